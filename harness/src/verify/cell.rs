//! Cell reference traces from outside our code: PyBaMM's SPM (`tests/reference/cell/<case>/`).
//!
//! Each case folder holds `current.csv` (the profile, linear interpolation), `pybamm.csv` (time,
//! current, voltage, cs_anode, cs_cathode from `tests/reference/pybamm_cell.py`),
//! `provenance.json` (PyBaMM's version, options, mesh, tolerances and its own mesh error) and
//! `tolerance.json`, written by [`convergence`]: our shells study (M = 8, 16, 32, 64 against the
//! reference, the observed order, the error estimate at the default M) plus PyBaMM's mesh error,
//! times a safety factor. [`verify_cells`] runs our cell (default parameters, the same initial
//! state as PyBaMM's `Ramadass2004`) on every profile and compares voltage, both surface
//! concentrations and the cut-off time with those tolerances. No Python is needed to compare.

use super::crosscheck::Table;
use super::reference::{json, Check, ReferenceError, Result, Source};
use crate::error::At;
use caev_core::battery::{Cell, CellParams, CellRun, CellRunEnd, CurrentProfile};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The compared signals (columns of `pybamm.csv`).
pub const CELL_SIGNALS: [&str; 3] = ["voltage", "cs_anode", "cs_cathode"];
/// Shells of the convergence study (`MAX_SHELLS` = 64 is the finest the cell holds).
pub const STUDY_SHELLS: [usize; 4] = [8, 16, 32, 64];
/// Internal RK4 step of the cell runs [s] (`caev battery`'s default; its time error is far below
/// the spatial one, see the study's `time_step_error`).
pub const CELL_DT: f64 = 0.1;
/// Tolerance = SAFETY × (our discretisation error at the default M + PyBaMM's mesh error).
pub const SAFETY: f64 = 2.0;

/// What `provenance.json` says that the comparison needs.
#[derive(Debug, Clone, Deserialize)]
pub struct Provenance {
    pub pybamm: String,
    pub stops_at_cutoff: bool,
    pub cutoff_time_s: Option<f64>,
    pub mesh_error: MeshError,
}

/// PyBaMM's own mesh error (fine against coarse mesh).
#[derive(Debug, Clone, Deserialize)]
pub struct MeshError {
    #[serde(rename = "voltage_V")]
    pub voltage: f64,
    #[serde(rename = "cs_anode_mol_m3")]
    pub cs_anode: f64,
    #[serde(rename = "cs_cathode_mol_m3")]
    pub cs_cathode: f64,
    pub cutoff_time_s: Option<f64>,
}

impl MeshError {
    fn of(&self, signal: &str) -> f64 {
        match signal {
            "voltage" => self.voltage,
            "cs_anode" => self.cs_anode,
            _ => self.cs_cathode,
        }
    }
}

/// One quantity of the shells study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Study {
    /// max |ours(M) − PyBaMM| for M in [`STUDY_SHELLS`].
    pub error_vs_pybamm: Vec<f64>,
    /// max |ours(M) − ours(64)| for M = 8, 16, 32.
    pub difference_to_finest: Vec<f64>,
    /// Observed order p = log2(‖y16 − y32‖ / ‖y32 − y64‖), bounded to [1, 4].
    pub observed_order: f64,
    /// Our error at the default M: ‖y_M − y_64‖ / (1 − (M/64)^p).
    pub error_at_default: f64,
    /// PyBaMM's mesh error (from provenance.json).
    pub pybamm_mesh_error: f64,
    /// SAFETY × (error_at_default + pybamm_mesh_error).
    pub tolerance: f64,
}

