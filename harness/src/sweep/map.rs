//! The 2-D (Δa × |ΔI|) safe-region map per defender: by tracing its boundary
//! ([`super::boundary`]), or by running every cell of the grid (the reference for the traced
//! map); every run through the resume cache `map_points.csv`.

use super::{bar, boundary, Cache, Channel, Point, Result, Settings, SweepError};
use crate::importer::Fmu;
use caev_core::DefenderMode;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Mutex;

/// The 2-D safe-region map: an n × n grid of (Δa, |ΔI|) per defender, by tracing its boundary
/// ([`boundary`]) instead of running every cell.
pub fn sweep_map(
    fmu_path: &Path,
    out: &Path,
    defenders: &[DefenderMode],
    n: usize,
    s: &Settings,
) -> Result<Vec<MapCell>> {
    let fmu = Fmu::open(fmu_path)?;
    let cache = Cache::open(&out.join("map_points.csv"), s)?;
    let t0 = std::time::Instant::now();
    let cells = trace_map(&fmu, &cache, defenders, n, s)?;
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

/// One cell of a traced (Δa × |ΔI|) map, with the fields the map figures read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapCell {
    pub defender: DefenderMode,
    pub delta_a: f64,
    pub delta_i: f64,
    pub safe: bool,
    /// The FMU stopped the run (only known for cells that were run).
    pub model_stop: bool,
    /// The cell was run (false: inferred from the traced boundary).
    pub run: bool,
}

/// The n × n (Δa × |ΔI|) safe-region map per defender by boundary tracing, every run through
/// `cache` (so it resumes and shares runs with the exhaustive map).
pub fn trace_map(
    fmu: &Fmu,
    cache: &Cache,
    defenders: &[DefenderMode],
    n: usize,
    s: &Settings,
) -> Result<Vec<MapCell>, SweepError> {
    let da = |i: usize| Channel::DeltaA.upper() * i as f64 / (n - 1) as f64;
    let di = |j: usize| -Channel::DeltaI.upper() * j as f64 / (n - 1) as f64;
    let mut cells = Vec::with_capacity(defenders.len() * n * n);
    // Keep the FMU's binary loaded between runs (see campaign::run_shard).
    let _keep_loaded = fmu.instantiate("map-keep-loaded", false)?;
    for &d in defenders {
        let stops = Mutex::new(HashMap::new());
        let region = boundary::trace(n, n, true, |i, j| {
            let p = cache.get(fmu, d, da(i), di(j), s)?;
            if let Ok(mut m) = stops.lock() {
                m.insert((i, j), p.model_stop);
            }
            Ok(p.safe)
        })?;
        if region.rows_fell_back {
            eprintln!("map ({}): the region is not monotone in Δa here; rows bisected independently", d);
        }
        let stops = stops.into_inner().unwrap_or_default();
        for i in 0..n {
            for j in 0..n {
                cells.push(MapCell {
                    defender: d,
                    delta_a: da(i),
                    delta_i: di(j),
                    safe: region.is_safe(i, j),
                    model_stop: stops.get(&(i, j)).copied().unwrap_or(false),
                    run: region.run[i * n + j],
                });
            }
        }
    }
    Ok(cells)
}
