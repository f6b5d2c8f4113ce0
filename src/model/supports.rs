//! Contact **sites** and their **faces**: a site is a degree of freedom (a beam node's
//! deflection, or the s.d.o.f. mass) with two optional faces, the positive one (a stop at `+g`,
//! engaged while `x_d > g`) and the negative one (a stop at `-g`, engaged while `x_d < -g`),
//! each with its own gap (any finite real; negative = a preload or interference fit: the face is
//! engaged at `x = 0`; absent = no stop on that side), stiffness and dashpot. The paper's rod and
//! its s.d.o.f. (eq. 1, eq. A.1) are one site with two equal faces at gaps `x1`, `x2` (the
//! paper's "site 1" is the positive face, "site 2" the negative one).
//!
//! The contact state is the **set of engaged faces**, a [`FaceSet`] (bit `2 i` the positive face
//! of site `i`, bit `2 i + 1` its negative face), and one face is named by a [`FaceId`]
//! (`0+`, `1-`). A site whose two gaps sum to more than zero has three reachable states (the
//! paper's Free, Site1, Site2); a preloaded site (`g_pos + g_neg <= 0`) can have both faces
//! engaged at once, which the face set states directly (`docs/supports.md`).

/// Most contact sites of one model: 32 faces fit the 64 bits of a [`FaceSet`] with room to
/// spare; a fuel rod has 6-10 spacer grids.
pub const MAX_SITES: usize = 16;

/// The side of a face: the positive face stops `x_d > g`, the negative one `x_d < -g`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The stop at `+g` (the paper's site 1).
    Pos,
    /// The stop at `-g` (the paper's site 2).
    Neg,
}

impl Side {
    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Pos => Side::Neg,
            Side::Neg => Side::Pos,
        }
    }

    /// `+1` for [`Side::Pos`], `-1` for [`Side::Neg`]: the sign of the threshold `+g` / `-g`
    /// and of the inward (impact) velocity.
    pub fn sign(self) -> f64 {
        match self {
            Side::Pos => 1.0,
            Side::Neg => -1.0,
        }
    }

    /// `+` or `-`.
    pub fn symbol(self) -> char {
        match self {
            Side::Pos => '+',
            Side::Neg => '-',
        }
    }

    /// 0 for [`Side::Pos`], 1 for [`Side::Neg`] (the bit offset within a site).
    pub fn offset(self) -> usize {
        match self {
            Side::Pos => 0,
            Side::Neg => 1,
        }
    }

    /// The paper's site number of this side of a one-site model: 1 (positive), 2 (negative).
    pub fn paper_site(self) -> u8 {
        self.offset() as u8 + 1
    }
}

/// One face of a site, dimensionless (see [`super`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Gap in units of X0: the positive face engages above `+gap`, the negative below `-gap`.
    /// Any finite real; negative is a preload (the face is engaged at `x = 0`).
    pub gap: f64,
    /// Spring stiffness `k / (m omega0^2)`, > 0.
    pub stiffness: f64,
    /// Dashpot `c / (m omega0)` while engaged, >= 0 (0: purely elastic).
    pub damping: f64,
}

/// A contact site: one degree of freedom and its two optional faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Index of the site's degree of freedom in `x` (for the beam: `2 * node`).
    pub dof: usize,
    /// The positive face (stop at `+gap`), if any.
    pub pos: Option<Face>,
    /// The negative face (stop at `-gap`), if any.
    pub neg: Option<Face>,
}

impl Site {
    /// The face on `side`, if present.
    pub fn face(&self, side: Side) -> Option<&Face> {
        match side {
            Side::Pos => self.pos.as_ref(),
            Side::Neg => self.neg.as_ref(),
        }
    }

    /// The face on `side`, if present, for changing it (the wear study's gaps).
    pub fn face_mut(&mut self, side: Side) -> Option<&mut Face> {
        match side {
            Side::Pos => self.pos.as_mut(),
            Side::Neg => self.neg.as_mut(),
        }
    }

    /// Whether both faces can be engaged at once (both present, `g_pos + g_neg <= 0`): then
    /// every face threshold of the site must be watched in every state.
    pub fn overlaps(&self) -> bool {
        match (self.pos, self.neg) {
            (Some(p), Some(n)) => p.gap + n.gap <= 0.0,
            _ => false,
        }
    }

    /// The larger gap magnitude of the present faces (the root tolerance's length scale; 0
    /// without faces).
    pub fn gap_scale(&self) -> f64 {
        let p = self.pos.map_or(0.0, |f| f.gap.abs());
        let n = self.neg.map_or(0.0, |f| f.gap.abs());
        p.max(n)
    }
}

/// The set of engaged faces: bit `2 i` the positive face of site `i`, bit `2 i + 1` its
/// negative face. The empty set is free flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FaceSet(pub u64);

impl FaceSet {
    /// No face engaged.
    pub const FREE: FaceSet = FaceSet(0);

    /// The bit of face `side` of site `site`.
    pub fn bit(site: usize, side: Side) -> u64 {
        1u64 << (2 * site + side.offset())
    }

    /// Whether face `side` of site `site` is engaged.
    pub fn engaged(self, site: usize, side: Side) -> bool {
        self.0 & FaceSet::bit(site, side) != 0
    }

