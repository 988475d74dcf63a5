//! `caev pack`: build the release cdylib and write the FMU archive.
//!
//! Layout of `SecureCaev.fmu` (a zip):
//! - `modelDescription.xml` — generated from the variable table (and identical to the
//!   checked-in `modelDescription/modelDescription.xml`, which is verified first);
//! - `binaries/linux64/SecureCaev.so` — the cdylib `libsecure_caev.so`, renamed to the
//!   model identifier as the standard requires;
//! - `documentation/index.html` — the variables table and a model summary.

use anyhow::{bail, Context, Result};
use secure_caev::{docs, model_description, MODEL_IDENTIFIER};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Build `caev-fmu` in release mode under `workspace_root` and write the FMU to `out` (a
/// `.fmu` file path, or a folder that receives `SecureCaev.fmu`). Returns the FMU's path.
pub fn pack(workspace_root: &Path, out: &Path) -> Result<PathBuf> {
    let checked_in = workspace_root.join("modelDescription/modelDescription.xml");
    let xml = model_description();
    let on_disk =
        std::fs::read_to_string(&checked_in).with_context(|| format!("reading {}", checked_in.display()))?;
    if on_disk != xml {
        bail!(
            "{} differs from what the variable table generates; run \
             `cargo run -p caev-fmu --bin gen-model-description` and commit the result",
            checked_in.display()
        );
    }

    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "-p", "caev-fmu", "--lib"])
        .current_dir(workspace_root)
        .status()
        .context("running cargo build --release -p caev-fmu")?;
    if !status.success() {
        bail!("cargo build --release -p caev-fmu failed ({status})");
    }
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) => {
            let t = PathBuf::from(t);
            if t.is_absolute() {
                t
            } else {
                workspace_root.join(t)
            }
        }
        None => workspace_root.join("target"),
    };
    let so = target.join("release/libsecure_caev.so");
    let binary = std::fs::read(&so).with_context(|| format!("reading {}", so.display()))?;

    let path = if out.extension().is_some_and(|e| e == "fmu") {
        out.to_path_buf()
    } else {
        out.join(format!("{MODEL_IDENTIFIER}.fmu"))
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    // Write next to the target and rename, so a reader never sees half an archive.
    let tmp = path.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut zip = ZipWriter::new(file);
    // Fixed timestamps: the same sources give the same archive.
    let opts = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default());
    let html = docs::index_html();
    let entries: [(String, &[u8], u32); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes(), 0o644),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), &binary, 0o755),
        ("documentation/index.html".into(), html.as_bytes(), 0o644),
    ];
    for (name, bytes, mode) in entries {
        zip.start_file(name.as_str(), opts.unix_permissions(mode))
            .with_context(|| format!("adding {name}"))?;
        zip.write_all(bytes).with_context(|| format!("writing {name}"))?;
    }
    zip.finish().context("finishing the archive")?;
    std::fs::rename(&tmp, &path).with_context(|| format!("moving to {}", path.display()))?;
    Ok(path)
}
