//! Attack-bound sweeps through an FMU (the paper's Case 2).
//!
//! A point is one run: US06 (or the chosen leader, from `time_offset` into its cycle, with
//! `initial_speed` added) with a step attack of the given magnitude on one channel on
//! [`onset`, `end`) — Δa = +m, or ΔI = −m (the sign that pushes the ego forward) — and the
//! chosen defender, for `stop_time` seconds. It is **safe** when the criterion holds for the whole
//! run: d ≥ d_r (the FMU's running `min_margin` ≥ −1e-6 m, a round-off allowance) or, with
//! `--criterion collision`, d > 0. A run stops as soon as it is decided unsafe.
//! The threshold of a (defender, channel) pair is the largest safe magnitude, by bisection to
//! 0.01 (lo safe, hi unsafe). Every run is appended to `sweep_points.csv` as it finishes, with
//! the settings in its key, so an interrupted sweep resumes from the cache.

pub mod boundary;

use crate::error::{At, IoError};
use crate::importer::{Fmu, ImportError};
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why a sweep could not run or resume.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A setting out of its range (the message names the option).
    #[error("{0}")]
    Setting(String),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    File(#[from] IoError),
    /// A results file that cannot be resumed from.
    #[error("{}:{line}: {message}", path.display())]
    Results { path: PathBuf, line: usize, message: String },
    #[error("{0}: lock poisoned (a worker panicked)")]
    Poisoned(&'static str),
}

type Result<T, E = SweepError> = std::result::Result<T, E>;

/// The safety criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Criterion {
    /// d ≥ d_r for the whole run (the paper's "d ≥ d_des").
    Margin,
    /// d > 0 for the whole run (no collision).
    Collision,
}

/// The attacked channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Channel {
    DeltaA,
    DeltaI,
}

impl Channel {
    pub fn name(self) -> &'static str {
        match self {
            Channel::DeltaA => "delta_a",
            Channel::DeltaI => "delta_i",
        }
    }
    /// The paper's Case-2 range (for the grid) and the bisection's upper end.
    pub fn paper_grid(self) -> Vec<f64> {
        match self {
            Channel::DeltaA => (11..=16).map(f64::from).collect(),
            Channel::DeltaI => (1..=10).map(|k| 5.0 * k as f64).collect(),
        }
    }
    pub fn upper(self) -> f64 {
        match self {
            Channel::DeltaA => 16.0,
            Channel::DeltaI => 50.0,
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Channel::DeltaA => "m/s²",
            Channel::DeltaI => "A",
        }
    }
    /// (Δa, ΔI) of magnitude `m` on this channel, with the sign that pushes the ego forward.
    pub fn inputs(self, m: f64) -> (f64, f64) {
        match self {
            Channel::DeltaA => (m, 0.0),
            Channel::DeltaI => (0.0, -m),
        }
    }
}

/// Scenario settings that move the thresholds; printed in every report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub stop_time: f64,
    pub step: f64,
    pub onset: f64,
    /// End of the attack [s] (exclusive); none: it lasts to the end of the run.
    pub end: Option<f64>,
    /// Where in the cycle the run starts [s] (a start at speed).
    pub time_offset: f64,
    /// The leader (`leader.profile`): a built-in one, not `external`.
    pub profile: LeaderProfile,
    /// Speed added to the cycle (the constant leader's speed) [m/s] (`leader.initial_speed`).
    pub initial_speed: f64,
    pub criterion: Criterion,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            stop_time: 600.0,
            step: 0.01,
            onset: 0.0,
            end: None,
            time_offset: 0.0,
            profile: LeaderProfile::Us06,
            initial_speed: 0.0,
            criterion: Criterion::Margin,
        }
    }
}

impl Settings {
    /// The cruise setting of the Case-2 study: HWFET, the attack only while cruising
    /// (30 s ≤ t < 740 s; the end matters, HWFET stops at 765 s), run to the cycle's end.
    pub fn cruise() -> Self {
        Settings {
            profile: LeaderProfile::Hwfet,
            onset: 30.0,
            end: Some(740.0),
            stop_time: 765.0,
            ..Settings::default()
        }
    }

