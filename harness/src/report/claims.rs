//! The report's claims section: which claims rest on agreement with a reference from outside
//! this code, checked when the report is written, and which only on this FMU's own runs.

use super::Result;
use crate::importer::Fmu;
use crate::verify::cell::{cell_case_dirs, check_case as cell_check, CellCase};
use crate::verify::closed_loop::check_case as loop_check;
use std::fmt::Write as _;
use std::path::Path;

/// The report's claims section: which claims rest on agreement with a reference from outside
/// our code (tests/reference: PyBaMM for the cell, the independent solver for the closed loop),
/// checked here, and which only on this FMU's own runs (regression goldens).
pub fn claims_markdown(fmu: &Fmu, references: &Path) -> Result<String> {
    let mut md = String::from("## Which claims rest on reference agreement\n\n");
    md += "Checked now against `tests/reference/` (traces from outside this code; the goldens in `tests/golden/` are \
           regression traces recorded from this FMU). Tolerances: each case's `tolerance.json`.\n\n";
    md += "| claim | rests on | agreement |\n|---|---|---|\n";
    let mut cell_rows = Vec::new();
    for dir in cell_case_dirs(&references.join("cell"))? {
        let case = CellCase::load(&dir)?;
        let checks = cell_check(&case, caev_core::battery::CellParams::default())?;
        let ok = checks.iter().all(|c| c.ok());
        let v = checks.iter().find(|c| c.quantity == "voltage");
        cell_rows.push(format!(
            "{} {}{}",
            case.name,
            if ok { "ok" } else { "FAIL" },
            v.map(|c| format!(" (max |ΔV| {:.1e} V ≤ {:.1e})", c.max_abs, c.tolerance)).unwrap_or_default()
        ));
    }
    writeln!(
        md,
        "| the cell (voltage, surface concentrations, cut-off time) is PyBaMM's SPM with Ramadass2004 | reference: PyBaMM | {} |",
        cell_rows.join("; ")
    )?;
    let loop_root = references.join("closed_loop");
    let agree = |case: &str| -> Result<String> {
        let checks = loop_check(fmu, &loop_root.join(case), &[])?;
        let ok = checks.iter().all(|c| c.ok());
        let d = checks.iter().find(|c| c.quantity == "d");
        Ok(format!(
            "{case} {}{}",
            if ok { "ok" } else { "FAIL" },
            d.map(|c| format!(" (max |Δd| {:.1e} m ≤ {:.1e})", c.max_abs, c.tolerance)).unwrap_or_default()
        ))
    };
    let rows: [(&str, &[&str]); 5] = [
        ("nominal e ≡ 0, r_v = r_b ≡ 0 on US06 (ideal power loop)", &["nominal_us06"]),
        (
            "Case 1 without a defender, with the baseline and with the oracle (table above)",
            &["case1_none", "case1_baseline", "case1_oracle"],
        ),
        ("the literal power loop (K_b = 0.1) lets the attack-free follower collide", &["literal_nominal"]),
        ("the oracle cancels a Δa ramp until it passes the action bound", &["ramp_delta_a"]),
        ("a sinusoidal ΔI shows in r_b and e at the attack's frequency", &["sine_delta_i"]),
    ];
    for (claim, cases) in rows {
        let parts: Vec<String> = cases.iter().map(|c| agree(c)).collect::<Result<_>>()?;
        writeln!(md, "| {claim} | reference: independent solver | {} |", parts.join("; "))?;
    }
    md += "| Case 1 and the generalisation runs with the PPO defender | regression only (the learned policy is not in the \
           independent solver) | — |\n";
    md += "| Case 2 thresholds and safe-region maps | this FMU's runs; the FMU agrees with the references above on the \
           step, ramp and sine cases, the thresholds themselves are not recomputed by the reference | indirect |\n\n";
    Ok(md)
}
