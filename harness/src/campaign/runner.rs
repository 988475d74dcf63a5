//! One scenario through the FMU (harness importer), with the attack shaped in time.

use super::plan::Scenario;
use super::spec::{Criterion, Kind, MetricOp, Spec};
use super::{CampaignError, Result};
use crate::importer::{Fmu, ImportError, VarType};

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

/// The attack shape's factor at time t (applied over the step [t, t + h)).
pub fn shape(spec: &Spec, s: &Scenario, t: f64) -> f64 {
    if !crate::sweep::attacked(s.onset, Some(s.end), t) {
        return 0.0;
    }
    let tau = t - s.onset;
    match s.kind {
        Kind::Step => 1.0,
        Kind::Ramp => (tau / spec.ramp_time).min(1.0),
        Kind::Sine => (2.0 * std::f64::consts::PI * tau / spec.period).sin(),
        Kind::Pulse => {
            if (tau / spec.period).fract() < spec.duty {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Check the spec's parameter and metric names against the FMU, naming the spec line.
pub fn check_against(spec: &Spec, fmu: &Fmu) -> Result<()> {
    for (name, _, line) in &spec.params {
        if let Err(e) = fmu.variable(name) {
            return Err(CampaignError::Spec(format!(
                "{}:{line}: `axes.params.\"{name}\"`: {e}",
                spec.path.display()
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
    let mut slave = fmu.instantiate("campaign", false)?;
    slave.set_enum("defender.mode", s.defender)?;
    slave.set_enum("leader.profile", s.leader)?;
    slave.set("leader.time_offset", s.time_offset)?;
    for (p, v) in spec.params.iter().zip(&s.params) {
        slave.set(&p.0, *v)?;
    }
    let inputs = slave.real_refs(&["attack.delta_a", "attack.delta_i"])?;
    let mut names: Vec<&str> = vec!["min_margin", "d"];
    names.extend(spec.metrics.iter().map(|m| m.var.as_str()));
    let outs = slave.real_refs(&names)?;
    let attack = |t: f64| {
        let f = shape(spec, s, t);
        [f * s.delta_a, f * s.delta_i]
    };
    slave.initialize(0.0, Some(spec.stop_time), |sl| sl.set_reals(&inputs, &attack(0.0)))?;
    let n = (spec.stop_time / spec.step).round() as u64;
    let mut y = vec![0.0; outs.len()];
    slave.get_reals(&outs, &mut y)?;
    let mut acc: Vec<f64> = y[2..].to_vec();
    let mut min_gap = y[1];
    let fails = |y: &[f64], min_gap: f64| match spec.criterion {
        Criterion::Margin => y[0] < -1e-6,
        Criterion::Collision => min_gap <= 0.0,
    };
    let (mut t_end, mut t_unsafe) = (0.0, if fails(&y, min_gap) { 0.0 } else { f64::INFINITY });
    let mut status = if t_unsafe == 0.0 { Status::Unsafe } else { Status::Safe };
    if !(spec.stop_on_unsafe && status == Status::Unsafe) {
        for k in 0..n {
            let t = k as f64 * spec.step;
            slave.set_reals(&inputs, &attack(t))?;
            match slave.do_step_at(t, spec.step) {
                Ok(()) => {}
                Err(ImportError::Call { function: "fmi2DoStep", .. }) => {
                    status = Status::ModelStop;
                    if t_unsafe.is_infinite() {
                        t_unsafe = t;
                    }
                    break;
                }
                Err(e) => return Err(e),
            }
            slave.get_reals(&outs, &mut y)?;
            t_end = (k + 1) as f64 * spec.step;
            min_gap = min_gap.min(y[1]);
            for ((a, m), &v) in acc.iter_mut().zip(&spec.metrics).zip(&y[2..]) {
                *a = match m.op {
                    MetricOp::Min => a.min(v),
                    MetricOp::Max => a.max(v),
                    MetricOp::Final => v,
                };
            }
            if t_unsafe.is_infinite() && fails(&y, min_gap) {
                t_unsafe = t_end;
                status = Status::Unsafe;
                if spec.stop_on_unsafe {
                    break;
                }
            }
        }
    }
    Ok(Outcome { status, t_end, t_unsafe, min_margin: y[0], min_gap, metrics: acc })
}
