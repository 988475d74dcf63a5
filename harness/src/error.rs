//! The error every library module shares for a failed file operation: it names the file and
//! what was being done, with the I/O error as its source.

use std::path::{Path, PathBuf};

/// A file operation that failed (`<path>: <what>`, caused by the I/O error).
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct IoError {
    pub path: PathBuf,
    /// What failed: "cannot read", "cannot create", "write failed", …
    pub what: &'static str,
    #[source]
    pub source: std::io::Error,
}

/// Name the file of an I/O result: `std::fs::read_to_string(p).at(p, "cannot read")?`.
pub trait At<T> {
    fn at(self, path: impl AsRef<Path>, what: &'static str) -> Result<T, IoError>;
}

impl<T> At<T> for std::io::Result<T> {
    fn at(self, path: impl AsRef<Path>, what: &'static str) -> Result<T, IoError> {
        self.map_err(|source| IoError { path: path.as_ref().to_path_buf(), what, source })
    }
}
