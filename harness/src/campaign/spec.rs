//! The campaign spec: the axes of the scenario space (declared once, in [`AXES`]), the run
//! settings, the criterion and the metrics to record; one [`Scenario`] is a point of it. The
//! TOML file it is read from ([`super::parse`]):
//!
//! ```toml
//! [run]
//! stop_time = 600.0        # s, each scenario's length
//! step = 0.01              # s, communication step
//! criterion = "margin"     # "margin" (d ≥ d_r) or "collision" (d > 0)
//! stop_on_unsafe = true    # end a scenario as soon as the criterion fails
//! shards = 8               # default shard count (plan, Ray driver)
//!
//! [attack]                 # shape parameters (not axes)
//! ramp_time = 30.0         # s: a ramp reaches full magnitude this long after onset
//! period = 20.0            # s: sine and pulse period
//! duty = 0.5               # pulse: fraction of the period the attack is on
//!
//! [axes]                   # a list, or { from, to, count } / { from, to, step }
//! delta_a = { from = 0.0, to = 16.0, count = 17 }   # attack.delta_a [m/s²]
//! delta_i = [0.0, -20.0]   # attack.delta_i [A] (negative pushes the ego forward)
//! onset = [0.0, 120.0]     # s
//! end = [1e300]            # s, absolute end of the attack window (or `duration`, relative)
//! kind = ["step", "ramp", "sine", "pulse"]
//! leader = ["us06", "udds", "hwfet", "constant"]
//! time_offset = [0.0]      # s into the drive cycle
//! defender = ["off", "baseline", "oracle", "ppo", "ppo_paper"]
//!
//! [axes.params]            # any FMU parameter by name, e.g. a noise seed
//! "cacc.kp" = [0.45, 0.5]
//!
//! [record]
//! metrics = ["min:d", "max:current", "final:soc"]   # min/max/final of any FMU output
//! ```

use crate::modes;
use crate::run::Criterion;
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;
use std::path::PathBuf;

/// Attack shape inside the window [onset, end) (the core's profiles: [`super::runner::profile`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kind {
    #[default]
    Step,
    Ramp,
    Sine,
    Pulse,
}

impl Kind {
    pub const ALL: [Kind; 4] = [Kind::Step, Kind::Ramp, Kind::Sine, Kind::Pulse];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Step => "step",
            Kind::Ramp => "ramp",
            Kind::Sine => "sine",
            Kind::Pulse => "pulse",
        }
    }
}

/// A metric to record: the min, max or final value of an FMU variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub op: MetricOp,
    pub var: String,
    /// Line in the spec (for errors found against the FMU).
    pub line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricOp {
    Min,
    Max,
    Final,
}

impl Metric {
    pub fn column(&self) -> String {
        let op = match self.op {
            MetricOp::Min => "min",
            MetricOp::Max => "max",
            MetricOp::Final => "final",
        };
        format!("{op}:{}", self.var)
    }
}

/// Either axis of the attack window's end.
#[derive(Debug, Clone, PartialEq)]
pub enum Window {
    /// Absolute end times [s].
    End(Vec<f64>),
    /// Durations after onset [s].
    Duration(Vec<f64>),
}

/// A parsed, checked campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    pub path: PathBuf,
    pub stop_time: f64,
    pub step: f64,
    pub criterion: Criterion,
    pub stop_on_unsafe: bool,
    pub shards: usize,
    pub ramp_time: f64,
    pub period: f64,
    pub duty: f64,
    /// Defenders ([`crate::modes::unattended`]: `external` needs an agent and is refused).
    pub defender: Vec<DefenderMode>,
    /// Leaders ([`crate::modes::built_in`]).
    pub leader: Vec<LeaderProfile>,
    pub time_offset: Vec<f64>,
    pub kind: Vec<Kind>,
    pub onset: Vec<f64>,
    pub window: Window,
    pub delta_a: Vec<f64>,
    pub delta_i: Vec<f64>,
    /// FMU parameters by name, sorted by name, with the spec line of each.
    pub params: Vec<(String, Vec<f64>, usize)>,
    pub metrics: Vec<Metric>,
}

/// Most scenarios one campaign may hold (keeps indices and counts exact in u64 and f64).
pub const MAX_SCENARIOS: u64 = 1 << 50;

impl Spec {
    /// Lengths of the axes in enumeration order (outermost first): those of
    /// [`AXES`] (defender, leader, time_offset, kind, onset, end/duration, delta_a, delta_i),
    /// then the parameters by name.
    pub fn axis_lengths(&self) -> Vec<usize> {
        let mut l: Vec<usize> = AXES.iter().map(|a| (a.len)(self)).collect();
        l.extend(self.params.iter().map(|p| p.1.len()));
        l
    }

    /// The settings that, beside the axes, decide a scenario's result (part of every key).
    pub fn settings_key(&self) -> String {
        format!(
            "stop_time={:?};step={:?};criterion={:?};stop_on_unsafe={};ramp_time={:?};period={:?};duty={:?};metrics={}",
            self.stop_time,
            self.step,
            self.criterion,
            self.stop_on_unsafe,
            self.ramp_time,
            self.period,
            self.duty,
            self.metrics.iter().map(Metric::column).collect::<Vec<_>>().join(",")
        )
    }
}

