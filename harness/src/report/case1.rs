//! The report's Case 1: the nominal run and the attacked one with each defender, their metrics
//! and the figures of the vehicle, the battery, the residuals and u_RL.

use super::traces::{metrics, panel, run};
use super::{Result, Stages};
use crate::importer::Fmu;
use crate::plots;
use crate::run::case1_attack;
use crate::verify::crosscheck::Table;
use caev_core::{DefenderMode, Params};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Run Case 1 with each defender, write its figures into `out`; returns the section.
pub fn section(fmu: &Fmu, out: &Path, defenders: &[DefenderMode], stages: &Stages) -> Result<String> {
    let runs = runs(fmu, defenders, stages)?;
    figures(out, &runs)?;
    let (da, di) = case1_attack();
    let dr = Params::default().cacc.dr;
    let mut md = format!("## Case 1: Δa = +{da} m/s², ΔI = −{} A from t = 0 (US06)\n\n", -di);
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
    Ok(md)
}

/// The nominal run and Case 1 with each defender, labelled (run in parallel, in this order).
fn runs(fmu: &Fmu, defenders: &[DefenderMode], stages: &Stages) -> Result<Vec<(String, Table)>> {
    let (da, di) = case1_attack();
    let mut plan: Vec<(String, Option<DefenderMode>, f64, f64)> = vec![("nominal".into(), None, 0.0, 0.0)];
    for &d in defenders {
        let label =
            if d == DefenderMode::Off { "attack, no defender".to_string() } else { format!("attack + {d}") };
        plan.push((label, Some(d), da, di));
    }
    let pb = stages.runs(plan.len() as u64, "case 1");
    let runs = plan
        .into_par_iter()
        .map(|(label, d, da, di)| {
            let t = run(fmu, d, da, di, 600.0)?;
            pb.inc(1);
            Ok((label, t))
        })
        .collect::<Result<_>>();
    pb.finish_and_clear();
    runs
}

/// The first `seconds` of a recorded run.
fn head(t: &Table, seconds: f64) -> Table {
    let n = t.time().iter().take_while(|&&x| x <= seconds).count();
    let mut s = Table::new(t.names.clone());
    for r in 0..n {
        let row: Vec<f64> = t.cols.iter().map(|c| c[r]).collect();
        s.push(&row);
    }
    s
}

/// The Case-1 figures: the first 40 s of the vehicle, the battery, the residuals and u_RL, and
/// the gap over the whole cycle.
fn figures(out: &Path, runs: &[(String, Table)]) -> Result<()> {
    let (da, di) = case1_attack();
    let dr = Params::default().cacc.dr;
    let first40: Vec<(String, Table)> = runs.iter().map(|(l, t)| (l.clone(), head(t, 40.0))).collect();
    plots::panels(
        &out.join("case1_vehicle.png"),
        &format!("Case 1 (Δa = {da} m/s², ΔI = −{} A from t = 0): vehicle, first 40 s", -di),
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
        &[panel("gap d [m]", runs, "d", Some(dr))],
    )?;
    Ok(())
}