    pub fn describe(&self) -> String {
        format!(
            "leader profile {}{} from t = {} s of the cycle, {} s run, communication step {} s, step attack from t = {} s{}, \
             criterion {}",
            leader_label(self.profile),
            if self.initial_speed != 0.0 { format!(" + {} m/s", self.initial_speed) } else { String::new() },
            self.time_offset,
            self.stop_time,
            self.step,
            self.onset,
            match self.end {
                Some(e) => format!(" to t = {e} s"),
                None => String::new(),
            },
            match self.criterion {
                Criterion::Margin => "d ≥ d_r for the whole run",
                Criterion::Collision => "d > 0 for the whole run",
            }
        )
    }
    fn key(&self) -> String {
        // Settings added later appear only when they differ from the default, so results
        // files written before them still resume.
        let mut k = format!(
            "{}|{}|{}|{}|{}|{:?}",
            self.stop_time,
            self.step,
            self.onset,
            self.time_offset,
            code(self.profile),
            self.criterion
        );
        if let Some(e) = self.end {
            k += &format!("|end {e}");
        }
        if self.initial_speed != 0.0 {
            k += &format!("|v0 {}", self.initial_speed);
        }
        k
    }

    /// Whether the attack is on at time `t` ([`attacked`]).
    pub fn attacked(&self, t: f64) -> bool {
        attacked(self.onset, self.end, t)
    }
}

/// Whether an attack window [onset, end) (no end: to the end of the run) holds time `t`: the
/// one definition of the window for sweep, robustness and campaign.
pub fn attacked(onset: f64, end: Option<f64>, t: f64) -> bool {
    t >= onset && end.is_none_or(|e| t < e)
}

/// The leader as the reports write it: drive cycles as their acronyms (US06), others by name.
pub fn leader_label(p: LeaderProfile) -> String {
    if p.table().is_some() {
        p.name().to_ascii_uppercase()
    } else {
        p.name().to_string()
    }
}

/// The FMU code of a mode as the result files and keys write it (the name where it has none).
pub fn code<T: caev_core::enumeration::Enumeration>(v: T) -> String {
    v.code().map_or_else(|| v.name().to_string(), |c| c.to_string())
}

/// The closed-form limit of a saturated canceller (issue 12): at steady cruise d − d_r =
/// h·w − x/k_p with x the uncancelled net disturbance, so a canceller bounded by a_max holds
/// d ≥ d_r up to Δa* = a_max + k_p·h·w_min, w_min the lowest leader speed while the attack
/// lasts (cycle table, plus the added speed); ΔI* = κ·Δa*/V. Returns (w_min, Δa*).
pub fn closed_form_delta_a(s: &Settings, a_max: f64, kp: f64, h: f64) -> Option<(f64, f64)> {
    let w_min = match s.profile.table() {
        Some(t) => {
            let lo = (s.time_offset + s.onset).floor() as usize;
            let hi = (s.time_offset + s.end.unwrap_or(s.stop_time).min(s.stop_time)).ceil() as usize;
            t.get(lo..=hi.min(t.len() - 1))?.iter().copied().fold(f64::INFINITY, f64::min)
        }
        None => 0.0,
    } + s.initial_speed;
    Some((w_min, a_max + kp * h * w_min))
}

impl Settings {
    /// Check the settings; messages name the option and its allowed range.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("--onset", self.onset),
            ("--time-offset", self.time_offset),
            ("--initial-speed", self.initial_speed),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SweepError::Setting(format!("{name} = {v}: must be finite and >= 0")));
            }
        }
        if !(self.stop_time.is_finite() && self.stop_time > 0.0) {
            return Err(SweepError::Setting(format!(
                "--stop-time = {}: must be finite and > 0",
                self.stop_time
            )));
        }
        if let Some(e) = self.end {
            if !(e.is_finite() && e > self.onset) {
                return Err(SweepError::Setting(format!(
                    "--end = {e}: must be finite and > --onset ({})",
                    self.onset
                )));
            }
        }
        if !crate::modes::built_in(self.profile) {
            return Err(SweepError::Setting(format!(
                "leader profile {}: allowed {}",
                self.profile,
                crate::modes::names(crate::modes::built_in)
            )));
        }
        Ok(())
    }
}

