//! A rod on several supports (issue 14): contact **sites** at degrees of freedom, each with two
//! **faces** (positive and negative side), every face with its own gap (any real number;
//! negative = preload / interference fit; absent = no stop on that side), stiffness and dashpot;
//! several harmonic loads with phase; base excitation. The paper's one-site rod
//! ([`System::contact`]) is the special case [`Supported::from_system`].
//!
//! ```text
//! M x'' + C x' + K x = Re(F e^{i omega tau}) + omega^2 a M r cos(omega tau) + sum_faces f_face
//! f_face = -(k (x_d - g) + c v_d) e_d   positive face, engaged while x_d >  g
//! f_face = -(k (x_d + g) + c v_d) e_d   negative face, engaged while x_d < -g
//! ```
//!
//! (`d` the site's dof, `g` the face's gap, `k`, `c` its stiffness and dashpot, all
//! dimensionless as in [`super`]). Each face is engaged or not: the contact state is the set of
//! engaged faces, a [`FaceSet`] (bit `2 i` the positive face of site `i`, bit `2 i + 1` its
//! negative face). A site whose two gaps sum to more than zero has three reachable states (the
//! paper's Free, Site1, Site2); a preloaded site (`g_pos + g_neg <= 0`) can have both faces
//! engaged at once, which the face set states directly. `docs/supports.md` says why.
//!
//! Base excitation: the supports (the stops and the clamped end's springs) move rigidly by
//! `a cos(omega tau)` (units of X0). In coordinates relative to the base, `x = X - a r cos`
//! (`r` the rigid lateral translation: 1 on every deflection dof, 0 on the rotations; for the
//! s.d.o.f. `r = 1`), the stops stay at their gaps and the base enters as the inertial load
//! `omega^2 a M r cos(omega tau)`: its amplitude grows as omega^2, so it is rebuilt at every
//! omega ([`Supported::harmonic_load`]). Displacements of a base-excited model are relative to
//! the base.

use super::{ContactState, ModelError, System};
use nalgebra::{Complex, DMatrix, DVector};

/// Most contact sites of one model: 32 faces fit the 64 bits of a [`FaceSet`] with room to
/// spare; a fuel rod has 6-10 spacer grids.
pub const MAX_SITES: usize = 16;

/// The side of a face: the positive face stops `x_d > g`, the negative one `x_d < -g`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The stop at `+g` (the paper's site 1).
    Pos,
    /// The stop at `-g` (the paper's site 2).
    Neg,
}

impl Side {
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

