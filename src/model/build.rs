//! Assembly of the dimensionless [`System`] (eq. 1) from a validated [`ModelConfig`]: the top
//! of the model layer, above [`super::beam`] (FE matrices), [`super::modes`] (eigenproblem),
//! [`super::sdof`] and [`super::validate`].

use super::config::{BeamConfig, ContactConfig, ForceConfig, ModelConfig, ModelKind, Omega0};
use super::rod::{self, ConstantLoad, SpringConfig};
use super::supports::{Face, Site};
use super::supports_config::Gap;
use super::validate::show;
use super::{beam, invalid, modes, sdof, ModelError, System};
use nalgebra::DVector;

/// The window `[w1 / 1e3, w1 * 1e3]` in rad/s that omega0 must lie in, for the fundamental
/// eigenfrequency `w1` of the beam without contact: farther, the dimensionless matrices are
/// scaled so far from 1 that the integrators' round-off tolerances no longer apply. Both ends
/// allowed.
pub fn omega0_window(w1: f64) -> (f64, f64) {
    (w1 * 1e-3, w1 * 1e3)
}

impl ModelConfig {
    /// Validate and assemble the dimensionless [`System`]: the structure (beam or s.d.o.f.),
    /// load 0, then the sites, extra loads and base excitation
    /// (`attach_supports`).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for a value out of range (including an omega0 outside
    /// [`omega0_window`]), [`ModelError::Linalg`] if the assembled matrices cannot be factorized.
    pub fn build(&self) -> Result<System, ModelError> {
        let sys = self.build_unreduced()?;
        if self.reduction.is_full() {
            return Ok(sys);
        }
        Ok(self.reduction.reduce(&sys)?.0.system)
    }

    /// The model's reduction (`reduction.*`), with its basis `T` and, for `reduction.tolerance`,
    /// the modes chosen; `None` for the full model.
    ///
    /// # Errors
    /// As [`ModelConfig::build`].
    pub fn build_reduction(
        &self,
    ) -> Result<
        Option<(
            super::reduction::Reduction,
            Option<super::reduction::ModeChoice>,
        )>,
        ModelError,
    > {
        if self.reduction.is_full() {
            self.validate()?;
            return Ok(None);
        }
        Ok(Some(self.reduction.reduce(&self.build_unreduced()?)?))
    }

    /// The assembled model without its reduction (the validation included).
    fn build_unreduced(&self) -> Result<System, ModelError> {
        self.validate()?;
        let mut sys = match self.model {
            ModelKind::Beam => {
                beam_system_with(&self.beam, &self.supports, &self.contact, &self.force)
                    .map_err(|e| ill_conditioned(&self.beam, e))?
            }
            ModelKind::Sdof => sdof::build_system(&self.sdof),
        };
        attach_supports(self, &mut sys)?;
        Ok(sys)
    }
}

/// A factorization failure of a beam whose values are each in range says which values set the
/// conditioning (it once said only "linear algebra failure: mass matrix has a
/// non-positive eigenvalue ..." for `beam.length=6.4e-4` with `beam.elements=256`).
fn ill_conditioned(b: &BeamConfig, e: ModelError) -> ModelError {
    match e {
        ModelError::Linalg(m) => ModelError::Linalg(format!(
            "{m}: the beam's mass and stiffness matrices are too ill-conditioned to factorize in \
             f64 with these values together (element length beam.length / beam.elements = \
             {:e} m, beam.flexural_rigidity = {:e} N m^2, beam.density * beam.area = {:e} kg/m; \
             Table 1: 0.16 m, 24.9 N m^2, 0.6625 kg/m); move them toward Table 1 or use fewer elements",
            b.length / b.elements as f64,
            b.flexural_rigidity,
            b.density * b.area
        )),
        other => other,
    }
}

/// Assemble the dimensionless [`System`] of the beam (eq. 1) with load 0 (`force`) and no site
/// yet (the sites are attached by [`ModelConfig::build`]).
///
/// omega0 follows `b.omega0` ([`Omega0`]): the fundamental eigenfrequency of the beam without
/// contact, `sqrt(k1 / m)` (Appendix A), or a given value.
///
/// # Errors
/// [`ModelError::Linalg`] if the mass matrix is not positive definite;
/// [`ModelError::InvalidParameter`] for an omega0 farther than three decades from the
/// fundamental eigenfrequency.
pub fn beam_system(
    b: &BeamConfig,
    c: &ContactConfig,
    f: &ForceConfig,
) -> Result<System, ModelError> {
    beam_system_with(b, &[], c, f)
}

