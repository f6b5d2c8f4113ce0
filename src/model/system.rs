//! The dimensionless piecewise-linear system every task integrates (eq. 1 of the paper,
//! generalised to several supports):
//!
//! ```text
//! M x'' + C x' + K x = Re(F e^{i omega tau}) + omega^2 a M r cos(omega tau) + sum_faces f_face
//! f_face = -(k (x_d - g) + c v_d) e_d   positive face, engaged while x_d >  g
//! f_face = -(k (x_d + g) + c v_d) e_d   negative face, engaged while x_d < -g
//! ```
//!
//! (`d` a site's dof, `g` the face's gap, `k`, `c` its stiffness and dashpot; `F = force - i
//! force_sin`). The paper's rod and the s.d.o.f. of Appendix A are the one-site case with two
//! faces of equal stiffness at gaps `x1` (the paper's site 1) and `x2` (site 2).
//!
//! Every quantity is dimensionless: `x = X / X0` for every degree of freedom, `tau = omega0 t`,
//! `omega = Omega / omega0`, and every matrix divided by the reference mass `m` (the beam's total
//! mass, or the s.d.o.f. mass): `M / m`, `C / (m omega0)`, `K / (m omega0^2)`,
//! `f = F / (m omega0^2 X0)`, `k / (m omega0^2)`, `c / (m omega0)`. Energies are in units of
//! `m omega0^2 X0^2`.
//!
//! Base excitation: the supports (the stops and the clamped end's springs) move rigidly by
//! `a cos(omega tau)` (units of X0). In coordinates relative to the base, `x = X - a r cos`
//! (`r` the rigid lateral translation: 1 on every deflection dof, 0 on the rotations; for the
//! s.d.o.f. `r = 1`), the stops stay at their gaps and the base enters as the inertial load
//! `omega^2 a M r cos(omega tau)`: its amplitude grows as omega^2, so it is rebuilt at every
//! omega ([`System::harmonic_load`]). Displacements of a base-excited model are relative to the
//! base.

use super::rod::ConstantLoad;
use super::supports::{Face, FaceId, FaceSet, Side, Site, MAX_SITES};
use super::{invalid, ModelError};
use nalgebra::{Complex, DMatrix, DVector};

/// The mechanical energies of a state, in units of `m omega0^2 X0^2` (module docs): without
/// damping and harmonic load `total` is conserved, across contact switches too.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Energies {
    /// `v^T M v / 2`.
    pub kinetic: f64,
    /// `x^T K x / 2`: the beam's strain energy and its end and support springs'.
    pub strain: f64,
    /// `sum k (x_d -+ g)^2 / 2` over the engaged faces.
    pub contact: f64,
    /// The constant load's potential `-f_c^T x` (0 without a constant load).
    pub load: f64,
    /// The sum of the four.
    pub total: f64,
}

/// The contact-free part of every state's first-order matrix ([`System::first_order_base`]).
#[derive(Debug, Clone)]
pub struct FirstOrderBase {
    lu: nalgebra::linalg::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    minv_k: DMatrix<f64>,
    minv_c: DMatrix<f64>,
}

impl FirstOrderBase {
    /// `M`'s LU (nalgebra's, partial pivoting).
    pub fn mass_lu(&self) -> &nalgebra::linalg::LU<f64, nalgebra::Dyn, nalgebra::Dyn> {
        &self.lu
    }
}

