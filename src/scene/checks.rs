//! Value checks shared by several task files (each message names the key and its range).

use super::SceneError;
use crate::continuation::{with_param, Param};
use crate::model::{FaceId, ModelConfig, ModelKind, System};

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

/// The largest transient (forcing periods iterated before Newton or recording) of `orbit`,
/// `continue`, `wear` (the same bound as `diagram` and `lyapunov`): 1e7 periods, minutes of
/// work, where an unbounded `usize` let `--transient 18446744073709551615` run until killed.
pub(crate) const MAX_TRANSIENT: usize = 10_000_000;

/// The most steps of a `wear` gap path (1e6, `to_gap / step`): each step's gaps, work-rates and
/// impacts are kept (`scene::memory::WEAR_ITEM_BYTES`); `to_gap <= 100` with `step >= 1e-6`
/// allowed 1e8.
pub const MAX_WEAR_STEPS: usize = 1_000_000;

/// A wear path from a gap above 0 to `to_gap` in steps of `step` takes at most
/// [`MAX_WEAR_STEPS`]: `to_gap / step <= 1e6` (checked only for finite positive values; their
/// own ranges are checked by the task).
pub(crate) fn check_wear_steps(to_gap: f64, step: f64) -> Result<(), SceneError> {
    let finite = to_gap.is_finite() && step.is_finite() && to_gap > 0.0 && step > 0.0;
    if finite && to_gap / step > MAX_WEAR_STEPS as f64 {
        return Err(bad(
            "step",
            step,
            format!(
                "a step >= to_gap / 1e6 = {:e} (at most {MAX_WEAR_STEPS} steps of the gap path, each kept, scene::memory; to_gap = {to_gap})",
                to_gap / MAX_WEAR_STEPS as f64
            ),
        ));
    }
    Ok(())
}

/// `transient` must be in `0..=MAX_TRANSIENT`.
pub(crate) fn check_transient(transient: usize) -> Result<(), SceneError> {
    if transient <= MAX_TRANSIENT {
        Ok(())
    } else {
        Err(bad(
            "transient",
            transient,
            format!("an integer in 0..={MAX_TRANSIENT}"),
        ))
    }
}

/// `w` must be a finite number > 0 (a forcing frequency, a length, ...).
pub(crate) fn check_positive(key: &str, w: f64) -> Result<(), SceneError> {
    if w.is_finite() && w > 0.0 {
        Ok(())
    } else {
        Err(bad(key, w, "a finite number > 0"))
    }
}

/// The map power `k` (key `period`) must be in `1..=1000`.
pub(crate) fn check_k(k: usize) -> Result<(), SceneError> {
    if (1..=1000).contains(&k) {
        Ok(())
    } else {
        Err(bad("period", k, "an integer in 1..=1000"))
    }
}

/// Check `param` (the value of option `option`) is `omega` or a model key, and that the
/// parameter can be applied at `values`: a swept omega in `[1e-4, 1e4]`; a model key one the
/// model reads, at values it accepts. The fixed `omega` of a model-key sweep is checked
/// likewise.
pub(crate) fn check_param(
    cfg: Option<&ModelConfig>,
    option: &str,
    param: &str,
    omega: Option<f64>,
    values: &[(&str, f64)],
) -> Result<(), SceneError> {
    for &(k, v) in values {
        if !v.is_finite() {
            return Err(bad(k, v, "a finite number"));
        }
    }
    if param == "omega" {
        for &(k, v) in values {
            check_positive(k, v)?;
            check_omega_range(k, v)?;
        }
        return Ok(());
    }
    // `omega` or a model key (the indexed `contacts.K.*`, `loads.K.*` included).
    Param::parse(param)?;
    match omega {
        Some(w) => {
            check_positive("omega", w)?;
            check_omega_range("omega", w)?;
        }
        None => {
            return Err(bad(
                "omega",
                "missing",
                format!("a forcing frequency > 0 (needed when param = {param})"),
            ))
        }
    }
    if let Some(cfg) = cfg {
        let p = Param::parse(param)?;
        check_swept_read(cfg, option, &p)?;
        for &(k, v) in values {
            with_param(cfg, omega.unwrap_or(1.0), &p, v).map_err(|e| {
                bad(
                    k,
                    v,
                    format!("a value of `{param}` the model accepts ({e})"),
                )
            })?;
        }
    }
    Ok(())
}

/// A swept forcing frequency `w` (field `key`) must lie in the integrator's omega range
/// ([`crate::continuation::check_omega_range`]).
pub(crate) fn check_omega_range(key: &str, w: f64) -> Result<(), SceneError> {
    Ok(crate::continuation::check_omega_range(key, w)?)
}

/// A swept or varied model key (option `option`) must be one the model of `cfg` reads
/// ([`ModelKey::read_by`](crate::model::ModelKey::read_by)); `omega` always is.
pub(crate) fn check_swept_read(
    cfg: &ModelConfig,
    option: &str,
    p: &Param,
) -> Result<(), SceneError> {
    match p {
        Param::Omega => Ok(()),
        Param::Model(key) => Ok(key.check_read(cfg, option)?),
    }
}

/// The face named by `text` (`K+` / `K-`, option `face`) on `sys`, `None` for none given.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming `face`: not of the form `K+` / `K-`, or a face the model
/// does not have (the faces it has listed).
pub(crate) fn face_of(sys: &System, text: Option<&str>) -> Result<Option<FaceId>, SceneError> {
    let Some(t) = text else { return Ok(None) };
    let list = crate::poincare::face_list(sys);
    let f: FaceId = t
        .parse()
        .map_err(|_| bad("face", t, format!("a face K+ or K- of the model: {list}")))?;
    if sys.face(f).is_none() {
        return Err(bad("face", t, format!("a face of the model: {list}")));
    }
    Ok(Some(f))
}