/// [`beam_system`] with the spring supports `supports` and the end conditions of `b`: the
/// constrained dofs removed from every matrix and load ([`rod::free_dofs`]).
///
/// # Errors
/// As [`beam_system`]; [`ModelError::InvalidParameter`] naming `beam.end0` for ends and
/// supports that leave a rigid-body motion, `force.node` for a force at a fixed deflection.
pub fn beam_system_with(
    b: &BeamConfig,
    supports: &[SpringConfig],
    c: &ContactConfig,
    f: &ForceConfig,
) -> Result<System, ModelError> {
    let (m, k) = rod::assemble(b, supports);
    let w1 = match modes::eigenfrequencies(&m, &k) {
        Err(ModelError::Linalg(msg))
            if msg.contains("stiffness") && (rod::constrained(b) || !supports.is_empty()) =>
        {
            return Err(invalid(
                "beam.end0",
                b.end0.name(),
                format!(
                    "ends and supports that hold the beam without a rigid-body motion \
                     (beam.end1 = {}, {} spring supports: {msg})",
                    b.end1.name(),
                    supports.len()
                ),
            ))
        }
        r => r?[0],
    };
    let mref = b.density * b.area * b.length;
    let omega0 = match b.omega0 {
        Omega0::FeFundamental => w1,
        Omega0::EquivalentSdof => (b.k1_equivalent / mref).sqrt(),
        Omega0::RadPerS(w) => w,
    };
    // Within three decades of the fundamental: farther, the dimensionless matrices are
    // scaled so far from 1 that the integrators' round-off tolerances no longer apply.
    let (lo, hi) = omega0_window(w1);
    if !(lo..=hi).contains(&omega0) {
        let key = match b.omega0 {
            Omega0::EquivalentSdof => "beam.k1_equivalent",
            _ => "beam.omega0",
        };
        // The bounds in Rust's shortest round-trip form, so that the printed bounds are
        // accepted (`{:.4e}` printed the upper one rounded up, and refused it).
        return Err(invalid(
            key,
            show(omega0),
            format!("an omega0 in [{lo:e}, {hi:e}] rad/s (1e-3 to 1e3 times the fundamental eigenfrequency {w1:.4} rad/s)"),
        ));
    }
    let mref = b.density * b.area * b.length;
    if let Some(why) = f.node.and_then(|node| rod::fixed_by(b, node)) {
        return Err(invalid(
            "force.node",
            f.node.unwrap_or_default(),
            format!("a node whose deflection is free ({why})"),
        ));
    }
    let load = rod::reduce_load(b, beam::load_vector(b, f)?);
    let damping = (&m * b.c_m + &k * b.c_k) / (mref * omega0);
    let n = m.nrows();
    Ok(System {
        mass: &m / mref,
        damping,
        stiffness: &k / (mref * omega0 * omega0),
        force: load / (mref * omega0 * omega0 * c.gap_m),
        force_sin: DVector::zeros(n),
        base_sin: DVector::zeros(n),
        base: DVector::zeros(n),
        sites: Vec::new(),
        omega0,
        x0: c.gap_m,
        constant: None,
        base_strain: None,
    })
}

/// Dimensionless factors of a beam's face values: stiffness `k / (m omega0^2)`, dashpot
/// `c / (m omega0)`, load `F / (m omega0^2 X0)` (`m` the beam's mass).
struct Scale {
    mref: f64,
    omega0: f64,
}

/// Put the sites of `cfg`, its extra loads and its base excitation into `sys` (built by
/// [`ModelConfig::build`] with no site and load 0 only).
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `contact.*`, `contacts.K.<field>`,
/// `loads.K.<field>` or `base.amplitude`: a node out of range or used twice, a site without any
/// face, the s.d.o.f. with more than one site, a load without a position.
pub(crate) fn attach_supports(cfg: &ModelConfig, sys: &mut System) -> Result<(), ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    if sdof && cfg.contacts.len() > 1 {
        return Err(invalid(
            "contacts.1.node",
            cfg.contacts[1]
                .node
                .map_or("unset".into(), |n| n.to_string()),
            "no second site: the s.d.o.f. has one degree of freedom (contacts.0 only)",
        ));
    }
    let scale = Scale {
        mref: cfg.beam.density * cfg.beam.area * cfg.beam.length,
        omega0: sys.omega0,
    };
    let mut sites = Vec::new();
    for k in 0..cfg.site_count() {
        let site = site(cfg, k, &scale, &sites)?;
        sites.push(site);
    }
    sys.sites = sites;
    attach_loads(cfg, sys, &scale)?;
    sys.check()
}

