//! `caev pack`: build the release cdylib for each platform and write the two FMU archives,
//! FMI 2.0 (`SecureCaev.fmu`) and FMI 3.0 (`SecureCaev-fmi3.fmu`, beside it), from the same
//! binaries.
//!
//! Layout of each archive (a zip):
//! - `modelDescription.xml` — the version's dialect, generated from the variable table (and
//!   identical to the checked-in `modelDescription/modelDescription.xml`, FMI 2.0, or
//!   `modelDescription/fmi3/modelDescription.xml`, FMI 3.0, which are verified first);
//! - `binaries/<platform>/SecureCaev.<so|dll|dylib>` — the cdylib renamed to the model
//!   identifier as the standard requires, one per platform built: `linux64` natively, `win64`
//!   with the MinGW-w64 linker, `darwin64` with LLVM's ld64.lld and zig's libSystem stub; each one
//!   passes [`check_binary`] (34 fmi2 and 75 fmi3 exports, system libraries only) before it is
//!   packed. FMI 3.0 names the folders by platform tuple (`x86_64-linux`, `x86_64-windows`,
//!   `x86_64-darwin`);
//! - `documentation/index.html` — the variables table and a model summary (both versions).

use super::platform::{check_binary, BinaryReport, Platform, PlatformError, ALL};
use secure_caev::{docs, model_description, Version, MODEL_IDENTIFIER};
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Why the FMU could not be packed.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    #[error("--platforms: `auto` cannot be combined with named platforms ({0})")]
    AutoCombined(String),
    #[error(transparent)]
    Platform(#[from] PlatformError),
    #[error("{} differs from what the variable table generates; run \
             `cargo run -p caev-fmu --bin gen-model-description` and commit the result", .0.display())]
    StaleModelDescription(PathBuf),
    #[error("{platform}: {command} failed ({status})")]
    BuildFailed { platform: Platform, command: String, status: std::process::ExitStatus },
    #[error("cannot build {platform}: {why}; `bash tests/setup/toolchains.sh` installs the toolchains")]
    Toolchain { platform: Platform, why: String },
    #[error("no platform could be built:\n{0}")]
    NothingBuilt(String),
    /// A file or process operation (`context` says which).
    #[error("{context}")]
    Io { context: String, source: std::io::Error },
    #[error("{context}")]
    Zip { context: String, source: zip::result::ZipError },
}

fn io(context: String) -> impl FnOnce(std::io::Error) -> PackError {
    move |source| PackError::Io { context, source }
}

fn zip_err(context: String) -> impl FnOnce(zip::result::ZipError) -> PackError {
    move |source| PackError::Zip { context, source }
}

/// Which platforms to pack.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Selection {
    /// Every platform whose toolchain is present (the host's always; the others skipped with
    /// the reason when their toolchain is missing).
    Auto,
    /// Exactly these; a missing toolchain is an error.
    Only(Vec<Platform>),
}

impl Selection {
    /// From the `--platforms` values: `auto`, or platform folder names.
    pub fn parse(values: &[String]) -> Result<Selection, PackError> {
        if values.is_empty() || values.iter().any(|v| v == "auto") {
            if values.len() > 1 {
                return Err(PackError::AutoCombined(values.join(",")));
            }
            return Ok(Selection::Auto);
        }
        let mut ps = values.iter().map(|v| Platform::from_folder(v)).collect::<Result<Vec<_>, _>>()?;
        ps.sort();
        ps.dedup();
        Ok(Selection::Only(ps))
    }
}

/// What `pack` wrote.
pub struct Packed {
    /// The FMI 2.0 archive.
    pub path: PathBuf,
    /// The FMI 3.0 archive ([`fmi3_path`] of `path`).
    pub path3: PathBuf,
    /// The platforms packed, with what the binary check found.
    pub built: Vec<(Platform, BinaryReport)>,
    /// The platforms left out under `Selection::Auto`, with the reason.
    pub skipped: Vec<(Platform, String)>,
}

impl Packed {
    /// One line per platform: packed (exports, dependencies) or skipped (why).
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for (p, r) in &self.built {
            s += &format!(
                "  {p:<9} packed: binaries/{}/{MODEL_IDENTIFIER}{} and binaries/{}/{MODEL_IDENTIFIER}{} \
                 ({} fmi2 and {} fmi3 exports, {} other; needs {})\n",
                p.folder(),
                p.suffix(),
                p.tuple(),
                p.suffix(),
                r.fmi2_exports,
                r.fmi3_exports,
                r.other_exports,
                r.dependencies.join(", ")
            );
        }
        for (p, why) in &self.skipped {
            s += &format!("  {p:<9} skipped: {why}\n");
        }
        s
    }
}

/// How one platform's binary is built.
struct Build {
    program: OsString,
    args: Vec<String>,
    env: Vec<(String, OsString)>,
    /// The built library, relative to the target folder.
    artifact: PathBuf,
}

fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join(name)).find(|p| p.is_file())
}