/// A dimensionless structural system with contact sites (module docs).
///
/// Built by [`super::ModelConfig::build`] from a beam or s.d.o.f. configuration.
#[derive(Debug, Clone)]
pub struct System {
    /// Mass matrix `M / m` (n x n, symmetric positive definite).
    pub mass: DMatrix<f64>,
    /// Damping matrix `C / (m omega0)` without contact (n x n, symmetric positive
    /// semi-definite); [`System::damping_in`] adds the dashpots of the engaged faces.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix without contact `K / (m omega0^2)` (n x n, symmetric positive definite).
    pub stiffness: DMatrix<f64>,
    /// The cosine part of the harmonic load: `force cos(omega tau)` (n).
    pub force: DVector<f64>,
    /// The sine part of the harmonic load: the total load is
    /// `force cos(omega tau) + force_sin sin(omega tau)`, i.e. `Re(F e^{i omega tau})` with
    /// `F = force - i force_sin` (a load `A cos(omega tau - phi)` adds `A cos phi` and
    /// `A sin phi`). Zero without phases.
    pub force_sin: DVector<f64>,
    /// `a M r`, the base excitation's load per omega^2 (zero without base excitation): the
    /// base adds `omega^2 (a M r) cos(omega tau)` (module docs).
    pub base: DVector<f64>,
    /// The sine load per omega of a base excitation with the stops fixed in space
    /// (`base.fixed_stops`): `-a C r`, adding `omega base_sin sin(omega tau)`, the damping force
    /// of the moving base in absolute coordinates (module docs). Zero otherwise.
    pub base_sin: DVector<f64>,
    /// The contact sites (at most [`MAX_SITES`], at distinct dofs).
    pub sites: Vec<Site>,
    /// The reference frequency omega0 in rad/s that scales time (`tau = omega0 t`).
    /// For the s.d.o.f. model this is 1 (its time is dimensionless already).
    pub omega0: f64,
    /// The gap X0 in metres that scales displacements (1 for the s.d.o.f. model).
    pub x0: f64,
    /// The constant load (gravity, static point loads) and its static equilibrium, the rest
    /// state ([`ConstantLoad`]); `None` without one (the paper's rod). It enters every contact
    /// state's constant term ([`System::contact_load`]).
    pub constant: Option<ConstantLoad>,
    /// With the stops fixed in space (`base.fixed_stops`), what the strain energy needs of the
    /// moving base ([`BaseStrain`], [`System::energies_at`]); `None` otherwise.
    pub base_strain: Option<BaseStrain>,
}

/// The moving base's share of the strain energy in absolute coordinates (`base.fixed_stops`):
/// the springs and fixed ends are stretched by `X - r b`, not `X`, so with `b = a cos(omega
/// tau)` the strain energy is `X^T K X / 2 - cos (a K r)^T X + cos^2 a^2 r^T K r / 2`.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseStrain {
    /// `a K r` (n; projected `T^T a K r` in a reduced model).
    pub kr: DVector<f64>,
    /// The model's own cosine load, before `a K r` was added to [`System::force`] (n; projected
    /// in a reduced model): what a signal load drives (`integrate::signal::signal_load_vector`).
    pub force: DVector<f64>,
    /// `a^2 r^T K r` (of the full model).
    pub rkr: f64,
}

impl System {
    /// Number of degrees of freedom `n` (the first-order state has `2 n` components).
    pub fn ndof(&self) -> usize {
        self.mass.nrows()
    }

    /// The face `f`, if the model has it.
    pub fn face(&self, f: FaceId) -> Option<&Face> {
        self.sites.get(f.site).and_then(|s| s.face(f.side))
    }

