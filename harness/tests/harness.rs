//! The verification harness end to end: goldens through the FMU, the importer's refusals, bad
//! cross-check files, and the sweeps (physics of the thresholds, resume after interruption).

use caev_core::DefenderMode;
use caev_harness::importer::{Fmu, ImportError, REQUIRED_SYMBOLS};
use caev_harness::run::Criterion;
use caev_harness::sweep::{self, Channel, Settings};
use caev_harness::verify::crosscheck::Table;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{caev, fmu, tmp};

fn golden_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/golden"))
}

/// The regression test: every golden case through the FMU passes both comparison rules.
#[test]
fn goldens_pass_through_the_fmu() {
    let refs = golden_root().join("../reference");
    let out = caev()
        .arg("verify")
        .arg(fmu())
        .arg("--golden")
        .arg(golden_root())
        .arg("--references")
        .arg(refs)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("verify: all regression cases pass"));
    assert!(text.contains("kind: REGRESSION") && text.contains("reference: cell vs PyBaMM pass"), "{text}");
    assert!(text.lines().filter(|l| l.contains("strict ok")).count() >= 8 * 15, "{text}");
}

/// A golden that no longer matches fails verify, with the signal named.
#[test]
fn verify_fails_on_a_perturbed_reference() {
    let root = tmp("perturbed");
    let case = root.join("case1_oracle");
    std::fs::create_dir_all(&case).unwrap();
    for f in ["SecureCaev_in.csv", "SecureCaev_ref.opt", "start_values.json"] {
        std::fs::copy(golden_root().join("case1_oracle").join(f), case.join(f)).unwrap();
    }
    let mut t = Table::read(&golden_root().join("case1_oracle/SecureCaev_ref.csv")).unwrap();
    let k = t.names.iter().position(|n| n == "voltage").unwrap();
    for v in t.cols[k].iter_mut().skip(1000) {
        *v += 1e-6;
    }
    t.write(&case.join("SecureCaev_ref.csv")).unwrap();
    let out = caev().arg("verify").arg(fmu()).arg("--golden").arg(&root).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    let row = text.lines().find(|l| l.contains("voltage")).unwrap();
    assert!(row.contains("strict FAIL") && row.contains("band   0.0 % out ok"), "{row}");
}

#[test]
fn malformed_inputs_name_file_line_and_variable() {
    let root = tmp("badin");
    let case = root.join("c");
    std::fs::create_dir_all(&case).unwrap();
    for f in ["SecureCaev_ref.csv", "SecureCaev_ref.opt"] {
        std::fs::copy(golden_root().join("nominal_us06").join(f), case.join(f)).unwrap();
    }
    let run = |input: &str| {
        std::fs::write(case.join("SecureCaev_in.csv"), input).unwrap();
        let out = caev().arg("verify").arg(fmu()).arg("--golden").arg(&root).output().unwrap();
        assert!(!out.status.success());
        format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
    };
    let msg = run("time,\"\"\n0,0\n");
    assert!(msg.contains("SecureCaev_in.csv:1") && msg.contains("variable name"), "{msg}");
    let msg = run("\"time\",\"attack.delta_a\"\n0,0\n5,1\n4,1\n");
    assert!(msg.contains("SecureCaev_in.csv:4") && msg.contains("time"), "{msg}");
    let msg = run("\"time\",\"attack.delta_a\"\n0,0\n5,NaN\n");
    assert!(msg.contains("SecureCaev_in.csv:3") && msg.contains("not finite"), "{msg}");
    let msg = run("\"time\",\"attack.delta_x\"\n0,0\n600,0\n");
    assert!(msg.contains("unknown variable `attack.delta_x`"), "{msg}");
}