/// `tolerance.json`: the study per signal and for the cut-off time.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tolerances {
    pub how: String,
    pub command: String,
    pub shells: Vec<usize>,
    pub default_shells: usize,
    pub dt_s: f64,
    pub safety_factor: f64,
    /// max |ours(M, dt) − ours(M, dt/2)| per signal (voltage, cs_anode, cs_cathode) at the
    /// default M: the RK4 time error, to be far below the tolerances.
    pub time_step_error: [f64; 3],
    pub voltage: Study,
    pub cs_anode: Study,
    pub cs_cathode: Study,
    pub cutoff_time: Option<Study>,
}

impl Tolerances {
    fn of(&self, signal: &str) -> &Study {
        match signal {
            "voltage" => &self.voltage,
            "cs_anode" => &self.cs_anode,
            _ => &self.cs_cathode,
        }
    }
}

/// One reference case as stored.
pub struct CellCase {
    pub name: String,
    pub dir: PathBuf,
    pub profile: CurrentProfile,
    pub reference: Table,
    pub provenance: Provenance,
}

impl CellCase {
    pub fn load(dir: &Path) -> Result<CellCase> {
        let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let cur = dir.join("current.csv");
        let text = std::fs::read_to_string(&cur).at(&cur, "cannot read")?;
        let profile = CurrentProfile::parse(&text, &cur.display().to_string())?;
        let reference = Table::read(&dir.join("pybamm.csv"))?;
        for s in CELL_SIGNALS {
            if reference.column(s).is_none() {
                return Err(ReferenceError::Case(format!(
                    "{}: no column `{s}`",
                    dir.join("pybamm.csv").display()
                )));
            }
        }
        let pp = dir.join("provenance.json");
        let provenance: Provenance =
            serde_json::from_str(&std::fs::read_to_string(&pp).at(&pp, "cannot read")?)
                .map_err(json(&pp, "not a provenance file"))?;
        Ok(CellCase { name, dir: dir.to_path_buf(), profile, reference, provenance })
    }

    fn tolerances_path(&self) -> PathBuf {
        self.dir.join("tolerance.json")
    }

    pub fn tolerances(&self) -> Result<Tolerances> {
        let p = self.tolerances_path();
        let text = std::fs::read_to_string(&p)
            .at(&p, "cannot read (write it with `caev verify --battery --convergence`)")?;
        serde_json::from_str(&text).map_err(json(&p, "not a tolerance file"))
    }
}

/// Our cell's trace at the reference's sample times: (samples [t, V, cs_n, cs_p], cut-off time).
pub struct CellTrace {
    pub rows: Vec<[f64; 4]>,
    pub cutoff: Option<f64>,
}

/// Run our cell (`params`) on `case`'s profile with step `dt`, sampled at the reference's times;
/// stops at the cut-off when the reference does.
pub fn run_cell(case: &CellCase, params: CellParams, dt: f64) -> Result<CellTrace> {
    let cell = Cell::new(params)?;
    let mut run = CellRun::new(cell);
    let stop = case.provenance.stops_at_cutoff;
    let mut rows = Vec::with_capacity(case.reference.rows());
    let mut cutoff = None;
    for &t in case.reference.time() {
        if t > run.t {
            match run.run(&case.profile, t, dt, 0, stop, |_| {})? {
                CellRunEnd::CutOff { time, .. } => {
                    cutoff = Some(time);
                    break;
                }
                CellRunEnd::Completed { .. } => {}
            }
        }
        let s = run.sample(case.profile.at(run.t))?;
        rows.push([t, s.voltage, s.cs_anode, s.cs_cathode]);
    }
    if stop && cutoff.is_none() {
        // The reference's last sample is its cut-off: ours lies a little further on.
        let t_end = case.profile.end().max(run.t + 1.0);
        if let CellRunEnd::CutOff { time, .. } = run.run(&case.profile, t_end, dt, 0, true, |_| {})? {
            cutoff = Some(time);
        }
    }
    Ok(CellTrace { rows, cutoff })
}

