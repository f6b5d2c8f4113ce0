//! The paper's rod stated as a site list is the paper's rod, bit for bit: the one-site model of
//! the `contact` shorthand (`contact.node`, `contact.gap1`, `contact.gap2`, `contact.stiffness`,
//! the `contact.damping` rule) and the same values given as site 0's keys (`contacts.0.node`,
//! `contacts.0.gap_pos`, `contacts.0.gap_neg`, `contacts.0.stiffness_pos`,
//! `contacts.0.stiffness_neg`, and the dashpots `contacts.0.dashpot_pos` / `_neg` when the
//! contact is damped) build the same [`System`] (every `f64` compared by its bits), and the exact
//! integrator gives exactly the same events and states on both (bits again, not a tolerance), on
//! the default beam, the beam with the contact dashpot, a beam with unequal gaps and the default
//! s.d.o.f.

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::{ModelConfig, ModelKind, System};

use crate::support::models;
use models::site_list;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The two systems are the same, every value by its bits.
fn assert_same_system(label: &str, a: &System, b: &System) {
    assert_eq!(
        bits(a.mass.as_slice()),
        bits(b.mass.as_slice()),
        "{label}: mass"
    );
    assert_eq!(
        bits(a.damping.as_slice()),
        bits(b.damping.as_slice()),
        "{label}: damping"
    );
    assert_eq!(
        bits(a.stiffness.as_slice()),
        bits(b.stiffness.as_slice()),
        "{label}: stiffness"
    );
    assert_eq!(
        bits(a.force.as_slice()),
        bits(b.force.as_slice()),
        "{label}: force"
    );
    assert_eq!(
        bits(a.force_sin.as_slice()),
        bits(b.force_sin.as_slice()),
        "{label}: force_sin"
    );
    assert_eq!(
        bits(a.base.as_slice()),
        bits(b.base.as_slice()),
        "{label}: base"
    );
    assert_eq!(a.omega0.to_bits(), b.omega0.to_bits(), "{label}: omega0");
    assert_eq!(a.x0.to_bits(), b.x0.to_bits(), "{label}: x0");
    assert_eq!(a.sites.len(), 1, "{label}: one site");
    assert_eq!(a.sites.len(), b.sites.len(), "{label}: site count");
    for (s, t) in a.sites.iter().zip(&b.sites) {
        assert_eq!(s.dof, t.dof, "{label}: site dof");
        for (f, g) in [(s.pos, t.pos), (s.neg, t.neg)] {
            let fb = f.map(|f| bits(&[f.gap, f.stiffness, f.damping]));
            let gb = g.map(|g| bits(&[g.gap, g.stiffness, g.damping]));
            assert_eq!(fb, gb, "{label}: face {f:?} vs {g:?}");
        }
    }
}

/// Build the shorthand model and its site-list twin, check they are one system, and run the
/// exact integrator on both from rest over `periods` periods in lockstep: the same states,
/// times, faces and events, by their bits. Returns the number of switches.
fn compare(label: &str, cfg: &ModelConfig, omega: f64, periods: u64) -> usize {
    let short = cfg.build().expect("shorthand model");
    let listed = site_list(cfg).build().expect("site-list model");
    assert_same_system(label, &short, &listed);
    assert!(
        short.paper_form() && listed.paper_form(),
        "{label}: the paper's form"
    );
    let mut one = ExactIntegrator::new(&short, omega).expect("integrator on the shorthand");
    let mut two = ExactIntegrator::new(&listed, omega).expect("integrator on the site list");
    let mut a = State::at_rest(&short);
    let mut b = State::at_rest(&listed);
    let until = Time::period_start(periods);
    let mut events = 0;
    loop {
        let sa = one.step(&mut a, until).expect("shorthand step");
        let sb = two.step(&mut b, until).expect("site-list step");
        assert_eq!(
            bits(a.y.as_slice()),
            bits(b.y.as_slice()),
            "{label}: states differ after {events} events"
        );
        assert_eq!(
            a.time, b.time,
            "{label}: times differ after {events} events"
        );
        assert_eq!(a.faces, b.faces, "{label}: contact states differ");
        match (sa, sb) {
            (Step::Reached, Step::Reached) => return events,
            (Step::Contact(_), Step::Contact(_)) => {
                let (ea, eb) = (one.events(), two.events());
                assert_eq!(
                    ea.len(),
                    1,
                    "{label}: a one-site switch is never simultaneous"
                );
                assert_eq!(ea.len(), eb.len(), "{label}: switch counts of a step");
                for (e, f) in ea.iter().zip(eb) {
                    assert_eq!(
                        (
                            e.tau.to_bits(),
                            e.x.to_bits(),
                            e.v.to_bits(),
                            e.face,
                            e.kind
                        ),
                        (
                            f.tau.to_bits(),
                            f.x.to_bits(),
                            f.v.to_bits(),
                            f.face,
                            f.kind
                        ),
                        "{label}: event {events} differs: {e:?} vs {f:?}"
                    );
                    assert_eq!(e.time, f.time, "{label}: event {events} time");
                }
                events += 1;
            }
            other => panic!("{label}: step outcomes differ after {events} events: {other:?}"),
        }
    }
}

#[test]
fn site_list_is_bit_identical_to_the_paper_model() {
    let beam = ModelConfig::default();
    let n = compare("default beam, omega 6.505", &beam, 6.505, 40);
    assert!(n > 40, "the comparison needs impacts, got {n}");
    compare("default beam, omega 3.2", &beam, 3.2, 30);
    let mut c = ModelConfig::default();
    c.contact.damping = true;
    compare("beam with contact dashpot", &c, 6.505, 30);
    let mut c = ModelConfig::default();
    c.contact.gap1 = Some(0.7);
    c.contact.gap2 = Some(1.6);
    compare("beam with unequal gaps", &c, 5.0, 30);
    let c = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    let n = compare("s.d.o.f., omega 4.4", &c, 4.4, 200);
    assert!(n > 100, "the comparison needs impacts, got {n}");
    let mut c = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    c.contact.damping = true;
    compare("s.d.o.f. with contact dashpot, omega 4.4", &c, 4.4, 100);
}