/// One scenario: the resolved axis values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scenario {
    pub index: u64,
    pub defender: DefenderMode,
    pub leader: LeaderProfile,
    pub time_offset: f64,
    pub kind: Kind,
    pub onset: f64,
    /// Absolute end of the attack window [s] (onset + duration when the spec gives durations).
    pub end: f64,
    pub delta_a: f64,
    pub delta_i: f64,
    /// Values of the spec's FMU parameters, in the spec's (sorted) order.
    pub params: Vec<f64>,
}

/// One axis of the scenario space, declared once: its name (the spec key, the result column,
/// the key's field), its length in a spec, how a digit of the scenario index sets it, and how it
/// is written in the canonical text (modes by code) and in the result files (modes by name).
/// The enumeration order, the keys, the columns and `caev campaign plan` all read [`AXES`];
/// the FMU parameters of `[axes.params]` follow them, sorted by name.
pub struct Axis {
    /// Spec key (`axes.<name>`; `end` also as `duration`), result column and key field.
    pub name: &'static str,
    /// Number of values in a spec.
    pub len: fn(&Spec) -> usize,
    /// Set the scenario's value to the spec's `k`-th (axes earlier in [`AXES`] are set first).
    pub set: fn(&Spec, usize, &mut Scenario),
    /// The value in the canonical text the key hashes (modes by FMU code).
    pub key: fn(&Scenario) -> String,
    /// The value in the result files (modes by name).
    pub column: fn(&Scenario) -> String,
}

fn window(spec: &Spec) -> &[f64] {
    match &spec.window {
        Window::End(v) | Window::Duration(v) => v,
    }
}

/// Every axis, outermost (slowest in the scenario index) first.
pub const AXES: [Axis; 8] = [
    Axis {
        name: "defender",
        len: |sp| sp.defender.len(),
        set: |sp, k, s| s.defender = sp.defender[k],
        key: |s| modes::key(s.defender),
        column: |s| s.defender.to_string(),
    },
    Axis {
        name: "leader",
        len: |sp| sp.leader.len(),
        set: |sp, k, s| s.leader = sp.leader[k],
        key: |s| modes::key(s.leader),
        column: |s| s.leader.to_string(),
    },
    Axis {
        name: "time_offset",
        len: |sp| sp.time_offset.len(),
        set: |sp, k, s| s.time_offset = sp.time_offset[k],
        key: |s| format!("{:?}", s.time_offset),
        column: |s| format!("{:?}", s.time_offset),
    },
    Axis {
        name: "kind",
        len: |sp| sp.kind.len(),
        set: |sp, k, s| s.kind = sp.kind[k],
        key: |s| s.kind.name().to_string(),
        column: |s| s.kind.name().to_string(),
    },
    Axis {
        name: "onset",
        len: |sp| sp.onset.len(),
        set: |sp, k, s| s.onset = sp.onset[k],
        key: |s| format!("{:?}", s.onset),
        column: |s| format!("{:?}", s.onset),
    },
    Axis {
        // Absolute end of the attack window: `end` as given, or onset + `duration`.
        name: "end",
        len: |sp| window(sp).len(),
        set: |sp, k, s| {
            s.end = match &sp.window {
                Window::End(v) => v[k],
                Window::Duration(v) => s.onset + v[k],
            }
        },
        key: |s| format!("{:?}", s.end),
        column: |s| format!("{:?}", s.end),
    },
    Axis {
        name: "delta_a",
        len: |sp| sp.delta_a.len(),
        set: |sp, k, s| s.delta_a = sp.delta_a[k],
        key: |s| format!("{:?}", s.delta_a),
        column: |s| format!("{:?}", s.delta_a),
    },
    Axis {
        name: "delta_i",
        len: |sp| sp.delta_i.len(),
        set: |sp, k, s| s.delta_i = sp.delta_i[k],
        key: |s| format!("{:?}", s.delta_i),
        column: |s| format!("{:?}", s.delta_i),
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Every axis is a key of the spec's `[axes]` table (and `duration` the other form of `end`).
    #[test]
    fn every_axis_is_a_spec_key() {
        let values = |name: &str| match name {
            "defender" => "[\"off\", \"oracle\"]",
            "leader" => "[\"us06\", \"udds\"]",
            "kind" => "[\"step\", \"sine\"]",
            _ => "[1.0, 2.0]",
        };
        for a in AXES.iter().map(|a| a.name).chain(["duration"]) {
            let text = format!("[axes]\n{a} = {}\n", values(a));
            let sp = Spec::parse(&text, Path::new("axes.toml")).unwrap_or_else(|e| panic!("{a}: {e}"));
            let name = if a == "duration" { "end" } else { a };
            let k = AXES.iter().position(|x| x.name == name).unwrap();
            assert_eq!(sp.axis_lengths()[k], 2, "{a}");
        }
    }
}
