//! How the reports name faces and events. The paper's rod (one site with both faces,
//! [`System::paper_form`]) keeps the paper's names, site 1 (`0+`) and site 2 (`0-`), and the
//! reports their documented one-site form; any other model names its faces `site K +` /
//! `site K -` (sites from 0, `contacts.K`).

use crate::model::{FaceId, Side, System};
use crate::simulation::{Event, EventKind};
use serde::Serialize;

/// The name of face `f` in a report: `site 1` / `site 2` for the paper's rod, else `site K +`.
pub fn face_label(sys: &System, f: FaceId) -> String {
    crate::model::FaceTag::new(sys.paper_form(), f).name
}

/// One contact switch as a report serializes it: for the paper's rod
/// `{"tau", "site": 1|2, "kind", "x", "v"}`, for any other model
/// `{"face": "site K +", "tau", "site": K, "side": "pos"|"neg", "kind", "x", "v"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRecord {
    /// The face's name (`site 1 +`); absent for the paper's rod.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub face: Option<String>,
    /// Dimensionless time tau of the switch.
    pub tau: f64,
    /// The paper's site number (1, 2) for the paper's rod; the site index (from 0) otherwise.
    pub site: usize,
    /// The side of the face; absent for the paper's rod.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    /// Enter or leave.
    pub kind: EventKind,
    /// The site's displacement at the switch (the threshold).
    pub x: f64,
    /// The site's velocity at the switch.
    pub v: f64,
    /// The face (not serialized).
    #[serde(skip)]
    pub id: FaceId,
}

impl EventRecord {
    /// The record of `e` of a run of `sys`.
    pub fn of(sys: &System, e: &Event) -> EventRecord {
        let paper = sys.paper_form();
        EventRecord {
            face: (!paper).then(|| face_label(sys, e.face)),
            tau: e.tau,
            site: if paper {
                usize::from(e.face.side.paper_site())
            } else {
                e.face.site
            },
            side: (!paper).then_some(e.face.side),
            kind: e.kind,
            x: e.x,
            v: e.v,
            id: e.face,
        }
    }
}
