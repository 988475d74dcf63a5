//! Our cell against PyBaMM's SPM (tests/reference/cell, committed traces; no Python needed).

use caev_core::battery::{CellParams, ElectrodeParams};
use caev_harness::verify::cell::{cell_case_dirs, check_case, shells_study, CellCase, STUDY_SHELLS};
use std::path::PathBuf;

fn cases() -> Vec<CellCase> {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference/cell"));
    cell_case_dirs(&root).unwrap().iter().map(|d| CellCase::load(d).unwrap()).collect()
}

/// The default cell agrees with PyBaMM on every profile (voltage, both surface concentrations,
/// cut-off time) within the committed tolerances.
#[test]
fn default_cell_agrees_with_pybamm() {
    let cases = cases();
    assert!(cases.len() >= 4, "CC discharge, CC charge, pulses, drive steps");
    assert!(cases.iter().filter(|c| c.provenance.cutoff_time_s.is_some()).count() >= 2);
    for case in &cases {
        for c in check_case(case, CellParams::default()).unwrap() {
            assert!(c.ok(), "{c}");
        }
    }
}

/// The committed tolerances are the study's result, still current: rerunning the study gives
/// the same numbers; the error against PyBaMM falls with every refinement of our shells
/// (converging to the independent solution, not to our own), and the RK4 time error at the
/// default step is far below the spatial tolerance.
#[test]
fn tolerances_are_the_measured_shells_study() {
    for case in cases() {
        let stored = case.tolerances().unwrap();
        let fresh = shells_study(&case).unwrap();
        assert_eq!(stored.shells, STUDY_SHELLS.to_vec());
        let studies = |t: &caev_harness::verify::cell::Tolerances| {
            let mut v = vec![t.voltage.clone(), t.cs_anode.clone(), t.cs_cathode.clone()];
            v.extend(t.cutoff_time.clone());
            v
        };
        for (s, f) in studies(&stored).iter().zip(studies(&fresh)) {
            let rel = (s.tolerance - f.tolerance).abs() / f.tolerance;
            assert!(rel < 1e-9, "{}: stored tolerance {} vs study {}", case.name, s.tolerance, f.tolerance);
            for w in f.error_vs_pybamm.windows(2) {
                assert!(
                    w[1] < w[0],
                    "{}: error vs PyBaMM must fall with M: {:?}",
                    case.name,
                    f.error_vs_pybamm
                );
            }
            assert!(f.observed_order >= 1.0);
        }
        for (k, e) in fresh.time_step_error.iter().enumerate() {
            let tol = studies(&fresh)[k].tolerance;
            assert!(*e < 0.05 * tol, "{}: time error {e} vs tolerance {tol}", case.name);
        }
    }
}

/// The comparison can fail: a cell with the anode diffusivity 20 % off, or the cathode's
/// exchange-current constant halved, is out of tolerance somewhere.
#[test]
fn a_wrong_cell_fails() {
    let cases = cases();
    let wrong = [
        CellParams {
            anode: ElectrodeParams {
                diffusivity: 1.2 * ElectrodeParams::RAMADASS_ANODE.diffusivity,
                ..ElectrodeParams::RAMADASS_ANODE
            },
            ..Default::default()
        },
        CellParams {
            cathode: ElectrodeParams {
                m_ref: 0.5 * ElectrodeParams::RAMADASS_CATHODE.m_ref,
                ..ElectrodeParams::RAMADASS_CATHODE
            },
            ..Default::default()
        },
    ];
    for params in wrong {
        let failed = cases.iter().flat_map(|c| check_case(c, params).unwrap()).filter(|c| !c.ok()).count();
        assert!(failed > 0, "{params:?} passed every check");
    }
}
