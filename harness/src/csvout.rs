//! CSV output in the FMI cross-check style: quoted header, C float literals, no units row.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub struct Writer {
    path: PathBuf,
    out: BufWriter<File>,
}

impl Writer {
    pub fn create<'a>(path: &Path, header: impl IntoIterator<Item = &'a str>) -> Result<Writer> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("{}: cannot create folder", dir.display()))?;
        }
        let f = File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
        let mut w = Writer { path: path.to_path_buf(), out: BufWriter::new(f) };
        let h: Vec<String> = header.into_iter().map(|n| format!("\"{n}\"")).collect();
        writeln!(w.out, "{}", h.join(",")).with_context(|| format!("{}: write failed", w.path.display()))?;
        Ok(w)
    }

    /// One row; values are written with Rust's shortest round-trip representation.
    pub fn row(&mut self, values: impl IntoIterator<Item = f64>) -> Result<()> {
        let mut first = true;
        for v in values {
            if !first {
                self.out.write_all(b",")?;
            }
            first = false;
            write!(self.out, "{v:e}")?;
        }
        self.out.write_all(b"\n").with_context(|| format!("{}: write failed", self.path.display()))
    }

    pub fn finish(mut self) -> Result<()> {
        self.out.flush().with_context(|| format!("{}: write failed", self.path.display()))
    }
}
