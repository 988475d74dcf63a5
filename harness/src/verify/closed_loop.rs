//! Closed-loop reference traces from an independent solver (`tests/reference/closed_loop/<case>/`).
//!
//! The traces come from `tests/reference/closed_loop.py` (the plant and residual generators
//! written again from the spec in Python, integrated by an adaptive solver at tight tolerance);
//! they use the FMI cross-check layout, so the FMU runs them exactly like the golden cases
//! ([`super::master::simulate`]). The tolerance is the FMU's own time-integration error at its
//! default internal step, measured by step halving (h, h/2, h/4: observed order and the
//! Richardson estimate of the error at h), plus the reference's own error (its run at a looser
//! tolerance, from `provenance.json`), times a safety factor; [`convergence`] writes it to
//! `tolerance.json` next to the traces.

use super::crosscheck::Table;
use super::golden::{case_dirs, Golden};
use super::master::simulate;
use super::reference::{json, Check, ReferenceError, Result, Source};
use crate::error::At;
use crate::importer::Fmu;
use caev_core::{param, Params};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The FMU's default internal RK4 step [s] (parameter `solver.internal_step`).
pub fn internal_step() -> f64 {
    Params::default().solver.internal_step
}
/// Tolerance = SAFETY × (RK4 error at the default step + the reference's own error).
pub const SAFETY: f64 = 2.0;

#[derive(Debug, Clone, Deserialize)]
struct OwnError {
    max_abs: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Deserialize)]
struct Provenance {
    own_error: OwnError,
}

/// The study of one signal.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SignalStudy {
    /// max |y(h) − y(h/2)| and max |y(h/2) − y(h/4)|.
    pub step_halving: [f64; 2],
    /// log2 of their ratio, bounded to [1, 4] (RK4's 4 where the error is the integrator's).
    pub observed_order: f64,
    /// The FMU's error at h: max |y(h) − y(h/2)| / (1 − 2^−p).
    pub rk4_error: f64,
    /// The reference's own error bound (provenance.json).
    pub reference_error: f64,
    /// SAFETY × (rk4_error + reference_error).
    pub tolerance: f64,
}

/// `tolerance.json` of one closed-loop case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LoopTolerances {
    pub how: String,
    pub command: String,
    pub internal_step: f64,
    pub safety_factor: f64,
    pub signals: BTreeMap<String, SignalStudy>,
}

fn max_abs(a: &Table, b: &Table, name: &str) -> Result<f64> {
    let (Some(x), Some(y)) = (a.column(name), b.column(name)) else {
        return Err(ReferenceError::Case(format!("signal `{name}` missing")));
    };
    if x.len() != y.len() {
        return Err(ReferenceError::Case(format!("`{name}`: {} samples against {}", x.len(), y.len())));
    }
    Ok(x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, |m, d| {
        if d.is_nan() {
            f64::INFINITY
        } else {
            m.max(d)
        }
    }))
}

fn run(fmu: &Fmu, g: &Golden, h: f64) -> Result<Table> {
    let mut start = g.start.clone();
    start.retain(|(n, _)| n != param!(solver.internal_step));
    start.push((param!(solver.internal_step).into(), h));
    let signals: Vec<&str> = g.reference.names[1..].iter().map(String::as_str).collect();
    Ok(simulate(fmu, &start, &g.inputs, &g.opt, &signals)?)
}

fn provenance(dir: &Path) -> Result<Provenance> {
    let p = dir.join("provenance.json");
    let text = std::fs::read_to_string(&p).at(&p, "cannot read")?;
    serde_json::from_str(&text).map_err(json(&p, "no own_error.max_abs"))
}

