//! Residual generators [paper Eq. 15–18, SPEC §6].
//!
//! **Vehicle motion.** The nominal closed-loop model `ẋ_v = A x_v + B u_v` (u = u_req, no
//! attack) drives a Luenberger estimator with the *locally predicted*, attack-free predecessor
//! data `û_v = [ŵ_c, â_c, d_r]`:
//! `x̂̇ = A x̂ + B û + M_v (x − x̂)`, `r_v = x − x̂`, with `M_v = A + λI` so that
//! `A − M_v = −λI` and `ṙ_v = −λ r_v + [0, 0, δu/τ]ᵀ`. The estimator never sees u_RL, so the
//! scalar residual `r_v := a − â` settles to the net disturbance `Δa + u_RL − (V/κ)ΔI` (DC gain
//! 1/(λτ) = 1 for the default λ = 1/τ).
//!
//! **Battery.** A parallel SPM observer driven by the *sensed* current `I + ΔI` with voltage
//! output injection: `ĉ̇ = f(ĉ, I + ΔI) + ℓ·(V − V̂)·[c_max,n; −c_max,p]`, `r_b = V − V̂`.

use crate::cacc::CaccParams;
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// Residual-generator parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResidualParams {
    /// Estimator pole λ [1/s]; 0 selects the SPEC's λ = 1/τ.
    pub lambda: f64,
    /// Battery-observer voltage-injection gain ℓ [1/(V·s)] (stoichiometry per volt per second).
    pub observer_gain: f64,
}

impl Default for ResidualParams {
    fn default() -> Self {
        ResidualParams { lambda: 0.0, observer_gain: 0.05 }
    }
}

impl ResidualParams {
    /// The estimator pole actually used: λ, or 1/τ when λ = 0.
    pub fn effective_lambda(&self, tau: f64) -> f64 {
        if self.lambda > 0.0 {
            self.lambda
        } else {
            1.0 / tau
        }
    }
}

/// The vehicle-motion estimator x̂̇ = A x̂ + B û + M_v (x − x̂).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionEstimator {
    /// Nominal closed-loop matrix A.
    pub a: Matrix3<f64>,
    /// Input matrix B for û = [w_c, a_c, d_r].
    pub b: Matrix3<f64>,
    /// Estimator gain M_v = A + λI.
    pub m: Matrix3<f64>,
    pub lambda: f64,
    pub dr: f64,
}

impl MotionEstimator {
    pub fn new(c: &CaccParams, tau: f64, lambda: f64) -> MotionEstimator {
        let (kp, kd, h) = (c.kp, c.kd, c.h);
        #[rustfmt::skip]
        let a = Matrix3::new(
            0.0, -1.0, 0.0,
            0.0, 0.0, 1.0,
            kp / tau, -(kp * h + kd) / tau, -(1.0 + kd * h) / tau,
        );
        #[rustfmt::skip]
        let b = Matrix3::new(
            1.0, 0.0, 0.0,
            0.0, 0.0, 0.0,
            kd / tau, 1.0 / tau, -kp / tau,
        );
        let m = a + Matrix3::identity() * lambda;
        MotionEstimator { a, b, m, lambda, dr: c.dr }
    }

    /// x̂̇ for measured state `x`, estimate `xh`, predicted predecessor data (ŵ_c, â_c):
    /// `A x̂ + B û + M_v (x − x̂) = −λ x̂ + M_v x + B û` (as A − M_v = −λI).
    ///
    /// With `hold` (the plant's standstill mode, a discrete signal the vehicle knows: brakes
    /// holding at w = 0) the nominal model holds too: the speed row's `A x` term is the realised
    /// acceleration `max(a, 0)` instead of `a`, as in the plant, so the residual stays 0 at rest
    /// without an attack.
    #[inline]
    pub fn rate(&self, x: &[f64; 3], xh: &[f64; 3], w_hat: f64, a_hat: f64, hold: bool) -> [f64; 3] {
        let (m, b, l) = (&self.m, &self.b, self.lambda);
        let row = |r: usize| {
            -l * xh[r]
                + m[(r, 0)] * x[0]
                + m[(r, 1)] * x[1]
                + m[(r, 2)] * x[2]
                + b[(r, 0)] * w_hat
                + b[(r, 1)] * a_hat
                + b[(r, 2)] * self.dr
        };
        let mut r1 = row(1);
        if hold {
            // A[(1, 2)] = 1: replace its a by the realised acceleration.
            r1 += m[(1, 2)] * (crate::vehicle::realised_acceleration(x[2], true) - x[2]);
        }
        [row(0), r1, row(2)]
    }
}
