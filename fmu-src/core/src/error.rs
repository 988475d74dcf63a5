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
    /// [min, +inf)
    pub const fn at_least(min: f64) -> Self {
        Range { min, max: f64::INFINITY, min_open: false, max_open: true }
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
                short(x)
            }
        };
        write!(f, "{l}{}, {}{r} (finite)", show(self.min), show(self.max))
    }
}

/// `x` in the shorter of its plain and its exponent form, both exact (`-1`, `0.01`, `1e300`,
/// `6e-6`): messages stay readable for values at the ends of the f64 range.
pub fn short(x: f64) -> String {
    let (plain, exp) = (format!("{x}"), format!("{x:?}"));
    if exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// A parameter outside its physical range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter `{name}` = {} is outside its allowed range {range}", short(*.value))]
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

/// A parameter bound that would make the dynamics stable (the others as they are).
#[derive(Debug, Clone, PartialEq)]
pub struct Remedy {
    pub name: &'static str,
    /// `true`: name ≥ bound; `false`: name ≤ bound.
    pub at_least: bool,
    pub bound: f64,
    pub unit: &'static str,
}

impl Remedy {
    pub(crate) fn at_least(name: &'static str, bound: f64, unit: &'static str) -> Remedy {
        Remedy { name, at_least: true, bound, unit }
    }
    pub(crate) fn at_most(name: &'static str, bound: f64, unit: &'static str) -> Remedy {
        Remedy { name, at_least: false, bound, unit }
    }
}

impl Remedy {
    /// "solver.internal_step ≤ h_max" (rounded down, capped at `max`), unless no allowed step
    /// (≥ `min`) is that short.
    pub(crate) fn internal_step(h_max: f64, min: f64, max: f64) -> Option<Remedy> {
        let h = round_sig(h_max.min(max), false);
        (h >= min).then(|| Remedy::at_most("solver.internal_step", h, "s"))
    }
}

impl fmt::Display for Remedy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let op = if self.at_least { '≥' } else { '≤' };
        write!(f, "{} {op} {}", self.name, short(self.bound))?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// A combination of parameters that makes fixed-step RK4 unstable on part of the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct StiffnessError {
    /// Which dynamics: "vehicle/CACC closed loop", "motion estimator", …
    pub subsystem: &'static str,
    /// The parameters that set its time scale: (dotted name, value, unit), the main one first.
    pub parameters: Vec<(&'static str, f64, &'static str)>,
    /// `solver.internal_step` [s].
    pub internal_step: f64,
    /// What the step does there: "RK4", or "its held injection" (the battery observer).
    pub method: &'static str,
    /// Why: the offending mode and the bound it breaks.
    pub detail: String,
    /// What would make it stable, each with the other values as they are.
    pub remedies: Vec<Remedy>,
}

impl fmt::Display for StiffnessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |(name, v, unit): &(&str, f64, &str)| {
            if unit.is_empty() {
                format!("{name} = {}", short(*v))
            } else {
                format!("{name} = {} {unit}", short(*v))
            }
        };
        let mut ps = self.parameters.iter();
        if let Some(first) = ps.next() {
            write!(f, "{}", show(first))?;
        }
        let rest: Vec<String> = ps.map(show).collect();
        if !rest.is_empty() {
            write!(f, " (with {})", rest.join(", "))?;
        }
        write!(
            f,
            " and solver.internal_step = {} s make the {} too stiff for {}: {}",
            short(self.internal_step),
            self.subsystem,
            self.method,
            self.detail
        )?;
        let rs: Vec<String> = self.remedies.iter().map(|r| r.to_string()).collect();
        if !rs.is_empty() {
            write!(f, "; use {}", rs.join(" or "))?;
        }
        Ok(())
    }
}

/// `x` rounded to 4 significant digits, up or down (so that a suggested bound, typed as shown,
/// still satisfies it).
pub(crate) fn round_sig(x: f64, up: bool) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let exp = x.log10().floor() as i32 - 3;
    let scaled = x / 10f64.powi(exp);
    let m = if up { scaled.ceil() } else { scaled.floor() };
    format!("{m}e{exp}").parse().unwrap_or(x)
}

/// `x` to 4 significant digits, in the shortest form (an exponent where it is shorter).
pub(crate) fn sig4(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x:?}");
    }
    if x.abs() < 1e-300 {
        return format!("{x:.3e}");
    }
    let exp = x.abs().log10().floor() as i32 - 3;
    let m = (x / 10f64.powi(exp)).round();
    short(format!("{m}e{exp}").parse::<f64>().unwrap_or(x))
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
    #[error("t = {time} s: output `{name}` is non-finite ({value})")]
    NonFiniteOutput { time: f64, name: &'static str, value: f64 },
    /// Parameters for which fixed-step RK4 is unstable on part of the model (SPEC §9).
    /// (Boxed: it names parameters and remedies, and `ModelError` is returned by every step.)
    #[error(transparent)]
    Stiff(Box<StiffnessError>),
    #[error(
        "advancing from t = {from} s to {to} s would take more than {limit:e} internal steps of \
         {step} s (`solver.internal_step` and `defender.sample_time`) in one call; advance in \
         shorter intervals"
    )]
    TooMuchWork { from: f64, to: f64, step: f64, limit: f64 },
    #[error(
        "t = {time} s is too far from 0 for the time grid to resolve steps of {step} s (its \
         tolerance there is {} s, more than 1 % of a step); start the run nearer t = 0 or use \
         longer steps",
        sig4(*.tolerance)
    )]
    TimeResolution { time: f64, step: f64, tolerance: f64 },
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
        "`{parameter}` = \"external\" reads {inputs} from the caller, and a scenario file drives \
         only the attack inputs: {instead}"
    )]
    Undriven { parameter: &'static str, inputs: &'static str, instead: &'static str },
    #[error(
        "`defender.mode` = \"policy\" but no policy is attached (a caller-supplied policy needs \
         Model::with_defender)"
    )]
    NoPolicyAttached,
}

impl From<StiffnessError> for ModelError {
    fn from(e: StiffnessError) -> ModelError {
        ModelError::Stiff(Box::new(e))
    }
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
            | ModelError::NonFiniteOutput { time, .. }
            | ModelError::TimeResolution { time, .. }
            | ModelError::LinkHistory { time, .. } => Some(*time),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_sig_rounds_in_the_safe_direction() {
        assert_eq!(round_sig(0.005_746_21, true), 0.005747);
        assert_eq!(round_sig(278.529_356, false), 278.5);
        assert_eq!(round_sig(f64::INFINITY, false), f64::INFINITY);
    }

    #[test]
    fn model_errors_stay_small() {
        // Every step returns `Result<(), ModelError>`: the stiffness error's message parts
        // (112 bytes unboxed) are boxed so the hot path moves at most one cache line; the largest
        // variants left are three `&'static str`s (`Undriven`) and `ParamError`.
        let size = std::mem::size_of::<ModelError>();
        assert!(size <= 64, "ModelError is {size} bytes");
    }

    #[test]
    fn sig4_is_short_and_keeps_four_digits() {
        assert_eq!(sig4(-400.00000001), "-400");
        assert_eq!(sig4(6.551_209_877e-13), "6.551e-13");
        assert_eq!(sig4(f64::NAN), "NaN");
    }
}
