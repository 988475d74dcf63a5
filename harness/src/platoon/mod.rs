//! Platoons of SecureCaev FMUs as SSP 1.0 systems, built on the generic SSP code
//! ([`crate::ssp`]: packages, checks, the fixed-step master): the platoon's system
//! ([`system`]), recorded runs with their summaries ([`study`]), the CACC's theoretical
//! string-stability condition ([`theory`]), the figures ([`figures`]), the string-stability
//! study of `caev reproduce` and `caev platoon --study` ([`string_stability`]) and the
//! `caev platoon` command ([`cli`]).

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
    System(#[from] crate::ssp::SystemError),
    #[error(transparent)]
    Ssp(#[from] crate::ssp::SspError),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    NoCode(#[from] crate::modes::NoCode),
    /// Settings the platoon refuses (the message names them).
    #[error("{0}")]
    Invalid(String),
    /// A file operation (`context` names the file and what failed).
    #[error("{context}")]
    Io { context: String, source: std::io::Error },
    #[error(transparent)]
    Plot(#[from] crate::plots::PlotError),
}

pub(crate) type Result<T, E = PlatoonError> = std::result::Result<T, E>;

/// The I/O error of the operation `context` describes.
pub(crate) fn io(context: String) -> impl FnOnce(std::io::Error) -> PlatoonError {
    move |source| PlatoonError::Io { context, source }
}
