//! What an episode is scored by: the per-step rewards ([`reward`]) and the episode's metrics
//! ([`EpisodeMetrics`], accumulated by [`MetricsAcc`]).

use serde::{Deserialize, Serialize};

/// The per-step rewards: the paper's (`+10 if |e| ≤ 1 m else −1000`, what is reported) and the
/// learning-only shaping of `c` for spacing error `e`, margin to the desired gap `margin`,
/// action `u` and its change `du`.
pub mod reward {
    use crate::config::CaevEnvConfig;
    pub use caev_core::defender::paper_reward as paper;

    /// `−shaping_u2·u² − shaping_du2·Δu² − shaping_e2·e² − shaping_margin2·min(0, margin)²`.
    pub fn shaping(c: &CaevEnvConfig, e: f64, margin: f64, u: f64, du: f64) -> f64 {
        -c.shaping_u2 * u * u
            - c.shaping_du2 * du * du
            - c.shaping_e2 * e * e
            - c.shaping_margin2 * margin.min(0.0).powi(2)
    }
}

/// What one episode is scored by (the metrics; the paper's reward beside them).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// ∫e² dt at the agent samples [m²·s].
    pub ise: f64,
    /// max |e| over the internal steps [m].
    pub max_abs_e: f64,
    /// min(d − d_r) over the internal steps [m].
    pub min_margin: f64,
    /// Time with d < d_r [s].
    pub unsafe_time: f64,
    /// max |I| [A].
    pub peak_current: f64,
    /// Mean |u_k − u_{k−1}| per agent sample [m/s²] (comfort).
    pub mean_abs_du: f64,
    /// RMS of u_RL over the agent samples [m/s²].
    pub rms_u: f64,
    /// Net charge drawn ∫I dt [Ah].
    pub charge_ah: f64,
    /// The paper's reward summed over the agent steps.
    pub paper_reward: f64,
}

/// Accumulates an episode's [`EpisodeMetrics`] sample by sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct MetricsAcc {
    sum_e2: f64,
    sum_du: f64,
    sum_u2: f64,
    u_prev: f64,
    paper: f64,
    n: usize,
    ts: f64,
}

impl MetricsAcc {
    pub fn new(sample_time: f64) -> MetricsAcc {
        MetricsAcc { ts: sample_time, ..Default::default() }
    }
    /// One agent step ended with spacing error `e` and the held action `u`.
    pub fn push(&mut self, e: f64, u: f64) {
        self.sum_e2 += e * e * self.ts;
        self.sum_du += (u - self.u_prev).abs();
        self.sum_u2 += u * u;
        self.u_prev = u;
        self.paper += reward::paper(e);
        self.n += 1;
    }
    /// The metrics, with the run's internal-step metrics and its charge [C].
    pub fn finish(&self, m: &caev_core::Metrics, charge_c: f64) -> EpisodeMetrics {
        let n = self.n.max(1) as f64;
        EpisodeMetrics {
            ise: self.sum_e2,
            max_abs_e: m.max_abs_e,
            min_margin: m.min_margin,
            unsafe_time: m.unsafe_time,
            peak_current: m.peak_abs_current,
            mean_abs_du: self.sum_du / n,
            rms_u: (self.sum_u2 / n).sqrt(),
            charge_ah: charge_c / 3600.0,
            paper_reward: self.paper,
        }
    }
}