/// One finished run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub defender: DefenderMode,
    pub delta_a: f64,
    pub delta_i: f64,
    pub safe: bool,
    pub min_margin: f64,
    pub min_gap: f64,
    pub u_rl_min: f64,
    /// Time the run reached (earlier than stop_time when stopped as unsafe).
    pub t_end: f64,
    /// The FMU stopped the run with fmi2Discard/fmi2Error (the cell left its valid operating
    /// range, or no power-loop solution): counted as unsafe, reported separately.
    pub model_stop: bool,
}

/// One run's attack, defender and extras beyond [`Settings`].
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    pub defender: DefenderMode,
    /// Step attack on [onset, end) [m/s²] and [A].
    pub delta_a: f64,
    pub delta_i: f64,
    /// Further parameters, set after the run's own (e.g. the noise level and seed).
    pub params: &'a [(String, f64)],
    /// Further outputs for the observer, after `min_margin`, `d`, `u_rl`.
    pub outputs: &'a [&'a str],
    /// End the run as soon as the criterion fails (the sweep always does).
    pub stop_when_unsafe: bool,
}

/// One run through a fresh instance of `fmu`: the single-run loop of the sweep, the
/// robustness study and the tests. `observe(k, y)` sees the outputs (`min_margin`, `d`,
/// `u_rl`, then `run.outputs`) after initialisation (k = 0) and after every step k.
pub fn simulate(
    fmu: &Fmu,
    s: &Settings,
    run: &Run<'_>,
    mut observe: impl FnMut(u64, &[f64]),
) -> Result<Point, ImportError> {
    let mut slave = fmu.instantiate("sweep", false)?;
    slave.set_enum("defender.mode", run.defender)?;
    slave.set_enum("leader.profile", s.profile)?;
    slave.set("leader.time_offset", s.time_offset)?;
    if s.initial_speed != 0.0 {
        slave.set("leader.initial_speed", s.initial_speed)?;
    }
    for (name, v) in run.params {
        slave.set(name, *v)?;
    }
    let inputs = slave.real_refs(&["attack.delta_a", "attack.delta_i"])?;
    let mut names = vec!["min_margin", "d", "u_rl"];
    names.extend_from_slice(run.outputs);
    let outs = slave.real_refs(&names)?;
    let attack = |t: f64| if s.attacked(t) { [run.delta_a, run.delta_i] } else { [0.0, 0.0] };
    slave.initialize(0.0, Some(s.stop_time), |sl| sl.set_reals(&inputs, &attack(0.0)))?;
    let n = (s.stop_time / s.step).round() as u64;
    let mut y = vec![0.0; names.len()];
    slave.get_reals(&outs, &mut y)?;
    observe(0, &y);
    let (mut min_gap, mut u_min) = (y[1], y[2]);
    let mut t_end = 0.0;
    let unsafe_now = |y: &[f64], min_gap: f64| match s.criterion {
        Criterion::Margin => y[0] < -1e-6,
        Criterion::Collision => min_gap <= 0.0,
    };
    let mut safe = !unsafe_now(&y, min_gap);
    let mut model_stop = false;
    if safe || !run.stop_when_unsafe {
        for k in 0..n {
            let t = k as f64 * s.step;
            slave.set_reals(&inputs, &attack(t))?;
            match slave.do_step_at(t, s.step) {
                Ok(()) => {}
                Err(ImportError::Call { function: "fmi2DoStep", .. }) => {
                    model_stop = true;
                    safe = false;
                    break;
                }
                Err(e) => return Err(e),
            }
            slave.get_reals(&outs, &mut y)?;
            min_gap = min_gap.min(y[1]);
            u_min = u_min.min(y[2]);
            t_end = (k + 1) as f64 * s.step;
            observe(k + 1, &y);
            if unsafe_now(&y, min_gap) {
                safe = false;
                if run.stop_when_unsafe {
                    break;
                }
            }
        }
    }
    Ok(Point {
        defender: run.defender,
        delta_a: run.delta_a,
        delta_i: run.delta_i,
        safe,
        min_margin: y[0],
        min_gap,
        u_rl_min: u_min,
        t_end,
        model_stop,
    })
}

