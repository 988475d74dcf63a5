//! The built shared library itself: `nm -D` shows exactly the 34 FMI 2.0 and the 75 FMI 3.0
//! functions, and loading it with `dlopen` gives a working FMU (the same numbers as the
//! in-process rlib).

mod common;

use secure_caev::fmi2::exports::EXPORTED;
use secure_caev::fmi2::*;
use std::collections::BTreeSet;
use std::ffi::{c_char, c_void, CString};
use std::path::PathBuf;

/// `target/<profile>/deps/libsecure_caev.so`, built with this test (cargo uplifts the cdylib
/// to `target/<profile>/` only for `cargo build`, so that copy may be stale).
fn cdylib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    let so = dir.join("libsecure_caev.so");
    assert!(so.exists(), "{} not built (cargo builds the cdylib with the tests)", so.display());
    so
}

#[test]
fn nm_shows_exactly_the_fmi2_and_fmi3_functions() {
    let out = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(cdylib())
        .output()
        .expect("nm (binutils) must be installed");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let defined: BTreeSet<&str> = text.lines().filter_map(|l| l.split_whitespace().nth(2)).collect();
    let want: BTreeSet<&str> = EXPORTED.iter().chain(secure_caev::fmi3::EXPORTED.iter()).copied().collect();
    assert_eq!(want.len(), 34 + 75);
    assert_eq!(defined, want, "exported dynamic symbols");
    for l in text.lines() {
        assert!(l.split_whitespace().nth(1) == Some("T"), "not a function: {l}");
    }
}

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    i32,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Setup = unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
type Free = unsafe extern "C" fn(fmi2Component);

#[test]
fn dlopen_and_run_gives_the_in_process_numbers() {
    let lib = unsafe { libloading::Library::new(cdylib()) }.unwrap();
    for name in EXPORTED {
        let sym: Result<libloading::Symbol<*const c_void>, _> = unsafe { lib.get(name.as_bytes()) };
        assert!(sym.is_ok(), "{name} missing");
    }
    unsafe {
        let inst: libloading::Symbol<Instantiate> = lib.get(b"fmi2Instantiate").unwrap();
        let setup: libloading::Symbol<Setup> = lib.get(b"fmi2SetupExperiment").unwrap();
        let enter: libloading::Symbol<Simple> = lib.get(b"fmi2EnterInitializationMode").unwrap();
        let exit: libloading::Symbol<Simple> = lib.get(b"fmi2ExitInitializationMode").unwrap();
        let set: libloading::Symbol<SetReal> = lib.get(b"fmi2SetReal").unwrap();
        let get: libloading::Symbol<GetReal> = lib.get(b"fmi2GetReal").unwrap();
        let step: libloading::Symbol<DoStep> = lib.get(b"fmi2DoStep").unwrap();
        let free: libloading::Symbol<Free> = lib.get(b"fmi2FreeInstance").unwrap();
        let log = common::Log::default();
        let cb = common::callbacks(&log);
        let name = CString::new("dl").unwrap();
        let guid = CString::new(secure_caev::guid()).unwrap();
        let c = inst(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null::<c_char>(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(enter(c), 0);
        let ins = [common::vr("attack.delta_a"), common::vr("attack.delta_i")];
        let vals = [10.0, -2.0];
        assert_eq!(set(c, ins.as_ptr(), 2, vals.as_ptr()), 0);
        assert_eq!(exit(c), 0);
        for n in 0..500 {
            assert_eq!(set(c, ins.as_ptr(), 2, vals.as_ptr()), 0);
            assert_eq!(step(c, n as f64 * 0.01, 0.01, 1), 0);
        }
        let vrs = common::output_vrs();
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(get(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()), 0);
        free(c);

        let f = common::Fmu::new("rlib");
        f.setup(0.0);
        f.enter();
        f.set_real("attack.delta_a", 10.0);
        f.set_real("attack.delta_i", -2.0);
        f.exit();
        for n in 0..500 {
            f.set_real("attack.delta_a", 10.0);
            f.set_real("attack.delta_i", -2.0);
            f.step(n as f64 * 0.01, 0.01);
        }
        let want = f.outputs();
        // Same source, possibly different optimisation of the two artifacts: equal to 1e-12.
        for (k, (a, b)) in out.iter().zip(&want).enumerate() {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "output {k}: {a} vs {b}");
        }
    }
}
