//! The FMU against the closed-loop references of the independent solver
//! (tests/reference/closed_loop, committed traces; no Python needed), and the kind labels of the
//! golden and reference folders.

use caev_harness::importer::Fmu;
use caev_harness::verify::closed_loop::{check_case, step_halving, LoopTolerances};
use caev_harness::verify::golden::case_dirs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// `$CAEV_FMU`, or one FMU packed by this test binary.
fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        if let Some(p) = std::env::var_os("CAEV_FMU") {
            return PathBuf::from(p);
        }
        let out = std::env::temp_dir().join(format!("caev-reference-{}", std::process::id()));
        let st = Command::new(env!("CARGO_BIN_EXE_caev")).args(["pack", "--out"]).arg(&out).status().unwrap();
        assert!(st.success(), "caev pack failed");
        out.join("SecureCaev.fmu")
    })
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference/closed_loop"))
}

fn stored(dir: &Path) -> LoopTolerances {
    serde_json::from_str(&std::fs::read_to_string(dir.join("tolerance.json")).unwrap()).unwrap()
}

/// The reference cases are all there, and the FMU agrees with every reference within the FMU's own
/// RK4 error (twice the step-halving estimate plus the reference's error) on every signal.
#[test]
fn fmu_agrees_with_the_independent_solver() {
    let fmu = Fmu::open(fmu()).unwrap();
    let dirs = case_dirs(&root()).unwrap();
    let names: Vec<String> = dirs.iter().map(|d| d.file_name().unwrap().to_string_lossy().into()).collect();
    for want in [
        "nominal_us06",
        "case1_none",
        "case1_baseline",
        "case1_oracle",
        "ramp_delta_a",
        "sine_delta_i",
        "literal_nominal",
    ] {
        assert!(names.iter().any(|n| n == want), "missing reference case {want}");
    }
    for dir in &dirs {
        for c in check_case(&fmu, dir, &[]).unwrap() {
            assert!(c.ok(), "{c}");
        }
    }
}

/// The stored tolerances are the measured step halving (rerun here: same numbers), the FMU
/// converges under step halving, and the agreement is not loose: the difference to the
/// reference is of the size of the RK4 error itself (the reference is the better solution).
#[test]
fn tolerances_are_the_measured_step_halving() {
    let fmu = Fmu::open(fmu()).unwrap();
    for dir in case_dirs(&root()).unwrap() {
        let (s, f) = (stored(&dir), step_halving(&fmu, &dir).unwrap());
        for (name, st) in &s.signals {
            let fr = &f.signals[name];
            assert!(
                (st.tolerance - fr.tolerance).abs() <= 1e-9 * fr.tolerance.max(1e-300),
                "{}: {name} stored {} vs measured {}",
                dir.display(),
                st.tolerance,
                fr.tolerance
            );
        }
        // The FMU converges as h → 0 (measured order ≥ 1). Before the plant limits the gap
        // converged at RK4's fourth order; with the brake hold and BMS window the measured order is
        // 1…3.9 (docs/SPEC.md §16, findings).
        let d = &f.signals["d"];
        assert!(d.observed_order > 0.9, "{}: d converges at order {}", dir.display(), d.observed_order);
        let checks = check_case(&fmu, &dir, &[]).unwrap();
        let dd = checks.iter().find(|c| c.quantity == "d").unwrap();
        assert!(
            dd.max_abs > 0.2 * d.rk4_error,
            "{}: |FMU − ref| {} ≪ RK4 error {}",
            dir.display(),
            dd.max_abs,
            d.rk4_error
        );
    }
}

/// The comparison can fail: a powertrain lag 1 % off, or the FMU at four times its internal step,
/// is outside the tolerance.
#[test]
fn a_wrong_fmu_fails() {
    let fmu = Fmu::open(fmu()).unwrap();
    let dir = root().join("case1_baseline");
    for extra in [vec![("vehicle.tau".to_string(), 0.606)], vec![("solver.internal_step".to_string(), 0.04)]]
    {
        let failed = check_case(&fmu, &dir, &extra).unwrap().iter().filter(|c| !c.ok()).count();
        assert!(failed > 0, "{extra:?} passed every check");
    }
}

/// Every golden folder says it is a regression trace, every reference folder that it is a
/// reference with its source.
#[test]
fn folders_say_what_they_are() {
    let golden = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/golden"));
    for dir in case_dirs(&golden).unwrap() {
        let r = std::fs::read_to_string(dir.join("README.md")).unwrap();
        assert!(r.contains("**Kind: regression**"), "{}", dir.display());
    }
    for dir in case_dirs(&root()).unwrap() {
        let r = std::fs::read_to_string(dir.join("README.md")).unwrap();
        assert!(r.contains("**Kind: reference**") && r.contains("closed_loop.py"), "{}", dir.display());
    }
    let cells = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference/cell"));
    let readme = std::fs::read_to_string(cells.join("../README.md")).unwrap();
    assert!(readme.contains("**Kind: reference**") && readme.contains("PyBaMM"));
}

/// The reproduce report's claims section checks the references now and says which claims rest on
/// them and which only on regression.
#[test]
fn report_says_which_claims_rest_on_references() {
    let fmu = Fmu::open(fmu()).unwrap();
    let refs = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference"));
    let md = caev_harness::report::claims::claims_markdown(&fmu, &refs).unwrap();
    assert!(md.contains("reference: PyBaMM") && md.contains("reference: independent solver"));
    assert!(md.contains("regression only"), "{md}");
    for case in [
        "nominal_us06",
        "case1_none",
        "case1_baseline",
        "case1_oracle",
        "literal_nominal",
        "ramp_delta_a",
        "sine_delta_i",
    ] {
        assert!(md.contains(&format!("{case} ok")), "{case}: {md}");
    }
    assert!(!md.contains("FAIL"), "{md}");
}