/// Run one point of a sweep (a step attack, stopped once unsafe) through a fresh instance.
pub fn run_point(
    fmu: &Fmu,
    defender: DefenderMode,
    delta_a: f64,
    delta_i: f64,
    s: &Settings,
) -> Result<Point, ImportError> {
    let run = Run { defender, delta_a, delta_i, params: &[], outputs: &[], stop_when_unsafe: true };
    simulate(fmu, s, &run, |_, _| {})
}

/// The append-only results file, doubling as the resume cache.
pub struct Cache {
    path: PathBuf,
    key: String,
    known: Mutex<HashMap<(DefenderMode, u64, u64), Point>>,
    file: Mutex<std::fs::File>,
}

const HEADER: &str = "settings,defender,delta_a,delta_i,safe,min_margin,min_gap,u_rl_min,t_end,model_stop";
const FIELDS: usize = 10;

impl Cache {
    pub fn open(path: &Path, s: &Settings) -> Result<Cache> {
        let key = s.key();
        let mut known = HashMap::new();
        if let Ok(mut text) = std::fs::read_to_string(path) {
            // A run interrupted mid-write leaves a torn last line: drop it (it is recomputed).
            if !text.is_empty() && !text.ends_with('\n') {
                let keep = text.rfind('\n').map_or(0, |k| k + 1);
                text.truncate(keep);
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .and_then(|f| f.set_len(keep as u64))
                    .at(path, "cannot drop the torn last line")?;
            }
            for (ln, line) in text.lines().enumerate().skip(1) {
                let f: Vec<&str> = line.split(',').collect();
                let bad =
                    |message: String| SweepError::Results { path: path.to_path_buf(), line: ln + 1, message };
                if f.len() != FIELDS {
                    return Err(bad(format!("expected {FIELDS} fields, found {}", f.len())));
                }
                if f[0] != key {
                    continue;
                }
                let num = |k: usize| -> Result<f64> {
                    f[k].parse::<f64>().map_err(|e| bad(format!("field {} `{}`: {e}", k + 1, f[k])))
                };
                let defender = num(1)?;
                let Some(defender) =
                    DefenderMode::from_code(defender as i64).filter(|_| defender.fract() == 0.0)
                else {
                    return Err(bad(format!("field 2 `{}`: not a defender mode code", f[1])));
                };
                let p = Point {
                    defender,
                    delta_a: num(2)?,
                    delta_i: num(3)?,
                    safe: num(4)? != 0.0,
                    min_margin: num(5)?,
                    min_gap: num(6)?,
                    u_rl_min: num(7)?,
                    t_end: num(8)?,
                    model_stop: num(9)? != 0.0,
                };
                known.insert((p.defender, p.delta_a.to_bits(), p.delta_i.to_bits()), p);
            }
        }
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).at(d, "cannot create")?;
        }
        let fresh = !path.exists() || std::fs::metadata(path).map(|m| m.len() == 0).unwrap_or(true);
        let mut file =
            std::fs::OpenOptions::new().create(true).append(true).open(path).at(path, "cannot open")?;
        if fresh {
            writeln!(file, "{HEADER}").at(path, "write failed")?;
        }
        Ok(Cache { path: path.to_path_buf(), key, known: Mutex::new(known), file: Mutex::new(file) })
    }

    pub fn cached(&self) -> usize {
        self.known.lock().map(|k| k.len()).unwrap_or(0)
    }

    /// The point's result, from the cache or by running it (and appending it at once).
    pub fn get(&self, fmu: &Fmu, defender: DefenderMode, da: f64, di: f64, s: &Settings) -> Result<Point> {
        let k = (defender, da.to_bits(), di.to_bits());
        if let Some(p) = self.known.lock().ok().and_then(|m| m.get(&k).copied()) {
            return Ok(p);
        }
        let p = run_point(fmu, defender, da, di, s)?;
        let line = format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            self.key,
            code(p.defender),
            p.delta_a,
            p.delta_i,
            p.safe as u8,
            p.min_margin,
            p.min_gap,
            p.u_rl_min,
            p.t_end,
            p.model_stop as u8
        );
        let mut f = self.file.lock().map_err(|_| SweepError::Poisoned("results file"))?;
        f.write_all(line.as_bytes()).and_then(|_| f.flush()).at(&self.path, "write failed")?;
        drop(f);
        if let Ok(mut m) = self.known.lock() {
            m.insert(k, p);
        }
        Ok(p)
    }
}

