//! Typed errors of the model core.
//!
//! Parameter errors name the parameter and its allowed range; run-time errors carry the
//! simulation time and the offending quantity so a caller can report exactly what failed.

use std::fmt;
use thiserror::Error;

/// The allowed range of a real parameter, used in error messages and by the FMU's variable table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    /// `true` when `min` itself is excluded.
    pub min_open: bool,
    /// `true` when `max` itself is excluded.
    pub max_open: bool,
}

impl Range {
    pub const fn closed(min: f64, max: f64) -> Self {
        Range { min, max, min_open: false, max_open: false }
    }
    /// (min, max]
    pub const fn left_open(min: f64, max: f64) -> Self {
        Range { min, max, min_open: true, max_open: false }
    }
    /// (min, max)
    pub const fn open(min: f64, max: f64) -> Self {
        Range { min, max, min_open: true, max_open: true }
    }
    /// (0, +inf)
    pub const fn positive() -> Self {
        Range::open(0.0, f64::INFINITY)
    }
    /// [0, +inf)
    pub const fn non_negative() -> Self {
        Range { min: 0.0, max: f64::INFINITY, min_open: false, max_open: true }
    }
    /// (−inf, 0]
    pub const fn non_positive() -> Self {
        Range { min: f64::NEG_INFINITY, max: 0.0, min_open: true, max_open: false }
    }
    /// Any finite value.
    pub const fn finite() -> Self {
        Range::open(f64::NEG_INFINITY, f64::INFINITY)
    }

    /// Whether `v` is finite and inside the range.
    pub fn contains(&self, v: f64) -> bool {
        if !v.is_finite() {
            return false;
        }
        let lo = if self.min_open { v > self.min } else { v >= self.min };
        let hi = if self.max_open { v < self.max } else { v <= self.max };
        lo && hi
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = if self.min_open { '(' } else { '[' };
        let r = if self.max_open { ')' } else { ']' };
        let show = |x: f64| -> String {
            if x == f64::INFINITY {
                "+inf".into()
            } else if x == f64::NEG_INFINITY {
                "-inf".into()
            } else {
                format!("{x}")
            }
        };
        write!(f, "{l}{}, {}{r} (finite)", show(self.min), show(self.max))
    }
}

/// A parameter outside its physical range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter `{name}` = {value} is outside its allowed range {range}")]
pub struct ParamError {
    pub name: String,
    pub value: f64,
    pub range: Range,
}

/// Check `value` against `range`, naming the parameter on failure.
pub fn check(name: &str, value: f64, range: Range) -> Result<(), ParamError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(ParamError { name: name.to_string(), value, range })
    }
}

/// Which electrode a battery condition refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Electrode {
    Anode,
    Cathode,
}

impl fmt::Display for Electrode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Electrode::Anode => "anode",
            Electrode::Cathode => "cathode",
        })
    }
}

/// Conditions that stop a run. Everything computed before the error stays valid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("t = {time} s: {electrode} surface stoichiometry left (0, 1) (θ = {theta} where it failed)")]
    Stoichiometry { time: f64, electrode: Electrode, theta: f64 },
    #[error("t = {time} s: terminal voltage {voltage} V left the window [{v_min}, {v_max}] V")]
    VoltageWindow { time: f64, voltage: f64, v_min: f64, v_max: f64 },
    #[error(
        "t = {time} s: the power request P_req = {p_req} W has no real solution of the power-loop \
         equation (the cell can deliver at most {p_max} W here, mode {mode})"
    )]
    NoPowerSolution { time: f64, p_req: f64, p_max: f64, mode: &'static str },
    #[error("t = {time} s: {quantity} became non-finite ({value})")]
    NonFinite { time: f64, quantity: &'static str, value: f64 },
    #[error("input `{name}` = {value} is not finite")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// An input outside its allowed range; `bound` names the parameter that sets the range,
    /// where one does.
    #[error("input `{name}` = {value} is outside its allowed range {range}{}", bound_text(bound))]
    InputRange { name: &'static str, value: f64, range: Range, bound: Option<&'static str> },
    #[error(
        "t = {time} s: the delayed link needs the external leader's data at {needed} s, but the \
         recorded history of its inputs starts at {oldest} s (it keeps the last {capacity} \
         input intervals): lower `attack.delay` or communicate less often"
    )]
    LinkHistory { time: f64, needed: f64, oldest: f64, capacity: usize },
    #[error("step size {dt} s must be finite and > 0")]
    BadStep { dt: f64 },
    #[error(
        "`defender.mode` = \"policy\" but no policy is attached (a caller-supplied policy needs \
         Model::with_defender)"
    )]
    NoPolicyAttached,
}

fn bound_text(bound: &Option<&'static str>) -> String {
    bound.map(|b| format!(" (set by `{b}`)")).unwrap_or_default()
}

impl ModelError {
    /// The simulation time the error refers to, where it has one.
    pub fn time(&self) -> Option<f64> {
        match self {
            ModelError::Stoichiometry { time, .. }
            | ModelError::VoltageWindow { time, .. }
            | ModelError::NoPowerSolution { time, .. }
            | ModelError::NonFinite { time, .. }
            | ModelError::LinkHistory { time, .. } => Some(*time),
            _ => None,
        }
    }
}
