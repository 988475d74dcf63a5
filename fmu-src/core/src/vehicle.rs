//! Ego vehicle longitudinal dynamics [paper Eq. 1–3, SPEC §2].
//!
//! `ḋ = w_c − w`, `ẇ = a`, `ȧ = (u − a)/τ`: a third-order model with the powertrain as a
//! first-order lag τ. The paper writes `1/h` for the lag; here τ is its own parameter,
//! defaulting to the paper's value τ = h = 0.6 s.
//!
//! **Brakes hold at standstill** (default; `brake_hold = false` gives the paper's linear model,
//! which brakes "through zero" into reverse). `a` is the powertrain/brake actuator's
//! acceleration; the realised acceleration is `ẇ = a` while the car moves, and at w = 0 a
//! braking command (a ≤ 0) holds the car: `ẇ = max(a, 0)`, so w ≥ 0 and the car drives off as
//! soon as the actuator pushes forward. The integrator takes the mode at the start of each step
//! ([`holds`]) and splits a step at the located crossing of w = 0 (see `Model::advance_to`).

use serde::{Deserialize, Serialize};

/// Vehicle parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Actuator (powertrain) lag τ [s]. The paper uses τ = h.
    pub tau: f64,
    /// Whether the brakes hold the car at standstill (w ≥ 0); `false`: the linear model.
    pub brake_hold: bool,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams { tau: 0.6, brake_hold: true }
    }
}

/// Vehicle state x_v = [d, w, a]ᵀ.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleState {
    /// Gap to the predecessor d [m].
    pub d: f64,
    /// Speed w [m/s].
    pub w: f64,
    /// Acceleration a [m/s²].
    pub a: f64,
}

impl VehicleState {
    pub fn as_array(&self) -> [f64; 3] {
        [self.d, self.w, self.a]
    }
    pub fn from_slice(x: &[f64]) -> Self {
        VehicleState { d: x[0], w: x[1], a: x[2] }
    }
}

/// Whether a step starting at `x` is taken in the standstill (hold) mode: brakes that hold,
/// the car at rest (w ≤ 0) and the actuator not pushing forward (a ≤ 0).
#[inline]
pub fn holds(p: &VehicleParams, x: &VehicleState) -> bool {
    p.brake_hold && x.w <= 0.0 && x.a <= 0.0
}

/// The realised acceleration ẇ in the mode `hold`: `max(a, 0)` at standstill, else `a`.
#[inline]
pub fn realised_acceleration(a: f64, hold: bool) -> f64 {
    if hold {
        a.max(0.0)
    } else {
        a
    }
}

/// ẋ_v for predecessor speed `w_c` and powertrain input `u` (the actual, battery-delivered one)
/// in the mode `hold` ([`holds`] at the start of the step).
#[inline]
pub fn rate(p: &VehicleParams, x: &VehicleState, w_c: f64, u: f64, hold: bool) -> [f64; 3] {
    // 1/τ is independent of u: it is computed off the critical path of the power-loop solve.
    [w_c - x.w, realised_acceleration(x.a, hold), (u - x.a) * (1.0 / p.tau)]
}