fn write_zip(path: &Path, files: &[(&str, &[u8])]) {
    let f = std::fs::File::create(path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    for (name, data) in files {
        z.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
        z.write_all(data).unwrap();
    }
    z.finish().unwrap();
}

fn read_member(fmu: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut f = z.by_name(name).unwrap();
    let mut v = Vec::new();
    std::io::Read::read_to_end(&mut f, &mut v).unwrap();
    v
}

#[test]
fn importer_refuses_broken_fmus_with_named_errors() {
    let dir = tmp("broken");
    let md = read_member(fmu(), "modelDescription.xml");
    let so = read_member(fmu(), "binaries/linux64/SecureCaev.so");

    let corrupt = dir.join("corrupt.fmu");
    std::fs::write(&corrupt, b"PK\x03\x04 this is not a zip").unwrap();
    let e = Fmu::open(&corrupt).unwrap_err();
    assert!(matches!(e, ImportError::Archive { .. }) && e.to_string().contains("corrupt.fmu"), "{e}");

    let missing = dir.join("nope.fmu");
    assert!(matches!(Fmu::open(&missing).unwrap_err(), ImportError::Io { .. }));

    let v3 = dir.join("v3.fmu");
    let md3 = String::from_utf8_lossy(&md).replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
    write_zip(&v3, &[("modelDescription.xml", md3.as_bytes())]);
    let e = Fmu::open(&v3).unwrap_err();
    assert!(e.to_string().contains("FMI version 3.0"), "{e}");

    let win = dir.join("win.fmu");
    write_zip(&win, &[("modelDescription.xml", &md), ("binaries/win64/SecureCaev.dll", b"MZ")]);
    let e = Fmu::open(&win).unwrap_err();
    assert!(
        matches!(e, ImportError::Platform { .. }) && e.to_string().contains("binaries/win64/SecureCaev.dll"),
        "{e}"
    );

    // A binary lacking fmi2DoStep (built here from C with every other symbol).
    let src = dir.join("lib.c");
    let body: String = REQUIRED_SYMBOLS
        .iter()
        .filter(|s| **s != "fmi2DoStep")
        .map(|s| format!("int {s}(void) {{ return 3; }}\n"))
        .collect();
    std::fs::write(&src, body).unwrap();
    let lib = dir.join("SecureCaev.so");
    let st = Command::new("cc").args(["-shared", "-fPIC", "-o"]).arg(&lib).arg(&src).status().expect("cc");
    assert!(st.success());
    let nosym = dir.join("nosym.fmu");
    write_zip(
        &nosym,
        &[("modelDescription.xml", &md), ("binaries/linux64/SecureCaev.so", &std::fs::read(&lib).unwrap())],
    );
    let e = Fmu::open(&nosym).unwrap_err();
    assert!(e.to_string().contains("does not export `fmi2DoStep`"), "{e}");

    // The genuine FMU opens, and the same bytes repacked still do.
    let ok = dir.join("ok.fmu");
    write_zip(&ok, &[("modelDescription.xml", &md), ("binaries/linux64/SecureCaev.so", &so)]);
    let f = Fmu::open(&ok).unwrap();
    assert_eq!(f.model_identifier, "SecureCaev");
    let e = f.variable("no.such").unwrap_err();
    assert!(e.to_string().contains("unknown variable `no.such`"));
}

/// Failures inside the FMU come back typed, naming the function and the status; the instance
/// is freed on every path (10³ instantiate/fail/drop cycles).
#[test]
fn importer_reports_statuses_and_frees_instances() {
    let f = Fmu::open(fmu()).unwrap();
    for _ in 0..1000 {
        let mut s = f.instantiate("x", false).unwrap();
        let e = s.set("cacc.h", -1.0).unwrap_err();
        assert!(matches!(e, ImportError::Call { function: "fmi2SetReal", .. }), "{e}");
        assert!(e.to_string().contains("cacc.h"));
    }
    let mut s = f.instantiate("y", false).unwrap();
    s.initialize(0.0, Some(10.0), |_| Ok(())).unwrap();
    let e = s.do_step_at(0.0, -0.01).unwrap_err();
    assert!(e.to_string().contains("fmi2DoStep returned fmi2Error"), "{e}");
}

/// Thresholds with physical meaning: the oracle cancels Δa exactly up to the 10 m/s² bound;
/// at speed it cancels |ΔI| up to 10κ/V (V between 3.95 and 4.10 V here); with the collision
/// criterion the two limits are the same net disturbance (ratio V/κ).
#[test]
fn sweep_thresholds_have_the_physics() {
    let out = tmp("sweep");
    let s = Settings::default();
    let (th, pts) = sweep::sweep_1d(fmu(), &out, &[DefenderMode::Oracle], &[Channel::DeltaA], &s).unwrap();
    assert!((th[0].value - 10.0).abs() <= 0.01, "{:?}", th[0]);
    assert_eq!(pts.len(), 6);
    assert!(pts.iter().all(|p| !p.safe && (p.u_rl_min + 10.0).abs() < 1e-12));
    let at_speed = Settings { onset: 120.0, ..Settings::default() };
    let (th, _) =
        sweep::sweep_1d(fmu(), &tmp("sweep2"), &[DefenderMode::Oracle], &[Channel::DeltaI], &at_speed)
            .unwrap();
    assert!(th[0].value > 100.0 / 4.10 - 0.1 && th[0].value < 100.0 / 3.95, "{:?}", th[0]);
    let coll = Settings { criterion: Criterion::Collision, ..Settings::default() };
    let (th, _) = sweep::sweep_1d(
        fmu(),
        &tmp("sweep3"),
        &[DefenderMode::Oracle],
        &[Channel::DeltaA, Channel::DeltaI],
        &coll,
    )
    .unwrap();
    let ratio = th[0].value / th[1].value;
    assert!(ratio > 0.395 && ratio < 0.41, "Δa/|ΔI| = {ratio} (V/κ)");
}

/// An interrupted sweep resumes from its results file: nothing computed is lost or rerun, a
/// torn last line is ignored, and the thresholds are the same.
#[test]
fn sweep_resumes_where_it_stopped() {
    let out = tmp("resume");
    let s = Settings::default();
    let (th1, _) =
        sweep::sweep_1d(fmu(), &out, &[DefenderMode::Baseline, DefenderMode::Oracle], &[Channel::DeltaA], &s)
            .unwrap();
    let file = out.join("sweep_points.csv");
    let full = std::fs::read_to_string(&file).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    let keep = lines.len() / 2;
    let mut cut = lines[..keep].join("\n");
    cut += "\n";
    cut += &lines[keep][..lines[keep].len() / 2]; // torn write
    std::fs::write(&file, &cut).unwrap();
    let (th2, _) =
        sweep::sweep_1d(fmu(), &out, &[DefenderMode::Baseline, DefenderMode::Oracle], &[Channel::DeltaA], &s)
            .unwrap();
    assert_eq!(th1, th2);
    let after = std::fs::read_to_string(&file).unwrap();
    assert!(after.starts_with(&lines[..keep].join("\n")), "kept results were rewritten");
    // Settings are part of the key: a different onset is not served from the cache.
    let cache = sweep::Cache::open(&file, &Settings { onset: 5.0, ..s }).unwrap();
    assert_eq!(cache.cached(), 0);
}
