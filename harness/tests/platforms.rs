//! The FMU's other platforms: the win64 DLL runs every golden case under Wine through a small
//! C master (tests/platforms/fmi_master.c, built with MinGW-w64), through its FMI 2.0 and its
//! FMI 3.0 functions, and agrees with the linux64 binary run by the same master built natively
//! (FMI 3.0 bit for bit equal to FMI 2.0 on each platform); the FMI 3.0 archive ships the same
//! binaries; every packed binary (darwin64 too, which is checked but cannot be run here) passes
//! the export and dependency check, and the check refuses what it must; `caev verify` passes on
//! the three-platform FMU.
//!
//! Needs the toolchains of `tests/setup/toolchains.sh` (MinGW-w64, Wine, lld, ziglang, the Rust
//! win64 and darwin targets).
//! Where one is missing the tests say so and pass — except under CI (`CI` set), where
//! `tests/run` has installed them, and a missing tool fails.

use caev_harness::importer::{Fmu, VarType};
use caev_harness::package::platform::{check_binary, Platform};
use caev_harness::verify::crosscheck::{compare, Table};
use caev_harness::verify::golden::{case_dirs, Golden};
use secure_caev::variables::{Type, TABLE};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join(name)).find(|p| p.is_file())
}

/// Wine: `wine` or `wine64` on PATH, or Debian's wine64 package location.
fn wine() -> Option<PathBuf> {
    on_path("wine").or_else(|| on_path("wine64")).or_else(|| {
        let p = PathBuf::from("/usr/lib/wine/wine64");
        p.is_file().then_some(p)
    })
}

/// The tools, or why the test cannot run (a failure under CI).
fn tools() -> Option<PathBuf> {
    let venv = Path::new(ROOT).join(".venv/bin/python");
    let python = if venv.is_file() { venv } else { PathBuf::from("python3") };
    let ziglang =
        Command::new(python).args(["-c", "import ziglang"]).output().is_ok_and(|o| o.status.success());
    let missing: Vec<&str> =
        [("gcc", on_path("gcc")), ("x86_64-w64-mingw32-gcc", on_path("x86_64-w64-mingw32-gcc"))]
            .into_iter()
            .filter(|(_, p)| p.is_none())
            .map(|(n, _)| n)
            .chain(wine().is_none().then_some("wine"))
            .chain((on_path("ld64.lld").is_none() && on_path("lld").is_none()).then_some("lld"))
            .chain((!ziglang).then_some("the ziglang Python package"))
            .collect();
    if missing.is_empty() {
        return wine();
    }
    let msg = format!("missing {}; `bash tests/setup/toolchains.sh` installs them", missing.join(", "));
    assert!(std::env::var_os("CI").is_none(), "{msg}");
    eprintln!("SKIPPED (not under CI): {msg}");
    None
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{what} failed ({}):\n{text}", out.status);
    text
}

/// The work folder: both FMUs packed for linux64, win64 and darwin64, their binaries, the
/// master built twice and the ProcessPrng stand-in.
struct Work {
    dir: PathBuf,
    fmu: PathBuf,
    fmu3: PathBuf,
    wine: PathBuf,
}

/// An archive entry's bytes.
fn entry(fmu: &Path, name: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut bytes = Vec::new();
    zip.by_name(name)
        .unwrap_or_else(|e| panic!("{}: {name}: {e}", fmu.display()))
        .read_to_end(&mut bytes)
        .unwrap();
    bytes
}

