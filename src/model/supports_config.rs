//! The configuration of a rod on several supports (issue 14): the `contacts` list, the extra
//! harmonic `loads`, the `base` excitation and the s.d.o.f.'s per-face ratios, on top of a
//! [`ModelConfig`] (whose `contact` is site 0 and `force` load 0), read from JSON or from
//! `KEY=VALUE` pairs ([`SupportsConfig::set`]) and assembled by [`SupportsConfig::build`] into
//! a [`Supported`] system. Keys, units and ranges: `docs/scenes.md` ("Supports"); choices:
//! `docs/supports.md`.
//!
//! Without any entry, `build` gives [`Supported::from_system`] of `ModelConfig::build`, the
//! paper's model bit for bit.

use super::config::{ForceConfig, ModelConfig, ModelKind};
use super::supports::{Face, Site, Supported, MAX_SITES};
use super::{beam, invalid, ModelError};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// A face's gap: a number in units of X0 (negative = preload), or `None` = no stop on that
/// side (JSON `null` or `"none"`).
pub type Gap = Option<f64>;

/// One contact site (`contacts.K.*`). Unset fields of site 0 come from the `contact` shorthand
/// (`contact.node`, `contact.gap1`, `contact.gap2`, `contact.stiffness`); of a site K >= 1:
/// gaps 1, stiffness `contact.stiffness`, and `node` must be given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiteConfig {
    /// Beam node of the site, `0..=beam.elements`, distinct from every other site's.
    pub node: Option<usize>,
    /// Gap of the positive face in units of X0 (any finite number; negative = preload), or
    /// none (`Some(None)`: no stop).
    #[serde(with = "gap_serde")]
    pub gap_pos: Option<Gap>,
    /// Gap of the negative face (as `gap_pos`).
    #[serde(with = "gap_serde")]
    pub gap_neg: Option<Gap>,
    /// Stiffness of both faces: N/m for the beam, the ratio `w^2 = (k1 + k2) / k1` for the
    /// s.d.o.f.
    pub stiffness: Option<f64>,
    /// Stiffness of the positive face (overrides `stiffness`).
    pub stiffness_pos: Option<f64>,
    /// Stiffness of the negative face (overrides `stiffness`).
    pub stiffness_neg: Option<f64>,
    /// Dashpot of the positive face while engaged: N s/m for the beam, `c / (m omega0)` for the
    /// s.d.o.f. Default: `contact.damping`'s rule (beam `c_k k`, s.d.o.f. `2 zeta k`) or 0.
    pub dashpot_pos: Option<f64>,
    /// Dashpot of the negative face (as `dashpot_pos`).
    pub dashpot_neg: Option<f64>,
}

/// One extra harmonic load `A cos(omega tau - phase)` (`loads.K.*`, K >= 1; load 0 is `force`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadConfig {
    /// Beam node (exclusive with `position_m`; one of them required). The s.d.o.f. ignores it.
    pub node: Option<usize>,
    /// Position in m from the supported end, as a consistent load.
    pub position_m: Option<f64>,
    /// Amplitude: N for the beam, `beta` units for the s.d.o.f.
    pub amplitude: f64,
    /// Phase lag in rad (`A cos(omega tau - phase)`), finite.
    pub phase: f64,
}

/// Everything beyond the one-site model.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupportsConfig {
    /// The sites; entry 0 refines the `contact` shorthand.
    pub contacts: Vec<SiteConfig>,
    /// Extra harmonic loads (load 0 is `force` / `sdof.beta`).
    pub loads: Vec<LoadConfig>,
    /// Base excitation amplitude `a` in units of X0 (`base.amplitude`; default 0): the supports
    /// move by `a cos(omega tau)`.
    pub base_amplitude: f64,
    /// s.d.o.f. stiffness ratio of the positive face (`sdof.w2_1`; default `sdof.w2`).
    pub w2_1: Option<f64>,
    /// s.d.o.f. stiffness ratio of the negative face (`sdof.w2_2`; default `sdof.w2`).
    pub w2_2: Option<f64>,
}

