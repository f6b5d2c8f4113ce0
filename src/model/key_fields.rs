//! The fields of the indexed model keys: `contacts.K.<field>` ([`SiteField`]),
//! `loads.K.<field>` ([`LoadField`]) and `supports.K.<field>` ([`SupportField`]), each with its
//! scene name; the keys themselves are [`super::ModelKey`] (`keys.rs`).

/// A field of a site, `contacts.K.<field>` ([`super::SiteConfig`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SiteField {
    /// `node`: the beam node.
    Node,
    /// `gap_pos`: the positive face's gap (units of X0) or none.
    GapPos,
    /// `gap_neg`: the negative face's gap or none.
    GapNeg,
    /// `stiffness`: both faces' stiffness (N/m; the s.d.o.f.: the ratio w^2).
    Stiffness,
    /// `stiffness_pos`: the positive face's stiffness.
    StiffnessPos,
    /// `stiffness_neg`: the negative face's stiffness.
    StiffnessNeg,
    /// `dashpot_pos`: the positive face's dashpot (N s/m; the s.d.o.f.: `c / (m omega0)`).
    DashpotPos,
    /// `dashpot_neg`: the negative face's dashpot.
    DashpotNeg,
}

impl SiteField {
    /// Every field, in the order of [`super::SiteConfig`].
    pub const ALL: [SiteField; 8] = [
        SiteField::Node,
        SiteField::GapPos,
        SiteField::GapNeg,
        SiteField::Stiffness,
        SiteField::StiffnessPos,
        SiteField::StiffnessNeg,
        SiteField::DashpotPos,
        SiteField::DashpotNeg,
    ];

    /// The field's name (`gap_pos`).
    pub fn name(self) -> &'static str {
        match self {
            SiteField::Node => "node",
            SiteField::GapPos => "gap_pos",
            SiteField::GapNeg => "gap_neg",
            SiteField::Stiffness => "stiffness",
            SiteField::StiffnessPos => "stiffness_pos",
            SiteField::StiffnessNeg => "stiffness_neg",
            SiteField::DashpotPos => "dashpot_pos",
            SiteField::DashpotNeg => "dashpot_neg",
        }
    }
}

/// A field of an extra load, `loads.K.<field>` ([`super::LoadConfig`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LoadField {
    /// `node`: the beam node (clears `position_m`).
    Node,
    /// `position_m`: the position in m (clears `node`).
    PositionM,
    /// `amplitude`: N for the beam, beta units for the s.d.o.f.
    Amplitude,
    /// `phase`: the phase lag in rad.
    Phase,
    /// `static`: a constant load at the same place (N for the beam, beta units for the
    /// s.d.o.f.).
    Static,
}

impl LoadField {
    /// Every field, in the order of [`super::LoadConfig`].
    pub const ALL: [LoadField; 5] = [
        LoadField::Node,
        LoadField::PositionM,
        LoadField::Amplitude,
        LoadField::Phase,
        LoadField::Static,
    ];

    /// The field's name (`amplitude`).
    pub fn name(self) -> &'static str {
        match self {
            LoadField::Node => "node",
            LoadField::PositionM => "position_m",
            LoadField::Amplitude => "amplitude",
            LoadField::Phase => "phase",
            LoadField::Static => "static",
        }
    }
}

/// A field of a spring support, `supports.K.<field>` ([`super::SpringConfig`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SupportField {
    /// `node`: the beam node.
    Node,
    /// `k_tra`: the lateral spring in N/m.
    KTra,
    /// `k_rot`: the torsion spring in N m/rad.
    KRot,
}

impl SupportField {
    /// Every field, in the order of [`super::SpringConfig`].
    pub const ALL: [SupportField; 3] = [SupportField::Node, SupportField::KTra, SupportField::KRot];

    /// The field's name (`k_tra`).
    pub fn name(self) -> &'static str {
        match self {
            SupportField::Node => "node",
            SupportField::KTra => "k_tra",
            SupportField::KRot => "k_rot",
        }
    }
}
