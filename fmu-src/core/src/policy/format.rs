//! The policy file format `caev-ppo-policy` (versions 1 and 2) and its validation. This file is shared by
//! the crate (`Policy::from_json`) and `build.rs` (which embeds the deployed policy), so a
//! file the build accepts is exactly a file the run-time loader accepts. It depends on
//! `serde_json` and `std` only.
//!
//! ```json
//! {
//!   "format": "caev-ppo-policy", "version": 1,
//!   "observation": ["e", "r_v"], "action": "u_rl",
//!   "hidden_activation": "tanh", "output_activation": "identity",
//!   "layers": [{"inputs": 2, "outputs": 64, "weights": [[w_00, w_01], …], "biases": […]}, …],
//!   "obs_mean": [m_e, m_r], "obs_var": [v_e, v_r], "obs_eps": 1e-8, "obs_clip": 10.0,
//!   "action_scale": 10.0, "action_min": -10.0, "action_max": 10.0,
//!   "provenance": { … free-form: seed, config, steps, date … }
//! }
//! ```
//! Inference: `x = clip((o − mean)/√(var + eps), ±obs_clip)`, hidden layers `tanh(W x + b)`,
//! linear output μ, action `clamp(action_scale·μ, action_min, action_max)`.
//!
//! Version 2 adds (all optional, defaults give version 1's meaning):
//! - `"observation"`: any distinct subset of `["e", "r_v", "r_v_prev", "u_prev"]` (the
//!   spacing error, the scalar motion residual now and at the previous agent sample, the
//!   action held over the previous interval);
//! - `"structure"`: `"memoryless"` (default: `u = clamp(s·μ(o))`) or `"incremental-odd"`:
//!   `u_k = clamp(u_{k−1} + b(o) + s·(μ(o) − μ(o′)), action_min, action_max)`, where `o′` is
//!   `o` with its residual entries (`r_v`, `r_v_prev`) negated. The increment is odd in the
//!   residuals, so it is exactly 0 whenever they are 0 (zero at zero and no drift by
//!   construction), whatever `e`, `u_{k−1}` and the weights are; the state is the saturated
//!   held action, so there is no wind-up at the bound. The negated entries are exactly the
//!   residual inputs present (at least one of them is required).
//! - `"base"`: `"none"` (default, `b = 0`) or `"baseline"`: `b(o) = −(r_v − φ·r_v,prev)/((1 − φ)·g)`,
//!   the model-based baseline's increment (residual policy learning on top of it);
//! - `"gate"`: `null` (default) or a threshold ε ≥ 0: the paper's rule "if r_v = 0 the agent
//!   takes u_RL = 0", read as `u = 0` whenever `|r_v| ≤ ε`.

use crate::enumeration::Enumeration;
use serde_json::Value;
use std::fmt;

pub const FORMAT_TAG: &str = "caev-ppo-policy";
/// The version this build writes; it reads 1 and 2.
pub const FORMAT_VERSION: u64 = 2;
/// The paper's observation [paper §III]: spacing error and scalar motion residual (the
/// version-1 observation and the default).
pub const OBSERVATION: [&str; 2] = ["e", "r_v"];
/// Every input a policy may read, by name; a policy's `features` index this list.
pub const FEATURES: [&str; 4] = ["e", "r_v", "r_v_prev", "u_prev"];
/// Feature indices of the residual inputs (negated in the odd structure).
pub const RESIDUAL_FEATURES: [usize; 2] = [1, 2];
/// Most inputs a policy may have.
pub const MAX_INPUTS: usize = FEATURES.len();

crate::enumeration! {
    /// How the network's output becomes the action (the policy file's `"structure"`).
    pub enum Structure: "policy structure" {
        #[default]
        Memoryless = "memoryless": "u = clamp(s mu(o)), the paper's.",
        IncrementalOdd = "incremental-odd": "u_k = clamp(u_{k-1} + b(o) + s (mu(o) - mu(o'))), odd in the residual inputs.",
    }
}

crate::enumeration! {
    /// The increment the network's correction is added to (the policy file's `"base"`,
    /// incremental structure only).
    pub enum Base: "policy base" {
        #[default]
        None = "none": "No base increment (b = 0).",
        Baseline = "baseline": "The model-based baseline's increment (residual policy learning).",
    }
}

/// Widest layer the allocation-free inference supports.
pub const MAX_WIDTH: usize = 128;
/// Most layers (hidden + output) the inference supports.
pub const MAX_LAYERS: usize = 8;

