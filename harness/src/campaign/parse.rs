//! Reading a campaign spec from TOML (the keys are documented on [`super::spec`]): the tables,
//! positive settings, numeric axes (lists or ranges) and names; every error names the spec file,
//! the line and the key.

use super::spec::{Kind, Metric, MetricOp, Spec, Window, MAX_SCENARIOS};
use super::{CampaignError, Result};
use crate::error::At;
use crate::modes;
use crate::run::Criterion;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::{param, DefenderMode};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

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
    attack_windows(cx, &ax, spec)?;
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

/// Every (onset, end) pair of the axes an attack window inside the run: onset < stop time and
/// onset < end (a duration > 0); an empty window would write rows saying an attack never
/// applied is safe.
fn attack_windows(cx: &Ctx<'_>, ax: &RawAxes, spec: &Spec) -> Result<()> {
    let span = |v: &Option<Spanned<toml::Value>>| v.as_ref().map(|v| v.span()).unwrap_or(0..0);
    if let Some(&o) = spec.onset.iter().find(|&&o| !(o < spec.stop_time)) {
        return cx.err(
            span(&ax.onset),
            "axes.onset",
            format!("{o} is not before run.stop_time = {}: no attack would be applied", spec.stop_time),
        );
    }
    match &spec.window {
        Window::Duration(d) => {
            if let Some(&d) = d.iter().find(|&&d| !(d > 0.0)) {
                return cx.err(
                    span(&ax.duration),
                    "axes.duration",
                    format!("{d}: must be > 0 (an empty attack window)"),
                );
            }
        }
        Window::End(e) => {
            let first = spec.onset.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if let Some(&e) = e.iter().find(|&&e| !(e > first)) {
                return cx.err(
                    span(&ax.end),
                    "axes.end",
                    format!("{e} is not after every axes.onset (up to {first}): the window [{first}, {e}) is empty"),
                );
            }
        }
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

type Span = std::ops::Range<usize>;

/// A TOML number as f64 (integers included).
fn number(x: &toml::Value) -> Option<f64> {
    match x {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The spec being read: its file (for messages) and text (for line numbers).
struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line(&self, at: usize) -> usize {
        self.text[..at.min(self.text.len())].bytes().filter(|&b| b == b'\n').count() + 1
    }
    fn err<T>(&self, span: Span, key: &str, msg: impl std::fmt::Display) -> Result<T> {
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
        let vals: Vec<f64> = match v.get_ref() {
            toml::Value::Array(a) => self.list(a, v.span(), key)?,
            toml::Value::Table(t) => self.range(t, v.span(), key)?,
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

    /// A list of numbers.
    fn list(&self, a: &[toml::Value], span: Span, key: &str) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(a.len());
        for (k, x) in a.iter().enumerate() {
            match number(x) {
                Some(f) => out.push(f),
                None => return self.err(span, key, format!("element {} `{x}` is not a number", k + 1)),
            }
        }
        Ok(out)
    }

    /// A range table `{ from, to, count }` (count points, ends included) or `{ from, to, step }`.
    fn range(&self, t: &toml::Table, span: Span, key: &str) -> Result<Vec<f64>> {
        for k in t.keys() {
            if !["from", "to", "count", "step"].contains(&k.as_str()) {
                return self.err(
                    span,
                    key,
                    format!("unknown range key `{k}` (allowed: from, to, count, step)"),
                );
            }
        }
        let get = |k: &str| t.get(k).map(|x| number(x).ok_or(()));
        let (from, to) = match (get("from"), get("to")) {
            (Some(Ok(a)), Some(Ok(b))) => (a, b),
            _ => return self.err(span, key, "a range needs numbers `from` and `to`"),
        };
        if !(from.is_finite() && to.is_finite()) {
            return self.err(span, key, "range ends must be finite");
        }
        match (get("count"), get("step")) {
            (Some(Ok(c)), None) => {
                if !(c >= 1.0 && c.fract() == 0.0 && c <= 1e7) || (c == 1.0 && from != to) {
                    return self.err(
                        span,
                        key,
                        format!("count = {c}: must be an integer in [2, 1e7] (1 only when from = to)"),
                    );
                }
                let n = c as usize;
                Ok((0..n)
                    .map(|k| {
                        if n == 1 {
                            from
                        } else if k + 1 == n {
                            to
                        } else {
                            from + (to - from) * k as f64 / (n - 1) as f64
                        }
                    })
                    .collect())
            }
            (None, Some(Ok(h))) => {
                let n = ((to - from) / h + 1e-9).floor();
                if !(h.is_finite() && h != 0.0 && (0.0..1e7).contains(&n)) {
                    return self.err(
                        span,
                        key,
                        format!(
                            "step = {h}: must be non-zero, pointing from `from` to `to`, giving < 1e7 points"
                        ),
                    );
                }
                Ok((0..=n as usize).map(|k| from + h * k as f64).collect())
            }
            _ => self.err(span, key, "a range needs exactly one of `count` or `step` (numbers)"),
        }
    }

    /// A list of names from `allowed` (case-insensitive).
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
