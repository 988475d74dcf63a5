//! The adversary's inputs [paper Eq. 13–14, SPEC §17]: Δa added to the communicated
//! acceleration a_c, ΔI added to the battery current-sensor reading, and the surfaces the
//! paper leaves to future work: Δw on the communicated speed, ΔV on the voltage sensor, the
//! controller's k_p, k_d, h (relative changes), a jammed link (packet-loss probability) and a
//! delayed or replayed link.
//!
//! The model takes these as inputs of each step ([`Inputs`]); this module describes time
//! profiles of them for scenario files, so an attack is data, not code. Every profile is zero
//! outside `[onset, end)`; several profiles on one channel add up (a sum outside the input's
//! range, e.g. a loss probability above 1, is refused by the model when it takes it). A
//! [`Replay`] of a recorded window is a delay.

use crate::error::{check, ParamError, Range};
use crate::model::Inputs;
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

/// A replay of the link: from `at` on, for `duration` seconds, the receiver gets the data the
/// sender sent from `record` on, i.e. the link's delay is `at − record` on [at, at + duration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Replay {
    /// Start of the recorded window [s].
    pub record: f64,
    /// When the replay starts [s] (≥ record).
    pub at: f64,
    /// Length of the replayed window [s].
    pub duration: f64,
}

impl Replay {
    /// The delay this replay adds at time `t`.
    pub fn delay(&self, t: f64) -> f64 {
        if t >= self.at && t < self.at + self.duration {
            self.at - self.record
        } else {
            0.0
        }
    }

    pub fn validate(&self, path: &str) -> Result<(), ParamError> {
        check(&format!("{path}.record"), self.record, Range::finite())?;
        check(&format!("{path}.at"), self.at, Range::closed(self.record, f64::MAX))?;
        check(&format!("{path}.duration"), self.duration, Range::positive())
    }
}

/// Attack profiles for every channel.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Attack {
    /// Profiles on Δa [m/s²] (communicated acceleration).
    pub delta_a: Vec<Profile>,
    /// Profiles on ΔI [A] (current sensor).
    pub delta_i: Vec<Profile>,
    /// Profiles on Δw [m/s] (communicated speed).
    pub delta_w: Vec<Profile>,
    /// Profiles on ΔV [V] (voltage sensor).
    pub delta_v: Vec<Profile>,
    /// Profiles on δ_kp, δ_kd, δ_h (relative tampering of the controller's k_p, k_d, h).
    pub delta_kp: Vec<Profile>,
    pub delta_kd: Vec<Profile>,
    pub delta_h: Vec<Profile>,
    /// Profiles on the packet-loss probability (jamming; a window of total loss is a step of 1).
    pub loss: Vec<Profile>,
    /// Profiles on the link delay [s].
    pub delay: Vec<Profile>,
    /// Replays of recorded windows (added to the delay).
    pub replay: Vec<Replay>,
}

/// The channel's value: the profiles' sum from +0 (a channel without profiles is +0, as one
/// whose profiles are all 0; `Iterator::sum` of no floats is −0).
fn sum(profiles: &[Profile], t: f64) -> f64 {
    profiles.iter().fold(0.0, |s, p| s + p.value(t))
}

impl Attack {
    /// Steps of constant magnitude from `onset` on both channels (the paper's case studies).
    pub fn steps(delta_a: f64, delta_i: f64, onset: f64) -> Attack {
        let step = |m: f64| Profile::Step { magnitude: m, onset, end: None };
        Attack { delta_a: vec![step(delta_a)], delta_i: vec![step(delta_i)], ..Default::default() }
    }

    /// (Δa, ΔI) at time t (summed as they always were: −0 without profiles).
    pub fn value(&self, t: f64) -> (f64, f64) {
        let channel = |ps: &[Profile]| ps.iter().map(|p| p.value(t)).sum();
        (channel(&self.delta_a), channel(&self.delta_i))
    }

    /// Every attack input at time t (the others — leader and defender inputs — 0).
    pub fn inputs(&self, t: f64) -> Inputs {
        let (delta_a, delta_i) = self.value(t);
        let replay = self.replay.iter().fold(0.0, |s, r| s + r.delay(t));
        Inputs {
            delta_a,
            delta_i,
            delta_w: sum(&self.delta_w, t),
            delta_v: sum(&self.delta_v, t),
            delta_kp: sum(&self.delta_kp, t),
            delta_kd: sum(&self.delta_kd, t),
            delta_h: sum(&self.delta_h, t),
            loss: sum(&self.loss, t),
            delay: sum(&self.delay, t) + replay,
            ..Default::default()
        }
    }

    /// The profile channels with their names.
    fn channels(&self) -> [(&'static str, &[Profile]); 9] {
        [
            ("delta_a", &self.delta_a),
            ("delta_i", &self.delta_i),
            ("delta_w", &self.delta_w),
            ("delta_v", &self.delta_v),
            ("delta_kp", &self.delta_kp),
            ("delta_kd", &self.delta_kd),
            ("delta_h", &self.delta_h),
            ("loss", &self.loss),
            ("delay", &self.delay),
        ]
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, profiles) in self.channels() {
            for (k, p) in profiles.iter().enumerate() {
                p.validate(&format!("attack.{name}[{k}]"))?;
            }
        }
        for (k, r) in self.replay.iter().enumerate() {
            r.validate(&format!("attack.replay[{k}]"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_reach_their_inputs_and_a_replay_is_a_delay() {
        let step = |m: f64| vec![Profile::Step { magnitude: m, onset: 1.0, end: Some(2.0) }];
        let a = Attack {
            delta_w: step(0.5),
            delta_v: step(-0.1),
            delta_kp: step(0.2),
            delta_kd: step(-0.3),
            delta_h: step(0.4),
            loss: [step(0.7), step(0.2)].concat(),
            delay: step(0.25),
            replay: vec![Replay { record: 0.5, at: 1.5, duration: 1.0 }],
            ..Default::default()
        };
        a.validate().unwrap();
        assert_eq!(a.inputs(0.5), Inputs::default());
        let i = a.inputs(1.6);
        assert_eq!(
            [i.delta_w, i.delta_v, i.delta_kp, i.delta_kd, i.delta_h, i.loss, i.delay],
            [0.5, -0.1, 0.2, -0.3, 0.4, 0.8999999999999999, 1.25]
        );
        assert_eq!(a.inputs(2.2).delay, 1.0, "the replay alone");
        let bad =
            Attack { replay: vec![Replay { record: 3.0, at: 1.0, duration: 1.0 }], ..Default::default() };
        assert_eq!(bad.validate().unwrap_err().name, "attack.replay[0].at");
        let bad = Attack {
            loss: vec![Profile::Pulse { amplitude: 1.0, period: 0.0, width: 0.1, onset: 0.0, end: None }],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "attack.loss[0].period");
    }
}
