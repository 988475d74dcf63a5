//! The report's onset map: the safe region over (attack onset × Δa) per defender, run as a
//! campaign.

use super::{ReportError, Result};
use crate::error::At;
use crate::plots;
use caev_core::DefenderMode;
use std::fmt::Write as _;
use std::path::Path;

/// The campaign-backed figure: the safe region over (attack onset × Δa) for each defender on
/// US06 — a 20 s step on Δa starting anywhere in the cycle, criterion d ≥ d_r over the whole
/// 600 s run — which shows where in a drive cycle an attack hurts. Runs through
/// `caev campaign` (resumable in `out/onset_map`).
pub fn section(fmu_path: &Path, out: &Path, defenders: &[DefenderMode]) -> Result<String> {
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