/// What is wrong with a policy file.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicyError {
    /// Not JSON at all.
    Json(String),
    Missing {
        field: String,
    },
    WrongType {
        field: String,
        expected: &'static str,
    },
    Format {
        found: String,
    },
    Version {
        found: u64,
    },
    Observation {
        found: String,
    },
    Shape {
        field: String,
        why: String,
    },
    NonFinite {
        field: String,
        value: String,
    },
    Range {
        field: String,
        why: String,
    },
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolicyError::Json(m) => write!(f, "not valid JSON: {m}"),
            PolicyError::Missing { field } => write!(f, "missing field `{field}`"),
            PolicyError::WrongType { field, expected } => write!(f, "field `{field}` must be {expected}"),
            PolicyError::Format { found } => {
                write!(f, "field `format` is {found:?}, expected {FORMAT_TAG:?}")
            }
            PolicyError::Version { found } => {
                write!(f, "field `version` is {found}, this build reads versions 1 and {FORMAT_VERSION}")
            }
            PolicyError::Observation { found } => {
                write!(
                    f,
                    "field `observation` is {found}, expected distinct names from {FEATURES:?} \
                     (version 1: exactly [\"e\", \"r_v\"])"
                )
            }
            PolicyError::Shape { field, why } => write!(f, "wrong shape at `{field}`: {why}"),
            PolicyError::NonFinite { field, value } => write!(f, "non-finite number {value} at `{field}`"),
            PolicyError::Range { field, why } => write!(f, "field `{field}`: {why}"),
        }
    }
}

impl std::error::Error for PolicyError {}

/// A validated policy: dense layers (row-major `outputs × inputs` weights) and the frozen
/// observation normaliser.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyData {
    pub structure: Structure,
    pub base: Base,
    /// The paper's gate threshold ε (`u = 0` when |r_v| ≤ ε), if enabled.
    pub gate: Option<f64>,
    /// Each input's index in [`FEATURES`].
    pub features: Vec<usize>,
    /// Whether each input is negated in `o′` (the residual inputs of the odd structure).
    pub odd: Vec<bool>,
    /// `[inputs, hidden…, 1]`.
    pub widths: Vec<usize>,
    /// Per layer, `outputs × inputs`, row-major.
    pub weights: Vec<Vec<f64>>,
    pub biases: Vec<Vec<f64>>,
    pub obs_mean: Vec<f64>,
    pub obs_var: Vec<f64>,
    pub obs_eps: f64,
    pub obs_clip: f64,
    pub action_scale: f64,
    pub action_min: f64,
    pub action_max: f64,
    /// The `provenance` object, re-serialised (empty object if absent).
    pub provenance: String,
}

impl PolicyData {
    /// All layers' weights transposed (`inputs × outputs`, row-major) and concatenated:
    /// the layout the inference loop streams through.
    pub fn weights_transposed(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for (l, w) in self.weights.iter().enumerate() {
            let (n_in, n_out) = (self.widths[l], self.widths[l + 1]);
            for j in 0..n_in {
                for i in 0..n_out {
                    out.push(w[i * n_in + j]);
                }
            }
        }
        out
    }
    pub fn biases_flat(&self) -> Vec<f64> {
        self.biases.iter().flatten().copied().collect()
    }
}

fn get<'a>(v: &'a Value, field: &str) -> Result<&'a Value, PolicyError> {
    v.get(field).ok_or_else(|| PolicyError::Missing { field: field.into() })
}

fn number(v: &Value, field: &str) -> Result<f64, PolicyError> {
    // Non-finite numbers cannot appear in strict JSON; writers emit them as strings or null.
    match v {
        Value::Number(n) => {
            n.as_f64().ok_or_else(|| PolicyError::WrongType { field: field.into(), expected: "a number" })
        }
        Value::String(s)
            if ["nan", "inf", "-inf", "infinity", "-infinity"].contains(&s.to_ascii_lowercase().as_str()) =>
        {
            Err(PolicyError::NonFinite { field: field.into(), value: s.clone() })
        }
        Value::Null => Err(PolicyError::NonFinite { field: field.into(), value: "null".into() }),
        _ => Err(PolicyError::WrongType { field: field.into(), expected: "a number" }),
    }
}

fn finite(v: &Value, field: &str) -> Result<f64, PolicyError> {
    let x = number(v, field)?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PolicyError::NonFinite { field: field.into(), value: x.to_string() })
    }
}

