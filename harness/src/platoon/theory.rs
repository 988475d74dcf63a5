//! String stability of the predecessor-following CACC of SPEC §2 with the feed-forward a_c.
//!
//! Follower i: ẇ_i = a_i, τ ȧ_i + a_i = u_i, u_i = k_p e_i + k_d ė_i + a_(i−1),
//! e_i = d_i − h w_i − d_r, ḋ_i = w_(i−1) − w_i. In the Laplace domain
//!
//! ```text
//!            W_i     E_i          s² + k_d s + k_p
//! Γ(s) = ─────── = ─────── = ──────────────────────────────────────
//!         W_(i−1)  E_(i−1)   τ s³ + (1 + h k_d) s² + (k_d + h k_p) s + k_p
//! ```
//!
//! (the error ratio holds for i ≥ 3 when only follower 1 is disturbed). With x = ω²,
//! |D(jω)|² − |N(jω)|² = x·(h² k_p² + (2 h k_d + h² k_d² − 2 τ (k_d + h k_p))·x + τ² x²), which is
//! ≥ 0 for all x ≥ 0 — i.e. |Γ(jω)| ≤ 1 for all ω, string stability — if and only if
//! **τ ≤ h + h² k_d / 2** (for k_d > 0, k_p > 0). For τ = h, Γ(s) = 1/(1 + h s) exactly.

/// The gains the condition depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Time headway h [s].
    pub h: f64,
    /// k_p [1/s²].
    pub kp: f64,
    /// k_d [1/s].
    pub kd: f64,
    /// Powertrain lag τ [s].
    pub tau: f64,
}

impl Default for Gains {
    /// The model's defaults (`Params::default()`: SPEC §2 / paper Table 1, τ = h).
    fn default() -> Self {
        let p = caev_core::Params::default();
        Gains { h: p.cacc.h, kp: p.cacc.kp, kd: p.cacc.kd, tau: p.vehicle.tau }
    }
}

/// |Γ(jω)|.
pub fn gain(g: &Gains, omega: f64) -> f64 {
    let w2 = omega * omega;
    let (nr, ni) = (g.kp - w2, g.kd * omega);
    let (dr, di) = (g.kp - (1.0 + g.h * g.kd) * w2, omega * (g.kd + g.h * g.kp) - g.tau * w2 * omega);
    ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt()
}

/// The largest τ for which the string is stable: h + h² k_d / 2.
pub fn tau_bound(g: &Gains) -> f64 {
    g.h + 0.5 * g.h * g.h * g.kd
}

/// Whether the closed-form condition τ ≤ h + h² k_d / 2 holds.
pub fn string_stable(g: &Gains) -> bool {
    g.tau <= tau_bound(g)
}

/// sup over ω of |Γ(jω)| on a log grid from 10⁻³ to 10³ rad/s (Γ(0) = 1), and where it is.
pub fn peak_gain(g: &Gains) -> (f64, f64) {
    let mut best = (0.0, 1.0);
    let n = 6000;
    for k in 0..=n {
        let w = 10f64.powf(-3.0 + 6.0 * k as f64 / n as f64);
        let m = gain(g, w);
        if m > best.1 {
            best = (w, m);
        }
    }
    best
}