/// max |ours − reference| per signal over the common samples.
fn max_diff(a: &CellTrace, b: &[[f64; 4]]) -> [f64; 3] {
    let mut out = [0.0f64; 3];
    for (x, y) in a.rows.iter().zip(b) {
        for k in 0..3 {
            let d = (x[k + 1] - y[k + 1]).abs();
            out[k] = if d.is_nan() { f64::INFINITY } else { out[k].max(d) };
        }
    }
    out
}

fn reference_rows(case: &CellCase) -> Vec<[f64; 4]> {
    let cols: Vec<&[f64]> =
        CELL_SIGNALS.iter().map(|s| case.reference.column(s).expect("checked at load")).collect();
    case.reference.time().iter().enumerate().map(|(i, &t)| [t, cols[0][i], cols[1][i], cols[2][i]]).collect()
}

fn study(diffs_ref: Vec<f64>, diffs_fine: Vec<f64>, default_diff: f64, m: usize, mesh: f64) -> Study {
    let finest = *STUDY_SHELLS.last().expect("non-empty") as f64;
    let ratio = diffs_fine[1] / diffs_fine[2];
    let p = if ratio.is_finite() && ratio > 0.0 { ratio.log2().clamp(1.0, 4.0) } else { 1.0 };
    let e = default_diff / (1.0 - (m as f64 / finest).powf(p));
    Study {
        error_vs_pybamm: diffs_ref,
        difference_to_finest: diffs_fine,
        observed_order: p,
        error_at_default: e,
        pybamm_mesh_error: mesh,
        tolerance: SAFETY * (e + mesh),
    }
}

/// The shells study for one case: writes `tolerance.json` next to the traces and returns it.
pub fn convergence(case: &CellCase) -> Result<Tolerances> {
    let tol = shells_study(case)?;
    let p = case.tolerances_path();
    let text = serde_json::to_string_pretty(&tol).expect("tolerances serialise");
    std::fs::write(&p, text + "\n").at(&p, "write failed")?;
    Ok(tol)
}

/// The shells study for one case (nothing written).
pub fn shells_study(case: &CellCase) -> Result<Tolerances> {
    let reference = reference_rows(case);
    let default_m = CellParams::default().shells;
    let runs: Vec<CellTrace> = STUDY_SHELLS
        .iter()
        .map(|&m| run_cell(case, CellParams { shells: m, ..Default::default() }, CELL_DT))
        .collect::<Result<_>>()?;
    let at_default = run_cell(case, CellParams::default(), CELL_DT)?;
    let half_dt = run_cell(case, CellParams::default(), 0.5 * CELL_DT)?;
    let finest = runs.last().expect("non-empty");
    let vs_ref: Vec<[f64; 3]> = runs.iter().map(|r| max_diff(r, &reference)).collect();
    let vs_fine: Vec<[f64; 3]> = runs[..runs.len() - 1].iter().map(|r| max_diff(r, &finest.rows)).collect();
    let default_fine = max_diff(&at_default, &finest.rows);
    let time_err = max_diff(&at_default, &half_dt.rows);
    let mesh = &case.provenance.mesh_error;
    let sig = |k: usize| {
        study(
            vs_ref.iter().map(|d| d[k]).collect(),
            vs_fine.iter().map(|d| d[k]).collect(),
            default_fine[k],
            default_m,
            mesh.of(CELL_SIGNALS[k]),
        )
    };
    let cutoff_time = match (case.provenance.cutoff_time_s, mesh.cutoff_time_s) {
        (Some(t_ref), Some(t_mesh)) => {
            let cut = |r: &CellTrace| r.cutoff.map(|c| c - t_ref).unwrap_or(f64::INFINITY).abs();
            let fine_cut = finest.cutoff.unwrap_or(f64::NAN);
            let to_fine = |r: &CellTrace| (r.cutoff.unwrap_or(f64::INFINITY) - fine_cut).abs();
            Some(study(
                runs.iter().map(cut).collect(),
                runs[..runs.len() - 1].iter().map(to_fine).collect(),
                to_fine(&at_default),
                default_m,
                t_mesh,
            ))
        }
        _ => None,
    };
    let tol = Tolerances {
        how: format!(
            "our cell (default parameters) at M = {STUDY_SHELLS:?} shells against PyBaMM; observed order from M = 16, 32, 64; \
             error at the default M = {default_m} by Richardson against M = 64; tolerance = {SAFETY} × (that error + \
             PyBaMM's mesh error from provenance.json)"
        ),
        command: "caev verify --battery --convergence".into(),
        shells: STUDY_SHELLS.to_vec(),
        default_shells: default_m,
        dt_s: CELL_DT,
        safety_factor: SAFETY,
        time_step_error: time_err,
        voltage: sig(0),
        cs_anode: sig(1),
        cs_cathode: sig(2),
        cutoff_time,
    };
    Ok(tol)
}

