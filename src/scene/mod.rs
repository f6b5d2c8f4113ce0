//! Scenes: a JSON file holding a model (the same keys as [`ModelConfig`]) and a task.
//! The schema is documented in `docs/scenes.md`; `--set KEY=VALUE` overrides use the same keys.
//!
//! One file per task (`modes`, `simulate`, `orbit`, ..., `basin`: settings, report, `run_*`,
//! its text through [`Report`], `prepare`), the [`Task`] enum and the one runner [`run`] in
//! `task.rs`, the prepared files ([`Outputs`]) in `report.rs` (`docs/architecture.md`).

pub mod basin;
pub mod calibrate;
pub mod census;
pub mod checks;
pub mod continuation;
pub mod curve;
pub mod diagram;
pub mod export;
pub mod initial;
pub mod lyapunov;
pub mod manifold;
pub mod map;
pub mod memory;
pub mod merge;
pub mod modes;
pub mod montecarlo;
pub mod naming;
pub mod orbit;
pub mod psd;
pub mod random;
pub mod report;
pub mod simulate;
pub mod task;
pub mod trajectory;
pub mod wear;

use crate::model::{InvalidValue, ModelConfig, ModelError, ModelKey};
use serde::{Deserialize, Serialize};

pub use modes::ModesTask;
pub use report::{Outputs, Report, Run};
pub use simulate::{IntegratorKind, SimulateTask};
pub use task::{run, RunOptions, Task};

/// Errors of scene parsing and option handling.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene (or `--initial` file) is not valid JSON or does not match the schema.
    #[error("malformed {source_name}: {message}")]
    Malformed {
        /// What was read: `scene <file>`, `--initial file <file>` or `--set`.
        source_name: String,
        /// serde's message (with line and column).
        message: String,
    },
    /// A `--set` key names no model value.
    #[error("unknown key `{key}`; valid keys: {}", valid.join(", "))]
    UnknownKey {
        /// The key given.
        key: String,
        /// Every valid key.
        valid: Vec<String>,
    },
    /// A value is out of range (the key or option, the value given, the allowed range).
    #[error(transparent)]
    InvalidValue(InvalidValue),
    /// A model that passed validation could not be assembled (a factorization failed, an
    /// undamped resonance): not bad input but a numerical failure.
    #[error(transparent)]
    Model(ModelError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
}

impl SceneError {
    /// A [`SceneError::InvalidValue`]: `key` = `value` is refused, `allowed` says what is
    /// allowed.
    pub fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl std::fmt::Display,
    ) -> SceneError {
        SceneError::InvalidValue(InvalidValue::new(key, value, allowed.to_string()))
    }
}

impl From<InvalidValue> for SceneError {
    fn from(v: InvalidValue) -> Self {
        SceneError::InvalidValue(v)
    }
}

impl From<ModelError> for SceneError {
    /// A bad value stays a [`SceneError::InvalidValue`], an unknown key a
    /// [`SceneError::UnknownKey`] (with the list of keys); a failure to assemble a valid model
    /// is [`SceneError::Model`].
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::InvalidParameter(v) => SceneError::InvalidValue(v),
            ModelError::UnknownKey { key } => SceneError::UnknownKey {
                key,
                valid: valid_keys(),
            },
            other => SceneError::Model(other),
        }
    }
}

/// A scene: what the paper's figure or study shows, the model, and the task.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// One line saying what the scene (or the paper's figure) shows.
    #[serde(default)]
    pub description: String,
    /// The model; absent keys take the defaults of Table 1 / Appendix A.
    #[serde(default)]
    pub model: ModelConfig,
    /// What to compute.
    pub task: Task,
}