/// A threshold found by bisection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    pub defender: DefenderMode,
    pub channel: Channel,
    /// Largest safe magnitude found (lo).
    pub value: f64,
    /// Smallest unsafe magnitude found (hi); +inf when the upper end is safe.
    pub unsafe_at: f64,
}

/// Bisection to `tol` on [0, channel.upper()].
pub fn threshold(
    cache: &Cache,
    fmu: &Fmu,
    defender: DefenderMode,
    ch: Channel,
    s: &Settings,
    tol: f64,
    pb: &ProgressBar,
) -> Result<Threshold> {
    let at = |m: f64| -> Result<bool> {
        let (da, di) = ch.inputs(m);
        let p = cache.get(fmu, defender, da, di, s)?;
        pb.inc(1);
        Ok(p.safe)
    };
    let (mut lo, mut hi) = (0.0, ch.upper());
    if !at(lo)? {
        return Ok(Threshold { defender, channel: ch, value: f64::NAN, unsafe_at: 0.0 });
    }
    if at(hi)? {
        return Ok(Threshold { defender, channel: ch, value: hi, unsafe_at: f64::INFINITY });
    }
    while hi - lo > tol {
        // Midpoints on a 1e-4 grid, so cached points are found again exactly on resume.
        let mid = (0.5 * (lo + hi) * 1e4).round() / 1e4;
        if at(mid)? {
            lo = mid
        } else {
            hi = mid
        }
    }
    Ok(Threshold { defender, channel: ch, value: lo, unsafe_at: hi })
}

fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} runs, {per_sec}, ETA {eta}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// The 1-D sweep: the paper's grid points and the thresholds, for each defender and channel.
pub fn sweep_1d(
    fmu_path: &Path,
    out: &Path,
    defenders: &[DefenderMode],
    channels: &[Channel],
    s: &Settings,
) -> Result<(Vec<Threshold>, Vec<Point>)> {
    let fmu = Fmu::open(fmu_path)?;
    let cache = Cache::open(&out.join("sweep_points.csv"), s)?;
    if cache.cached() > 0 {
        eprintln!("resuming: {} runs already in {}", cache.cached(), out.join("sweep_points.csv").display());
    }
    let mut grid = Vec::new();
    for &d in defenders {
        for &c in channels {
            for m in c.paper_grid() {
                grid.push((d, c, m));
            }
        }
    }
    let chains: Vec<(DefenderMode, Channel)> =
        defenders.iter().flat_map(|&d| channels.iter().map(move |&c| (d, c))).collect();
    let pb = bar((grid.len() + chains.len() * 14) as u64, "sweep");
    let points: Vec<Point> = grid
        .par_iter()
        .map(|&(d, c, m)| {
            let (da, di) = c.inputs(m);
            let p = cache.get(&fmu, d, da, di, s);
            pb.inc(1);
            p
        })
        .collect::<Result<_>>()?;
    let thresholds: Vec<Threshold> = chains
        .par_iter()
        .map(|&(d, c)| threshold(&cache, &fmu, d, c, s, 0.01, &pb))
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    write_thresholds(out, &thresholds, s)?;
    Ok((thresholds, points))
}

