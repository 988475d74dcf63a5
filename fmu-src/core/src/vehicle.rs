//! Ego vehicle longitudinal dynamics [paper Eq. 1–3, SPEC §2].
//!
//! `ḋ = w_c − w`, `ẇ = a`, `ȧ = (u − a)/τ`: a third-order model with the powertrain as a
//! first-order lag τ. The paper writes `1/h` for the lag; here τ is its own parameter,
//! defaulting to the paper's value τ = h = 0.6 s.

use crate::error::{check, ParamError, Range};
use serde::{Deserialize, Serialize};

/// Vehicle parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Actuator (powertrain) lag τ [s]. The paper uses τ = h.
    pub tau: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams { tau: 0.6 }
    }
}

impl VehicleParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        check("vehicle.tau", self.tau, Range::positive())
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

/// ẋ_v for predecessor speed `w_c` and powertrain input `u` (the actual, battery-delivered one).
#[inline]
pub fn rate(p: &VehicleParams, x: &VehicleState, w_c: f64, u: f64) -> [f64; 3] {
    // 1/τ is independent of u: it is computed off the critical path of the power-loop solve.
    [w_c - x.w, x.a, (u - x.a) * (1.0 / p.tau)]
}
