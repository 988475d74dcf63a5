//! The 1-D sweep (the paper's Case 2): the paper's grid points and, per defender and channel,
//! the threshold by bisection to 0.01, written to `thresholds.csv` and `thresholds.md`.

use super::{bar, threshold, Cache, Channel, Point, Result, Settings, Threshold};
use crate::error::At;
use crate::importer::Fmu;
use caev_core::DefenderMode;
use rayon::prelude::*;
use std::path::Path;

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