mod gap_serde {
    use super::Gap;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(g: &Option<Gap>, s: S) -> Result<S::Ok, S::Error> {
        match g {
            None => s.serialize_none(),
            Some(None) => s.serialize_str("none"),
            Some(Some(x)) => x.serialize(s),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Gap>, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        match &v {
            serde_json::Value::Null => Ok(Some(None)),
            serde_json::Value::String(s) if s == "none" => Ok(Some(None)),
            serde_json::Value::Number(n) => Ok(Some(n.as_f64())),
            other => Err(serde::de::Error::custom(format!(
                "a gap is a number (units of X0) or \"none\", not {other}"
            ))),
        }
    }
}

/// The fields of `contacts.K.<field>`.
pub const SITE_FIELDS: [&str; 8] = [
    "node",
    "gap_pos",
    "gap_neg",
    "stiffness",
    "stiffness_pos",
    "stiffness_neg",
    "dashpot_pos",
    "dashpot_neg",
];

/// The fields of `loads.K.<field>`.
pub const LOAD_FIELDS: [&str; 4] = ["node", "position_m", "amplitude", "phase"];

/// A gap value: `none` or a finite number.
fn gap_value(key: &str, raw: &str) -> Result<Gap, ModelError> {
    if raw == "none" || raw == "null" {
        return Ok(None);
    }
    number(
        key,
        raw,
        "a finite number (units of X0; negative = preload) or none",
    )
    .map(Some)
}

fn number(key: &str, raw: &str, allowed: &str) -> Result<f64, ModelError> {
    match raw.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(invalid(key, raw, allowed)),
    }
}

fn count(key: &str, raw: &str, allowed: &str) -> Result<usize, ModelError> {
    raw.parse::<usize>().map_err(|_| invalid(key, raw, allowed))
}

impl SupportsConfig {
    /// Whether `key` is one of this configuration's keys (`contacts.*`, `loads.*`,
    /// `base.amplitude`, `sdof.w2_1`, `sdof.w2_2`); `contact.gap1=none` / `contact.gap2=none`
    /// are also taken here (see [`SupportsConfig::set`]).
    pub fn owns(key: &str, raw: &str) -> bool {
        key.starts_with("contacts.")
            || key.starts_with("loads.")
            || matches!(key, "base.amplitude" | "sdof.w2_1" | "sdof.w2_2")
            || (matches!(key, "contact.gap1" | "contact.gap2")
                && (raw == "none" || raw.parse::<f64>().is_ok_and(|g| g.is_finite() && g <= 0.0)))
    }

