//! Platoons of SecureCaev FMUs as SSP 1.0 systems: the package writer and reader ([`ssp`]),
//! the platoon's system ([`system`]), a fixed-step Jacobi master over the harness importer
//! ([`master`]), recorded runs with the string-stability figures ([`study`]), the CACC's
//! theoretical string-stability condition ([`theory`]), the figures ([`figures`]), the
//! `caev platoon` command ([`cli`]) and the study of `caev reproduce` ([`reproduce`]).

pub mod cli;
pub mod figures;
pub mod string_stability;
pub mod study;
pub mod system;
pub mod theory;

use crate::importer::ImportError;

/// Why a platoon could not be written, loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum PlatoonError {
    #[error(transparent)]
    Ssp(#[from] crate::ssp::SspError),
    #[error(transparent)]
    Import(#[from] ImportError),
    /// Settings the platoon or the master refuses (the message names them).
    #[error("{0}")]
    Invalid(String),
    #[error("initialising instance `{name}`")]
    Initialise { name: String, source: ImportError },
    /// A file operation (`context` names the file and what failed).
    #[error("{context}")]
    Io { context: String, source: std::io::Error },
    #[error("{context}")]
    Zip { context: String, source: zip::result::ZipError },
    #[error(transparent)]
    Plot(#[from] crate::plots::PlotError),
}

pub(crate) type Result<T, E = PlatoonError> = std::result::Result<T, E>;

/// The I/O error of the operation `context` describes.
pub(crate) fn io(context: String) -> impl FnOnce(std::io::Error) -> PlatoonError {
    move |source| PlatoonError::Io { context, source }
}

/// The zip error of the operation `context` describes.
pub(crate) fn zip_err(context: String) -> impl FnOnce(zip::result::ZipError) -> PlatoonError {
    move |source| PlatoonError::Zip { context, source }
}
