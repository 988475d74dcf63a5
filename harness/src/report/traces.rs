//! The recorded runs of the report: a run through the FMU by the cross-check master with the
//! outputs every 0.1 s, its metrics, and the figures' series and panels.

use super::Result;
use crate::importer::Fmu;
use crate::modes;
use crate::plots::{Panel, Series};
use crate::verify::crosscheck::{Opt, Table};
use crate::verify::master;
use caev_core::{param, DefenderMode};

/// The signals a report run records.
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

/// A column of a recorded run (empty when absent).
pub fn col<'a>(t: &'a Table, n: &str) -> &'a [f64] {
    t.column(n).unwrap_or(&[])
}

/// The metrics of a recorded run with standstill distance `dr`.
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

/// A run of `stop` seconds with constant attack inputs (Δa, ΔI) from t = 0 and `defender`
/// (none: the FMU's default).
pub fn run(fmu: &Fmu, defender: Option<DefenderMode>, da: f64, di: f64, stop: f64) -> Result<Table> {
    let inputs = Table::attack_inputs(&[[0.0, da, di], [stop, da, di]]);
    let start: Vec<(String, f64)> =
        defender.map(|d| modes::start(param!(defender.mode), d)).transpose()?.into_iter().collect();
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

/// One signal of a recorded run as a labelled series.
pub fn series(label: &str, t: &Table, name: &str) -> Series {
    Series { label: label.to_string(), t: t.time().to_vec(), y: col(t, name).to_vec() }
}

/// A panel of one signal over several labelled runs, shading below `shade`.
pub fn panel(ylabel: &str, runs: &[(String, Table)], name: &str, shade: Option<f64>) -> Panel {
    Panel {
        ylabel: ylabel.into(),
        series: runs.iter().map(|(l, t)| series(l, t, name)).collect(),
        shade_below: shade,
    }
}
