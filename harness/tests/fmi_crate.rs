//! The Rust `fmi` crate (rust-fmi 0.8, an importer nobody here wrote) imports the packed FMU,
//! instantiates it for Co-Simulation and runs paper Case 1 for 600 s.
//!
//! The FMU is `$CAEV_FMU` when set, otherwise this package's `caev pack` writes a fresh one.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;

fn fmu() -> PathBuf {
    if let Some(p) = std::env::var_os("CAEV_FMU") {
        return PathBuf::from(p);
    }
    let out = std::env::temp_dir().join(format!("caev-fmi-crate-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_caev"))
        .args(["pack", "--out"])
        .arg(&out)
        .status()
        .expect("running caev pack");
    assert!(status.success(), "caev pack failed");
    out.join("SecureCaev.fmu")
}

#[test]
fn rust_fmi_imports_and_runs_case1() {
    let import: Fmi2Import = fmi::import::from_path(fmu()).expect("import");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    let vr = |name: &str| {
        md.get_model_variables()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    };
    let (da, di, d, min_margin, v) =
        (vr("attack.delta_a"), vr("attack.delta_i"), vr("d"), vr("min_margin"), vr("voltage"));
    let mut cs = import.instantiate_cs("follower", false, true).expect("instantiate");
    assert_eq!(cs.get_version(), "2.0");
    cs.setup_experiment(None, 0.0, Some(600.0)).expect("setup");
    cs.enter_initialization_mode().expect("enter init");
    cs.set_real(&[da, di], &[10.0, -2.0]).expect("set inputs");
    cs.exit_initialization_mode().expect("exit init");
    let h = 0.01;
    for n in 0..60_000u32 {
        cs.do_step(n as f64 * h, h, true).expect("do_step");
    }
    let mut out = [0.0; 3];
    cs.get_real(&[d, min_margin, v], &mut out).expect("get_real");
    let [d, margin, volt] = out;
    assert!(d.is_finite() && volt > 2.8 && volt < 4.3, "d = {d}, V = {volt}");
    assert!(margin < 0.0, "Case 1 without defender enters d < d_r (min margin {margin})");
    assert!((cs.last_successful_time().expect("status") - 600.0).abs() < 1e-9);
    cs.terminate().expect("terminate");
}