impl Scene {
    /// Parse a scene from JSON text; `name` labels error messages.
    ///
    /// # Errors
    /// [`SceneError::Malformed`] for invalid JSON, unknown keys or wrong types;
    /// [`SceneError::InvalidValue`] for a value out of range.
    pub fn from_json(text: &str, name: &str) -> Result<Scene, SceneError> {
        let mut scene: Scene = parse_json(text, &format!("scene {name}"))?;
        // Site 0's values stated in the site list: a refusal names them so.
        let listed: Vec<&str> = scene.model.contacts.first().map_or(Vec::new(), |s0| {
            [
                (s0.node.is_some(), "contacts.0.node="),
                (s0.gap_pos.is_some(), "contacts.0.gap_pos="),
                (s0.gap_neg.is_some(), "contacts.0.gap_neg="),
            ]
            .into_iter()
            .filter_map(|(set, k)| set.then_some(k))
            .collect()
        });
        scene.model.normalize();
        scene
            .task
            .validate_model(&scene.model)
            .map_err(|e| named_as_given(e, &listed))?;
        scene.task.validate()?;
        check_model(&scene.model, &scene.task)?;
        Ok(scene)
    }

    /// Read and parse a scene file.
    ///
    /// # Errors
    /// [`SceneError::Io`] if the file cannot be read, else as [`Scene::from_json`].
    pub fn from_file(path: &str) -> Result<Scene, SceneError> {
        // At most `SCENE_MAX_BYTES` (1 MiB; `/dev/zero` costs the cap, not all memory), a
        // UTF-8 byte-order mark dropped.
        let text = crate::files::read_capped(path, crate::files::SCENE_MAX_BYTES, "scene file")
            .map_err(report::files_error)?;
        Scene::from_json(&text, path)
    }
}

/// Parse JSON text into `T`. A value of the wrong type, an unknown or missing field is reported
/// with the dotted path of the value at fault (`model.beam.elements`) before serde's message and
/// position.
///
/// # Errors
/// [`SceneError::Malformed`] labelled with `source_name`.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    source_name: &str,
) -> Result<T, SceneError> {
    serde_json::from_str(text).map_err(|e| {
        let msg = e.to_string();
        let at = match e.classify() {
            // Reported at the closing brace of the object that lacks the field: locate that object.
            serde_json::error::Category::Data if msg.starts_with("missing field") => {
                json_path_at(text, e.line(), e.column() + 1)
            }
            serde_json::error::Category::Data => json_path_at(text, e.line(), e.column()),
            _ if msg.starts_with("number out of range") => json_path_at(text, e.line(), e.column()),
            _ => None,
        };
        let message = match at {
            Some(path) => format!("at `{path}`: {e}"),
            None => e.to_string(),
        };
        SceneError::Malformed {
            source_name: source_name.into(),
            message,
        }
    })
}

/// The dotted path (`model.beam.elements`, `initial.x[2]`) of the value being read when serde
/// stopped at 1-based `line`, `column` (the last character it consumed) of the JSON `text`, from
/// a scan of the text before that character; `None` at the top level. Errors inside the
/// internally tagged `task` are raised after its closing brace and are located at `task`.
fn json_path_at(text: &str, line: usize, column: usize) -> Option<String> {
    enum Frame {
        Object {
            key: Option<String>,
            expect_key: bool,
        },
        Array(usize),
    }
    let line_start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let end = (line_start + column.saturating_sub(1)).min(text.len());
    let bytes = &text.as_bytes()[..end];
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if let Some(Frame::Object {
                    key,
                    expect_key: expect @ true,
                }) = stack.last_mut()
                {
                    *key = Some(
                        String::from_utf8_lossy(&bytes[start..i.min(bytes.len())]).into_owned(),
                    );
                    *expect = false;
                }
            }
            b'{' => stack.push(Frame::Object {
                key: None,
                expect_key: true,
            }),
            b'[' => stack.push(Frame::Array(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Object { key, expect_key }) => {
                    *key = None;
                    *expect_key = true;
                }
                Some(Frame::Array(n)) => *n += 1,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    let mut path = String::new();
    for f in &stack {
        match f {
            Frame::Object { key: Some(k), .. } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None, .. } => break,
            Frame::Array(n) => path.push_str(&format!("[{n}]")),
        }
    }
    (!path.is_empty()).then_some(path)
}