/// Refuse an option that needs a mirror-symmetric model (every site's two faces equal:
/// `--mirror`, `--asymmetric`) on one that is not, naming the option and why.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming `key`.
pub(crate) fn require_mirror(sys: &System, key: &str) -> Result<(), SceneError> {
    if sys.is_mirror_symmetric() {
        Ok(())
    } else {
        Err(bad(
            key,
            "true",
            "false: the model is not mirror symmetric (a site's two faces differ), so no orbit has a mirror twin",
        ))
    }
}

/// How a task reads beam node `node`'s deflection (and velocity) from a state.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum NodeReading {
    /// One coordinate of the state: the node's dof (the full model), a site's coordinate (a
    /// reduced model), 0 (the s.d.o.f.).
    Coordinate(usize),
    /// A node of a reduced beam that carries no site: its row of the Craig-Bampton basis,
    /// `x_node = T[d, :] q` (`model::reduction`), so the reading is the physical deflection the
    /// reduced model gives there, not a coordinate.
    Combination(Vec<f64>),
}

impl NodeReading {
    /// The node's deflection (units of X0) in the first-order state `y = (x, v)`.
    pub(crate) fn displacement(&self, y: &nalgebra::DVector<f64>) -> f64 {
        match self {
            Self::Coordinate(c) => y[*c],
            Self::Combination(row) => row.iter().zip(y.iter()).map(|(t, q)| t * q).sum(),
        }
    }

    /// The node's velocity `dx / dtau` in `y = (x, v)` of `n` dofs.
    pub(crate) fn velocity(&self, y: &nalgebra::DVector<f64>, n: usize) -> f64 {
        match self {
            Self::Coordinate(c) => y[n + *c],
            Self::Combination(row) => row.iter().zip(y.iter().skip(n)).map(|(t, q)| t * q).sum(),
        }
    }

    /// The state coordinate read, if the reading is one coordinate.
    pub(crate) fn coordinate(&self) -> Option<usize> {
        match self {
            Self::Coordinate(c) => Some(*c),
            Self::Combination(_) => None,
        }
    }
}

/// The model of `cfg`, built once, and how to read node `node`'s deflection from its states
/// (`None`: site 0's coordinate): the node's dof (`2 node` less the dofs an end condition
/// removes, [`crate::model::rod::deflection_dof`]; 0 for the s.d.o.f.); on a reduced beam a
/// site's coordinate, or for any other node the row of the reduction's basis at the node's dof
/// (docs/supports.md, "Modal reduction"). A node past the beam or whose deflection an end fixes
/// is refused, with the key `node` and its range.
///
/// # Errors
/// The model's own errors first, then [`SceneError::InvalidValue`] naming `node`.
pub(crate) fn model_and_reading(
    cfg: &ModelConfig,
    node: Option<usize>,
) -> Result<(System, NodeReading), crate::Error> {
    cfg.validate()?;
    let Some(node) = node else {
        let sys = cfg.build()?;
        let c = NodeReading::Coordinate(sys.sites[0].dof);
        return Ok((sys, c));
    };
    let reading = match cfg.model {
        ModelKind::Sdof if node == 0 => NodeReading::Coordinate(0),
        ModelKind::Sdof => return Err(bad("node", node, "0 (the s.d.o.f. mass)").into()),
        ModelKind::Beam if node > cfg.beam.elements => {
            return Err(bad(
                "node",
                node,
                format!("a beam node in 0..={} (beam.elements)", cfg.beam.elements),
            )
            .into())
        }
        ModelKind::Beam if cfg.reduction.is_full() => {
            NodeReading::Coordinate(free_deflection_dof(cfg, node)?)
        }
        ModelKind::Beam => match reduced_site_coordinate(cfg, node) {
            Some(j) => NodeReading::Coordinate(j),
            None => {
                let d = free_deflection_dof(cfg, node)?;
                match cfg.build_reduction()? {
                    Some((red, _)) => {
                        let row = red.basis.row(d).iter().copied().collect();
                        return Ok((red.system, NodeReading::Combination(row)));
                    }
                    // (Not reached: a beam that is not full has a reduction.)
                    None => NodeReading::Coordinate(d),
                }
            }
        },
    };
    Ok((cfg.build()?, reading))
}

/// The full beam's dof of node `node`'s deflection, refused if an end fixes it.
fn free_deflection_dof(cfg: &ModelConfig, node: usize) -> Result<usize, SceneError> {
    crate::model::rod::deflection_dof(&cfg.beam, node).ok_or_else(|| {
        bad(
            "node",
            node,
            format!(
                "a node whose deflection is free ({})",
                crate::model::rod::fixed_by(&cfg.beam, node).unwrap_or_default()
            ),
        )
    })
}

/// The coordinate of `node` in a reduced beam (`reduction.modes` > 0) if a site is there: site
/// `j`'s deflection is coordinate `j` (`model::reduction`).
fn reduced_site_coordinate(cfg: &ModelConfig, node: usize) -> Option<usize> {
    std::iter::once(cfg.contact.node)
        .chain(cfg.contacts.iter().skip(1).filter_map(|s| s.node))
        .position(|n| n == node)
}