/// Step halving of the FMU on one case (nothing written).
pub fn step_halving(fmu: &Fmu, dir: &Path) -> Result<LoopTolerances> {
    let g = Golden::load(dir)?;
    let prov = provenance(dir)?;
    let runs: Vec<Table> =
        [1.0, 0.5, 0.25].iter().map(|f| run(fmu, &g, f * internal_step())).collect::<Result<_>>()?;
    let mut signals = BTreeMap::new();
    for name in &g.reference.names[1..] {
        let d1 = max_abs(&runs[0], &runs[1], name)?;
        let d2 = max_abs(&runs[1], &runs[2], name)?;
        let ratio = d1 / d2;
        let p = if ratio.is_finite() && ratio > 0.0 { ratio.log2().clamp(1.0, 4.0) } else { 1.0 };
        let rk4 = d1 / (1.0 - 2f64.powf(-p));
        let own =
            *prov.own_error.max_abs.get(name).ok_or_else(|| {
                ReferenceError::Case(format!("{}: no own error for `{name}`", dir.display()))
            })?;
        signals.insert(
            name.clone(),
            SignalStudy {
                step_halving: [d1, d2],
                observed_order: p,
                rk4_error: rk4,
                reference_error: own,
                tolerance: SAFETY * (rk4 + own),
            },
        );
    }
    Ok(LoopTolerances {
        how: format!(
            "the FMU at internal steps h, h/2, h/4 (h = {} s); order p from the two differences; RK4 error at h \
             = max|y(h) − y(h/2)|/(1 − 2^−p); tolerance = {SAFETY} × (that + the reference's own error)",
            internal_step()
        ),
        command: "caev verify --loop --convergence".into(),
        internal_step: internal_step(),
        safety_factor: SAFETY,
        signals,
    })
}

/// Step halving for one case, written to `tolerance.json`.
pub fn convergence(fmu: &Fmu, dir: &Path) -> Result<LoopTolerances> {
    let t = step_halving(fmu, dir)?;
    let p = dir.join("tolerance.json");
    let text = serde_json::to_string_pretty(&t).expect("tolerances serialise");
    std::fs::write(&p, text + "\n").at(&p, "write failed")?;
    Ok(t)
}

/// The FMU (with extra start values `extra`, e.g. a deliberately wrong parameter) against one
/// case's reference under its stored tolerances.
pub fn check_case(fmu: &Fmu, dir: &Path, extra: &[(String, f64)]) -> Result<Vec<Check>> {
    let mut g = Golden::load(dir)?;
    let tp = dir.join("tolerance.json");
    let text = std::fs::read_to_string(&tp)
        .at(&tp, "cannot read (write it with `caev verify --loop --convergence`)")?;
    let tol: LoopTolerances = serde_json::from_str(&text).map_err(json(&tp, "not a tolerance file"))?;
    g.start.extend(extra.iter().cloned());
    // An internal step among the extras replaces the default one.
    let h = extra
        .iter()
        .rev()
        .find(|(n, _)| n == param!(solver.internal_step))
        .map_or(internal_step(), |(_, v)| *v);
    let ours = run(fmu, &g, h)?;
    let case = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let mut out = Vec::new();
    for name in &g.reference.names[1..] {
        let t = tol
            .signals
            .get(name)
            .ok_or_else(|| ReferenceError::Case(format!("{}: no tolerance for `{name}`", tp.display())))?;
        out.push(Check {
            source: Source::ClosedLoop,
            case: case.clone(),
            quantity: name.clone(),
            max_abs: max_abs(&ours, &g.reference, name)?,
            tolerance: t.tolerance,
        });
    }
    Ok(out)
}

/// `caev verify --loop`: the FMU against every closed-loop reference; false if any signal is out
/// of tolerance. With `study`, first redo the step halving and rewrite each `tolerance.json`.
pub fn verify_loop(fmu_path: &Path, root: &Path, study: bool) -> Result<bool> {
    let fmu = Fmu::open(fmu_path)?;
    let mut all_ok = true;
    println!("closed-loop references (source: independent solver tests/reference/closed_loop.py; tolerance: the FMU's RK4 error by step halving)");
    for dir in case_dirs(root)? {
        if study {
            let t = convergence(&fmu, &dir)?;
            let worst = t.signals.iter().max_by(|a, b| (a.1.rk4_error).total_cmp(&b.1.rk4_error));
            if let Some((n, s)) = worst {
                println!(
                    "{:<18} step halving: largest RK4 error {n} {:.2e} (order {:.2})",
                    dir.file_name().unwrap_or_default().to_string_lossy(),
                    s.rk4_error,
                    s.observed_order
                );
            }
        }
        let checks = check_case(&fmu, &dir, &[])?;
        let case_ok = checks.iter().all(Check::ok);
        for c in &checks {
            if !c.ok() || study {
                println!("{c}");
            }
        }
        all_ok &= case_ok;
        if case_ok && !study {
            println!(
                "{:<18} all signals within tolerance (reference)",
                dir.file_name().unwrap_or_default().to_string_lossy()
            );
        }
    }
    println!(
        "{}",
        if all_ok {
            "verify --loop: the FMU agrees with every closed-loop reference"
        } else {
            "verify --loop: FAILED"
        }
    );
    Ok(all_ok)
}
