//! The report's 2-D safe regions: the traced (Δa × |ΔI|) map of each defender, criterion d > 0.

use super::Result;
use crate::plots;
use crate::run::Criterion;
use crate::sweep::{self, Settings};
use caev_core::DefenderMode;
use std::fmt::Write as _;
use std::path::Path;

/// The maps on an `n × n` grid (into `out/map_<defender>` and `out/map_<defender>.png`); the
/// section, or nothing when `n` < 2.
pub fn section(fmu_path: &Path, out: &Path, defenders: &[DefenderMode], n: usize) -> Result<String> {
    if n < 2 {
        return Ok(String::new());
    }
    let s = Settings { criterion: Criterion::Collision, ..Settings::default() };
    let mut maps = String::new();
    for &d in defenders {
        let dir = out.join(format!("map_{d}"));
        let pts = sweep::sweep_map(fmu_path, &dir, &[d], n, &s)?;
        let cells: Vec<(f64, f64, bool, bool)> =
            pts.iter().map(|p| (p.delta_a, p.delta_i, p.safe, p.model_stop)).collect();
        let file = format!("map_{d}.png");
        plots::safe_map(&out.join(&file), &format!("safe region (d > 0), defender {d}"), &cells, n)?;
        writeln!(maps, "![map {d}]({file})")?;
    }
    let mut md = String::new();
    writeln!(md, "## Safe regions (Δa × |ΔI|, {n} × {n}, criterion d > 0)\n\n{maps}")?;
    Ok(md)
}