/// Site `k` of `cfg`, dimensionless; `others` the sites before it.
fn site(cfg: &ModelConfig, k: usize, sc: &Scale, others: &[Site]) -> Result<Site, ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    let nodes = if sdof { 0 } else { cfg.beam.elements };
    let s = cfg.contacts.get(k).copied().unwrap_or_default();
    let key = |f: &str| format!("contacts.{k}.{f}");
    let (node, gap_pos, gap_neg) = if k == 0 {
        (cfg.contact.node, cfg.contact.gap1, cfg.contact.gap2)
    } else {
        let node = s
            .node
            .ok_or_else(|| invalid(&key("node"), "unset", format!("a beam node in 0..={nodes}")))?;
        (
            node,
            s.gap_pos.unwrap_or(Some(1.0)),
            s.gap_neg.unwrap_or(Some(1.0)),
        )
    };
    if !sdof && node > nodes {
        return Err(invalid(
            &if k == 0 {
                "contact.node".into()
            } else {
                key("node")
            },
            node,
            format!("a node in 0..={nodes} (beam.elements = {nodes})"),
        ));
    }
    let dof = if sdof {
        0
    } else {
        rod::deflection_dof(&cfg.beam, node).ok_or_else(|| {
            invalid(
                &if k == 0 {
                    "contact.node".into()
                } else {
                    key("node")
                },
                node,
                format!(
                    "a node whose deflection is free ({})",
                    rod::fixed_by(&cfg.beam, node).unwrap_or_default()
                ),
            )
        })?
    };
    if others.iter().any(|o| o.dof == dof) {
        return Err(invalid(&key("node"), node, "a node no other site uses"));
    }
    if gap_pos.is_none() && gap_neg.is_none() {
        let name = if k == 0 {
            "contact.gap1".into()
        } else {
            key("gap_pos")
        };
        return Err(invalid(
            &name,
            "none (and the other face's gap none)",
            "at least one face per site (a number for gap_pos or gap_neg)",
        ));
    }
    let kp = face_stiffness(cfg, s.stiffness_pos.or(s.stiffness), cfg.sdof.w2_1, sc);
    let kn = face_stiffness(cfg, s.stiffness_neg.or(s.stiffness), cfg.sdof.w2_2, sc);
    let face = |g: Gap, (kf, c_default): (f64, f64), d: Option<f64>| {
        g.map(|gap| Face {
            gap,
            stiffness: kf,
            damping: match d {
                Some(c) if cfg.model == ModelKind::Sdof => c,
                Some(c) => c / (sc.mref * sc.omega0),
                None => c_default,
            },
        })
    };
    Ok(Site {
        dof,
        pos: face(gap_pos, kp, s.dashpot_pos),
        neg: face(gap_neg, kn, s.dashpot_neg),
    })
}

/// A face's dimensionless stiffness and its default dashpot. The beam's `k / (m omega0^2)` from
/// N/m (default `contact.stiffness`) and, with `contact.damping`, the dashpot `c_k k / (m
/// omega0)` (`c_k k` in N s/m: the Rayleigh stiffness-proportional damper of the spring); the
/// s.d.o.f.'s `w^2 - 1` from the ratio (default `sdof.w2_i`, then `sdof.w2`) and `2 zeta k`.
/// Without `contact.damping` the default dashpot is 0. The values were range-checked by
/// [`ModelConfig::validate`].
fn face_stiffness(
    cfg: &ModelConfig,
    given: Option<f64>,
    w2_side: Option<f64>,
    sc: &Scale,
) -> (f64, f64) {
    let on = cfg.contact.damping;
    if cfg.model == ModelKind::Sdof {
        let k = given.or(w2_side).unwrap_or(cfg.sdof.w2) - 1.0;
        return (k, if on { 2.0 * cfg.sdof.zeta * k } else { 0.0 });
    }
    let k_n = given.unwrap_or(cfg.contact.stiffness);
    let c = if on {
        cfg.beam.c_k * k_n / (sc.mref * sc.omega0)
    } else {
        0.0
    };
    (k_n / (sc.mref * sc.omega0 * sc.omega0), c)
}