/// Compare our cell (`params`) with one case's PyBaMM trace under its stored tolerances.
pub fn check_case(case: &CellCase, params: CellParams) -> Result<Vec<Check>> {
    let tol = case.tolerances()?;
    let ours = run_cell(case, params, CELL_DT)?;
    let d = max_diff(&ours, &reference_rows(case));
    let mut checks: Vec<Check> = CELL_SIGNALS
        .iter()
        .enumerate()
        .map(|(k, s)| Check {
            source: Source::Cell,
            case: case.name.clone(),
            quantity: s.to_string(),
            max_abs: d[k],
            tolerance: tol.of(s).tolerance,
        })
        .collect();
    // Every reference sample must have been reached (an early cut-off is a failure).
    let missing =
        reference_rows(case).len().saturating_sub(ours.rows.len() + usize::from(ours.cutoff.is_some()));
    if missing > 0 {
        checks.push(Check {
            source: Source::Cell,
            case: case.name.clone(),
            quantity: "samples".into(),
            max_abs: missing as f64,
            tolerance: 0.0,
        });
    }
    if let (Some(t_ref), Some(study)) = (case.provenance.cutoff_time_s, &tol.cutoff_time) {
        checks.push(Check {
            source: Source::Cell,
            case: case.name.clone(),
            quantity: "cutoff_time".into(),
            max_abs: ours.cutoff.map(|c| (c - t_ref).abs()).unwrap_or(f64::INFINITY),
            tolerance: study.tolerance,
        });
    }
    Ok(checks)
}

/// The case folders under `root` (those with a `pybamm.csv`), sorted.
pub fn cell_case_dirs(root: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .at(root, "cannot list the cell references")?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("pybamm.csv").is_file())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(ReferenceError::Case(format!(
            "{}: no cell reference cases (folders with pybamm.csv)",
            root.display()
        )));
    }
    Ok(dirs)
}

/// `caev verify --battery`: every cell reference case; false if any quantity is out of tolerance.
/// With `study`, first rerun the shells study and rewrite each `tolerance.json`.
pub fn verify_cells(root: &Path, study: bool) -> Result<bool> {
    let mut all_ok = true;
    println!("cell references (source: PyBaMM SPM, Ramadass2004; tolerances from the shells study in tolerance.json)");
    for dir in cell_case_dirs(root)? {
        let case = CellCase::load(&dir)?;
        if study {
            let t = convergence(&case)?;
            println!(
                "{:<18} study: voltage error at M = {} ≈ {:.2e} V (order {:.2}), PyBaMM mesh {:.2e} V -> tolerance {:.2e} V",
                case.name, t.default_shells, t.voltage.error_at_default, t.voltage.observed_order, t.voltage.pybamm_mesh_error,
                t.voltage.tolerance
            );
        }
        for c in check_case(&case, CellParams::default())? {
            println!("{c}");
            all_ok &= c.ok();
        }
    }
    println!(
        "{}",
        if all_ok {
            "verify --battery: all cell references agree (reference)"
        } else {
            "verify --battery: FAILED"
        }
    );
    Ok(all_ok)
}