    /// The paper's one-site state of site 0, `None` when both its faces are engaged (preload).
    pub fn one_site(self) -> Option<ContactState> {
        match (self.engaged(0, Side::Pos), self.engaged(0, Side::Neg)) {
            (false, false) => Some(ContactState::Free),
            (true, false) => Some(ContactState::Site1),
            (false, true) => Some(ContactState::Site2),
            (true, true) => None,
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

/// A dimensionless system on several supports: the structure of [`System`] (mass, damping,
/// stiffness, the real load `force` of `force cos(omega tau)`, omega0, X0; its `contact` field
/// is not used), the sites, the sine part of the loads and the base excitation.
#[derive(Debug, Clone)]
pub struct Supported {
    /// The structure; `sys.force` is the cosine part of the harmonic load.
    pub sys: System,
    /// The contact sites (at most [`MAX_SITES`], at distinct dofs).
    pub sites: Vec<Site>,
    /// The sine part of the harmonic load: the total load is
    /// `force cos(omega tau) + force_sin sin(omega tau)`, i.e. `Re(F e^{i omega tau})` with
    /// `F = force - i force_sin` (a load `A cos(omega tau - phi)` adds `A cos phi` and
    /// `A sin phi`). Zero without phases.
    pub force_sin: DVector<f64>,
    /// `a M r`, the base excitation's load per omega^2 (zero without base excitation): the
    /// base adds `omega^2 (a M r) cos(omega tau)` (module docs).
    pub base: DVector<f64>,
}

impl Supported {
    /// The paper's one-site model as a supported system: site 0 at `sys.contact.dof` with both
    /// faces of stiffness `sys.contact.stiffness`, dashpot `sys.contact.damping` and gaps
    /// `gap1`, `gap2`; no sine load, no base excitation. Its matrices are those of `sys`
    /// operation for operation (`tests/supports_identity.rs`).
    pub fn from_system(sys: &System) -> Supported {
        let c = sys.contact;
        let face = |gap| Face {
            gap,
            stiffness: c.stiffness,
            damping: c.damping,
        };
        let n = sys.ndof();
        Supported {
            sys: sys.clone(),
            sites: vec![Site {
                dof: c.dof,
                pos: Some(face(c.gap1)),
                neg: Some(face(c.gap2)),
            }],
            force_sin: DVector::zeros(n),
            base: DVector::zeros(n),
        }
    }

    /// Number of degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.sys.ndof()
    }

    /// The engaged faces at displacement `x` (length n): positive face engaged iff
    /// `x_d > gap`, negative iff `x_d < -gap`; exactly at a gap the face is not engaged (its
    /// elastic force is zero there), as [`ContactState::of_displacement`].
    pub fn faces_of(&self, x: &[f64]) -> FaceSet {
        let mut s = 0u64;
        for (i, site) in self.sites.iter().enumerate() {
            let xd = x[site.dof];
            if site.pos.is_some_and(|f| xd > f.gap) {
                s |= FaceSet::bit(i, Side::Pos);
            }
            if site.neg.is_some_and(|f| xd < -f.gap) {
                s |= FaceSet::bit(i, Side::Neg);
            }
        }
        FaceSet(s)
    }

    /// The engaged faces of `s`, as (site, side, face).
    pub fn engaged(&self, s: FaceSet) -> impl Iterator<Item = (usize, Side, &Face)> + '_ {
        self.sites.iter().enumerate().flat_map(move |(i, site)| {
            [Side::Pos, Side::Neg]
                .into_iter()
                .filter_map(move |side| site.face(side).map(|f| (i, side, f)))
                .filter(move |(i, side, _)| s.engaged(*i, *side))
        })
    }

    /// Stiffness matrix of state `s`: `K` plus `k e_d e_d^T` for every engaged face (one face
    /// of one site: the operations of [`System::stiffness_in`]).
    pub fn stiffness_in(&self, s: FaceSet) -> DMatrix<f64> {
        let mut k = self.sys.stiffness.clone();
        for (i, _, f) in self.engaged(s) {
            let d = self.sites[i].dof;
            k[(d, d)] += f.stiffness;
        }
        k
    }

    /// Damping matrix of state `s`: `C` plus `c e_d e_d^T` for every engaged face with a
    /// dashpot (as [`System::damping_in`]).
    pub fn damping_in(&self, s: FaceSet) -> DMatrix<f64> {
        let mut c = self.sys.damping.clone();
        for (i, _, f) in self.engaged(s) {
            if f.damping != 0.0 {
                let d = self.sites[i].dof;
                c[(d, d)] += f.damping;
            }
        }
        c
    }

    /// Constant load of state `s` (n): `+k g e_d` for an engaged positive face, `-k g e_d` for
    /// an engaged negative one, so that the elastic contact force is `-k x_d e_d` plus it.
    pub fn contact_load(&self, s: FaceSet) -> DVector<f64> {
        let mut g = DVector::zeros(self.ndof());
        for (i, side, f) in self.engaged(s) {
            let d = self.sites[i].dof;
            g[d] += match side {
                Side::Pos => f.stiffness * f.gap,
                Side::Neg => -f.stiffness * f.gap,
            };
        }
        g
    }

    /// The complex harmonic load amplitude at `omega` (n): `F = force - i force_sin` plus the
    /// base excitation `omega^2 base` (real). Without sine load and base it is `force + 0 i`,
    /// the value the one-site tables use.
    pub fn harmonic_load(&self, omega: f64) -> DVector<Complex<f64>> {
        let w2 = omega * omega;
        DVector::from_fn(self.ndof(), |i, _| {
            let base = self.base[i];
            let re = if base != 0.0 {
                self.sys.force[i] + w2 * base
            } else {
                self.sys.force[i]
            };
            // `0.0 - 0`: +0.0, the imaginary part the one-site tables use.
            Complex::new(re, 0.0 - self.force_sin[i])
        })
    }

    /// The first-order matrix `[[0, I], [-M^-1 K_s, -M^-1 C_s]]` of state `s` (as
    /// [`System::first_order_matrix`]).
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `M` is singular.
    pub fn first_order_matrix(&self, s: FaceSet) -> Result<DMatrix<f64>, ModelError> {
        let n = self.ndof();
        let lu = self.sys.mass.clone().lu();
        let minv_k = lu
            .solve(&self.stiffness_in(s))
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let minv_c = lu
            .solve(&self.damping_in(s))
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -minv_k[(i, j)];
                a[(n + i, n + j)] = -minv_c[(i, j)];
            }
        }
        Ok(a)
    }

    /// The contact forces at `x`, `v` (n): every engaged face's `-(k (x_d -+ g) + c v_d)`.
    pub fn contact_force(&self, x: &[f64], v: &[f64]) -> DVector<f64> {
        let s = self.faces_of(x);
        let mut f = DVector::zeros(self.ndof());
        for (i, side, face) in self.engaged(s) {
            let d = self.sites[i].dof;
            let shift = match side {
                Side::Pos => x[d] - face.gap,
                Side::Neg => x[d] + face.gap,
            };
            f[d] -= face.stiffness * shift + face.damping * v[d];
        }
        f
    }

    /// Elastic energy stored in the engaged faces at `x`: `sum k (x_d -+ g)^2 / 2`.
    pub fn contact_energy(&self, x: &[f64]) -> f64 {
        let s = self.faces_of(x);
        self.engaged(s)
            .map(|(i, side, f)| {
                let xd = x[self.sites[i].dof];
                let d = match side {
                    Side::Pos => xd - f.gap,
                    Side::Neg => xd + f.gap,
                };
                0.5 * f.stiffness * d * d
            })
            .sum()
    }

    /// Whether `x -> -x, tau -> tau + pi / omega` maps solutions to solutions: every site's two
    /// faces equal (same presence, gap, stiffness, dashpot). Loads and base only change sign
    /// under the half-period shift, so they never break it. When false, a mirror orbit is no
    /// solution and must not be reported.
    pub fn is_mirror_symmetric(&self) -> bool {
        self.sites.iter().all(|s| s.pos == s.neg)
    }

    /// Check the sites: at most [`MAX_SITES`], dofs in range and distinct, finite gaps,
    /// stiffness > 0, dashpot >= 0, at least one face per site.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `contacts.K.<field>`.
    pub fn check(&self) -> Result<(), ModelError> {
        use super::invalid;
        if self.sites.len() > MAX_SITES {
            return Err(invalid(
                "contacts",
                format!("{} sites", self.sites.len()),
                format!("at most {MAX_SITES} sites"),
            ));
        }
        let n = self.ndof();
        for (k, s) in self.sites.iter().enumerate() {
            if s.dof >= n {
                return Err(invalid(
                    &format!("contacts.{k}.node"),
                    s.dof,
                    format!("a dof below {n}"),
                ));
            }
            if self.sites[..k].iter().any(|o| o.dof == s.dof) {
                return Err(invalid(
                    &format!("contacts.{k}.node"),
                    s.dof,
                    "a node no other site uses",
                ));
            }
            if s.pos.is_none() && s.neg.is_none() {
                return Err(invalid(
                    &format!("contacts.{k}.gap_pos"),
                    "none (and gap_neg none)",
                    "at least one face per site",
                ));
            }
            for (side, name) in [(Side::Pos, "pos"), (Side::Neg, "neg")] {
                let Some(f) = s.face(side) else { continue };
                if !f.gap.is_finite() {
                    return Err(invalid(
                        &format!("contacts.{k}.gap_{name}"),
                        f.gap,
                        "a finite number or none",
                    ));
                }
                if !(f.stiffness.is_finite() && f.stiffness > 0.0) {
                    return Err(invalid(
                        &format!("contacts.{k}.stiffness_{name}"),
                        f.stiffness,
                        "a finite number > 0",
                    ));
                }
                if !(f.damping.is_finite() && f.damping >= 0.0) {
                    return Err(invalid(
                        &format!("contacts.{k}.dashpot_{name}"),
                        f.damping,
                        "a finite number >= 0",
                    ));
                }
            }
        }
        Ok(())
    }
}