/// Every `--set` key of a model ([`ModelKey::all_names`]): the dotted paths of the leaves of
/// the paper's [`ModelConfig`] (sorted), the supports keys and the indexed patterns
/// `contacts.K.<field>`, `loads.K.<field>`.
pub fn valid_keys() -> Vec<String> {
    ModelKey::all_names()
}

/// Assemble the model once (unless the task is `modes`, which needs the beam alone), so that a
/// bad value of the sites or loads (a node out of range or used twice, a site without any face,
/// a load without a position) is refused before any task runs.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming the key; a model that does not assemble.
pub fn check_model(cfg: &ModelConfig, task: &Task) -> Result<(), SceneError> {
    if matches!(task, Task::Modes(_)) {
        return Ok(());
    }
    cfg.build()?;
    Ok(())
}

/// Apply one `KEY=VALUE` override to a model configuration, then validate it.
///
/// # Errors
/// As [`set_value`], and [`SceneError::InvalidValue`] if the result is out of range.
pub fn apply_set(cfg: &mut ModelConfig, assignment: &str) -> Result<(), SceneError> {
    set_value(cfg, assignment)?;
    cfg.validate()?;
    Ok(())
}

/// Apply several `KEY=VALUE` overrides in order and validate once at the end, so that the
/// order does not matter (`contact.node=8 beam.elements=8` works).
///
/// # Errors
/// As [`set_value`] and [`ModelConfig::validate`].
pub fn apply_sets<S: AsRef<str>>(
    cfg: &mut ModelConfig,
    assignments: &[S],
) -> Result<(), SceneError> {
    let mut c = cfg.clone();
    for a in assignments {
        set_value(&mut c, a.as_ref())?;
    }
    c.validate().map_err(|e| named_as_given(e, assignments))?;
    *cfg = c;
    Ok(())
}

/// Site 0's node and gaps have two spellings, the shorthand (`contact.node`, `contact.gap1`,
/// `contact.gap2`) and the site list's (`contacts.0.node`, `contacts.0.gap_pos`,
/// `contacts.0.gap_neg`), stored once (the shorthand's). A refusal of such a value names the
/// spelling of the last assignment of it in `assignments`.
fn named_as_given<S: AsRef<str>>(e: ModelError, assignments: &[S]) -> ModelError {
    const PAIRS: [(&str, &str); 3] = [
        ("contact.node", "contacts.0.node"),
        ("contact.gap1", "contacts.0.gap_pos"),
        ("contact.gap2", "contacts.0.gap_neg"),
    ];
    let ModelError::InvalidParameter(mut iv) = e else {
        return e;
    };
    if let Some(&(short, listed)) = PAIRS.iter().find(|p| p.0 == iv.key || p.1 == iv.key) {
        let last = assignments.iter().rev().find_map(|a| {
            let k = a.as_ref().split_once('=')?.0.trim();
            (k == short || k == listed).then(|| k.to_string())
        });
        if let Some(k) = last {
            iv.key = k;
        }
    }
    ModelError::InvalidParameter(iv)
}

/// Apply one `KEY=VALUE` override without validating the whole model (see [`apply_sets`]).
///
/// KEY is parsed into a [`ModelKey`], VALUE read by [`ModelKey::parse_value`]: JSON (`8`,
/// `0.5`, `null`, `"sdof"`), or a bare string when it is not JSON (`model=sdof`); a switch
/// (`contact.damping`) takes exactly `true` or `false`. Setting `force.node` clears
/// `force.position_m` and vice versa.
///
/// # Errors
/// [`SceneError::UnknownKey`] with the list of valid keys; [`SceneError::InvalidValue`] for a
/// value of the wrong type, NaN or an infinity (with the key's range from its validation rule,
/// [`ModelKey::rule`]), or a switch set to anything but `true` or `false` (allowed "true or
/// false").
pub fn set_value(cfg: &mut ModelConfig, assignment: &str) -> Result<(), SceneError> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| SceneError::invalid("--set", format!("`{assignment}`"), "KEY=VALUE"))?;
    let key: ModelKey = key.trim().parse()?;
    let value = key.parse_value(cfg, raw.trim())?;
    key.set(cfg, value)?;
    Ok(())
}