fn work() -> Option<&'static Work> {
    static WORK: OnceLock<Option<Work>> = OnceLock::new();
    WORK.get_or_init(|| {
        let wine = tools()?;
        let dir = std::env::temp_dir().join(format!("caev-platforms-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("win")).unwrap();
        let fmu = dir.join("SecureCaev.fmu");
        run(
            Command::new(env!("CARGO_BIN_EXE_caev"))
                .args(["pack", "--platforms", "linux64,win64,darwin64", "--out"])
                .arg(&fmu),
            "caev pack --platforms linux64,win64,darwin64",
        );
        let fmu3 = dir.join("SecureCaev-fmi3.fmu");
        for (name, name3, to) in [
            (
                "binaries/linux64/SecureCaev.so",
                "binaries/x86_64-linux/SecureCaev.so",
                dir.join("SecureCaev.so"),
            ),
            (
                "binaries/win64/SecureCaev.dll",
                "binaries/x86_64-windows/SecureCaev.dll",
                dir.join("win/SecureCaev.dll"),
            ),
            (
                "binaries/darwin64/SecureCaev.dylib",
                "binaries/x86_64-darwin/SecureCaev.dylib",
                dir.join("SecureCaev.dylib"),
            ),
        ] {
            let bytes = entry(&fmu, name);
            assert!(entry(&fmu3, name3) == bytes, "{name3} of the FMI 3.0 archive is not {name}");
            std::fs::write(to, bytes).unwrap();
        }
        let src = Path::new(ROOT).join("tests/platforms");
        let cflags = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror"];
        run(
            Command::new("gcc")
                .args(cflags)
                .arg("-o")
                .arg(dir.join("fmi_master"))
                .arg(src.join("fmi_master.c"))
                .arg("-ldl"),
            "gcc fmi_master.c",
        );
        run(
            Command::new("x86_64-w64-mingw32-gcc")
                .args(cflags)
                .arg("-o")
                .arg(dir.join("win/fmi_master.exe"))
                .arg(src.join("fmi_master.c")),
            "x86_64-w64-mingw32-gcc fmi_master.c",
        );
        run(
            Command::new("x86_64-w64-mingw32-gcc")
                .args(["-O2", "-Wall", "-Werror", "-shared", "-o"])
                .arg(dir.join("win/bcryptprimitives.dll"))
                .arg(src.join("process_prng.c"))
                .arg("-lbcrypt"),
            "x86_64-w64-mingw32-gcc process_prng.c",
        );
        Some(Work { dir, fmu, fmu3, wine })
    })
    .as_ref()
}

/// The master's plan for one golden case: start values, the inputs at every communication
/// point (linear interpolation, as `caev verify` applies them), the output references.
fn plan(fmu: &Fmu, g: &Golden, signals: &[&str]) -> String {
    let mut p = format!("guid {}\n", fmu.guid);
    for (name, v) in &g.start {
        let var = fmu.variable(name).unwrap();
        // The type from the variable table: an FMI 2.0 Integer may be an FMI 3.0 Enumeration.
        let kind = match (var.kind, TABLE.by_name(name).map(|t| t.ty)) {
            (VarType::Real, _) => "real",
            (VarType::Integer, Some(Type::Enumeration)) => "enum",
            (VarType::Integer, _) => "int",
            (VarType::Boolean, _) => "bool",
            (k, _) => panic!("{name}: start value of a {k:?} variable"),
        };
        p += &format!("{kind} {} {v:e}\n", var.value_reference);
    }
    let refs = |names: &[&str]| -> String {
        names
            .iter()
            .map(|n| fmu.variable(n).unwrap().value_reference.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let inputs: Vec<&str> = g.inputs.names[1..].iter().map(String::as_str).collect();
    p += &format!("inputs {} {}\noutputs {} {}\n", inputs.len(), refs(&inputs), signals.len(), refs(signals));
    let (t0, h) = (g.opt.start_time, g.opt.step_size);
    let n = ((g.opt.stop_time - t0) / h).round() as usize;
    let every = ((g.opt.output_interval / h).round() as usize).max(1);
    p += &format!("steps {n} {h:e} {every} {t0:e} {:e}\n", g.opt.stop_time);
    let mut u = vec![0.0; inputs.len()];
    for k in 0..n {
        g.inputs.interpolate(t0 + k as f64 * h, &mut u);
        p += &u.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ");
        p.push('\n');
    }
    p
}

/// The master's output as a table named like the reference.
fn read_out(path: &Path, names: &[String]) -> Table {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut t = Table::new(names.to_vec());
    for (k, line) in text.lines().enumerate() {
        let row: Vec<f64> = line
            .split_whitespace()
            .map(|x| {
                x.parse().unwrap_or_else(|_| panic!("{}:{}: `{x}` is not a number", path.display(), k + 1))
            })
            .collect();
        assert_eq!(row.len(), names.len(), "{}:{}: wrong column count", path.display(), k + 1);
        t.push(&row);
    }
    t
}

/// The master over one binary and one version: `dir/out` from the plan `dir/plan.txt`.
fn master(w: &Work, version: u8, windows: bool, out: &str, what: &str) {
    if windows {
        // Relative names inside the folder: the DLL, the stand-in beside the master, the files.
        run(
            Command::new(&w.wine)
                .args(["fmi_master.exe", &version.to_string(), "SecureCaev.dll", "plan.txt", out])
                .current_dir(w.dir.join("win"))
                .env("WINEPREFIX", w.dir.join("wineprefix"))
                .env("WINEDEBUG", "-all")
                .env("WINEDLLOVERRIDES", "mscoree,mshtml=;bcryptprimitives=n"),
            what,
        );
    } else {
        run(
            Command::new(w.dir.join("fmi_master"))
                .arg(version.to_string())
                .arg(w.dir.join("SecureCaev.so"))
                .arg(w.dir.join("win/plan.txt"))
                .arg(w.dir.join(out)),
            what,
        );
    }
}

fn bitwise(a: &Table, b: &Table) -> bool {
    a.cols.iter().zip(&b.cols).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

#[test]
fn win64_under_wine_agrees_with_linux64_on_every_golden_case_through_both_versions() {
    let Some(w) = work() else { return };
    let fmu = Fmu::open(&w.fmu).unwrap();
    let mut report = Vec::new();
    let mut bitwise_cases = 0;
    let cases = case_dirs(&Path::new(ROOT).join("tests/golden")).unwrap();
    for dir in &cases {
        let case = dir.file_name().unwrap().to_string_lossy().to_string();
        let g = Golden::load(dir).unwrap();
        let signals: Vec<&str> = g.reference.names[1..].iter().map(String::as_str).collect();
        std::fs::write(w.dir.join("win/plan.txt"), plan(&fmu, &g, &signals)).unwrap();
        master(w, 2, false, "linux.txt", &format!("{case}: linux64 master, FMI 2.0"));
        master(w, 3, false, "linux3.txt", &format!("{case}: linux64 master, FMI 3.0"));
        master(w, 2, true, "win.txt", &format!("{case}: win64 master under Wine, FMI 2.0"));
        master(w, 3, true, "win3.txt", &format!("{case}: win64 master under Wine, FMI 3.0"));
        let names = &g.reference.names;
        let linux = read_out(&w.dir.join("linux.txt"), names);
        let win = read_out(&w.dir.join("win/win.txt"), names);
        // The native master reproduces the golden (what `caev verify` checks with the Rust importer).
        for c in compare(&linux, &g.reference, g.opt.rel_tol, g.opt.abs_tol).unwrap() {
            assert!(c.ok(), "{case}: linux64 through the C master vs golden: {c}");
        }
        // FMI 3.0 gives FMI 2.0's bits on each platform.
        assert!(
            bitwise(&read_out(&w.dir.join("linux3.txt"), names), &linux),
            "{case}: linux64 FMI 3.0 vs 2.0"
        );
        assert!(bitwise(&read_out(&w.dir.join("win/win3.txt"), names), &win), "{case}: win64 FMI 3.0 vs 2.0");
        // Windows against Linux: the same rule as the goldens' strict one (atol + rtol·|ref|).
        let checks = compare(&win, &linux, g.opt.rel_tol, g.opt.abs_tol).unwrap();
        let same = bitwise(&linux, &win);
        bitwise_cases += usize::from(same);
        let worst = checks.iter().max_by(|a, b| a.max_abs.total_cmp(&b.max_abs)).unwrap();
        report.push(format!(
            "{case:<16} {} largest |win64 − linux64| {:.3e} ({}), rel {:.3e}",
            if same { "bitwise   " } else { "not bitwise" },
            worst.max_abs,
            worst.name,
            worst.max_rel
        ));
        for c in &checks {
            assert!(c.ok(), "{case}: win64 vs linux64: {c}");
        }
    }
    eprintln!("win64 (Wine) vs linux64, same C master, {} golden cases:\n{}", cases.len(), report.join("\n"));
    eprintln!(
        "{bitwise_cases} of {} cases bitwise identical; FMI 3.0 = FMI 2.0 bitwise on both platforms",
        cases.len()
    );
}

#[test]
fn packed_binaries_export_exactly_the_fmi2_functions_and_need_only_system_libraries() {
    let Some(w) = work() else { return };
    for (p, path) in [
        (Platform::Linux64, w.dir.join("SecureCaev.so")),
        (Platform::Win64, w.dir.join("win/SecureCaev.dll")),
        (Platform::Darwin64, w.dir.join("SecureCaev.dylib")),
    ] {
        let r = check_binary(p, &std::fs::read(&path).unwrap(), &path.display().to_string()).unwrap();
        assert_eq!((r.fmi2_exports, r.fmi3_exports, r.other_exports), (34, 75, 0), "{p}: {r:?}");
        assert!(!r.dependencies.is_empty(), "{p}: a shared library with no dependencies at all: {r:?}");
    }
    // Each archive carries its version's model description.
    for (archive, version) in [(&w.fmu, secure_caev::Version::Fmi2), (&w.fmu3, secure_caev::Version::Fmi3)] {
        let xml = String::from_utf8(entry(archive, "modelDescription.xml")).unwrap();
        assert!(xml == secure_caev::model_description(version), "{}", archive.display());
    }
}

#[test]
fn the_binary_check_refuses_a_wrong_format_and_a_library_without_the_fmi2_functions() {
    let Some(w) = work() else { return };
    let so = std::fs::read(w.dir.join("SecureCaev.so")).unwrap();
    let e = check_binary(Platform::Win64, &so, "the .so").unwrap_err().to_string();
    assert!(e.contains("not a 64-bit x86-64 PE binary for win64"), "{e}");
    // A real PE DLL that exports only ProcessPrng.
    let dll = std::fs::read(w.dir.join("win/bcryptprimitives.dll")).unwrap();
    let e = check_binary(Platform::Win64, &dll, "stand-in").unwrap_err().to_string();
    assert!(e.contains("does not export 109 of the 109 FMI functions (34 fmi2, 75 fmi3)"), "{e}");
    let e = check_binary(Platform::Linux64, b"not a binary", "junk").unwrap_err().to_string();
    assert!(e.contains("junk"), "{e}");
}

#[test]
fn darwin64_is_a_relocatable_macos_10_12_dylib_needing_only_libsystem() {
    let Some(w) = work() else { return };
    let bytes = std::fs::read(w.dir.join("SecureCaev.dylib")).unwrap();
    let goblin::Object::Mach(goblin::mach::Mach::Binary(m)) = goblin::Object::parse(&bytes).unwrap() else {
        panic!("darwin64: not a thin Mach-O binary")
    };
    assert_eq!(m.header.filetype, goblin::mach::header::MH_DYLIB);
    assert_eq!(m.name, Some("@rpath/SecureCaev.dylib"), "install name");
    assert_eq!(m.libs[1..], ["/usr/lib/libSystem.B.dylib"]);
    let min = m.load_commands.iter().find_map(|c| match c.command {
        goblin::mach::load_command::CommandVariant::VersionMinMacosx(v) => Some(v.version),
        _ => None,
    });
    assert_eq!(min, Some((10 << 16) | (12 << 8)), "minimum macOS version (LC_VERSION_MIN_MACOSX)");
}

#[test]
fn caev_verify_passes_on_the_multi_platform_fmu_and_names_the_binary_it_ran() {
    let Some(w) = work() else { return };
    let golden = Path::new(ROOT).join("tests/golden");
    let references = Path::new(ROOT).join("tests/reference");
    let out = run(
        Command::new(env!("CARGO_BIN_EXE_caev"))
            .arg("verify")
            .arg(&w.fmu)
            .arg("--golden")
            .arg(golden)
            .arg("--references")
            .arg(references),
        "caev verify",
    );
    assert!(out.contains(": running binaries/linux64/SecureCaev.so"), "{out}");
    assert!(out.contains("verify: all regression cases pass"), "{out}");
    assert!(out.contains("closed loop vs independent solver pass"), "{out}");
}

/// `caev pack` with a PATH holding only what a Rust-only machine has (cargo, rustc, rustup, the
/// C linker): linux64 alone, one line per skipped platform with the missing tool; naming a
/// platform whose toolchain is missing, or an unknown one, is an error that says so.
#[test]
fn a_rust_only_machine_packs_linux64_and_names_what_it_skipped() {
    let dir = std::env::temp_dir().join(format!("caev-rust-only-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for tool in ["cargo", "rustc", "rustup", "cc", "ld"] {
        let Some(p) = on_path(tool) else { panic!("{tool} is not on PATH") };
        std::os::unix::fs::symlink(p, bin.join(tool)).unwrap();
    }
    let caev = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_caev")).args(args).env("PATH", &bin).output().unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr),
        )
    };
    let fmu = dir.join("SecureCaev.fmu");
    let (ok, text) = caev(&["pack", "--out", fmu.to_str().unwrap()]);
    assert!(ok, "{text}");
    assert!(
        text.contains(
            "linux64   packed: binaries/linux64/SecureCaev.so and binaries/x86_64-linux/SecureCaev.so \
             (34 fmi2 and 75 fmi3 exports, 0 other"
        ),
        "{text}"
    );
    assert!(
        text.contains("win64     skipped: the MinGW-w64 linker x86_64-w64-mingw32-gcc is not on PATH"),
        "{text}"
    );
    assert!(text.contains("darwin64  skipped: "), "{text}");
    for (archive, want) in [
        (fmu.clone(), "binaries/linux64/SecureCaev.so"),
        (dir.join("SecureCaev-fmi3.fmu"), "binaries/x86_64-linux/SecureCaev.so"),
    ] {
        let zip = zip::ZipArchive::new(std::fs::File::open(&archive).unwrap()).unwrap();
        let binaries: Vec<&str> = zip.file_names().filter(|n| n.starts_with("binaries/")).collect();
        assert_eq!(binaries, [want], "{}", archive.display());
    }

    let (ok, text) = caev(&["pack", "--platforms", "linux64,win64", "--out", fmu.to_str().unwrap()]);
    assert!(!ok && text.contains("cannot build win64: the MinGW-w64 linker"), "{text}");
    let (ok, text) = caev(&["pack", "--platforms", "macos", "--out", fmu.to_str().unwrap()]);
    assert!(!ok && text.contains("unknown platform `macos`; allowed: linux64, win64, darwin64"), "{text}");
    let (ok, text) = caev(&["pack", "--platforms", "auto,win64", "--out", fmu.to_str().unwrap()]);
    assert!(!ok && text.contains("`auto` cannot be combined"), "{text}");
}
