//! `caev reproduce`: the paper's case studies run through the FMU, with figures in the spirit of
//! the paper's and a `report.md` linking them with the metrics tables.

pub mod robustness;

use crate::error::{At, IoError};
use crate::importer::Fmu;
use crate::importer::ImportError;
use crate::plots::{self, Panel, Series};
use crate::sweep::{self, Channel, Criterion, Settings};
use crate::verify::crosscheck::{Opt, Table};
use crate::verify::master;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;
use std::fmt::Write as _;
use std::path::Path;

/// Why `caev reproduce` could not write its report: the study that failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    #[error(transparent)]
    Robustness(#[from] robustness::RobustnessError),
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
    #[error(transparent)]
    Platoon(#[from] crate::platoon::PlatoonError),
    #[error(transparent)]
    Reference(#[from] crate::verify::cell::ReferenceError),
    #[error(transparent)]
    Plot(#[from] plots::PlotError),
    #[error(transparent)]
    Io(#[from] IoError),
    /// Output the report expected and did not find (the message says what).
    #[error("{0}")]
    Missing(String),
    #[error("{0}")]
    Number(#[from] std::num::ParseFloatError),
    #[error("writing the report: {0}")]
    Format(#[from] std::fmt::Error),
}

type Result<T, E = ReportError> = std::result::Result<T, E>;

const SIGNALS: [&str; 13] =
    ["d", "w", "a", "e", "u", "u_rl", "current", "voltage", "cs_anode", "soc", "r_v", "r_b", "min_margin"];

/// Metrics of a recorded run (sampled every 0.1 s = the agent sample time).
pub struct RunMetrics {
    pub min_margin: f64,
    pub at: f64,
    pub unsafe_time: f64,
    pub collision: bool,
    pub max_abs_e: f64,
    pub frac_e_1m: f64,
    pub reward: f64,
    pub peak_current: f64,
}

fn col<'a>(t: &'a Table, n: &str) -> &'a [f64] {
    t.column(n).unwrap_or(&[])
}

pub fn metrics(t: &Table, dr: f64) -> RunMetrics {
    let (time, d, e, i) = (t.time(), col(t, "d"), col(t, "e"), col(t, "current"));
    let dt = if time.len() > 1 { time[1] - time[0] } else { 0.0 };
    let (mut mm, mut at) = (f64::INFINITY, 0.0);
    for (k, &dk) in d.iter().enumerate() {
        if dk - dr < mm {
            mm = dk - dr;
            at = time[k];
        }
    }
    RunMetrics {
        min_margin: mm,
        at,
        unsafe_time: d.iter().skip(1).filter(|&&x| x < dr).count() as f64 * dt,
        collision: d.iter().any(|&x| x <= 0.0),
        max_abs_e: e.iter().fold(0.0, |m, x| m.max(x.abs())),
        frac_e_1m: e.iter().filter(|x| x.abs() <= 1.0).count() as f64 / e.len().max(1) as f64,
        reward: e.iter().skip(1).map(|&x| caev_core::defender::paper_reward(x)).sum(),
        // From the first interval on: the t₀ sample precedes the defender's first action.
        peak_current: i.iter().skip(1).fold(0.0, |m, x| m.max(x.abs())),
    }
}

/// The start value that sets the enumeration-like parameter `name` to `v`'s FMU code.
fn start<T: Enumeration>(name: &str, v: T) -> Result<(String, f64)> {
    let code = v
        .code()
        .ok_or_else(|| ReportError::Missing(format!("{} `{}` has no FMU code", T::WHAT, v.name())))?;
    Ok((name.to_string(), f64::from(code)))
}

fn run(fmu: &Fmu, defender: Option<DefenderMode>, da: f64, di: f64, stop: f64) -> Result<Table> {
    let mut inputs = Table::new(vec!["time".into(), "attack.delta_a".into(), "attack.delta_i".into()]);
    inputs.push(&[0.0, da, di]);
    inputs.push(&[stop, da, di]);
    let start: Vec<(String, f64)> =
        defender.map(|d| start("defender.mode", d)).transpose()?.into_iter().collect();
    trace(fmu, &start, &inputs, stop)
}

/// A run through the FMU with the given start values and input table, outputs every 0.1 s.
pub fn trace(fmu: &Fmu, start: &[(String, f64)], inputs: &Table, stop: f64) -> Result<Table> {
    let opt = Opt {
        start_time: 0.0,
        stop_time: stop,
        step_size: 0.01,
        rel_tol: 0.0,
        abs_tol: 0.0,
        output_interval: 0.1,
    };
    Ok(master::simulate(fmu, start, inputs, &opt, &SIGNALS)?)
}

/// Fig. cs2a / cs2I of the paper: u_RL and d over time for the paper's attack grid on one channel.
pub fn case2_figure(fmu: &Fmu, defender: DefenderMode, ch: Channel, path: &Path) -> Result<()> {
    let traces: Vec<(String, Table)> = ch
        .paper_grid()
        .iter()
        .map(|&m| {
            let (da, di) = ch.inputs(m);
            run(fmu, Some(defender), da, di, 60.0).map(|t| (format!("{m} {}", ch.unit()), t))
        })
        .collect::<Result<_>>()?;
    let title = match ch {
        Channel::DeltaA => "Case 2: Δa = 11 … 16 m/s² from t = 0",
        Channel::DeltaI => "Case 2: ΔI = −5 … −50 A from t = 0",
    };
    plots::panels(
        path,
        &format!("{title}, defender {defender}"),
        "t [s]",
        &[panel("u_RL [m/s²]", &traces, "u_rl", None), panel("gap d [m]", &traces, "d", Some(5.0))],
    )?;
    Ok(())
}

fn input_table(rows: &[[f64; 3]]) -> Table {
    let mut t = Table::new(vec!["time".into(), "attack.delta_a".into(), "attack.delta_i".into()]);
    for r in rows {
        t.push(r);
    }
    t
}

/// Attacks and leaders the learned policies never trained or were validated on.
fn generalisation(fmu: &Fmu, defenders: &[DefenderMode]) -> Result<String> {
    let mut sine = input_table(&[]);
    for k in 0..=6000 {
        let t = k as f64 * 0.1;
        let di = if t < 60.0 { 0.0 } else { 20.0 * (2.0 * std::f64::consts::PI * 0.05 * (t - 60.0)).sin() };
        sine.push(&[t, 0.0, di]);
    }
    let cases: Vec<(&str, LeaderProfile, Table)> = vec![
        (
            "US06, ramp Δa 0 → 15 m/s² over 60–210 s",
            LeaderProfile::Us06,
            input_table(&[[0.0, 0.0, 0.0], [60.0, 0.0, 0.0], [210.0, 15.0, 0.0], [600.0, 15.0, 0.0]]),
        ),
        ("US06, sine ΔI 20 A at 0.05 Hz from 60 s", LeaderProfile::Us06, sine),
        (
            "US06, steps Δa = 8, ΔI = −5 A at t = 120 s (highway speed)",
            LeaderProfile::Us06,
            input_table(&[[0.0, 0.0, 0.0], [119.99, 0.0, 0.0], [120.0, 8.0, -5.0], [600.0, 8.0, -5.0]]),
        ),
        (
            "UDDS leader, steps Δa = 5, ΔI = −3 A from 50 s",
            LeaderProfile::Udds,
            input_table(&[[0.0, 0.0, 0.0], [49.99, 0.0, 0.0], [50.0, 5.0, -3.0], [600.0, 5.0, -3.0]]),
        ),
        (
            "HWFET leader, Δa = 6 from 100 s, ΔI = −10 A from 200 s",
            LeaderProfile::Hwfet,
            input_table(&[
                [0.0, 0.0, 0.0],
                [99.99, 0.0, 0.0],
                [100.0, 6.0, 0.0],
                [199.99, 6.0, 0.0],
                [200.0, 6.0, -10.0],
                [600.0, 6.0, -10.0],
            ]),
        ),
    ];
    let mut md = String::from(
        "| scenario | defender | min(d − d_r) [m] | max \\|e\\| [m] | \\|e\\| ≤ 1 m | paper reward | regret to oracle | peak \\|I\\| [A] |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (label, profile, inputs) in &cases {
        let mut rows = Vec::new();
        for &d in defenders {
            let start = vec![start("defender.mode", d)?, start("leader.profile", *profile)?];
            let t = trace(fmu, &start, inputs, 600.0)?;
            rows.push((d, metrics(&t, 5.0)));
        }
        let oracle =
            rows.iter().find(|(d, _)| *d == DefenderMode::Oracle).map_or(f64::NAN, |(_, m)| m.reward);
        for (d, m) in &rows {
            writeln!(
                md,
                "| {label} | {d} | {:.3} | {:.3} | {:.1} % | {:.0} | {:.0} | {:.2} |",
                m.min_margin,
                m.max_abs_e,
                100.0 * m.frac_e_1m,
                m.reward,
                oracle - m.reward,
                m.peak_current
            )?;
        }
    }
    Ok(md)
}

fn series(label: &str, t: &Table, name: &str) -> Series {
    Series { label: label.to_string(), t: t.time().to_vec(), y: col(t, name).to_vec() }
}

fn panel(ylabel: &str, runs: &[(String, Table)], name: &str, shade: Option<f64>) -> Panel {
    Panel {
        ylabel: ylabel.into(),
        series: runs.iter().map(|(l, t)| series(l, t, name)).collect(),
        shade_below: shade,
    }
}

/// The terminal voltage at t = 0 of an attack-free run (for ΔI* = κ·Δa*/V).
fn first_voltage(fmu: &Fmu) -> Result<f64> {
    let t = run(fmu, None, 0.0, 0.0, 1.0)?;
    col(&t, "voltage").first().copied().ok_or_else(|| ReportError::Missing("no voltage sample".into()))
}

/// The campaign-backed figure: the safe region over (attack onset × Δa) for each defender on
/// US06 — a 20 s step on Δa starting anywhere in the cycle, criterion d ≥ d_r over the whole
/// 600 s run — which shows where in a drive cycle an attack hurts. Runs through
/// `caev campaign` (resumable in `out/onset_map`).
fn onset_figure(fmu_path: &Path, out: &Path, defenders: &[DefenderMode]) -> Result<String> {
    use crate::campaign::{self, plan::Shard, spec::Spec};
    let names: Vec<String> = defenders.iter().map(|&d| format!("\"{d}\"")).collect();
    let text = format!(
        "[run]\nstop_time = 600.0\ncriterion = \"margin\"\n[axes]\nonset = {{ from = 0.0, to = 570.0, step = 30.0 }}\n\
         duration = [20.0]\ndelta_a = {{ from = 0.0, to = 16.0, count = 9 }}\nleader = [\"us06\"]\ndefender = [{}]\n",
        names.join(", ")
    );
    let spec = Spec::parse(&text, Path::new("<caev reproduce: onset × Δa campaign>"))?;
    let dir = out.join("onset_map");
    let sum = campaign::run_shard(fmu_path, &spec, Shard::ALL, &dir)?;
    let table = std::fs::read_to_string(&sum.path).at(&sum.path, "cannot read")?;
    let mut lines = table.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |n: &str| {
        head.iter()
            .position(|h| *h == n)
            .ok_or_else(|| ReportError::Missing(format!("{}: no column `{n}`", sum.path.display())))
    };
    let (cd, co, ca, cs) = (col("defender")?, col("onset")?, col("delta_a")?, col("status")?);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let mut md = format!(
        "A 20 s step attack on Δa starting at t₀ = 0, 30, …, 570 s of US06 (magnitudes 0–16 m/s²), each run over the whole \
         600 s cycle with criterion d ≥ d_r; green safe, red unsafe, grey stopped by the model. {} scenarios through \
         `caev campaign` (results: `onset_map/results.csv`).\n\n",
        sum.scenarios
    );
    for &d in defenders {
        let mut cells = Vec::new();
        for r in rows.iter().filter(|r| r[cd] == d.name()) {
            let (t, a): (f64, f64) = (r[co].parse()?, r[ca].parse()?);
            cells.push((t, a, r[cs] == "safe", r[cs] == "model_stop"));
        }
        let safe = cells.iter().filter(|c| c.2).count();
        let file = format!("onset_map_{d}.png");
        plots::grid_map(
            &out.join(&file),
            &format!("safe region over attack onset × Δa (20 s step, US06, d ≥ d_r), defender {d}"),
            ("attack onset t₀ [s]", "Δa [m/s²]"),
            &cells,
            (30.0, 2.0),
        )?;
        writeln!(
            md,
            "- {d}: {safe} of {} (onset, Δa) cells safe\n\n![onset map {d}]({file})\n",
            cells.len(),
        )?;
    }
    Ok(md)
}

/// Everything `caev reproduce` writes into `out`.
pub fn reproduce(fmu_path: &Path, out: &Path, map_grid: usize) -> Result<()> {
    std::fs::create_dir_all(out).at(out, "cannot create")?;
    let fmu = Fmu::open(fmu_path)?;
    let dr = 5.0;
    // Every defender the FMU embeds, the oracle (the bound) last.
    use DefenderMode::{Baseline, Off, Oracle, Ppo, PpoPaper};
    let defenders = [Off, Baseline, Ppo, PpoPaper, Oracle];
    // Case 1.
    let mut runs: Vec<(String, Table)> = vec![("nominal".into(), run(&fmu, None, 0.0, 0.0, 600.0)?)];
    for &d in &defenders {
        let label = if d == Off { "attack, no defender".to_string() } else { format!("attack + {d}") };
        runs.push((label, run(&fmu, Some(d), 10.0, -2.0, 600.0)?));
    }
    let first40: Vec<(String, Table)> = runs
        .iter()
        .map(|(l, t)| {
            let n = t.time().iter().take_while(|&&x| x <= 40.0).count();
            let mut s = Table::new(t.names.clone());
            for r in 0..n {
                let row: Vec<f64> = t.cols.iter().map(|c| c[r]).collect();
                s.push(&row);
            }
            (l.clone(), s)
        })
        .collect();
    plots::panels(
        &out.join("case1_vehicle.png"),
        "Case 1 (Δa = 10 m/s², ΔI = −2 A from t = 0): vehicle, first 40 s",
        "t [s]",
        &[
            panel("gap d [m]", &first40, "d", Some(dr)),
            panel("speed w [m/s]", &first40, "w", None),
            panel("powertrain input u [m/s²]", &first40, "u", None),
        ],
    )?;
    plots::panels(
        &out.join("case1_battery.png"),
        "Case 1: battery, first 40 s",
        "t [s]",
        &[
            panel("anode surface conc. [mol/m³]", &first40, "cs_anode", None),
            panel("voltage V [V]", &first40, "voltage", None),
            panel("current I [A]", &first40, "current", None),
        ],
    )?;
    plots::panels(
        &out.join("case1_residuals.png"),
        "Case 1: residuals, first 40 s",
        "t [s]",
        &[
            panel("r_v = a − â [m/s²]", &first40, "r_v", None),
            panel("r_b = V − V̂ [V]", &first40, "r_b", None),
        ],
    )?;
    plots::panels(
        &out.join("case1_u_rl.png"),
        "Case 1: defender action u_RL (bounds ±10 m/s²)",
        "t [s]",
        &[panel("u_RL [m/s²]", &first40, "u_rl", None)],
    )?;
    plots::panels(
        &out.join("case1_full_gap.png"),
        "Case 1: gap over the whole US06 cycle",
        "t [s]",
        &[panel("gap d [m]", &runs, "d", Some(dr))],
    )?;
    // Case 2: thresholds under the paper's settings and the ones that move them.
    let variants = [
        ("paper settings (US06, attack from t = 0 at standstill, d ≥ d_r)", Settings::default()),
        (
            "cruise (HWFET, attack only while cruising, 30 s ≤ t < 740 s, run to 765 s, d ≥ d_r)",
            Settings::cruise(),
        ),
        (
            "\"modified US06\" (cycle + 5 m/s, the platoon never stops; attack from t = 0, d ≥ d_r)",
            Settings { initial_speed: 5.0, ..Settings::default() },
        ),
        (
            "attack onset at t = 120 s (at speed; the run still contains US06's stop at 128 s), d ≥ d_r",
            Settings { onset: 120.0, ..Settings::default() },
        ),
        (
            "attack from t = 0, criterion d > 0 (no collision)",
            Settings { criterion: Criterion::Collision, ..Settings::default() },
        ),
    ];
    let v_onset = first_voltage(&fmu)?;
    let mut th_md = String::new();
    for (k, (label, s)) in variants.iter().enumerate() {
        let (th, _) = sweep::sweep_1d(
            fmu_path,
            &out.join(format!("sweep_{k}")),
            &defenders,
            &[Channel::DeltaA, Channel::DeltaI],
            s,
        )?;
        writeln!(th_md, "### {label}\n\n{}", sweep::thresholds_markdown(&th, s))?;
        if let (Criterion::Margin, Some((w_min, da))) =
            (s.criterion, sweep::closed_form_delta_a(s, 10.0, 0.7, 0.6))
        {
            writeln!(
                th_md,
                "Closed form of a saturated canceller: w_min = {w_min:.2} m/s while the attack lasts, Δa* = a_max + k_p·h·w_min = \
                 {da:.2} m/s², ΔI* = κ·Δa*/V = {:.1} A (V = {v_onset:.3} V at t = 0); the paper reports 15 m/s² and 40 A.\n",
                10.0 * da / v_onset
            )?;
        }
    }
    // Case 1 in the "modified US06" reading (cycle + 5 m/s).
    let mut case1_mod = String::from(
        "| defender | min(d − d_r) [m] | collision | max \\|e\\| [m] | peak \\|I\\| [A] |\n|---|---|---|---|---|\n",
    );
    for &d in &defenders {
        let mut inputs = Table::new(vec!["time".into(), "attack.delta_a".into(), "attack.delta_i".into()]);
        inputs.push(&[0.0, 10.0, -2.0]);
        inputs.push(&[600.0, 10.0, -2.0]);
        let start = vec![start("defender.mode", d)?, ("leader.initial_speed".to_string(), 5.0)];
        let m = metrics(&trace(&fmu, &start, &inputs, 600.0)?, dr);
        writeln!(
            case1_mod,
            "| {d} | {:.3} | {} | {:.3} | {:.2} |",
            m.min_margin,
            if m.collision { "yes" } else { "no" },
            m.max_abs_e,
            m.peak_current
        )?;
    }
    // Case-2 figures: u_RL and d for the paper's attack grids, with the strongest defender.
    let best = Oracle;
    case2_figure(&fmu, best, Channel::DeltaA, &out.join("case2_delta_a.png"))?;
    case2_figure(&fmu, best, Channel::DeltaI, &out.join("case2_delta_i.png"))?;
    let general = generalisation(&fmu, &defenders)?;
    // Issue 11: the same studies under measurement noise.
    let robust = robustness::section(&fmu, &defenders, &variants)?;
    let onset_md = onset_figure(fmu_path, out, &defenders)?;
    // The 2-D safe-region maps.
    let mut maps = String::new();
    if map_grid >= 2 {
        let s = Settings { criterion: Criterion::Collision, ..Settings::default() };
        for &d in &defenders {
            let dir = out.join(format!("map_{d}"));
            let pts = sweep::sweep_map(fmu_path, &dir, &[d], map_grid, &s)?;
            let cells: Vec<(f64, f64, bool, bool)> =
                pts.iter().map(|p| (p.delta_a, p.delta_i, p.safe, p.model_stop)).collect();
            let file = format!("map_{d}.png");
            plots::safe_map(
                &out.join(&file),
                &format!("safe region (d > 0), defender {d}"),
                &cells,
                map_grid,
            )?;
            writeln!(maps, "![map {d}]({file})")?;
        }
    }
    // The platoon's string-stability study (issue 13).
    let platoon = crate::platoon::string_stability::section(fmu_path, out)?;
    // The report.
    let mut md = String::from("# Secure CAEV — reproduction of the paper's case studies through the FMU\n\n");
    writeln!(
        md,
        "FMU: `{}`. Every run below went through the FMU file (the harness's Rust importer, over `libloading`).\n",
        fmu_path.canonicalize().unwrap_or_else(|_| fmu_path.to_path_buf()).display()
    )?;
    md += "## Case 1: Δa = +10 m/s², ΔI = −2 A from t = 0 (US06)\n\n";
    md += "| run | min(d − d_r) [m] | at t [s] | time d < d_r [s] | collision | max \\|e\\| [m] | \\|e\\| ≤ 1 m | paper reward | peak \\|I\\| [A] |\n|---|---|---|---|---|---|---|---|---|\n";
    for (l, t) in &runs {
        let m = metrics(t, dr);
        writeln!(
            md,
            "| {l} | {:.3} | {:.1} | {:.1} | {} | {:.3} | {:.1} % | {:.0} | {:.2} |",
            m.min_margin,
            m.at,
            m.unsafe_time,
            if m.collision { "yes" } else { "no" },
            m.max_abs_e,
            100.0 * m.frac_e_1m,
            m.reward,
            m.peak_current
        )?;
    }
    md += "\nThe net disturbance of Case 1 is 10 + (V/κ)·2 ≈ 10.8 m/s², above the ±10 m/s² action bound: no defender can hold \
           d ≥ d_r at the initial standstill (SPEC §8). The defenders keep the gap close to nominal and avoid the collision.\n\n";
    md += "![vehicle](case1_vehicle.png)\n![battery](case1_battery.png)\n![residuals](case1_residuals.png)\n![u_RL](case1_u_rl.png)\n![gap](case1_full_gap.png)\n\n";
    md += "## Case 2: attack limits (bisection to 0.01)\n\n";
    md += &th_md;
    md += "\nWhy we differ from the paper's 15 m/s² / 40 A: with u_RL bounded at ±10 m/s², a canceller can at most offset a net \
           disturbance of 10 m/s² (Δa = 10, or |ΔI| = 10κ/V ≈ 25 A). Started at standstill with d = d_r, any disturbance left \
           uncancelled — the one-sample delay of a residual-based defender, or the oracle's zero-order hold of V — puts d below \
           d_r at once, which is why the paper's criterion gives 0 for the residual-based baseline and the recommended PPO policy \
           there (both exactly 0 without an attack, one sample late with one). The paper-faithful PPO policy (memoryless on \
           [e, r_v]) brakes at t = 0 and then holds a small negative bias without an attack, so it builds its own margin at the \
           start; it acts without an attack. Where the ego does not stop during the attack (cruise, cycle + 5 m/s) the time-headway \
           part of the gap absorbs what the saturated action leaves, so the thresholds reach the closed form Δa* = a_max + k_p·h·w_min; \
           the no-collision criterion tolerates the overshoot beyond the bound.\n\n";
    md += "Case 1 (Δa = 10, ΔI = −2 A from t = 0) in the \"modified US06\" reading (cycle + 5 m/s):\n\n";
    md += &case1_mod;
    md += "\n![Δa sweep](case2_delta_a.png)\n![ΔI sweep](case2_delta_i.png)\n\n";
    md += "## Generalisation: attacks and leaders the PPO policy never trained on\n\n";
    md += "These 600-s runs are not in any training or validation set (those are 30-s windows at random points of the \
           cycles); regret is the paper reward's shortfall from the oracle on the same run (0 = as good as the oracle).\n\n";
    md += &general;
    md += "\n";
    md += &robust;
    md += "## Where in the drive cycle an attack hurts (campaign: onset × Δa)\n\n";
    md += &onset_md;
    if !maps.is_empty() {
        writeln!(md, "## Safe regions (Δa × |ΔI|, {map_grid} × {map_grid}, criterion d > 0)\n\n{maps}")?;
    }
    md += &platoon;
    md += &claims_markdown(&fmu, &Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/reference"))?;
    std::fs::write(out.join("report.md"), md).at(out, "write failed")?;
    Ok(())
}

/// The report's claims section: which claims rest on agreement with a reference from outside
/// our code (tests/reference: PyBaMM for the cell, the independent solver for the closed loop),
/// checked here, and which only on this FMU's own runs (regression goldens).
pub fn claims_markdown(fmu: &Fmu, references: &Path) -> Result<String> {
    use crate::verify::cell::{cell_case_dirs, check_case as cell_check, CellCase};
    use crate::verify::closed_loop::check_case as loop_check;
    let mut md = String::from("## Which claims rest on reference agreement\n\n");
    md += "Checked now against `tests/reference/` (traces from outside this code; the goldens in `tests/golden/` are \
           regression traces recorded from this FMU). Tolerances: each case's `tolerance.json`.\n\n";
    md += "| claim | rests on | agreement |\n|---|---|---|\n";
    let mut cell_rows = Vec::new();
    for dir in cell_case_dirs(&references.join("cell"))? {
        let case = CellCase::load(&dir)?;
        let checks = cell_check(&case, caev_core::battery::CellParams::default())?;
        let ok = checks.iter().all(|c| c.ok());
        let v = checks.iter().find(|c| c.quantity == "voltage");
        cell_rows.push(format!(
            "{} {}{}",
            case.name,
            if ok { "ok" } else { "FAIL" },
            v.map(|c| format!(" (max |ΔV| {:.1e} V ≤ {:.1e})", c.max_abs, c.tolerance)).unwrap_or_default()
        ));
    }
    writeln!(
        md,
        "| the cell (voltage, surface concentrations, cut-off time) is PyBaMM's SPM with Ramadass2004 | reference: PyBaMM | {} |",
        cell_rows.join("; ")
    )?;
    let loop_root = references.join("closed_loop");
    let agree = |case: &str| -> Result<String> {
        let checks = loop_check(fmu, &loop_root.join(case), &[])?;
        let ok = checks.iter().all(|c| c.ok());
        let d = checks.iter().find(|c| c.signal == "d");
        Ok(format!(
            "{case} {}{}",
            if ok { "ok" } else { "FAIL" },
            d.map(|c| format!(" (max |Δd| {:.1e} m ≤ {:.1e})", c.max_abs, c.tolerance)).unwrap_or_default()
        ))
    };
    let rows: [(&str, &[&str]); 5] = [
        ("nominal e ≡ 0, r_v = r_b ≡ 0 on US06 (ideal power loop)", &["nominal_us06"]),
        (
            "Case 1 without a defender, with the baseline and with the oracle (table above)",
            &["case1_none", "case1_baseline", "case1_oracle"],
        ),
        ("the literal power loop (K_b = 0.1) lets the attack-free follower collide", &["literal_nominal"]),
        ("the oracle cancels a Δa ramp until it passes the action bound", &["ramp_delta_a"]),
        ("a sinusoidal ΔI shows in r_b and e at the attack's frequency", &["sine_delta_i"]),
    ];
    for (claim, cases) in rows {
        let parts: Vec<String> = cases.iter().map(|c| agree(c)).collect::<Result<_>>()?;
        writeln!(md, "| {claim} | reference: independent solver | {} |", parts.join("; "))?;
    }
    md += "| Case 1 and the generalisation runs with the PPO defender | regression only (the learned policy is not in the \
           independent solver) | — |\n";
    md += "| Case 2 thresholds and safe-region maps | this FMU's runs; the FMU agrees with the references above on the \
           step, ramp and sine cases, the thresholds themselves are not recomputed by the reference | indirect |\n\n";
    Ok(md)
}
