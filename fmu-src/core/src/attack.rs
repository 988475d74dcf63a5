//! The adversary's inputs [paper Eq. 13–14]: Δa added to the communicated acceleration a_c,
//! ΔI added to the battery current-sensor reading.
//!
//! The model takes Δa and ΔI as inputs of each step; this module describes time profiles of
//! them for scenario files, so an attack is data, not code. Every profile is zero outside
//! `[onset, end)`; several profiles on one channel add up.

use crate::error::{check, ParamError, Range};
use serde::{Deserialize, Serialize};

/// One attack profile on one channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Profile {
    /// Constant `magnitude` on [onset, end).
    Step {
        magnitude: f64,
        #[serde(default)]
        onset: f64,
        /// End of the attack [s] (exclusive); none: it never ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end: Option<f64>,
    },
    /// `slope·(t − onset)` on [onset, end), optionally capped at |limit|.
    Ramp {
        slope: f64,
        #[serde(default)]
        onset: f64,
        /// End of the attack [s] (exclusive); none: it never ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end: Option<f64>,
        /// Cap on |value|; none: uncapped.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        limit: Option<f64>,
    },
    /// `bias + amplitude·sin(2π·frequency·(t − onset) + phase)` on [onset, end).
    Sine {
        amplitude: f64,
        /// [Hz]
        frequency: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        bias: f64,
        #[serde(default)]
        onset: f64,
        /// End of the attack [s] (exclusive); none: it never ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end: Option<f64>,
    },
    /// `amplitude` during the first `width` seconds of every `period` from onset, else 0.
    Pulse {
        amplitude: f64,
        period: f64,
        width: f64,
        #[serde(default)]
        onset: f64,
        /// End of the attack [s] (exclusive); none: it never ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end: Option<f64>,
    },
}

impl Profile {
    fn window(&self) -> (f64, f64) {
        match *self {
            Profile::Step { onset, end, .. }
            | Profile::Ramp { onset, end, .. }
            | Profile::Sine { onset, end, .. }
            | Profile::Pulse { onset, end, .. } => (onset, end.unwrap_or(f64::INFINITY)),
        }
    }

    /// Value of the profile at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        let (onset, end) = self.window();
        if t < onset || t >= end {
            return 0.0;
        }
        let s = t - onset;
        match *self {
            Profile::Step { magnitude, .. } => magnitude,
            Profile::Ramp { slope, limit, .. } => {
                let v = slope * s;
                match limit {
                    Some(l) => v.clamp(-l.abs(), l.abs()),
                    None => v,
                }
            }
            Profile::Sine { amplitude, frequency, phase, bias, .. } => {
                bias + amplitude * (2.0 * std::f64::consts::PI * frequency * s + phase).sin()
            }
            Profile::Pulse { amplitude, period, width, .. } => {
                if s.rem_euclid(period) < width {
                    amplitude
                } else {
                    0.0
                }
            }
        }
    }

    /// Check every field; `path` names the profile in messages (e.g. `attack.delta_a[0]`).
    pub fn validate(&self, path: &str) -> Result<(), ParamError> {
        let f = |field: &str| format!("{path}.{field}");
        let (onset, end) = self.window();
        check(&f("onset"), onset, Range::finite())?;
        if !(end > onset) {
            return Err(ParamError {
                name: f("end"),
                value: end,
                range: Range::left_open(onset, f64::INFINITY),
            });
        }
        match *self {
            Profile::Step { magnitude, .. } => check(&f("magnitude"), magnitude, Range::finite()),
            Profile::Ramp { slope, limit, .. } => {
                check(&f("slope"), slope, Range::finite())?;
                match limit {
                    Some(l) => check(&f("limit"), l, Range::non_negative()),
                    None => Ok(()),
                }
            }
            Profile::Sine { amplitude, frequency, phase, bias, .. } => {
                check(&f("amplitude"), amplitude, Range::finite())?;
                check(&f("frequency"), frequency, Range::non_negative())?;
                check(&f("phase"), phase, Range::finite())?;
                check(&f("bias"), bias, Range::finite())
            }
            Profile::Pulse { amplitude, period, width, .. } => {
                check(&f("amplitude"), amplitude, Range::finite())?;
                check(&f("period"), period, Range::positive())?;
                check(&f("width"), width, Range::left_open(0.0, period))
            }
        }
    }
}

/// Attack profiles for both channels.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Attack {
    /// Profiles on Δa [m/s²] (communicated acceleration).
    pub delta_a: Vec<Profile>,
    /// Profiles on ΔI [A] (current sensor).
    pub delta_i: Vec<Profile>,
}

impl Attack {
    /// Steps of constant magnitude from `onset` on both channels (the paper's case studies).
    pub fn steps(delta_a: f64, delta_i: f64, onset: f64) -> Attack {
        let step = |m: f64| Profile::Step { magnitude: m, onset, end: None };
        Attack { delta_a: vec![step(delta_a)], delta_i: vec![step(delta_i)] }
    }

    /// (Δa, ΔI) at time t.
    pub fn value(&self, t: f64) -> (f64, f64) {
        (self.delta_a.iter().map(|p| p.value(t)).sum(), self.delta_i.iter().map(|p| p.value(t)).sum())
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        for (k, p) in self.delta_a.iter().enumerate() {
            p.validate(&format!("attack.delta_a[{k}]"))?;
        }
        for (k, p) in self.delta_i.iter().enumerate() {
            p.validate(&format!("attack.delta_i[{k}]"))?;
        }
        Ok(())
    }
}