    /// This set with face `side` of site `site` toggled.
    pub fn toggled(self, site: usize, side: Side) -> FaceSet {
        FaceSet(self.0 ^ FaceSet::bit(site, side))
    }

    /// Whether face `f` is engaged.
    pub fn contains(self, f: FaceId) -> bool {
        self.engaged(f.site, f.side)
    }

    /// This set with face `f` toggled.
    pub fn toggled_face(self, f: FaceId) -> FaceSet {
        self.toggled(f.site, f.side)
    }

    /// Whether no face is engaged (free flight).
    pub fn is_free(self) -> bool {
        self.0 == 0
    }

    /// The engaged faces, by site then side.
    pub fn faces(self) -> impl Iterator<Item = FaceId> {
        (0..64usize)
            .filter(move |b| self.0 & (1u64 << b) != 0)
            .map(|b| FaceId {
                site: b / 2,
                side: if b % 2 == 0 { Side::Pos } else { Side::Neg },
            })
    }

    /// The name of the state in messages: `Free` for free flight, else the engaged faces
    /// (`0+ 1-`).
    pub fn name(self) -> String {
        if self.0 == 0 {
            "Free".into()
        } else {
            self.label()
        }
    }

    /// Text for messages: `free`, or the engaged faces as `0+ 1-` (site and side).
    pub fn label(self) -> String {
        if self.0 == 0 {
            return "free".into();
        }
        let mut v = Vec::new();
        for b in 0..64 {
            if self.0 & (1u64 << b) != 0 {
                v.push(format!("{}{}", b / 2, if b % 2 == 0 { '+' } else { '-' }));
            }
        }
        v.join(" ")
    }
}

/// One face of one site: `0+` (site 0's positive face, the paper's site 1), `0-` (the paper's
/// site 2), `3+`, ... Parsed from and printed as that text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FaceId {
    /// The site (index into [`super::System::sites`], from 0).
    pub site: usize,
    /// The side.
    pub side: Side,
}

impl FaceId {
    /// Site 0's positive face: the paper's site 1 and its impact section Sigma (eq. 2).
    pub const PAPER_SITE1: FaceId = FaceId {
        site: 0,
        side: Side::Pos,
    };
    /// Site 0's negative face: the paper's site 2.
    pub const PAPER_SITE2: FaceId = FaceId {
        site: 0,
        side: Side::Neg,
    };

    /// The face `side` of `site`.
    pub fn new(site: usize, side: Side) -> FaceId {
        FaceId { site, side }
    }

    /// The bit of this face in a [`FaceSet`].
    pub fn bit(self) -> u64 {
        FaceSet::bit(self.site, self.side)
    }

    /// The mirror face (`x -> -x`): the same site's other side.
    pub fn mirror(self) -> FaceId {
        FaceId {
            site: self.site,
            side: self.side.other(),
        }
    }

    /// The slot of this face among `2 * sites` (`2 site + side`).
    pub fn slot(self) -> usize {
        2 * self.site + self.side.offset()
    }
}

/// A face as the reports name it: on the paper's rod ([`super::System::paper_form`]) the
/// paper's site number (1 for `0+`, 2 for `0-`), on any other model the face; and its text name
/// (`site 1`, `site 1 +`). Serialized as `{"site": 1}` or `{"face": "1+"}` (flattened into the
/// record that holds it).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FaceTag {
    /// The paper's site number (1 or 2) of a face of the paper's rod; `None` otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub site: Option<u8>,
    /// The face (`1+`) of a model beyond the paper's rod; `None` for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub face: Option<FaceId>,
    /// The name in a text report (not serialized).
    #[serde(skip)]
    pub name: String,
}

impl FaceTag {
    /// The tag of face `f` of a model of the paper's form (`paper`) or not.
    pub fn new(paper: bool, f: FaceId) -> FaceTag {
        if paper {
            FaceTag {
                site: Some(f.side.paper_site()),
                face: None,
                name: format!("site {}", f.side.paper_site()),
            }
        } else {
            FaceTag {
                site: None,
                face: Some(f),
                name: format!("site {} {}", f.site, f.side.symbol()),
            }
        }
    }
}

impl std::fmt::Display for FaceId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}{}", self.site, self.side.symbol())
    }
}

impl std::str::FromStr for FaceId {
    type Err = String;

    /// `K+` or `K-` (`0+`, `3-`), K a site index.
    fn from_str(s: &str) -> Result<FaceId, String> {
        let t = s.trim();
        let (num, side) = match t.chars().last() {
            Some('+') => (&t[..t.len() - 1], Side::Pos),
            Some('-') => (&t[..t.len() - 1], Side::Neg),
            _ => return Err(format!("`{s}`: a face is K+ or K- (site K from 0)")),
        };
        let site = num
            .parse::<usize>()
            .map_err(|_| format!("`{s}`: a face is K+ or K- (site K from 0)"))?;
        Ok(FaceId { site, side })
    }
}

impl serde::Serialize for FaceId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for FaceId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<FaceId, D::Error> {
        let t = String::deserialize(d)?;
        t.parse().map_err(serde::de::Error::custom)
    }
}
