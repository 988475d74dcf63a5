//! What a model is built from and driven by: [`Params`] (every block's parameters),
//! [`SolverParams`] and the [`WindowPolicy`], and the per-step [`Inputs`].

use crate::battery::CellParams;
use crate::bms::BmsParams;
use crate::cacc::CaccParams;
use crate::defender::DefenderParams;
use crate::error::{ModelError, ParamError};
use crate::leader::LeaderParams;
use crate::link::LinkParams;
use crate::noise::NoiseParams;
use crate::nominal::NominalParams;
use crate::residual::ResidualParams;
use crate::vehicle::VehicleParams;
use serde::{Deserialize, Serialize};

crate::enumeration! {
    /// What happens when the terminal voltage leaves [v_min, v_max]. The codes are the FMU's
    /// `solver.voltage_window` codes.
    pub enum WindowPolicy: "voltage-window policy" {
        #[default]
        Error = "error": "Stop the run with a voltage-window error.",
        Warn = "warn": "Keep going (the model counts the internal steps where V left the window).",
    }
}

/// The shortest internal step and agent sample time [s]: the time grid of a run resolves steps
/// this short, and a call that would take more than [`MAX_WORK_PER_CALL`] of them is refused.
pub const MIN_INTERNAL_STEP: f64 = 1e-6;
/// The longest internal step [s].
pub const MAX_INTERNAL_STEP: f64 = 1.0;
/// Bound on the work of one [`crate::Model::advance_to`]: internal steps plus agent samples.
pub const MAX_WORK_PER_CALL: f64 = 1e7;

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverParams {
    /// Internal RK4 step [s] (independent of the caller's communication step).
    pub internal_step: f64,
    pub voltage_window: WindowPolicy,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams { internal_step: 0.01, voltage_window: WindowPolicy::Error }
    }
}

/// Every parameter of the model, grouped by paper block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub cacc: CaccParams,
    pub vehicle: VehicleParams,
    pub battery: CellParams,
    pub bms: BmsParams,
    pub leader: LeaderParams,
    pub residual: ResidualParams,
    pub defender: DefenderParams,
    pub solver: SolverParams,
    pub noise: NoiseParams,
    /// The V2V link (packet slots, fallback, delay bound, coordinated attacker).
    pub link: LinkParams,
    /// The defender's model of the plant (defaults: the plant's default values).
    pub nominal: NominalParams,
}

impl Params {
    /// Check every parameter against its range ([`crate::parameters`]), then the cross-field
    /// constraints of the blocks.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::parameters::check_ranges(self)?;
        self.battery.check_consistency()
    }
}

/// Inputs of a step, held constant over it. Every attack input is neutral at 0 (the tampering
/// inputs are relative changes, the factor is 1 + δ), so `Inputs::default()` is the attack-free
/// model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    /// Δa [m/s²]: added to the communicated acceleration a_c.
    pub delta_a: f64,
    /// ΔI [A]: added to the battery current-sensor reading.
    pub delta_i: f64,
    /// Predecessor speed w_c [m/s] (external leader mode only).
    pub w_c: f64,
    /// Predecessor acceleration a_c [m/s²] (external leader mode only).
    pub a_c: f64,
    /// Defender action u_RL [m/s²] (external defender mode only; sampled every T_s).
    pub u_rl: f64,
    /// Δw [m/s]: added to the communicated predecessor speed w_c.
    pub delta_w: f64,
    /// ΔV [V]: added to the battery voltage-sensor reading (the BMS and the observer read it).
    pub delta_v: f64,
    /// δ_kp: the controller uses k_p·(1 + δ_kp).
    pub delta_kp: f64,
    /// δ_kd: the controller uses k_d·(1 + δ_kd).
    pub delta_kd: f64,
    /// δ_h: the controller uses h·(1 + δ_h).
    pub delta_h: f64,
    /// Probability that a packet of the link is lost (jamming), in [0, 1].
    pub loss: f64,
    /// Delay δ of the link [s], in [0, link.max_delay].
    pub delay: f64,
}

impl Inputs {
    pub fn attack(delta_a: f64, delta_i: f64) -> Inputs {
        Inputs { delta_a, delta_i, ..Default::default() }
    }
    /// Every input finite and inside its range ([`crate::inputs`]).
    pub(super) fn validate(&self) -> Result<(), ModelError> {
        for d in crate::inputs::inputs() {
            let v = (d.get)(self);
            if !v.is_finite() {
                // The field's name (the last part of the dotted name).
                let name = d.name.rsplit_once('.').map_or(d.name, |(_, f)| f);
                return Err(ModelError::NonFiniteInput { name, value: v });
            }
            if !d.range.contains(v) {
                return Err(ModelError::InputRange { name: d.name, value: v, range: d.range, bound: None });
            }
        }
        Ok(())
    }
}