    /// Set `key` to the text `raw` (a `--set KEY=VALUE` pair). `contacts.K` / `loads.K` with
    /// K equal to the list's length appends an entry; `contact.gap1` / `contact.gap2` set site
    /// 0's faces (`none`, zero or negative gaps, which the shorthand's own range refuses).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the key: an unknown field (the fields listed), a
    /// K past the end, a value not of the field's kind (NaN and infinities included).
    pub fn set(&mut self, key: &str, raw: &str) -> Result<(), ModelError> {
        let raw = raw.trim();
        match key {
            "base.amplitude" => {
                self.base_amplitude = number(key, raw, "a finite number (units of X0)")?;
                return Ok(());
            }
            "sdof.w2_1" | "sdof.w2_2" => {
                let w = number(key, raw, "a finite number > 1")?;
                if w <= 1.0 {
                    return Err(invalid(key, raw, "a finite number > 1"));
                }
                *(if key == "sdof.w2_1" {
                    &mut self.w2_1
                } else {
                    &mut self.w2_2
                }) = Some(w);
                return Ok(());
            }
            "contact.gap1" | "contact.gap2" => {
                if self.contacts.is_empty() {
                    self.contacts.push(SiteConfig::default());
                }
                let g = Some(gap_value(key, raw)?);
                if key == "contact.gap1" {
                    self.contacts[0].gap_pos = g;
                } else {
                    self.contacts[0].gap_neg = g;
                }
                return Ok(());
            }
            _ => {}
        }
        let mut parts = key.splitn(3, '.');
        let (list, k, field) = (parts.next(), parts.next(), parts.next());
        let k: usize = match k.and_then(|k| k.parse().ok()) {
            Some(k) => k,
            None => {
                return Err(invalid(
                    key,
                    raw,
                    "contacts.K.<field> or loads.K.<field> with K = 0, 1, ...",
                ))
            }
        };
        let field = field.unwrap_or("");
        match list {
            Some("contacts") => {
                // Site 0 (the shorthand's) always exists.
                if self.contacts.is_empty() {
                    self.contacts.push(SiteConfig::default());
                }
                if k >= MAX_SITES || k > self.contacts.len() {
                    return Err(invalid(
                        key,
                        raw,
                        format!(
                            "a site index in 0..={} (sites are numbered from 0 without holes, at most {MAX_SITES})",
                            self.contacts.len().min(MAX_SITES - 1)
                        ),
                    ));
                }
                if !SITE_FIELDS.contains(&field) {
                    return Err(invalid(
                        key,
                        field,
                        format!("a site field: {}", SITE_FIELDS.join(", ")),
                    ));
                }
                if k == self.contacts.len() {
                    self.contacts.push(SiteConfig::default());
                }
                let s = &mut self.contacts[k];
                let (is_k, is_c) = (field.starts_with("stiffness"), field.starts_with("dashpot"));
                if is_k || is_c {
                    let x = number(
                        key,
                        raw,
                        if is_k {
                            "a finite number > 0"
                        } else {
                            "a finite number >= 0"
                        },
                    )?;
                    if (is_k && x <= 0.0) || x < 0.0 {
                        return Err(invalid(
                            key,
                            raw,
                            if is_k {
                                "a finite number > 0"
                            } else {
                                "a finite number >= 0"
                            },
                        ));
                    }
                }
                let pos = "a finite number > 0";
                match field {
                    "node" => s.node = Some(count(key, raw, "a beam node 0..=beam.elements")?),
                    "gap_pos" => s.gap_pos = Some(gap_value(key, raw)?),
                    "gap_neg" => s.gap_neg = Some(gap_value(key, raw)?),
                    "stiffness" => s.stiffness = Some(number(key, raw, pos)?),
                    "stiffness_pos" => s.stiffness_pos = Some(number(key, raw, pos)?),
                    "stiffness_neg" => s.stiffness_neg = Some(number(key, raw, pos)?),
                    "dashpot_pos" => {
                        s.dashpot_pos = Some(number(key, raw, "a finite number >= 0")?)
                    }
                    _ => s.dashpot_neg = Some(number(key, raw, "a finite number >= 0")?),
                }
            }
            Some("loads") => {
                if k == 0 {
                    return Err(invalid(
                        key,
                        raw,
                        "loads.K with K >= 1 (load 0 is force.* / sdof.beta)",
                    ));
                }
                if k > self.loads.len() + 1 {
                    return Err(invalid(
                        key,
                        raw,
                        format!(
                            "a load index in 1..={} (numbered without holes)",
                            self.loads.len() + 1
                        ),
                    ));
                }
                if !LOAD_FIELDS.contains(&field) {
                    return Err(invalid(
                        key,
                        field,
                        format!("a load field: {}", LOAD_FIELDS.join(", ")),
                    ));
                }
                if k == self.loads.len() + 1 {
                    self.loads.push(LoadConfig::default());
                }
                let l = &mut self.loads[k - 1];
                match field {
                    "node" => {
                        l.node = Some(count(key, raw, "a beam node 0..=beam.elements")?);
                        l.position_m = None;
                    }
                    "position_m" => {
                        l.position_m = Some(number(key, raw, "a position in m")?);
                        l.node = None;
                    }
                    "amplitude" => l.amplitude = number(key, raw, "a finite number")?,
                    _ => l.phase = number(key, raw, "a finite number (rad)")?,
                }
            }
            _ => return Err(invalid(key, raw, "contacts.K.<field> or loads.K.<field>")),
        }
        Ok(())
    }

    /// Whether nothing goes beyond the one-site model.
    pub fn is_empty(&self) -> bool {
        *self == SupportsConfig::default()
    }

