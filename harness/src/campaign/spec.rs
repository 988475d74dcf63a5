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

use super::{CampaignError, Result};
use crate::error::At;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Attack shape inside the window [onset, end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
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

/// The safety criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// d ≥ d_r for the whole run (FMU `min_margin` ≥ −1e-6 m).
    Margin,
    /// d > 0 for the whole run.
    Collision,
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

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line(&self, at: usize) -> usize {
        self.text[..at.min(self.text.len())].bytes().filter(|&b| b == b'\n').count() + 1
    }
    fn err<T>(&self, span: std::ops::Range<usize>, key: &str, msg: impl std::fmt::Display) -> Result<T> {
        Err(CampaignError::Spec(format!("{}:{}: `{key}`: {msg}", self.path.display(), self.line(span.start))))
    }
    fn positive(&self, v: &Option<Spanned<f64>>, key: &str, default: f64) -> Result<f64> {
        match v {
            None => Ok(default),
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => Ok(*s.get_ref()),
            Some(s) => self.err(s.span(), key, format!("{} must be finite and > 0", s.get_ref())),
        }
    }
    /// A numeric axis: a list of numbers or a range table; values within [lo, hi].
    fn numbers(&self, v: &Spanned<toml::Value>, key: &str, lo: f64, hi: f64) -> Result<Vec<f64>> {
        let num = |x: &toml::Value| -> Option<f64> {
            match x {
                toml::Value::Float(f) => Some(*f),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            }
        };
        let vals: Vec<f64> = match v.get_ref() {
            toml::Value::Array(a) => {
                let mut out = Vec::with_capacity(a.len());
                for (k, x) in a.iter().enumerate() {
                    match num(x) {
                        Some(f) => out.push(f),
                        None => {
                            return self.err(
                                v.span(),
                                key,
                                format!("element {} `{x}` is not a number", k + 1),
                            )
                        }
                    }
                }
                out
            }
            toml::Value::Table(t) => {
                for k in t.keys() {
                    if !["from", "to", "count", "step"].contains(&k.as_str()) {
                        return self.err(
                            v.span(),
                            key,
                            format!("unknown range key `{k}` (allowed: from, to, count, step)"),
                        );
                    }
                }
                let get = |k: &str| t.get(k).map(|x| num(x).ok_or(()));
                let (from, to) = match (get("from"), get("to")) {
                    (Some(Ok(a)), Some(Ok(b))) => (a, b),
                    _ => return self.err(v.span(), key, "a range needs numbers `from` and `to`"),
                };
                if !(from.is_finite() && to.is_finite()) {
                    return self.err(v.span(), key, "range ends must be finite");
                }
                match (get("count"), get("step")) {
                    (Some(Ok(c)), None) => {
                        if !(c >= 1.0 && c.fract() == 0.0 && c <= 1e7) || (c == 1.0 && from != to) {
                            return self.err(
                                v.span(),
                                key,
                                format!(
                                    "count = {c}: must be an integer in [2, 1e7] (1 only when from = to)"
                                ),
                            );
                        }
                        let n = c as usize;
                        (0..n)
                            .map(|k| {
                                if n == 1 {
                                    from
                                } else if k + 1 == n {
                                    to
                                } else {
                                    from + (to - from) * k as f64 / (n - 1) as f64
                                }
                            })
                            .collect()
                    }
                    (None, Some(Ok(h))) => {
                        let n = ((to - from) / h + 1e-9).floor();
                        if !(h.is_finite() && h != 0.0 && (0.0..1e7).contains(&n)) {
                            return self.err(v.span(), key, format!("step = {h}: must be non-zero, pointing from `from` to `to`, giving < 1e7 points"));
                        }
                        (0..=n as usize).map(|k| from + h * k as f64).collect()
                    }
                    _ => {
                        return self.err(
                            v.span(),
                            key,
                            "a range needs exactly one of `count` or `step` (numbers)",
                        )
                    }
                }
            }
            other => {
                return self.err(
                    v.span(),
                    key,
                    format!("expected a list of numbers or a range table, found `{other}`"),
                )
            }
        };
        if vals.is_empty() {
            return self.err(v.span(), key, "an axis needs at least one value");
        }
        for &x in &vals {
            if !(x >= lo && x <= hi) {
                return self.err(v.span(), key, format!("value {x} outside the allowed range [{lo}, {hi}]"));
            }
        }
        Ok(vals)
    }
    fn names<T: Copy>(
        &self,
        v: &Spanned<Vec<Spanned<String>>>,
        key: &str,
        allowed: &[(&str, T)],
    ) -> Result<Vec<T>> {
        if v.get_ref().is_empty() {
            return self.err(v.span(), key, "an axis needs at least one value");
        }
        v.get_ref()
            .iter()
            .map(|s| {
                allowed
                    .iter()
                    .find(|(n, _)| n.eq_ignore_ascii_case(s.get_ref()))
                    .map(|(_, t)| *t)
                    .map_or_else(
                        || {
                            let names: Vec<&str> = allowed.iter().map(|(n, _)| *n).collect();
                            self.err(
                                s.span(),
                                key,
                                format!("unknown value `{}` (allowed: {})", s.get_ref(), names.join(", ")),
                            )
                        },
                        Ok,
                    )
            })
            .collect()
    }
}

