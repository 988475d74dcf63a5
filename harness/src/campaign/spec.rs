//! The campaign spec (TOML): the axes of the scenario space, the run settings, the criterion and
//! the metrics to record. Every error names the spec file, the line and the key.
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

use super::axes::AXES;
use super::parse::Ctx;
use super::{CampaignError, Result};
use crate::error::At;
use crate::modes;
use crate::run::Criterion;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::{param, DefenderMode};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Attack shape inside the window [onset, end) (the core's profiles: `campaign::runner::profile`).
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    run: Option<RawRun>,
    attack: Option<RawAttack>,
    axes: Option<RawAxes>,
    record: Option<RawRecord>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    stop_time: Option<Spanned<f64>>,
    step: Option<Spanned<f64>>,
    criterion: Option<Spanned<String>>,
    stop_on_unsafe: Option<bool>,
    shards: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAttack {
    ramp_time: Option<Spanned<f64>>,
    period: Option<Spanned<f64>>,
    duty: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxes {
    delta_a: Option<Spanned<toml::Value>>,
    delta_i: Option<Spanned<toml::Value>>,
    onset: Option<Spanned<toml::Value>>,
    end: Option<Spanned<toml::Value>>,
    duration: Option<Spanned<toml::Value>>,
    time_offset: Option<Spanned<toml::Value>>,
    kind: Option<Spanned<Vec<Spanned<String>>>>,
    leader: Option<Spanned<Vec<Spanned<String>>>>,
    defender: Option<Spanned<Vec<Spanned<String>>>>,
    params: Option<BTreeMap<String, Spanned<toml::Value>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRecord {
    metrics: Option<Vec<Spanned<String>>>,
}

/// Most scenarios one campaign may hold (keeps indices and counts exact in u64 and f64).
pub const MAX_SCENARIOS: u64 = 1 << 50;

/// The spec's `[run]` settings.
struct RunSettings {
    stop_time: f64,
    step: f64,
    criterion: Criterion,
    stop_on_unsafe: bool,
    shards: usize,
}

/// The spec's `[attack]` shape parameters: (ramp_time, period, duty).
type Shape = (f64, f64, f64);

/// The axes that have their own key (every other parameter goes under `[axes.params]`).
const RESERVED: [&str; 5] = [
    param!(defender.mode),
    param!(leader.profile),
    param!(leader.time_offset),
    caev_core::inputs::DELTA_A,
    caev_core::inputs::DELTA_I,
];

impl Spec {
    pub fn load(path: &Path) -> Result<Spec> {
        let text = std::fs::read_to_string(path).at(path, "cannot read")?;
        Spec::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Spec> {
        let raw: Raw =
            toml::from_str(text).map_err(|e| CampaignError::Spec(format!("{}: {e}", path.display())))?;
        let cx = Ctx { path, text };
        let run = run_settings(&cx, raw.run)?;
        let (ramp_time, period, duty) = shape(&cx, raw.attack)?;
        let mut spec = Spec {
            path: path.to_path_buf(),
            stop_time: run.stop_time,
            step: run.step,
            criterion: run.criterion,
            stop_on_unsafe: run.stop_on_unsafe,
            shards: run.shards,
            ramp_time,
            period,
            duty,
            defender: vec![],
            leader: vec![],
            time_offset: vec![],
            kind: vec![],
            onset: vec![],
            window: Window::End(vec![]),
            delta_a: vec![],
            delta_i: vec![],
            params: vec![],
            metrics: vec![],
        };
        axes(&cx, raw.axes, &mut spec)?;
        spec.metrics = metrics(&cx, raw.record)?;
        let n = spec.axis_lengths().iter().try_fold(1u64, |acc, &l| acc.checked_mul(l as u64));
        match n {
            Some(n) if n <= MAX_SCENARIOS => Ok(spec),
            _ => Err(CampaignError::Spec(format!(
                "{}: the axes give more than 2^50 scenarios",
                path.display()
            ))),
        }
    }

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

/// `[run]`: stop time, step (a whole number of steps), criterion, early stop, shards.
fn run_settings(cx: &Ctx<'_>, run: Option<RawRun>) -> Result<RunSettings> {
    let run = run.unwrap_or(RawRun {
        stop_time: None,
        step: None,
        criterion: None,
        stop_on_unsafe: None,
        shards: None,
    });
    let stop_time = cx.positive(&run.stop_time, "run.stop_time", 600.0)?;
    let step = cx.positive(&run.step, "run.step", 0.01)?;
    let steps = stop_time / step;
    if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
        let span = run.stop_time.as_ref().or(run.step.as_ref()).map(|s| s.span()).unwrap_or(0..0);
        return cx.err(
            span,
            "run.stop_time",
            format!("{stop_time} is not a whole number of steps of {step} s"),
        );
    }
    let criterion = match &run.criterion {
        None => Criterion::Margin,
        Some(c) => match Criterion::ALL.into_iter().find(|k| k.name() == c.get_ref()) {
            Some(k) => k,
            None => {
                let names: Vec<&str> = Criterion::ALL.iter().map(|k| k.name()).collect();
                return cx.err(
                    c.span(),
                    "run.criterion",
                    format!("unknown `{}` (allowed: {})", c.get_ref(), names.join(", ")),
                );
            }
        },
    };
    let shards = match &run.shards {
        None => 1,
        Some(s) if (1..=1_000_000).contains(s.get_ref()) => *s.get_ref() as usize,
        Some(s) => return cx.err(s.span(), "run.shards", format!("{} outside [1, 1000000]", s.get_ref())),
    };
    Ok(RunSettings { stop_time, step, criterion, stop_on_unsafe: run.stop_on_unsafe.unwrap_or(true), shards })
}

/// `[attack]`: ramp time, period and duty of the shapes.
fn shape(cx: &Ctx<'_>, attack: Option<RawAttack>) -> Result<Shape> {
    let att = attack.unwrap_or(RawAttack { ramp_time: None, period: None, duty: None });
    let ramp_time = cx.positive(&att.ramp_time, "attack.ramp_time", 30.0)?;
    let period = cx.positive(&att.period, "attack.period", 20.0)?;
    let duty = match &att.duty {
        None => 0.5,
        Some(d) if *d.get_ref() > 0.0 && *d.get_ref() <= 1.0 => *d.get_ref(),
        Some(d) => return cx.err(d.span(), "attack.duty", format!("{} outside (0, 1]", d.get_ref())),
    };
    Ok((ramp_time, period, duty))
}

/// `[axes]` and `[axes.params]` into `spec`.
fn axes(cx: &Ctx<'_>, axes: Option<RawAxes>, spec: &mut Spec) -> Result<()> {
    let ax = axes.unwrap_or(RawAxes {
        delta_a: None,
        delta_i: None,
        onset: None,
        end: None,
        duration: None,
        time_offset: None,
        kind: None,
        leader: None,
        defender: None,
        params: None,
    });
    let big = 1e300;
    let num_axis = |v: &Option<Spanned<toml::Value>>, key: &str, lo: f64, hi: f64, default: f64| match v {
        None => Ok(vec![default]),
        Some(v) => cx.numbers(v, key, lo, hi),
    };
    spec.delta_a = num_axis(&ax.delta_a, "axes.delta_a", -1e3, 1e3, 0.0)?;
    spec.delta_i = num_axis(&ax.delta_i, "axes.delta_i", -1e4, 1e4, 0.0)?;
    spec.onset = num_axis(&ax.onset, "axes.onset", 0.0, big, 0.0)?;
    spec.time_offset = num_axis(&ax.time_offset, "axes.time_offset", 0.0, 1e6, 0.0)?;
    spec.window = match (&ax.end, &ax.duration) {
        (Some(e), Some(_)) => {
            return cx.err(e.span(), "axes.end", "give either `end` or `duration`, not both")
        }
        (Some(e), None) => Window::End(cx.numbers(e, "axes.end", 0.0, big)?),
        (None, Some(d)) => Window::Duration(cx.numbers(d, "axes.duration", 0.0, big)?),
        (None, None) => Window::End(vec![big]),
    };
    let kinds: Vec<(&str, Kind)> = Kind::ALL.iter().map(|k| (k.name(), *k)).collect();
    spec.kind = match &ax.kind {
        None => vec![Kind::Step],
        Some(v) => cx.names(v, "axes.kind", &kinds)?,
    };
    let leaders: Vec<(&str, LeaderProfile)> =
        LeaderProfile::all().filter(|p| modes::built_in(*p)).map(|p| (p.name(), p)).collect();
    spec.leader = match &ax.leader {
        None => vec![LeaderProfile::Us06],
        Some(v) => cx.names(v, "axes.leader", &leaders)?,
    };
    let defs: Vec<(&str, DefenderMode)> =
        DefenderMode::all().filter(|m| modes::unattended(*m)).map(|m| (m.name(), m)).collect();
    spec.defender = match &ax.defender {
        None => vec![DefenderMode::Oracle],
        Some(v) => cx.names(v, "axes.defender", &defs)?,
    };
    for (name, v) in ax.params.iter().flatten() {
        let key = format!("axes.params.\"{name}\"");
        if RESERVED.contains(&name.as_str()) {
            return cx.err(
                v.span(),
                &key,
                "set by its own axis (defender, leader, time_offset, delta_a, delta_i)",
            );
        }
        spec.params.push((name.clone(), cx.numbers(v, &key, -f64::MAX, f64::MAX)?, cx.line(v.span().start)));
    }
    Ok(())
}

/// `[record] metrics`: `min:VAR`, `max:VAR`, `final:VAR`, each once.
fn metrics(cx: &Ctx<'_>, record: Option<RawRecord>) -> Result<Vec<Metric>> {
    let mut metrics = Vec::new();
    for m in record.and_then(|r| r.metrics).unwrap_or_default() {
        let s = m.get_ref();
        let (op, var) = match s.split_once(':') {
            Some(("min", v)) => (MetricOp::Min, v),
            Some(("max", v)) => (MetricOp::Max, v),
            Some(("final", v)) => (MetricOp::Final, v),
            _ => {
                return cx.err(
                    m.span(),
                    "record.metrics",
                    format!("`{s}`: expected min:VAR, max:VAR or final:VAR"),
                )
            }
        };
        if var.is_empty() {
            return cx.err(m.span(), "record.metrics", format!("`{s}`: no variable name"));
        }
        let metric = Metric { op, var: var.to_string(), line: cx.line(m.span().start) };
        if metrics.contains(&metric) {
            return cx.err(m.span(), "record.metrics", format!("`{s}` listed twice"));
        }
        metrics.push(metric);
    }
    Ok(metrics)
}