/// The rustc standard library for `triple` is installed (`rustup target add <triple>`).
fn target_installed(triple: &str) -> Result<(), String> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let out = Command::new(rustc)
        .args(["--print", "sysroot"])
        .output()
        .map_err(|e| format!("cannot run rustc ({e})"))?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    if sysroot.join("lib/rustlib").join(triple).join("lib").is_dir() {
        Ok(())
    } else {
        Err(format!("the Rust target {triple} is not installed (`rustup target add {triple}`)"))
    }
}

/// The build for `p`, or why its toolchain is missing.
fn toolchain(root: &Path, p: Platform) -> Result<Build, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut args: Vec<String> = ["build", "--release", "-p", "caev-fmu", "--lib"].map(String::from).to_vec();
    if Platform::host() == Some(p) {
        // With the harness in the same selection, cargo resolves the features the harness's own
        // build resolved (caev-core with `clap`, serde, nalgebra… as the harness uses them), so
        // every dependency of the cdylib is already built: nothing is compiled a second time.
        args.splice(2..2, ["-p".to_string(), "caev-harness".to_string()]);
        let lib = format!("{}secure_caev{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
        return Ok(Build { program: cargo, args, env: vec![], artifact: PathBuf::from("release").join(lib) });
    }
    target_installed(p.triple())?;
    args.extend(["--target".into(), p.triple().into()]);
    let artifact = PathBuf::from(p.triple()).join("release");
    match p {
        Platform::Linux64 => Err("linux64 is built only on a Linux x86-64 host".into()),
        Platform::Win64 => {
            let linker = "x86_64-w64-mingw32-gcc";
            on_path(linker).ok_or_else(|| format!("the MinGW-w64 linker {linker} is not on PATH"))?;
            Ok(Build {
                program: cargo,
                args,
                env: vec![("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER".into(), linker.into())],
                artifact: artifact.join("secure_caev.dll"),
            })
        }
        Platform::Darwin64 => {
            // LLVM's Mach-O linker (Debian `lld`) honours rustc's export list; the only part of
            // an SDK the link needs is libSystem's text stub, which the `ziglang` wheel ships.
            let linker = ["ld64.lld", "lld"]
                .into_iter()
                .find(|l| on_path(l).is_some())
                .ok_or("LLVM's Mach-O linker (ld64.lld or lld, Debian package `lld`) is not on PATH")?;
            let sdk = darwin_sdk(root)?;
            args[0] = "rustc".into();
            args.extend(
                [
                    "--",
                    "-C",
                    &format!("linker={linker}"),
                    "-C",
                    "linker-flavor=ld64.lld",
                    // The install name, otherwise the build folder's absolute path.
                    "-C",
                    "link-arg=-install_name",
                    "-C",
                    &format!("link-arg=@rpath/{MODEL_IDENTIFIER}.dylib"),
                ]
                .map(String::from),
            );
            Ok(Build {
                program: cargo,
                args,
                // 10.12: Rust's own minimum for this target, stated so nothing else picks one.
                env: vec![
                    ("SDKROOT".into(), sdk.into()),
                    ("MACOSX_DEPLOYMENT_TARGET".into(), "10.12".into()),
                ],
                artifact: artifact.join("libsecure_caev.dylib"),
            })
        }
    }
}

/// A minimal macOS SDK root under the target folder: `usr/lib/libSystem.tbd` (with `libc.tbd`
/// and `libm.tbd`, which are libSystem on macOS) copied from the `ziglang` wheel, found through
/// the project's `.venv` or `python3` on PATH.
fn darwin_sdk(root: &Path) -> Result<PathBuf, String> {
    let venv = root.join(".venv/bin/python");
    let python = if venv.is_file() { venv } else { PathBuf::from("python3") };
    let out = Command::new(&python)
        .args(["-c", "import ziglang, os; print(os.path.dirname(ziglang.__file__))"])
        .output()
        .map_err(|e| format!("cannot run {} ({e})", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "the `ziglang` Python package is not installed for {} (its libSystem.tbd is needed)",
            python.display()
        ));
    }
    let tbd =
        PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()).join("lib/libc/darwin/libSystem.tbd");
    let sdk = target_dir(root).join("darwin-sdk");
    let lib = sdk.join("usr/lib");
    std::fs::create_dir_all(&lib).map_err(|e| format!("creating {}: {e}", lib.display()))?;
    for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
        std::fs::copy(&tbd, lib.join(name)).map_err(|e| format!("copying {}: {e}", tbd.display()))?;
    }
    Ok(sdk)
}

fn target_dir(workspace_root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) => {
            let t = PathBuf::from(t);
            if t.is_absolute() {
                t
            } else {
                workspace_root.join(t)
            }
        }
        None => workspace_root.join("target"),
    }
}

/// Build one platform's binary and check it; returns its bytes.
fn build(workspace_root: &Path, p: Platform, b: &Build) -> Result<(Vec<u8>, BinaryReport), PackError> {
    let shown = format!("{} {}", b.program.to_string_lossy(), b.args.join(" "));
    let status = Command::new(&b.program)
        .args(&b.args)
        .envs(b.env.iter().map(|(k, v)| (k, v)))
        .current_dir(workspace_root)
        .status()
        .map_err(io(format!("{p}: running {shown}")))?;
    if !status.success() {
        return Err(PackError::BuildFailed { platform: p, command: shown, status });
    }
    let lib = target_dir(workspace_root).join(&b.artifact);
    let bytes = std::fs::read(&lib).map_err(io(format!("{p}: reading {}", lib.display())))?;
    let report = check_binary(p, &bytes, &format!("{p} binary {}", lib.display()))?;
    Ok((bytes, report))
}