/// The base excitation `a cos(omega tau)` of `cfg` (`base.*`, `a != 0`) in `sys`.
///
/// Relative to the base (the default), `x = X - r b`, `b = a cos(omega tau)`, `r` the rigid
/// lateral translation (1 on every deflection dof of the full beam, 0 on the rotations; 1 on
/// the s.d.o.f.): `M x'' + C x' + K x = f + omega^2 B cos(omega tau)` with `B = a (M_full
/// r_full)` on the free dofs, the consistent load of the distributed inertia `-rho A b''`
/// (`M_full` before an end's dofs are removed, so the element next to a clamped or pinned end
/// carries its share: `M_ff r_f`, the reduced mass times the reduced `r`, missed the coupling
/// to the fixed dof).
///
/// With `base.fixed_stops` the model is stated in absolute coordinates `X = x + r_f b`, in
/// which the stops are fixed at their gaps: substituting, `M X'' + C X' + K X = f + omega^2
/// (B - a M r_f) cos + a K r_f cos - omega a C r_f sin`, so `base = B - a M r_f` (exactly 0
/// without a fixed end), `force += a K r_f` (the springs' and fixed ends' pull of the moving
/// base) and `base_sin = -a C r_f` (docs/supports.md, "Stops fixed in space").
fn attach_base(cfg: &ModelConfig, sys: &mut System, sc: &Scale) {
    let a = cfg.base.amplitude;
    let (consistent, r) = if cfg.model == ModelKind::Sdof {
        let r = DVector::from_element(1, 1.0);
        (&sys.mass * &r, r)
    } else {
        let full = 2 * (cfg.beam.elements + 1);
        let r = DVector::from_fn(full, |i, _| if i % 2 == 0 { 1.0 } else { 0.0 });
        // Without a fixed end `M_full / m` is `sys.mass` itself, so the product is the one
        // the model always had, bit for bit.
        let m_full = beam::assemble(&cfg.beam).0 / sc.mref;
        let consistent = rod::reduce_load(&cfg.beam, &m_full * &r);
        (consistent, rod::reduce_load(&cfg.beam, r))
    };
    sys.base = consistent * a;
    if cfg.base.fixed_stops {
        sys.base -= &sys.mass * &r * a;
        let kr = &sys.stiffness * &r * a;
        sys.base_strain = Some(super::system::BaseStrain {
            rkr: a * r.dot(&kr),
            kr: kr.clone(),
            force: sys.force.clone(),
        });
        sys.force += kr;
        sys.base_sin = -(&sys.damping * &r * a);
    }
}

/// Add the extra loads and the base excitation of `cfg` to `sys`.
fn attach_loads(cfg: &ModelConfig, sys: &mut System, sc: &Scale) -> Result<(), ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    let nodes = cfg.beam.elements;
    let mut constant = DVector::zeros(sys.ndof());
    for (i, l) in cfg.loads.iter().enumerate() {
        let k = i + 1;
        let key = |f: &str| format!("loads.{k}.{f}");
        let (c, s) = (l.amplitude * l.phase.cos(), l.amplitude * l.phase.sin());
        if sdof {
            sys.force[0] += c;
            sys.force_sin[0] += s;
            constant[0] += l.static_n;
            continue;
        }
        if let Some(why) = l.node.and_then(|node| rod::fixed_by(&cfg.beam, node)) {
            return Err(invalid(
                &key("node"),
                l.node.unwrap_or_default(),
                format!("a node whose deflection is free ({why})"),
            ));
        }
        if l.node.is_none() && l.position_m.is_none() {
            return Err(invalid(&key("node"), "unset", "a node or a position_m"));
        }
        let f = ForceConfig {
            amplitude: 1.0,
            node: l.node,
            position_m: l.position_m,
        };
        let v = beam::load_vector(&cfg.beam, &f).map_err(|_| {
            invalid(
                &key("node"),
                l.node.map_or_else(
                    || format!("position_m {:?}", l.position_m),
                    |n| n.to_string(),
                ),
                format!(
                    "a node in 0..={nodes} or a position in [0, {}] m",
                    cfg.beam.length
                ),
            )
        })?;
        let v = rod::reduce_load(&cfg.beam, v);
        let scale = 1.0 / (sc.mref * sc.omega0 * sc.omega0 * cfg.contact.gap_m);
        for d in 0..v.len() {
            sys.force[d] += c * v[d] * scale;
            sys.force_sin[d] += s * v[d] * scale;
            constant[d] += l.static_n * v[d] * scale;
        }
    }
    if cfg.base.amplitude != 0.0 {
        attach_base(cfg, sys, sc);
    }
    if !sdof && cfg.gravity != 0.0 {
        let q = rod::reduce_load(&cfg.beam, rod::gravity_load(&cfg.beam, cfg.gravity));
        constant += q / (sc.mref * sc.omega0 * sc.omega0 * cfg.contact.gap_m);
    }
    if constant.iter().any(|f| *f != 0.0) {
        let rest = rod::static_equilibrium(sys, &constant)?;
        sys.constant = Some(ConstantLoad {
            load: constant,
            rest,
        });
    }
    Ok(())
}
