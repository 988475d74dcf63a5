//! Cooperative adaptive cruise control [paper Eq. 4–5, 13, SPEC §2].
//!
//! Constant time-headway spacing policy: reference gap `d_r + h·w`, spacing error
//! `e = d − h·w − d_r`, and the PD-plus-feedforward law
//! `u_req' = k_p e + k_d ė + a_c + Δa`, where `a_c + Δa` is the (possibly attacked)
//! communicated predecessor acceleration.

use crate::vehicle::VehicleState;
use serde::{Deserialize, Serialize};

/// CACC parameters [paper Table 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CaccParams {
    /// Time headway h [s].
    pub h: f64,
    /// Proportional gain k_p [1/s²].
    pub kp: f64,
    /// Derivative gain k_d [1/s].
    pub kd: f64,
    /// Standstill distance d_r [m].
    pub dr: f64,
}

impl Default for CaccParams {
    fn default() -> Self {
        CaccParams { h: 0.6, kp: 0.7, kd: 1.0, dr: 5.0 }
    }
}

impl CaccParams {
    /// Spacing error e = d − h·w − d_r.
    #[inline]
    pub fn spacing_error(&self, x: &VehicleState) -> f64 {
        x.d - self.h * x.w - self.dr
    }

    /// Its time derivative ė = w_c − w − h·a.
    #[inline]
    pub fn spacing_error_rate(&self, x: &VehicleState, w_c: f64) -> f64 {
        w_c - x.w - self.h * x.a
    }

    /// Requested acceleration u_req' = k_p e + k_d ė + a_c + Δa.
    #[inline]
    pub fn control(&self, e: f64, e_dot: f64, a_c: f64, delta_a: f64) -> f64 {
        self.kp * e + self.kd * e_dot + a_c + delta_a
    }

    /// The parameters a tampered controller uses: k_p·(1 + δ_kp), k_d·(1 + δ_kd), h·(1 + δ_h)
    /// (bitwise these parameters when every δ is 0).
    #[inline]
    pub fn tampered(&self, delta_kp: f64, delta_kd: f64, delta_h: f64) -> CaccParams {
        CaccParams {
            h: self.h * (1.0 + delta_h),
            kp: self.kp * (1.0 + delta_kp),
            kd: self.kd * (1.0 + delta_kd),
            dr: self.dr,
        }
    }

    /// Initial state with e(0) = 0 and ė(0) = 0 behind a predecessor moving at `w0`.
    pub fn initial_state(&self, w0: f64) -> VehicleState {
        VehicleState { d: self.dr + self.h * w0, w: w0, a: 0.0 }
    }
}
