//! What the two kinds of reference (the cell against PyBaMM, [`super::cell`]; the closed loop
//! against the independent solver, [`super::closed_loop`]) share: their error, and the one
//! comparison of a quantity with its tolerance.

use super::crosscheck::FileError;
use super::golden::VerifyError;
use crate::error::IoError;
use crate::importer::ImportError;
use std::path::{Path, PathBuf};

/// Why a reference case could not be read, run or checked.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Format(#[from] FileError),
    #[error(transparent)]
    Verify(#[from] VerifyError),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    Param(#[from] caev_core::ParamError),
    #[error(transparent)]
    Profile(#[from] caev_core::battery::ProfileError),
    #[error(transparent)]
    Model(#[from] caev_core::ModelError),
    /// A JSON file of the case that does not parse (`what` says which).
    #[error("{}: {what}", path.display())]
    Json { path: PathBuf, what: &'static str, source: serde_json::Error },
    /// A case that lacks what the check needs (the message names the file).
    #[error("{0}")]
    Case(String),
}

pub type Result<T, E = ReferenceError> = std::result::Result<T, E>;

/// The error of a JSON file `path` that is not `what` it should be.
pub fn json<'a>(path: &'a Path, what: &'static str) -> impl FnOnce(serde_json::Error) -> ReferenceError + 'a {
    move |source| ReferenceError::Json { path: path.to_path_buf(), what, source }
}

/// Which reference a check compares with (it decides how the check is shown).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Our cell against PyBaMM's SPM.
    Cell,
    /// The FMU against the independent closed-loop solver.
    ClosedLoop,
}

/// One compared quantity of one case: the largest difference against its tolerance.
#[derive(Debug, Clone)]
pub struct Check {
    pub source: Source,
    pub case: String,
    /// The signal (or `cutoff_time`, `samples`) compared.
    pub quantity: String,
    pub max_abs: f64,
    pub tolerance: f64,
}

impl Check {
    pub fn ok(&self) -> bool {
        self.max_abs <= self.tolerance
    }
}

impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ok = if self.ok() { "ok" } else { "FAIL" };
        let (case, q, d, tol) = (&self.case, &self.quantity, self.max_abs, self.tolerance);
        match self.source {
            Source::Cell => {
                write!(f, "{case:<18} {q:<12} max |ours − PyBaMM| = {d:.3e}, tolerance {tol:.3e}  {ok}")
            }
            Source::ClosedLoop => {
                write!(f, "{case:<18} {q:<10} max |FMU − reference| = {d:.3e}, tolerance {tol:.3e}  {ok}")
            }
        }
    }
}