impl Spec {
    pub fn load(path: &Path) -> Result<Spec> {
        let text = std::fs::read_to_string(path).at(path, "cannot read")?;
        Spec::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Spec> {
        let raw: Raw =
            toml::from_str(text).map_err(|e| CampaignError::Spec(format!("{}: {e}", path.display())))?;
        let cx = Ctx { path, text };
        let run = raw.run.unwrap_or(RawRun {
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
            Some(c) => match c.get_ref().as_str() {
                "margin" => Criterion::Margin,
                "collision" => Criterion::Collision,
                o => {
                    return cx.err(
                        c.span(),
                        "run.criterion",
                        format!("unknown `{o}` (allowed: margin, collision)"),
                    )
                }
            },
        };
        let shards = match &run.shards {
            None => 1,
            Some(s) if (1..=1_000_000).contains(s.get_ref()) => *s.get_ref() as usize,
            Some(s) => {
                return cx.err(s.span(), "run.shards", format!("{} outside [1, 1000000]", s.get_ref()))
            }
        };
        let att = raw.attack.unwrap_or(RawAttack { ramp_time: None, period: None, duty: None });
        let ramp_time = cx.positive(&att.ramp_time, "attack.ramp_time", 30.0)?;
        let period = cx.positive(&att.period, "attack.period", 20.0)?;
        let duty = match &att.duty {
            None => 0.5,
            Some(d) if *d.get_ref() > 0.0 && *d.get_ref() <= 1.0 => *d.get_ref(),
            Some(d) => return cx.err(d.span(), "attack.duty", format!("{} outside (0, 1]", d.get_ref())),
        };
        let ax = raw.axes.unwrap_or(RawAxes {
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
        let delta_a = num_axis(&ax.delta_a, "axes.delta_a", -1e3, 1e3, 0.0)?;
        let delta_i = num_axis(&ax.delta_i, "axes.delta_i", -1e4, 1e4, 0.0)?;
        let onset = num_axis(&ax.onset, "axes.onset", 0.0, big, 0.0)?;
        let time_offset = num_axis(&ax.time_offset, "axes.time_offset", 0.0, 1e6, 0.0)?;
        let window = match (&ax.end, &ax.duration) {
            (Some(e), Some(_)) => {
                return cx.err(e.span(), "axes.end", "give either `end` or `duration`, not both")
            }
            (Some(e), None) => Window::End(cx.numbers(e, "axes.end", 0.0, big)?),
            (None, Some(d)) => Window::Duration(cx.numbers(d, "axes.duration", 0.0, big)?),
            (None, None) => Window::End(vec![big]),
        };
        let kinds: Vec<(&str, Kind)> = Kind::ALL.iter().map(|k| (k.name(), *k)).collect();
        let kind = match &ax.kind {
            None => vec![Kind::Step],
            Some(v) => cx.names(v, "axes.kind", &kinds)?,
        };
        let leaders: Vec<(&str, LeaderProfile)> =
            LeaderProfile::all().filter(|p| crate::modes::built_in(*p)).map(|p| (p.name(), p)).collect();
        let leader = match &ax.leader {
            None => vec![LeaderProfile::Us06],
            Some(v) => cx.names(v, "axes.leader", &leaders)?,
        };
        let defs: Vec<(&str, DefenderMode)> =
            DefenderMode::all().filter(|m| crate::modes::unattended(*m)).map(|m| (m.name(), m)).collect();
        let defender = match &ax.defender {
            None => vec![DefenderMode::Oracle],
            Some(v) => cx.names(v, "axes.defender", &defs)?,
        };
        let reserved =
            ["defender.mode", "leader.profile", "leader.time_offset", "attack.delta_a", "attack.delta_i"];
        let mut params = Vec::new();
        for (name, v) in ax.params.iter().flatten() {
            let key = format!("axes.params.\"{name}\"");
            if reserved.contains(&name.as_str()) {
                return cx.err(
                    v.span(),
                    &key,
                    "set by its own axis (defender, leader, time_offset, delta_a, delta_i)",
                );
            }
            params.push((name.clone(), cx.numbers(v, &key, -f64::MAX, f64::MAX)?, cx.line(v.span().start)));
        }
        let mut metrics = Vec::new();
        for m in raw.record.and_then(|r| r.metrics).unwrap_or_default() {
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
        let spec = Spec {
            path: path.to_path_buf(),
            stop_time,
            step,
            criterion,
            stop_on_unsafe: run.stop_on_unsafe.unwrap_or(true),
            shards,
            ramp_time,
            period,
            duty,
            defender,
            leader,
            time_offset,
            kind,
            onset,
            window,
            delta_a,
            delta_i,
            params,
            metrics,
        };
        let n = spec.axis_lengths().iter().try_fold(1u64, |acc, &l| acc.checked_mul(l as u64));
        match n {
            Some(n) if n <= MAX_SCENARIOS => Ok(spec),
            _ => Err(CampaignError::Spec(format!(
                "{}: the axes give more than 2^50 scenarios",
                path.display()
            ))),
        }
    }

    /// Lengths of the axes in enumeration order (outermost first): defender, leader,
    /// time_offset, kind, onset, end/duration, delta_a, delta_i, then the parameters by name.
    pub fn axis_lengths(&self) -> Vec<usize> {
        let w = match &self.window {
            Window::End(v) | Window::Duration(v) => v.len(),
        };
        let mut l = vec![
            self.defender.len(),
            self.leader.len(),
            self.time_offset.len(),
            self.kind.len(),
            self.onset.len(),
            w,
            self.delta_a.len(),
            self.delta_i.len(),
        ];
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
