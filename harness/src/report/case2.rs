//! The report's Case 2: the attack limits by bisection under the paper's settings and the ones
//! that move them, the closed form of a saturated canceller, Case 1 on the cycle + 5 m/s, and
//! the figures of the paper's attack grids.

use super::traces::{col, metrics, panel, run, trace, RunMetrics};
use super::{ReportError, Result, Stages};
use crate::importer::Fmu;
use crate::modes;
use crate::plots;
use crate::run::{case1_attack, Criterion};
use crate::sweep::{self, Channel, Settings};
use crate::verify::crosscheck::Table;
use caev_core::{param, DefenderMode, Params};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The settings of the Case-2 study, labelled: the paper's and the ones that move the limits
/// (also the robustness study's).
pub fn variants() -> [(&'static str, Settings); 5] {
    [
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
    ]
}

/// Run the study (sweeps into `out/sweep_<k>`, figures into `out`); returns the section.
pub fn section(
    fmu_path: &Path,
    fmu: &Fmu,
    out: &Path,
    defenders: &[DefenderMode],
    stages: &Stages,
) -> Result<String> {
    let th_md = thresholds(fmu_path, fmu, out, defenders)?;
    let case1_mod = case1_at_speed(fmu, defenders, stages)?;
    // u_RL and d for the paper's attack grids, with the strongest defender.
    let best = DefenderMode::Oracle;
    case2_figure(fmu, best, Channel::DeltaA, &out.join("case2_delta_a.png"))?;
    case2_figure(fmu, best, Channel::DeltaI, &out.join("case2_delta_i.png"))?;
    let (da, di) = case1_attack();
    let mut md = String::from("## Case 2: attack limits (bisection to 0.01)\n\n");
    md += &th_md;
    md += "\nWhy we differ from the paper's 15 m/s² / 40 A: with u_RL bounded at ±10 m/s², a canceller can at most offset a net \
           disturbance of 10 m/s² (Δa = 10, or |ΔI| = 10κ/V ≈ 25 A). Started at standstill with d = d_r, any disturbance left \
           uncancelled — the one-sample delay of a residual-based defender, or the oracle's zero-order hold of V — puts d below \
           d_r at once, which is why the paper's criterion gives 0 for the residual-based baseline and the recommended PPO policy \
           there (both exactly 0 without an attack, one sample late with one). The paper-faithful PPO policy (memoryless on \
           [e, r_v]) acts at t = 0 without an attack: π(0, 0) is not 0 (it accelerates at the first sample, then brakes), so it \
           leaves d = d_r on its own. Where the ego does not stop during the attack (cruise, cycle + 5 m/s) the time-headway \
           part of the gap absorbs what the saturated action leaves, so the thresholds reach the closed form Δa* = a_max + k_p·h·w_min; \
           the no-collision criterion tolerates the overshoot beyond the bound.\n\n";
    writeln!(
        md,
        "Case 1 (Δa = {da}, ΔI = −{} A from t = 0) in the \"modified US06\" reading (cycle + 5 m/s):\n",
        -di
    )?;
    md += &case1_mod;
    md += "\n![Δa sweep](case2_delta_a.png)\n![ΔI sweep](case2_delta_i.png)\n\n";
    Ok(md)
}

/// The thresholds of every setting, with the closed form where the criterion is d ≥ d_r.
fn thresholds(fmu_path: &Path, fmu: &Fmu, out: &Path, defenders: &[DefenderMode]) -> Result<String> {
    let p = Params::default();
    let v_onset = first_voltage(fmu)?;
    let mut th_md = String::new();
    for (k, (label, s)) in variants().iter().enumerate() {
        let (th, _) = sweep::sweep_1d(
            fmu_path,
            &out.join(format!("sweep_{k}")),
            defenders,
            &[Channel::DeltaA, Channel::DeltaI],
            s,
        )?;
        writeln!(th_md, "### {label}\n\n{}", sweep::thresholds_markdown(&th, s))?;
        if let (Criterion::Margin, Some((w_min, da))) = (s.criterion, sweep::closed_form_delta_a(s, &p)) {
            writeln!(
                th_md,
                "Closed form of a saturated canceller: w_min = {w_min:.2} m/s while the attack lasts, Δa* = a_max + k_p·h·w_min = \
                 {da:.2} m/s², ΔI* = κ·Δa*/V = {:.1} A (V = {v_onset:.3} V at t = 0); the paper reports 15 m/s² and 40 A.\n",
                p.bms.kappa * da / v_onset
            )?;
        }
    }
    Ok(th_md)
}

/// Case 1 in the "modified US06" reading (cycle + 5 m/s): a table row per defender.
fn case1_at_speed(fmu: &Fmu, defenders: &[DefenderMode], stages: &Stages) -> Result<String> {
    let (da, di) = case1_attack();
    let dr = Params::default().cacc.dr;
    let mut md = String::from(
        "| defender | min(d − d_r) [m] | collision | max \\|e\\| [m] | peak \\|I\\| [A] |\n|---|---|---|---|---|\n",
    );
    let pb = stages.runs(defenders.len() as u64, "case 1 at cycle + 5 m/s");
    let all: Vec<RunMetrics> = defenders
        .par_iter()
        .map(|&d| -> Result<RunMetrics> {
            let inputs = Table::attack_inputs(&[[0.0, da, di], [600.0, da, di]]);
            let start = vec![
                modes::start(param!(defender.mode), d)?,
                (param!(leader.initial_speed).to_string(), 5.0),
            ];
            let m = metrics(&trace(fmu, &start, &inputs, 600.0)?, dr);
            pb.inc(1);
            Ok(m)
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    for (d, m) in defenders.iter().zip(&all) {
        writeln!(
            md,
            "| {d} | {:.3} | {} | {:.3} | {:.2} |",
            m.min_margin,
            if m.collision { "yes" } else { "no" },
            m.max_abs_e,
            m.peak_current
        )?;
    }
    Ok(md)
}

/// The terminal voltage at t = 0 of an attack-free run (for ΔI* = κ·Δa*/V).
fn first_voltage(fmu: &Fmu) -> Result<f64> {
    let t = run(fmu, None, 0.0, 0.0, 1.0)?;
    col(&t, "voltage").first().copied().ok_or_else(|| ReportError::Missing("no voltage sample".into()))
}

/// Fig. cs2a / cs2I of the paper: u_RL and d over time for the paper's attack grid on one channel.
pub fn case2_figure(fmu: &Fmu, defender: DefenderMode, ch: Channel, path: &Path) -> Result<()> {
    let traces: Vec<(String, Table)> = ch
        .paper_grid()
        .par_iter()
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
        &[
            panel("u_RL [m/s²]", &traces, "u_rl", None),
            panel("gap d [m]", &traces, "d", Some(Params::default().cacc.dr)),
        ],
    )?;
    Ok(())
}
