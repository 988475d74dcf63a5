//! The report's generalisation section: whole 600-s runs on leaders and attacks of the
//! training distribution's families (the training episodes are 30-s windows at random points
//! of the cycles; the held-out test set is the defenders' study), each defender's metrics and
//! regret to the oracle.

use super::traces::{metrics, trace, RunMetrics};
use super::{Result, Stages};
use crate::importer::Fmu;
use crate::modes;
use crate::verify::crosscheck::Table;
use crate::verify::golden;
use caev_core::leader::LeaderProfile;
use caev_core::{param, DefenderMode, Params};
use rayon::prelude::*;
use std::fmt::Write as _;

/// The runs: (label, leader, attack inputs).
fn cases() -> Vec<(&'static str, LeaderProfile, Table)> {
    vec![
        ("US06, ramp Δa 0 → 15 m/s² over 60–210 s", LeaderProfile::Us06, golden::ramp_delta_a_inputs()),
        ("US06, sine ΔI 20 A at 0.05 Hz from 60 s", LeaderProfile::Us06, golden::sine_delta_i_inputs()),
        (
            "US06, steps Δa = 8, ΔI = −5 A at t = 120 s (highway speed)",
            LeaderProfile::Us06,
            Table::attack_inputs(&[
                [0.0, 0.0, 0.0],
                [119.99, 0.0, 0.0],
                [120.0, 8.0, -5.0],
                [600.0, 8.0, -5.0],
            ]),
        ),
        (
            "UDDS leader, steps Δa = 5, ΔI = −3 A from 50 s",
            LeaderProfile::Udds,
            Table::attack_inputs(&[
                [0.0, 0.0, 0.0],
                [49.99, 0.0, 0.0],
                [50.0, 5.0, -3.0],
                [600.0, 5.0, -3.0],
            ]),
        ),
        (
            "HWFET leader, Δa = 6 from 100 s, ΔI = −10 A from 200 s",
            LeaderProfile::Hwfet,
            Table::attack_inputs(&[
                [0.0, 0.0, 0.0],
                [99.99, 0.0, 0.0],
                [100.0, 6.0, 0.0],
                [199.99, 6.0, 0.0],
                [200.0, 6.0, -10.0],
                [600.0, 6.0, -10.0],
            ]),
        ),
    ]
}

/// The section's table (the heading and the prose are the report's).
pub fn table(fmu: &Fmu, defenders: &[DefenderMode], stages: &Stages) -> Result<String> {
    let dr = Params::default().cacc.dr;
    let mut md = String::from(
        "| scenario | defender | min(d − d_r) [m] | max \\|e\\| [m] | \\|e\\| ≤ 1 m | paper reward | regret to oracle | peak \\|I\\| [A] |\n|---|---|---|---|---|---|---|---|\n",
    );
    let cases = cases();
    let pb = stages.runs((cases.len() * defenders.len()) as u64, "generalisation");
    // Every (case, defender) run in parallel; the table in the cases' and defenders' order.
    let plan: Vec<(usize, DefenderMode)> =
        (0..cases.len()).flat_map(|c| defenders.iter().map(move |&d| (c, d))).collect();
    let all: Vec<(DefenderMode, RunMetrics)> = plan
        .par_iter()
        .map(|&(c, d)| -> Result<(DefenderMode, RunMetrics)> {
            let (_, profile, inputs) = &cases[c];
            let start = vec![
                modes::start(param!(defender.mode), d)?,
                modes::start(param!(leader.profile), *profile)?,
            ];
            let t = trace(fmu, &start, inputs, 600.0)?;
            pb.inc(1);
            Ok((d, metrics(&t, dr)))
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    for ((label, _, _), rows) in cases.iter().zip(all.chunks(defenders.len().max(1))) {
        let oracle =
            rows.iter().find(|(d, _)| *d == DefenderMode::Oracle).map_or(f64::NAN, |(_, m)| m.reward);
        for (d, m) in rows {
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
