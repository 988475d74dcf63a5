//! One attacked run through the FMU: the loop that the sweeps, the robustness study and the
//! campaigns share (each calls [`run`] with its own settings). It instantiates, sets the
//! modes and parameters, applies the attack inputs — the core's waveforms
//! ([`caev_core::attack`]), evaluated at every communication point and held over the step —
//! steps, counts a step the FMU refuses as a stop of the model, and applies the safety
//! [`Criterion`] after every step (and at t = 0), ending the run early once it fails when
//! asked to.

use crate::importer::{Fmu, ImportError};
use caev_core::attack::Attack;
use caev_core::inputs::{DELTA_A, DELTA_I};
use caev_core::leader::LeaderProfile;
use caev_core::scenario::Scenario;
use caev_core::{param, DefenderMode};

/// The safety criterion of a run (sweeps, maps, campaigns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Criterion {
    /// d ≥ d_r for the whole run (the paper's "d ≥ d_des").
    Margin,
    /// d > 0 for the whole run (no collision).
    Collision,
}

impl Criterion {
    /// Every criterion, in declaration order.
    pub const ALL: [Criterion; 2] = [Criterion::Margin, Criterion::Collision];
    /// Round-off allowance of the margin criterion on the FMU's running min(d − d_r) [m].
    pub const MARGIN_ALLOWANCE: f64 = 1e-6;

    /// The name in campaign specs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Margin => "margin",
            Criterion::Collision => "collision",
        }
    }

    /// The condition that must hold, as the reports write it.
    pub fn condition(self) -> &'static str {
        match self {
            Criterion::Margin => "d ≥ d_r",
            Criterion::Collision => "d > 0",
        }
    }

    /// Whether the criterion fails given the FMU's running `min_margin` and min d so far.
    pub fn fails(self, min_margin: f64, min_gap: f64) -> bool {
        match self {
            Criterion::Margin => min_margin < -Self::MARGIN_ALLOWANCE,
            Criterion::Collision => min_gap <= 0.0,
        }
    }
}

/// Case 1's attack (Δa [m/s²], ΔI [A], steps from t = 0), as the core's [`Scenario::case1`]
/// declares it.
pub fn case1_attack() -> (f64, f64) {
    Scenario::case1(DefenderMode::Off).attack.value(0.0)
}

/// What one run does.
#[derive(Debug, Clone, Copy)]
pub struct Setup<'a> {
    /// The instance name handed to `fmi2Instantiate`.
    pub instance: &'a str,
    pub defender: DefenderMode,
    /// The leader (`leader.profile`): a built-in one.
    pub leader: LeaderProfile,
    /// Where in the cycle the run starts [s] (`leader.time_offset`).
    pub time_offset: f64,
    /// Speed added to the cycle [m/s] (`leader.initial_speed`, set only when non-zero).
    pub initial_speed: f64,
    pub stop_time: f64,
    /// Communication step [s].
    pub step: f64,
    pub criterion: Criterion,
    /// The attack on Δa and ΔI (times from the start of the run).
    pub attack: &'a Attack,
    /// Further parameters, set after the run's own (e.g. a noise level and seed).
    pub params: &'a [(&'a str, f64)],
    /// Further outputs for the observer, after `min_margin`, `d`, `u_rl`.
    pub outputs: &'a [&'a str],
    /// End the run as soon as the criterion fails.
    pub stop_when_unsafe: bool,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The criterion held for the whole run (false after a stop of the model).
    pub safe: bool,
    /// The FMU refused a step (fmi2Discard/fmi2Error: the cell left its valid operating range,
    /// or no power-loop solution): counted as unsafe, reported separately.
    pub model_stop: bool,
    /// Time the run reached [s] (earlier than the stop time when it ended early).
    pub t_end: f64,
    /// First time the criterion failed, or the start of the refused step when the model
    /// stopped first [s]; +inf when neither happened.
    pub t_unsafe: f64,
    /// The FMU's running min(d − d_r) at `t_end` [m].
    pub min_margin: f64,
    /// min d over the samples [m].
    pub min_gap: f64,
    /// min u_RL over the samples [m/s²].
    pub u_rl_min: f64,
}

/// The outputs every run reads, in this order, before [`Setup::outputs`].
pub const OUTPUTS: [&str; 3] = ["min_margin", "d", "u_rl"];

/// One run through a fresh instance of `fmu`. `observe(k, y)` sees the outputs ([`OUTPUTS`],
/// then `setup.outputs`) after initialisation (k = 0) and after every step k.
pub fn run(fmu: &Fmu, s: &Setup<'_>, mut observe: impl FnMut(u64, &[f64])) -> Result<Outcome, ImportError> {
    let mut slave = fmu.instantiate(s.instance, false)?;
    slave.set_enum(param!(defender.mode), s.defender)?;
    slave.set_enum(param!(leader.profile), s.leader)?;
    slave.set(param!(leader.time_offset), s.time_offset)?;
    if s.initial_speed != 0.0 {
        slave.set(param!(leader.initial_speed), s.initial_speed)?;
    }
    for (name, v) in s.params {
        slave.set(name, *v)?;
    }
    let inputs = slave.real_refs(&[DELTA_A, DELTA_I])?;
    let mut names = OUTPUTS.to_vec();
    names.extend_from_slice(s.outputs);
    let outs = slave.real_refs(&names)?;
    let attack = |t: f64| {
        let (da, di) = s.attack.value(t);
        [da, di]
    };
    slave.initialize(0.0, Some(s.stop_time), |sl| sl.set_reals(&inputs, &attack(0.0)))?;
    let n = (s.stop_time / s.step).round() as u64;
    let mut y = vec![0.0; names.len()];
    slave.get_reals(&outs, &mut y)?;
    observe(0, &y);
    let (mut min_gap, mut u_rl_min, mut t_end) = (y[1], y[2], 0.0);
    let mut safe = !s.criterion.fails(y[0], min_gap);
    let mut t_unsafe = if safe { f64::INFINITY } else { 0.0 };
    let mut model_stop = false;
    if safe || !s.stop_when_unsafe {
        for k in 0..n {
            let t = k as f64 * s.step;
            slave.set_reals(&inputs, &attack(t))?;
            match slave.do_step_at(t, s.step) {
                Ok(()) => {}
                Err(ImportError::Call { function: "fmi2DoStep", .. }) => {
                    model_stop = true;
                    safe = false;
                    t_unsafe = t_unsafe.min(t);
                    break;
                }
                Err(e) => return Err(e),
            }
            slave.get_reals(&outs, &mut y)?;
            min_gap = min_gap.min(y[1]);
            u_rl_min = u_rl_min.min(y[2]);
            t_end = (k + 1) as f64 * s.step;
            observe(k + 1, &y);
            if s.criterion.fails(y[0], min_gap) {
                safe = false;
                t_unsafe = t_unsafe.min(t_end);
                if s.stop_when_unsafe {
                    break;
                }
            }
        }
    }
    Ok(Outcome { safe, model_stop, t_end, t_unsafe, min_margin: y[0], min_gap, u_rl_min })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn criteria_and_case1() {
        assert!(!Criterion::Margin.fails(-1e-6, -1.0) && Criterion::Margin.fails(-1.1e-6, 5.0));
        assert!(Criterion::Collision.fails(5.0, 0.0) && !Criterion::Collision.fails(-3.0, 1e-9));
        assert_eq!(Criterion::ALL.map(Criterion::name), ["margin", "collision"]);
        assert_eq!(case1_attack(), (10.0, -2.0));
    }
}