    /// Assemble the [`Supported`] system of `cfg` with these supports.
    ///
    /// # Errors
    /// The errors of [`ModelConfig::build`] (the shorthand's keys), and
    /// [`ModelError::InvalidParameter`] naming `contacts.K.<field>`, `loads.K.<field>`,
    /// `base.amplitude` or `sdof.w2_i`: a node out of range or used twice, a site without any
    /// face, the s.d.o.f. with more than one site, a non-finite or out-of-range value.
    pub fn build(&self, cfg: &ModelConfig) -> Result<Supported, ModelError> {
        // The structure and site 0's defaults come from the shorthand. Its gaps are checked
        // by the shorthand's rule only when site 0 does not replace them.
        let mut base_cfg = *cfg;
        if let Some(s0) = self.contacts.first() {
            if s0.gap_pos.is_some() {
                base_cfg.contact.gap1 = 1.0;
            }
            if s0.gap_neg.is_some() {
                base_cfg.contact.gap2 = 1.0;
            }
        }
        let sys = base_cfg.build()?;
        let mut sup = Supported::from_system(&sys);
        let sdof = cfg.model == ModelKind::Sdof;
        if sdof && self.contacts.len() > 1 {
            return Err(invalid(
                "contacts.1.node",
                self.contacts[1]
                    .node
                    .map_or("unset".into(), |n| n.to_string()),
                "no second site: the s.d.o.f. has one degree of freedom (contacts.0 only)",
            ));
        }
        let nodes = if sdof { 0 } else { cfg.beam.elements };
        // N/m -> dimensionless: the factor the shorthand's stiffness was scaled by.
        let mref = cfg.beam.density * cfg.beam.area * cfg.beam.length;
        let kscale = 1.0 / (mref * sys.omega0 * sys.omega0);
        let cscale = 1.0 / (mref * sys.omega0);
        let mut sites = Vec::new();
        let count = self.contacts.len().max(1);
        for k in 0..count {
            let sc = self.contacts.get(k).copied().unwrap_or_default();
            let key = |f: &str| format!("contacts.{k}.{f}");
            let node = match (sc.node, k) {
                (Some(n), _) => n,
                (None, 0) => cfg.contact.node,
                (None, _) => {
                    return Err(invalid(
                        &key("node"),
                        "unset",
                        format!("a beam node in 0..={nodes}"),
                    ))
                }
            };
            if sdof && sc.node.is_some_and(|n| n != 0) {
                return Err(invalid(&key("node"), node, "0 (the s.d.o.f. mass)"));
            }
            if !sdof && node > nodes {
                return Err(invalid(
                    &key("node"),
                    node,
                    format!("a beam node in 0..={nodes} (beam.elements = {nodes})"),
                ));
            }
            let dof = if sdof { 0 } else { 2 * node };
            if sites.iter().any(|s: &Site| s.dof == dof) {
                return Err(invalid(&key("node"), node, "a node no other site uses"));
            }
            let (g1, g2) = if k == 0 {
                (cfg.contact.gap1, cfg.contact.gap2)
            } else {
                (1.0, 1.0)
            };
            let gap_pos = sc.gap_pos.unwrap_or(Some(g1));
            let gap_neg = sc.gap_neg.unwrap_or(Some(g2));
            for (g, f) in [(gap_pos, "gap_pos"), (gap_neg, "gap_neg")] {
                if let Some(g) = g {
                    if !(g.is_finite() && g.abs() <= 1e6) {
                        return Err(invalid(
                            &key(f),
                            g,
                            "a finite number in [-1e6, 1e6] (units of X0) or none",
                        ));
                    }
                }
            }
            if gap_pos.is_none() && gap_neg.is_none() {
                return Err(invalid(
                    &key("gap_pos"),
                    "none (and gap_neg none)",
                    "at least one face per site (a number for gap_pos or gap_neg)",
                ));
            }
            // Stiffness of each face, dimensionless; the shorthand's own value when unchanged
            // (so site 0 of the default is the System's contact operation for operation).
            let face_k = |side_val: Option<f64>,
                          side: &str,
                          w2_side: Option<f64>|
             -> Result<f64, ModelError> {
                if sdof {
                    let w2 = side_val.or(sc.stiffness).or(w2_side);
                    return match w2 {
                        None => Ok(sys.contact.stiffness),
                        Some(w) if w.is_finite() && w > 1.0 => Ok(w - 1.0),
                        Some(w) => {
                            Err(invalid(&key(side), w, "a stiffness ratio w^2 > 1 (finite)"))
                        }
                    };
                }
                match side_val.or(sc.stiffness) {
                    None if k == 0 => Ok(sys.contact.stiffness),
                    None => Ok(cfg.contact.stiffness * kscale),
                    Some(s) if s.is_finite() && s > 0.0 => Ok(s * kscale),
                    Some(s) => Err(invalid(&key(side), s, "a finite number > 0 (N/m)")),
                }
            };
            let kp = face_k(sc.stiffness_pos, "stiffness_pos", self.w2_1)?;
            let kn = face_k(sc.stiffness_neg, "stiffness_neg", self.w2_2)?;
            let dash = |d: Option<f64>, side: &str, kface: f64| -> Result<f64, ModelError> {
                match d {
                    Some(c) if c.is_finite() && c >= 0.0 => Ok(if sdof { c } else { c * cscale }),
                    Some(c) => Err(invalid(&key(side), c, "a finite number >= 0")),
                    None if !cfg.contact.damping => Ok(0.0),
                    None if sdof => Ok(2.0 * cfg.sdof.zeta * kface),
                    None if k == 0 && kface == sys.contact.stiffness => Ok(sys.contact.damping),
                    // c_k k in N s/m over m omega0: c_k (s) times the dimensionless k times omega0.
                    None => Ok(cfg.beam.c_k * kface * sys.omega0),
                }
            };
            let face =
                |g: Gap, kf: f64, d: Option<f64>, side: &str| -> Result<Option<Face>, ModelError> {
                    g.map(|gap| {
                        Ok(Face {
                            gap,
                            stiffness: kf,
                            damping: dash(d, side, kf)?,
                        })
                    })
                    .transpose()
                };
            sites.push(Site {
                dof,
                pos: face(gap_pos, kp, sc.dashpot_pos, "dashpot_pos")?,
                neg: face(gap_neg, kn, sc.dashpot_neg, "dashpot_neg")?,
            });
        }
        sup.sites = sites;
        // Extra loads.
        for (i, l) in self.loads.iter().enumerate() {
            let k = i + 1;
            let key = |f: &str| format!("loads.{k}.{f}");
            if !(l.amplitude.is_finite() && l.phase.is_finite()) {
                return Err(invalid(
                    &key("amplitude"),
                    l.amplitude,
                    "a finite amplitude and phase",
                ));
            }
            let (c, s) = (l.amplitude * l.phase.cos(), l.amplitude * l.phase.sin());
            if sdof {
                sup.sys.force[0] += c;
                sup.force_sin[0] += s;
                continue;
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
                    l.node
                        .map_or_else(|| format!("position_m {:?}", l.position_m), |n| n.to_string()),
                    format!(
                        "a node in 0..={nodes} or a position in [0, {}] m",
                        cfg.beam.length
                    ),
                )
            })?;
            let scale = 1.0 / (mref * sys.omega0 * sys.omega0 * cfg.contact.gap_m);
            for d in 0..v.len() {
                sup.sys.force[d] += c * v[d] * scale;
                sup.force_sin[d] += s * v[d] * scale;
            }
        }
        if self.base_amplitude != 0.0 {
            let a = self.base_amplitude;
            if !(a.is_finite() && a.abs() <= 1e6) {
                return Err(invalid(
                    "base.amplitude",
                    a,
                    "a finite number in [-1e6, 1e6] (units of X0)",
                ));
            }
            let n = sup.ndof();
            let r = DVector::from_fn(n, |i, _| if sdof || i % 2 == 0 { 1.0 } else { 0.0 });
            sup.base = &sup.sys.mass * r * a;
        }
        sup.check()?;
        Ok(sup)
    }
}