/// The FMI 3.0 archive beside an FMI 2.0 one: `dist/SecureCaev.fmu` → `dist/SecureCaev-fmi3.fmu`.
pub fn fmi3_path(fmi2: &Path) -> PathBuf {
    let stem = fmi2.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    fmi2.with_file_name(format!("{stem}-fmi3.fmu"))
}

/// The generated model description of `version`, after checking that the checked-in copy is
/// the same.
fn checked_model_description(workspace_root: &Path, version: Version) -> Result<String, PackError> {
    let file = match version {
        Version::Fmi2 => "modelDescription/modelDescription.xml",
        Version::Fmi3 => "modelDescription/fmi3/modelDescription.xml",
    };
    let checked_in = workspace_root.join(file);
    let xml = model_description(version);
    let on_disk =
        std::fs::read_to_string(&checked_in).map_err(io(format!("reading {}", checked_in.display())))?;
    if on_disk != xml {
        return Err(PackError::StaleModelDescription(checked_in));
    }
    Ok(xml)
}

/// Build `caev-fmu` in release mode under `workspace_root` for the selected platforms and write
/// the FMI 2.0 FMU to `out` (a `.fmu` file path, or a folder that receives `SecureCaev.fmu`) and
/// the FMI 3.0 FMU beside it ([`fmi3_path`]).
pub fn pack(workspace_root: &Path, out: &Path, selection: &Selection) -> Result<Packed, PackError> {
    let xml2 = checked_model_description(workspace_root, Version::Fmi2)?;
    let xml3 = checked_model_description(workspace_root, Version::Fmi3)?;

    let wanted: Vec<Platform> = match selection {
        Selection::Auto => ALL.to_vec(),
        Selection::Only(ps) => ps.clone(),
    };
    let mut binaries = Vec::new();
    let mut built = Vec::new();
    let mut skipped = Vec::new();
    for p in wanted {
        match toolchain(workspace_root, p) {
            Ok(b) => {
                let (bytes, report) = build(workspace_root, p, &b)?;
                binaries.push((p, bytes));
                built.push((p, report));
            }
            Err(why) if *selection == Selection::Auto => {
                skipped.push((p, format!("{why}; `bash tests/setup/toolchains.sh` installs it")))
            }
            Err(why) => return Err(PackError::Toolchain { platform: p, why }),
        }
    }
    if binaries.is_empty() {
        return Err(PackError::NothingBuilt(
            skipped.iter().map(|(p, w)| format!("  {p}: {w}")).collect::<Vec<_>>().join("\n"),
        ));
    }

    let path = if out.extension().is_some_and(|e| e == "fmu") {
        out.to_path_buf()
    } else {
        out.join(format!("{MODEL_IDENTIFIER}.fmu"))
    };
    let path3 = fmi3_path(&path);
    let html = docs::index_html();
    write_archive(&path, &xml2, &html, binaries.iter().map(|(p, b)| (p.folder(), p.suffix(), b.as_slice())))?;
    write_archive(&path3, &xml3, &html, binaries.iter().map(|(p, b)| (p.tuple(), p.suffix(), b.as_slice())))?;
    Ok(Packed { path, path3, built, skipped })
}

/// Write one archive: the model description, the binaries under `binaries/<folder>/`, the
/// documentation page.
fn write_archive<'a>(
    path: &Path,
    xml: &str,
    html: &str,
    binaries: impl Iterator<Item = (&'static str, &'static str, &'a [u8])>,
) -> Result<(), PackError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(format!("creating {}", dir.display())))?;
    }
    // Write next to the target and rename, so a reader never sees half an archive.
    let tmp = path.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp).map_err(io(format!("creating {}", tmp.display())))?;
    let mut zip = ZipWriter::new(file);
    // Fixed timestamps: the same sources give the same archive.
    let opts = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default());
    let mut entries: Vec<(String, &[u8], u32)> = vec![("modelDescription.xml".into(), xml.as_bytes(), 0o644)];
    for (folder, suffix, bytes) in binaries {
        entries.push((format!("binaries/{folder}/{MODEL_IDENTIFIER}{suffix}"), bytes, 0o755));
    }
    entries.push(("documentation/index.html".into(), html.as_bytes(), 0o644));
    for (name, bytes, mode) in entries {
        zip.start_file(name.as_str(), opts.unix_permissions(mode))
            .map_err(zip_err(format!("adding {name}")))?;
        zip.write_all(bytes).map_err(io(format!("writing {name}")))?;
    }
    zip.finish().map_err(zip_err("finishing the archive".into()))?;
    std::fs::rename(&tmp, path).map_err(io(format!("moving to {}", path.display())))?;
    Ok(())
}
