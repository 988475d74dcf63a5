//! Metrics of a run [issue: min(d − d_r), time unsafe, collision, max |e|, time |e| ≤ 1 m,
//! the paper's reward, peak |I|].

use serde::{Deserialize, Serialize};

/// Accumulated over the internal steps (and, for the reward, the agent samples) of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// min over the run of d − d_r [m] and when it occurred.
    pub min_margin: f64,
    pub min_margin_time: f64,
    /// Time spent with d < d_r [s].
    pub unsafe_time: f64,
    /// Whether d ≤ 0 occurred, and first when.
    pub collision: bool,
    pub collision_time: Option<f64>,
    /// max |e| [m].
    pub max_abs_e: f64,
    /// Time with |e| ≤ 1 m [s] and total time [s].
    pub time_e_within_1m: f64,
    pub duration: f64,
    /// Sum of the paper's per-agent-step reward (+10 if |e| ≤ 1 m, else −1000).
    pub reward: f64,
    pub agent_steps: u64,
    /// max |I| [A].
    pub peak_abs_current: f64,
    /// Time with the BMS current window active [s], and how often it engaged (a step ending
    /// on the window's edge after one that did not).
    pub limit_time: f64,
    pub limit_engagements: u64,
    /// The side of the window at the last recorded point (0, +1, −1).
    pub limit_side: f64,
    /// How often the car came to rest with brakes holding (a located crossing of w = 0).
    pub stops: u64,
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics {
            min_margin: f64::INFINITY,
            min_margin_time: 0.0,
            unsafe_time: 0.0,
            collision: false,
            collision_time: None,
            max_abs_e: 0.0,
            time_e_within_1m: 0.0,
            duration: 0.0,
            reward: 0.0,
            agent_steps: 0,
            peak_abs_current: 0.0,
            limit_time: 0.0,
            limit_engagements: 0,
            limit_side: 0.0,
            stops: 0,
        }
    }
}

impl Metrics {
    /// Record the state reached at time `t` after an interval of length `dt`
    /// (`dt` = 0 for the initial point).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn record(&mut self, t: f64, dt: f64, margin: f64, d: f64, e: f64, current: f64, limit: f64) {
        if margin < self.min_margin {
            self.min_margin = margin;
            self.min_margin_time = t;
        }
        if margin < 0.0 {
            self.unsafe_time += dt;
        }
        if d <= 0.0 && !self.collision {
            self.collision = true;
            self.collision_time = Some(t);
        }
        self.max_abs_e = self.max_abs_e.max(e.abs());
        if e.abs() <= 1.0 {
            self.time_e_within_1m += dt;
        }
        self.duration += dt;
        self.peak_abs_current = self.peak_abs_current.max(current.abs());
        if limit != 0.0 {
            self.limit_time += dt;
            if limit != self.limit_side {
                self.limit_engagements += 1;
            }
        }
        self.limit_side = limit;
    }

    /// Fraction of the run with |e| ≤ 1 m.
    pub fn fraction_e_within_1m(&self) -> f64 {
        if self.duration > 0.0 {
            self.time_e_within_1m / self.duration
        } else {
            1.0
        }
    }

    /// Whether d ≥ d_r held for the whole run.
    pub fn safe(&self) -> bool {
        self.min_margin >= 0.0
    }

    /// (name, value, unit) rows for printing and reports.
    pub fn rows(&self) -> Vec<(&'static str, f64, &'static str)> {
        vec![
            ("min(d - d_r)", self.min_margin, "m"),
            ("  at t", self.min_margin_time, "s"),
            ("time with d < d_r", self.unsafe_time, "s"),
            ("collision (d <= 0)", if self.collision { 1.0 } else { 0.0 }, "bool"),
            ("max |e|", self.max_abs_e, "m"),
            ("fraction |e| <= 1 m", self.fraction_e_within_1m(), "-"),
            ("paper reward (sum)", self.reward, "-"),
            ("agent steps", self.agent_steps as f64, "-"),
            ("peak |I|", self.peak_abs_current, "A"),
            ("BMS limit active", self.limit_time, "s"),
            ("BMS limit engagements", self.limit_engagements as f64, "-"),
            ("stops (brakes hold)", self.stops as f64, "-"),
        ]
    }
}