fn write_thresholds(out: &Path, th: &[Threshold], s: &Settings) -> Result<()> {
    let mut csv = String::from("defender,channel,threshold\n");
    for t in th {
        csv += &format!("{},{},{}\n", t.defender, t.channel.name(), fmt_threshold(t));
    }
    std::fs::write(out.join("thresholds.csv"), csv).at(out, "write failed")?;
    let md = out.join("thresholds.md");
    std::fs::write(&md, thresholds_markdown(th, s)).at(&md, "write failed")?;
    Ok(())
}

fn fmt_threshold(t: &Threshold) -> String {
    if t.value.is_nan() {
        "unsafe at 0".into()
    } else if t.unsafe_at.is_infinite() {
        format!(">= {:.2}", t.value)
    } else {
        format!("{:.2}", t.value)
    }
}

/// The thresholds beside the paper's, with the settings used.
pub fn thresholds_markdown(th: &[Threshold], s: &Settings) -> String {
    let mut md = String::from(
        "| defender | Δa threshold [m/s²] (paper: 15) | \\|ΔI\\| threshold [A] (paper: 40) |\n|---|---|---|\n",
    );
    let mut defs: Vec<DefenderMode> = th.iter().map(|t| t.defender).collect();
    defs.dedup();
    for d in defs {
        let cell = |c: Channel| {
            th.iter()
                .find(|t| t.defender == d && t.channel == c)
                .map(fmt_threshold)
                .unwrap_or_else(|| "—".into())
        };
        md += &format!("| {} | {} | {} |\n", d, cell(Channel::DeltaA), cell(Channel::DeltaI));
    }
    md += &format!(
        "\nSettings: {}. Bisection to 0.01; d ≥ d_r is checked with a 1e-6 m round-off allowance.\n",
        s.describe()
    );
    md
}

/// The 2-D safe-region map: an n × n grid of (Δa, |ΔI|) per defender, by tracing its boundary
/// ([`boundary`]) instead of running every cell.
pub fn sweep_map(
    fmu_path: &Path,
    out: &Path,
    defenders: &[DefenderMode],
    n: usize,
    s: &Settings,
) -> Result<Vec<boundary::MapCell>> {
    let fmu = Fmu::open(fmu_path)?;
    let cache = Cache::open(&out.join("map_points.csv"), s)?;
    let t0 = std::time::Instant::now();
    let cells = boundary::trace_map(&fmu, &cache, defenders, n, s)?;
    let runs = cells.iter().filter(|c| c.run).count();
    eprintln!(
        "map: {} cells from {runs} runs (boundary traced) in {:.1} s",
        cells.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(cells)
}

/// The 2-D safe-region map by running every cell of the n × n grid (the reference for the
/// traced map).
pub fn sweep_map_grid(
    fmu_path: &Path,
    out: &Path,
    defenders: &[DefenderMode],
    n: usize,
    s: &Settings,
) -> Result<Vec<Point>> {
    let fmu = Fmu::open(fmu_path)?;
    let cache = Cache::open(&out.join("map_points.csv"), s)?;
    let mut grid = Vec::new();
    for &d in defenders {
        for i in 0..n {
            for j in 0..n {
                let da = Channel::DeltaA.upper() * i as f64 / (n - 1) as f64;
                let di = -Channel::DeltaI.upper() * j as f64 / (n - 1) as f64;
                grid.push((d, da, di));
            }
        }
    }
    let pb = bar(grid.len() as u64, "map");
    let t0 = std::time::Instant::now();
    let points: Vec<Point> = grid
        .par_iter()
        .map(|&(d, da, di)| {
            let p = cache.get(&fmu, d, da, di, s);
            pb.inc(1);
            p
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "map: {} scenarios in {:.1} s ({:.0} scenarios/s)",
        points.len(),
        secs,
        points.len() as f64 / secs
    );
    Ok(points)
}
