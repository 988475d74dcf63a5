//! One scenario through the FMU: its attack as the core's waveforms ([`profile`]), run by the
//! harness's one attacked run ([`crate::run::run`]) with the spec's metrics accumulated.

use super::spec::{Kind, MetricOp, Scenario, Spec};
use super::{CampaignError, Result};
use crate::importer::{Fmu, ImportError, VarType};
use crate::run;
use caev_core::attack::{Attack, Profile};

/// How a scenario ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// The criterion held for the whole run.
    Safe,
    /// The criterion failed (at `t_unsafe`).
    Unsafe,
    /// The FMU stopped the run (fmi2Discard/fmi2Error: the cell left its valid range, or no
    /// power-loop solution); counted as unsafe, reported separately.
    ModelStop,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Safe => "safe",
            Status::Unsafe => "unsafe",
            Status::ModelStop => "model_stop",
        }
    }
}

/// One scenario's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub status: Status,
    /// Time the run reached [s].
    pub t_end: f64,
    /// First time the criterion failed [s]; +inf when it never did.
    pub t_unsafe: f64,
    /// The FMU's running min(d − d_r) [m] at the end of the run.
    pub min_margin: f64,
    /// min d over the run [m].
    pub min_gap: f64,
    /// The spec's metrics, in its order.
    pub metrics: Vec<f64>,
}

/// The scenario's attack on one channel of amplitude `m` as a core profile on the window
/// [onset, end): step m; ramp of slope m/T_r capped at |m|; sine m·sin(2π(t − onset)/P);
/// pulse m for the first D·P of every period P (the spec's `attack.ramp_time` T_r,
/// `attack.period` P and `attack.duty` D).
pub fn profile(spec: &Spec, s: &Scenario, m: f64) -> Profile {
    let (onset, end) = (s.onset, Some(s.end));
    match s.kind {
        Kind::Step => Profile::Step { magnitude: m, onset, end },
        Kind::Ramp => Profile::Ramp { slope: m / spec.ramp_time, onset, end, limit: Some(m.abs()) },
        Kind::Sine => {
            Profile::Sine { amplitude: m, frequency: 1.0 / spec.period, phase: 0.0, bias: 0.0, onset, end }
        }
        Kind::Pulse => {
            Profile::Pulse { amplitude: m, period: spec.period, width: spec.duty * spec.period, onset, end }
        }
    }
}

/// The scenario's attack on both channels.
pub fn attack(spec: &Spec, s: &Scenario) -> Attack {
    Attack {
        delta_a: vec![profile(spec, s, s.delta_a)],
        delta_i: vec![profile(spec, s, s.delta_i)],
        ..Attack::default()
    }
}

/// Check the spec's parameter and metric names against the FMU, naming the spec line.
pub fn check_against(spec: &Spec, fmu: &Fmu) -> Result<()> {
    for (name, values, line) in &spec.params {
        let var = fmu.variable(name).map_err(|e| {
            CampaignError::Spec(format!("{}:{line}: `axes.params.\"{name}\"`: {e}", spec.path.display()))
        })?;
        // A value the variable's type cannot hold would run with another one and be labelled
        // with the one given.
        let whole = matches!(var.kind, VarType::Integer | VarType::Enumeration | VarType::Boolean);
        if let Some(v) = values.iter().find(|v| whole && v.fract() != 0.0) {
            return Err(CampaignError::Spec(format!(
                "{}:{line}: `axes.params.\"{name}\"` = {v}: the variable is {:?}, give whole numbers",
                spec.path.display(),
                var.kind
            )));
        }
    }
    for m in &spec.metrics {
        match fmu.variable(&m.var) {
            Err(e) => {
                return Err(CampaignError::Spec(format!(
                    "{}:{}: `record.metrics` `{}`: {e}",
                    spec.path.display(),
                    m.line,
                    m.column()
                )))
            }
            Ok(v) if v.kind != VarType::Real => {
                return Err(CampaignError::Spec(format!(
                    "{}:{}: `record.metrics` `{}`: the variable is {:?}, metrics need a Real",
                    spec.path.display(),
                    m.line,
                    m.column(),
                    v.kind
                )))
            }
            Ok(_) => {}
        }
    }
    Ok(())
}

/// Run one scenario through a fresh instance of `fmu`.
pub fn run(fmu: &Fmu, spec: &Spec, s: &Scenario) -> Result<Outcome, ImportError> {
    let attack = attack(spec, s);
    let params: Vec<(&str, f64)> =
        spec.params.iter().zip(&s.params).map(|(p, &v)| (p.0.as_str(), v)).collect();
    let outputs: Vec<&str> = spec.metrics.iter().map(|m| m.var.as_str()).collect();
    let setup = run::Setup {
        instance: "campaign",
        defender: s.defender,
        leader: s.leader,
        time_offset: s.time_offset,
        initial_speed: 0.0,
        stop_time: spec.stop_time,
        step: spec.step,
        criterion: spec.criterion,
        attack: &attack,
        params: &params,
        outputs: &outputs,
        stop_when_unsafe: spec.stop_on_unsafe,
    };
    // The metrics over the samples the run reached, t = 0 included (y: the run's outputs,
    // then the metrics' variables).
    let first = run::OUTPUTS.len();
    let mut acc: Vec<f64> = Vec::with_capacity(outputs.len());
    let o = run::run(fmu, &setup, |k, y| {
        if k == 0 {
            acc.extend_from_slice(&y[first..]);
            return;
        }
        for ((a, m), &v) in acc.iter_mut().zip(&spec.metrics).zip(&y[first..]) {
            *a = accumulate(m.op, *a, v);
        }
    })?;
    let status = if o.model_stop {
        Status::ModelStop
    } else if o.safe {
        Status::Safe
    } else {
        Status::Unsafe
    };
    Ok(Outcome {
        status,
        t_end: o.t_end,
        t_unsafe: o.t_unsafe,
        min_margin: o.min_margin,
        min_gap: o.min_gap,
        metrics: acc,
    })
}

/// One metric after the sample `v`: `final` is the last value, NaN or not; `min`/`max` are NaN
/// once a NaN was seen (f64::min/max would skip it and report the others' extreme).
fn accumulate(op: MetricOp, a: f64, v: f64) -> f64 {
    match op {
        MetricOp::Final => v,
        _ if a.is_nan() || v.is_nan() => f64::NAN,
        MetricOp::Min => a.min(v),
        MetricOp::Max => a.max(v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_sample_makes_min_and_max_nan_and_final_the_last_value() {
        let over = |op, xs: &[f64]| xs[1..].iter().fold(xs[0], |a, &v| accumulate(op, a, v));
        let xs = [1.0, f64::NAN, 3.0];
        assert!(over(MetricOp::Min, &xs).is_nan());
        assert!(over(MetricOp::Max, &xs).is_nan());
        assert!(over(MetricOp::Min, &[f64::NAN, 1.0]).is_nan());
        assert_eq!(over(MetricOp::Final, &xs), 3.0);
        assert!(over(MetricOp::Final, &[1.0, f64::NAN]).is_nan());
        assert_eq!(
            (over(MetricOp::Min, &[2.0, 1.0, 3.0]), over(MetricOp::Max, &[2.0, 1.0, 3.0])),
            (1.0, 3.0)
        );
    }
}