fn array<'a>(v: &'a Value, field: &str) -> Result<&'a Vec<Value>, PolicyError> {
    v.as_array().ok_or_else(|| PolicyError::WrongType { field: field.into(), expected: "an array" })
}

fn vector(v: &Value, field: &str, len: usize) -> Result<Vec<f64>, PolicyError> {
    let a = array(v, field)?;
    if a.len() != len {
        return Err(PolicyError::Shape {
            field: field.into(),
            why: format!("{} entries, expected {len}", a.len()),
        });
    }
    a.iter().enumerate().map(|(k, x)| finite(x, &format!("{field}[{k}]"))).collect()
}

fn count(v: &Value, field: &str) -> Result<usize, PolicyError> {
    v.as_u64()
        .map(|n| n as usize)
        .ok_or_else(|| PolicyError::WrongType { field: field.into(), expected: "a non-negative integer" })
}

/// Parse and validate a policy file's text.
pub fn parse(text: &str) -> Result<PolicyData, PolicyError> {
    let root: Value = serde_json::from_str(text).map_err(|e| PolicyError::Json(e.to_string()))?;
    if !root.is_object() {
        return Err(PolicyError::WrongType { field: "(root)".into(), expected: "an object" });
    }
    let tag = get(&root, "format")?
        .as_str()
        .ok_or_else(|| PolicyError::WrongType { field: "format".into(), expected: "a string" })?;
    if tag != FORMAT_TAG {
        return Err(PolicyError::Format { found: tag.into() });
    }
    let version = get(&root, "version")?
        .as_u64()
        .ok_or_else(|| PolicyError::WrongType { field: "version".into(), expected: "an integer" })?;
    if version != 1 && version != FORMAT_VERSION {
        return Err(PolicyError::Version { found: version });
    }
    let obs = get(&root, "observation")?;
    let names: Option<Vec<&str>> =
        obs.as_array().and_then(|a| a.iter().map(|s| s.as_str()).collect::<Option<Vec<&str>>>());
    let features: Option<Vec<usize>> = names
        .as_ref()
        .and_then(|n| n.iter().map(|s| FEATURES.iter().position(|f| f == s)).collect::<Option<Vec<_>>>());
    let features = match features {
        Some(f)
            if !f.is_empty()
                && (1..f.len()).all(|i| !f[..i].contains(&f[i]))
                && (version == FORMAT_VERSION || names.as_deref() == Some(&OBSERVATION[..])) =>
        {
            f
        }
        _ => return Err(PolicyError::Observation { found: obs.to_string() }),
    };
    let n_inputs = features.len();
    fn word<T: Enumeration>(root: &Value, field: &str) -> Result<T, PolicyError> {
        match root.get(field) {
            None | Some(Value::Null) => Ok(T::default()),
            Some(v) => match v.as_str().and_then(|s| T::VARIANTS.iter().find(|a| a.name == s)) {
                Some(a) => Ok(a.value),
                None => Err(PolicyError::Range {
                    field: field.into(),
                    why: format!("is {v}, expected one of {:?}", T::NAMES),
                }),
            },
        }
    }
    let structure: Structure = word(&root, "structure")?;
    let base: Base = word(&root, "base")?;
    let odd: Vec<bool> = features
        .iter()
        .map(|f| structure == Structure::IncrementalOdd && RESIDUAL_FEATURES.contains(f))
        .collect();
    if structure == Structure::IncrementalOdd {
        if !odd.iter().any(|o| *o) {
            return Err(PolicyError::Observation {
                found: format!("{obs} (the incremental-odd structure needs r_v or r_v_prev)"),
            });
        }
    } else if base != Base::None {
        return Err(PolicyError::Range {
            field: "base".into(),
            why: "a base increment needs \"structure\": \"incremental-odd\"".into(),
        });
    }
    let gate = match root.get("gate") {
        None | Some(Value::Null) => None,
        Some(v) => {
            let g = finite(v, "gate")?;
            if g < 0.0 {
                return Err(PolicyError::Range { field: "gate".into(), why: format!("{g} must be ≥ 0") });
            }
            Some(g)
        }
    };
    for (field, want) in
        [("action", "u_rl"), ("hidden_activation", "tanh"), ("output_activation", "identity")]
    {
        let v = get(&root, field)?;
        if v.as_str() != Some(want) {
            return Err(PolicyError::Range {
                field: field.into(),
                why: format!("is {v}, expected {want:?}"),
            });
        }
    }

    let layers = array(get(&root, "layers")?, "layers")?;
    if layers.len() < 2 || layers.len() > MAX_LAYERS {
        return Err(PolicyError::Shape {
            field: "layers".into(),
            why: format!("{} layers, expected 2..={MAX_LAYERS} (hidden layers + output)", layers.len()),
        });
    }
    let mut widths = vec![n_inputs];
    let mut weights = Vec::new();
    let mut biases = Vec::new();
    for (l, layer) in layers.iter().enumerate() {
        let p = format!("layers[{l}]");
        let n_in = count(
            get(layer, "inputs").map_err(|_| PolicyError::Missing { field: format!("{p}.inputs") })?,
            &format!("{p}.inputs"),
        )?;
        let n_out = count(
            get(layer, "outputs").map_err(|_| PolicyError::Missing { field: format!("{p}.outputs") })?,
            &format!("{p}.outputs"),
        )?;
        let prev = widths[l];
        if n_in != prev {
            return Err(PolicyError::Shape {
                field: format!("{p}.inputs"),
                why: format!(
                    "{n_in}, but the previous layer (or the {n_inputs}-element observation) gives {prev}"
                ),
            });
        }
        let last = l + 1 == layers.len();
        if last && n_out != 1 {
            return Err(PolicyError::Shape {
                field: format!("{p}.outputs"),
                why: format!("{n_out}, the output layer must have 1 (u_RL)"),
            });
        }
        if n_out == 0 || n_out > MAX_WIDTH {
            return Err(PolicyError::Shape {
                field: format!("{p}.outputs"),
                why: format!("{n_out}, expected 1..={MAX_WIDTH}"),
            });
        }
        let wf = format!("{p}.weights");
        let rows =
            array(get(layer, "weights").map_err(|_| PolicyError::Missing { field: wf.clone() })?, &wf)?;
        if rows.len() != n_out {
            return Err(PolicyError::Shape {
                field: wf,
                why: format!("{} rows, expected {n_out} (outputs)", rows.len()),
            });
        }
        let mut w = Vec::with_capacity(n_out * n_in);
        for (i, row) in rows.iter().enumerate() {
            w.extend(vector(row, &format!("{wf}[{i}]"), n_in)?);
        }
        let bf = format!("{p}.biases");
        let b = vector(
            get(layer, "biases").map_err(|_| PolicyError::Missing { field: bf.clone() })?,
            &bf,
            n_out,
        )?;
        widths.push(n_out);
        weights.push(w);
        biases.push(b);
    }

    let obs_mean = vector(get(&root, "obs_mean")?, "obs_mean", n_inputs)?;
    let obs_var = vector(get(&root, "obs_var")?, "obs_var", n_inputs)?;
    if let Some(k) = obs_var.iter().position(|v| *v < 0.0) {
        return Err(PolicyError::Range {
            field: format!("obs_var[{k}]"),
            why: "a variance must be ≥ 0".into(),
        });
    }
    let obs_eps = finite(get(&root, "obs_eps")?, "obs_eps")?;
    if obs_eps < 0.0 || obs_var.iter().any(|v| v + obs_eps <= 0.0) {
        return Err(PolicyError::Range { field: "obs_eps".into(), why: "var + eps must be > 0".into() });
    }
    let obs_clip = finite(get(&root, "obs_clip")?, "obs_clip")?;
    if obs_clip <= 0.0 {
        return Err(PolicyError::Range { field: "obs_clip".into(), why: "must be > 0".into() });
    }
    let action_scale = finite(get(&root, "action_scale")?, "action_scale")?;
    if action_scale <= 0.0 {
        return Err(PolicyError::Range { field: "action_scale".into(), why: "must be > 0".into() });
    }
    let action_min = finite(get(&root, "action_min")?, "action_min")?;
    let action_max = finite(get(&root, "action_max")?, "action_max")?;
    if !(action_min <= 0.0 && 0.0 <= action_max) {
        return Err(PolicyError::Range {
            field: "action_min/action_max".into(),
            why: "need action_min ≤ 0 ≤ action_max".into(),
        });
    }
    let provenance = root.get("provenance").map(|p| p.to_string()).unwrap_or_else(|| "{}".into());
    Ok(PolicyData {
        structure,
        base,
        gate,
        features,
        odd,
        widths,
        weights,
        biases,
        obs_mean,
        obs_var,
        obs_eps,
        obs_clip,
        action_scale,
        action_min,
        action_max,
        provenance,
    })
}
