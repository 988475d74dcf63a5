//! The Rust `fmi` crate (rust-fmi 0.8, an importer nobody here wrote) imports the packed FMUs,
//! instantiates them for Co-Simulation and runs paper Case 1 for 600 s: the FMI 2.0 archive
//! through its `fmi2` module, the FMI 3.0 archive through its `fmi3` module (which resolves all
//! 75 functions of the FMI 3.0 API from the binary), with the same results bit for bit.
//!
//! The FMUs are `$CAEV_FMU` (and the `-fmi3.fmu` beside it) when set, otherwise this package's
//! `caev pack` writes fresh ones.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The FMI 2.0 and FMI 3.0 archives.
fn fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let fmu = match std::env::var_os("CAEV_FMU") {
            Some(p) => PathBuf::from(p),
            None => {
                let out = std::env::temp_dir().join(format!("caev-fmi-crate-{}", std::process::id()));
                let status = std::process::Command::new(env!("CARGO_BIN_EXE_caev"))
                    .args(["pack", "--platforms", "linux64", "--out"])
                    .arg(&out)
                    .status()
                    .expect("running caev pack");
                assert!(status.success(), "caev pack failed");
                out.join("SecureCaev.fmu")
            }
        };
        let fmu3 = caev_harness::package::pack::fmi3_path(&fmu);
        (fmu, fmu3)
    })
}

fn fmu() -> PathBuf {
    fmus().0.clone()
}

/// Case 1 through the FMI 2.0 archive: the final d, min_margin and voltage.
fn case1_fmi2() -> [f64; 3] {
    let import: Fmi2Import = fmi::import::from_path(fmu()).expect("import");
    let md = import.model_description();
    let vr = |name: &str| md.get_model_variables().find(|v| v.name == name).unwrap().value_reference;
    let mut cs = import.instantiate_cs("follower", false, true).expect("instantiate");
    cs.setup_experiment(None, 0.0, Some(600.0)).expect("setup");
    cs.enter_initialization_mode().expect("enter init");
    cs.set_real(&[vr("attack.delta_a"), vr("attack.delta_i")], &[10.0, -2.0]).expect("set inputs");
    cs.exit_initialization_mode().expect("exit init");
    for n in 0..60_000u32 {
        cs.do_step(n as f64 * 0.01, 0.01, true).expect("do_step");
    }
    let mut out = [0.0; 3];
    cs.get_real(&[vr("d"), vr("min_margin"), vr("voltage")], &mut out).expect("get_real");
    out
}

/// The FMI 3.0 archive in the dialect rust-fmi 0.8's schema reads: `A="` and `K="` in its
/// `<BaseUnit>` elements spelled `a`, `k`, and the `<Float64>` variables without their `unit` and
/// `displayUnit` attributes (which the standard allows there and the crate's strict schema
/// refuses: `UnknownField { name: "FmiFloat64", field: "unit" }`); every other byte as packed.
fn rust_fmi_dialect(fmu: &std::path::Path) -> Vec<u8> {
    use std::io::{Read, Write};
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).expect("open")).expect("zip");
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for k in 0..zip.len() {
        let mut f = zip.by_index(k).expect("entry");
        let name = f.name().to_string();
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes).expect("read");
        if name == "modelDescription.xml" {
            let text = String::from_utf8(bytes).expect("utf-8");
            let fixed: Vec<String> = text
                .lines()
                .map(|l| {
                    if l.contains("<BaseUnit ") {
                        l.replace(" A=\"", " a=\"").replace(" K=\"", " k=\"")
                    } else if l.trim_start().starts_with("<Float64 ") {
                        without_attribute(&without_attribute(l, "unit"), "displayUnit")
                    } else {
                        l.into()
                    }
                })
                .collect();
            bytes = (fixed.join("\n") + "\n").into_bytes();
        }
        out.start_file(name, zip::write::SimpleFileOptions::default()).expect("start");
        out.write_all(&bytes).expect("write");
    }
    out.finish().expect("finish").into_inner()
}

/// `line` without its attribute ` name="…"` (unchanged if it has none).
fn without_attribute(line: &str, name: &str) -> String {
    let key = format!(" {name}=\"");
    match line.find(&key) {
        Some(at) => {
            let value = at + key.len();
            let end = value + line[value..].find('"').expect("closing quote");
            format!("{}{}", &line[..at], &line[end + 1..])
        }
        None => line.into(),
    }
}

#[test]
fn rust_fmi_fmi3_imports_the_fmi3_archive_and_runs_case1_bitwise_as_fmi2() {
    use fmi::fmi3::import::Fmi3Import;
    use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model, GetSet as _};
    use secure_caev::variables::TABLE;
    // rust-fmi 0.8's schema spells the FMI 3.0 base units `a` and `k` (the standard: `A`, `K`,
    // as FMI 2.0, which it reads right) and refuses any other attribute, so it cannot read a
    // unit with amperes or kelvins; nor does it accept `unit`/`displayUnit` on a `<Float64>`
    // variable. The archive as packed is refused for the first; the crate gets a copy in its own
    // dialect (`rust_fmi_dialect`), and the rest (binding all 75 functions, the calls) is the
    // crate's as it is.
    let Err(e) = fmi::import::from_path::<Fmi3Import>(&fmus().1) else {
        panic!("rust-fmi reads `A` now: drop the copy with lowercase base units")
    };
    assert!(format!("{e:?}").contains(r#"UnknownField { name: "BaseUnit", field: "A" }"#), "{e:?}");
    let import: Fmi3Import =
        fmi::import::new(std::io::Cursor::new(rust_fmi_dialect(&fmus().1))).expect("import FMI 3.0");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.instantiation_token, secure_caev::guid());
    let vr = |name: &str| TABLE.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr;
    let mut cs = import.instantiate_cs("follower3", false, true, false, false, &[]).expect("instantiate");
    assert_eq!(cs.get_version(), "3.0");
    cs.set_int64(&[vr("defender.mode")], &[0]).expect("set_int64 (an enumeration)");
    cs.set_boolean(&[vr("bms.current_limit")], &[true]).expect("set_boolean");
    cs.enter_initialization_mode(None, 0.0, Some(600.0)).expect("enter init");
    cs.set_float64(&[vr("attack.delta_a"), vr("attack.delta_i")], &[10.0, -2.0]).expect("set inputs");
    cs.exit_initialization_mode().expect("exit init");
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    for n in 0..60_000u32 {
        cs.do_step(n as f64 * 0.01, 0.01, true, &mut event, &mut terminate, &mut early, &mut last)
            .expect("do_step");
        assert!(!event && !terminate && !early);
    }
    assert!((last - 600.0).abs() < 1e-9, "last successful time {last}");
    let mut out = [0.0; 3];
    cs.get_float64(&[vr("d"), vr("min_margin"), vr("voltage")], &mut out).expect("get_float64");
    let mut mode = [7i64];
    cs.get_int64(&[vr("defender.mode")], &mut mode).expect("get_int64");
    assert_eq!(mode, [0]);
    cs.terminate().expect("terminate");
    let want = case1_fmi2();
    assert_eq!(out.map(f64::to_bits), want.map(f64::to_bits), "FMI 3.0 {out:?} vs FMI 2.0 {want:?}");
    assert!(out[1] < 0.0, "Case 1 without defender enters d < d_r (min margin {})", out[1]);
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