    /// Every face the model has, by site then side.
    pub fn faces(&self) -> impl Iterator<Item = FaceId> + '_ {
        self.sites.iter().enumerate().flat_map(|(i, s)| {
            [Side::Pos, Side::Neg]
                .into_iter()
                .filter(move |&side| s.face(side).is_some())
                .map(move |side| FaceId::new(i, side))
        })
    }

    /// The dof of face `f`'s site.
    pub fn dof(&self, f: FaceId) -> usize {
        self.sites[f.site].dof
    }

    /// The threshold of face `f`: `+g` for a positive face, `-g` for a negative one (NaN for a
    /// face the model does not have).
    pub fn threshold(&self, f: FaceId) -> f64 {
        self.face(f)
            .map_or(f64::NAN, |face| f.side.sign() * face.gap)
    }

    /// The reference face: site 0's positive face (the paper's site 1, whose impacts make the
    /// section Sigma, eq. 2), or its negative face when it has none.
    pub fn reference_face(&self) -> FaceId {
        match self.sites.first() {
            Some(s) if s.pos.is_none() => FaceId::PAPER_SITE2,
            _ => FaceId::PAPER_SITE1,
        }
    }

    /// Whether the model is the paper's form: one site with both faces (the results then name
    /// the faces the paper's way, site 1 for `0+` and site 2 for `0-`).
    pub fn paper_form(&self) -> bool {
        self.sites.len() == 1 && self.sites[0].pos.is_some() && self.sites[0].neg.is_some()
    }

    /// The engaged faces at displacement `x` (length n): positive face engaged iff
    /// `x_d > gap`, negative iff `x_d < -gap`; exactly at a gap the face is not engaged (its
    /// elastic force is zero there).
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

    /// Stiffness matrix of state `s`: `K` plus `k e_d e_d^T` for every engaged face.
    pub fn stiffness_in(&self, s: FaceSet) -> DMatrix<f64> {
        let mut k = self.stiffness.clone();
        for (i, _, f) in self.engaged(s) {
            let d = self.sites[i].dof;
            k[(d, d)] += f.stiffness;
        }
        k
    }

    /// Damping matrix of state `s`: `C` plus `c e_d e_d^T` for every engaged face with a
    /// dashpot; exactly `C` otherwise.
    pub fn damping_in(&self, s: FaceSet) -> DMatrix<f64> {
        let mut c = self.damping.clone();
        for (i, _, f) in self.engaged(s) {
            if f.damping != 0.0 {
                let d = self.sites[i].dof;
                c[(d, d)] += f.damping;
            }
        }
        c
    }

    /// Constant load of state `s` (n): `+k g e_d` for an engaged positive face, `-k g e_d` for
    /// an engaged negative one, so that the elastic contact force is `-k x_d e_d` plus it; plus
    /// the model's constant load ([`System::constant`]) when it has one.
    pub fn contact_load(&self, s: FaceSet) -> DVector<f64> {
        let mut g = match &self.constant {
            Some(c) => c.load.clone(),
            None => DVector::zeros(self.ndof()),
        };
        for (i, side, f) in self.engaged(s) {
            let d = self.sites[i].dof;
            g[d] += match side {
                Side::Pos => f.stiffness * f.gap,
                Side::Neg => -f.stiffness * f.gap,
            };
        }
        g
    }

    /// Whether the model carries a sine load or a base excitation (beyond `force cos`).
    pub fn has_phased_load(&self) -> bool {
        self.force_sin.iter().any(|f| *f != 0.0)
            || self.base.iter().any(|b| *b != 0.0)
            || self.has_base_sine()
    }

    /// Whether the model carries the base's sine load (`base.fixed_stops`, [`System::base_sin`]).
    pub fn has_base_sine(&self) -> bool {
        self.base_sin.iter().any(|b| *b != 0.0)
    }

    /// The real load vector of `sin(omega tau)` at `omega`: `force_sin + omega base_sin`
    /// (exactly `force_sin` without the base's sine load).
    pub fn sine_load(&self, omega: f64) -> DVector<f64> {
        if !self.has_base_sine() {
            return self.force_sin.clone();
        }
        DVector::from_fn(self.ndof(), |i, _| {
            self.force_sin[i] + omega * self.base_sin[i]
        })
    }

    /// The complex harmonic load amplitude at `omega` (n): `F = force - i force_sin` plus the
    /// base excitation `omega^2 base` (real) and, with the stops fixed in space, `- i omega
    /// base_sin`. Without sine load and base it is `force + 0 i`.
    pub fn harmonic_load(&self, omega: f64) -> DVector<Complex<f64>> {
        let w2 = omega * omega;
        if self.has_base_sine() {
            let s = self.sine_load(omega);
            let c = self.cosine_load(omega);
            return DVector::from_fn(self.ndof(), |i, _| Complex::new(c[i], 0.0 - s[i]));
        }
        DVector::from_fn(self.ndof(), |i, _| {
            let base = self.base[i];
            let re = if base != 0.0 {
                self.force[i] + w2 * base
            } else {
                self.force[i]
            };
            // `0.0 - 0`: +0.0, the imaginary part of a real load.
            Complex::new(re, 0.0 - self.force_sin[i])
        })
    }

    /// The real load vector of `cos(omega tau)` at `omega`: `force + omega^2 base` (exactly
    /// `force` without base excitation).
    pub fn cosine_load(&self, omega: f64) -> DVector<f64> {
        if self.base.iter().all(|b| *b == 0.0) {
            return self.force.clone();
        }
        let w2 = omega * omega;
        DVector::from_fn(self.ndof(), |i, _| self.force[i] + w2 * self.base[i])
    }

    /// The first-order matrix `A_s = [[0, I], [-M^-1 K_s, -M^-1 C_s]]` of state `s` (2n x 2n),
    /// `K_s` = [`System::stiffness_in`], `C_s` = [`System::damping_in`].
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `M` is singular.
    pub fn first_order_matrix(&self, s: FaceSet) -> Result<DMatrix<f64>, ModelError> {
        self.first_order_matrix_from(&self.first_order_base()?, s)
    }

    /// What every state's first-order matrix shares: `M`'s LU, `M^-1 K` and `M^-1 C` without
    /// contact (`O(n^3)`, once per model; [`System::first_order_matrix_from`]).
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `M` is singular.
    pub fn first_order_base(&self) -> Result<FirstOrderBase, ModelError> {
        let lu = self.mass.clone().lu();
        let singular = || ModelError::Linalg("mass matrix is singular".into());
        let minv_k = lu.solve(&self.stiffness).ok_or_else(singular)?;
        let minv_c = lu.solve(&self.damping).ok_or_else(singular)?;
        Ok(FirstOrderBase { lu, minv_k, minv_c })
    }

    /// [`System::first_order_matrix`] from the model's [`FirstOrderBase`]: a face adds to one
    /// diagonal entry of `K_s` (and of `C_s` with a dashpot), so only the columns of the
    /// engaged sites' dofs are solved again (`O(n^2)` each). Bit for bit the matrix of a whole
    /// solve: the LU solves each column on its own, in the same operations
    /// (`tests::the_shared_base_gives_the_same_bits`).
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `M` is singular.
    pub fn first_order_matrix_from(
        &self,
        base: &FirstOrderBase,
        s: FaceSet,
    ) -> Result<DMatrix<f64>, ModelError> {
        let n = self.ndof();
        let mut minv_k = std::borrow::Cow::Borrowed(&base.minv_k);
        let mut minv_c = std::borrow::Cow::Borrowed(&base.minv_c);
        let singular = || ModelError::Linalg("mass matrix is singular".into());
        let mut solved: Vec<usize> = Vec::new();
        for (i, _, _) in self.engaged(s) {
            let d = self.sites[i].dof;
            // Both faces of a preloaded site may be engaged: its column once.
            if solved.contains(&d) {
                continue;
            }
            solved.push(d);
            // The column of `K_s` (`C_s`) at `d`, summed as `stiffness_in` (`damping_in`) does.
            let (mut kd, mut cd) = (self.stiffness.column(d).into_owned(), None);
            for (j, _, f) in self.engaged(s) {
                if self.sites[j].dof == d {
                    kd[d] += f.stiffness;
                    if f.damping != 0.0 {
                        let c = cd.get_or_insert_with(|| self.damping.column(d).into_owned());
                        c[d] += f.damping;
                    }
                }
            }
            let x = base.lu.solve(&kd).ok_or_else(singular)?;
            minv_k.to_mut().set_column(d, &x);
            if let Some(c) = cd {
                let y = base.lu.solve(&c).ok_or_else(singular)?;
                minv_c.to_mut().set_column(d, &y);
            }
        }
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

    /// The contact forces at `x`, `v` (n): every engaged face's `-(k (x_d -+ g) + c v_d)`. The
    /// elastic part is continuous and zero at the thresholds; with a dashpot the force jumps by
    /// `c v_d` there.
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

    /// Elastic energy stored in the faces engaged at `x`: `sum k (x_d -+ g)^2 / 2` (the
    /// dashpots store none).
    pub fn contact_energy(&self, x: &[f64]) -> f64 {
        self.contact_energy_in(self.faces_of(x), x)
    }

    /// Elastic energy of the faces of state `s` at `x`.
    pub fn contact_energy_in(&self, s: FaceSet, x: &[f64]) -> f64 {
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

    /// The energies of a state at time `tau` of forcing frequency `omega`: [`System::energies`],
    /// with the strain energy of the springs and fixed ends measured from the moving base when
    /// the stops are fixed in space ([`BaseStrain`]; bit for bit [`System::energies`] otherwise).
    pub fn energies_at(
        &self,
        x: &DVector<f64>,
        v: &DVector<f64>,
        omega: f64,
        tau: f64,
    ) -> Energies {
        let mut e = self.energies(x, v);
        if let Some(bs) = &self.base_strain {
            let c = (omega * tau).cos();
            e.strain += -c * bs.kr.dot(x) + 0.5 * c * c * bs.rkr;
            e.total = e.kinetic + e.strain + e.contact + e.load;
        }
        e
    }

    /// The energies of a state (units of `m omega0^2 X0^2`): kinetic, strain (beam and its
    /// springs), contact (engaged faces) and the constant load's potential.
    pub fn energies(&self, x: &DVector<f64>, v: &DVector<f64>) -> Energies {
        let kinetic = 0.5 * v.dot(&(&self.mass * v));
        let strain = 0.5 * x.dot(&(&self.stiffness * x));
        // `+ 0.0`: an empty sum is -0.0, printed `-0.0`.
        let contact = self.contact_energy(x.as_slice()) + 0.0;
        let load = self.constant.as_ref().map_or(0.0, |c| -c.load.dot(x));
        Energies {
            kinetic,
            strain,
            contact,
            load,
            total: kinetic + strain + contact + load,
        }
    }

    /// Total mechanical energy `v^T M v / 2 + x^T K x / 2 + contact energy` of a state, less
    /// the constant load's work `f_c^T x` when the model has one (its potential).
    pub fn energy(&self, x: &DVector<f64>, v: &DVector<f64>) -> f64 {
        let e = 0.5 * v.dot(&(&self.mass * v))
            + 0.5 * x.dot(&(&self.stiffness * x))
            + self.contact_energy(x.as_slice());
        match &self.constant {
            Some(c) => e - c.load.dot(x),
            None => e,
        }
    }

    /// Whether `x -> -x, tau -> tau + pi / omega` maps solutions to solutions: every site's two
    /// faces equal (same presence, gap, stiffness, dashpot). Loads and base only change sign
    /// under the half-period shift, so they never break it. When false, a mirror orbit is no
    /// solution and must not be reported.
    pub fn is_mirror_symmetric(&self) -> bool {
        self.sites.iter().all(|s| s.pos == s.neg)
    }

    /// The mirror image of a state vector: `(x, v) -> (-x, -v)`. On a mirror-symmetric model
    /// the map `x -> -x, tau -> tau + pi / omega` takes solutions to solutions.
    pub fn mirror(y: &DVector<f64>) -> DVector<f64> {
        -y
    }

    /// Check the sites: at least one and at most [`MAX_SITES`], dofs in range and distinct,
    /// finite gaps, stiffness > 0, dashpot >= 0, at least one face per site.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `contacts.K.<field>`.
    pub fn check(&self) -> Result<(), ModelError> {
        if self.sites.len() > MAX_SITES {
            return Err(invalid(
                "contacts",
                format!("{} sites", self.sites.len()),
                format!("at most {MAX_SITES} sites"),
            ));
        }
        if self.sites.is_empty() {
            return Err(invalid("contacts", "no site", "at least one contact site"));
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
            for side in [Side::Pos, Side::Neg] {
                let Some(f) = s.face(side) else { continue };
                let name = if side == Side::Pos { "pos" } else { "neg" };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelConfig, SiteConfig};

    /// The first-order matrix from the shared base is bit for bit that of a whole solve of
    /// `M^-1 K_s` and `M^-1 C_s`, on the paper's rod and on a 24-element rod with 4 sites, one
    /// face with a dashpot, one preloaded (gap -0.5), in every state of up to two faces.
    #[test]
    fn the_shared_base_gives_the_same_bits() {
        let mut big = ModelConfig::default();
        big.beam.elements = 24;
        big.contact.node = 24;
        big.contacts = (0..4)
            .map(|k| SiteConfig {
                node: (k > 0).then_some(6 * k),
                dashpot_pos: (k == 2).then_some(40.0),
                gap_neg: (k == 3).then_some(Some(-0.5)),
                ..SiteConfig::default()
            })
            .collect();
        for cfg in [ModelConfig::default(), big] {
            let sys = cfg.build().unwrap();
            let base = sys.first_order_base().unwrap();
            let faces = 2 * sys.sites.len();
            let mut states = vec![FaceSet::FREE];
            for a in 0..faces {
                states.push(FaceSet(1 << a));
                for b in a + 1..faces {
                    states.push(FaceSet((1 << a) | (1 << b)));
                }
            }
            let bits = |m: &DMatrix<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for s in states {
                let lu = sys.mass.clone().lu();
                let minv_k = lu.solve(&sys.stiffness_in(s)).unwrap();
                let minv_c = lu.solve(&sys.damping_in(s)).unwrap();
                let n = sys.ndof();
                let mut whole = DMatrix::zeros(2 * n, 2 * n);
                for i in 0..n {
                    whole[(i, n + i)] = 1.0;
                    for j in 0..n {
                        whole[(n + i, j)] = -minv_k[(i, j)];
                        whole[(n + i, n + j)] = -minv_c[(i, j)];
                    }
                }
                let from = sys.first_order_matrix_from(&base, s).unwrap();
                assert_eq!(bits(&from), bits(&whole), "state {}", s.name());
            }
        }
    }
}
