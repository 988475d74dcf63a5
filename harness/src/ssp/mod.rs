//! SSP 1.0 (System Structure and Parameterization) packages: the `.ssd` system description's
//! data model, its writer and reader, the structural checks that need no FMU, and the `.ssp`
//! zip (`SystemStructure.ssd` at the root, FMUs under `resources/`).
//!
//! Every error names the file, the line and the `.ssd` element it is about, e.g.
//! `SystemStructure.ssd:41: <ssd:Connection startElement="follower1" startConnector="w"
//! endElement="follower9" endConnector="leader.w_c">: unknown instance `follower9``.
//!
//! The subset read is the one a fixed-step co-simulation of FMUs needs: one `ssd:System` of
//! `ssd:Component`s (no nested systems), their `ssd:Connectors`, inline
//! `ssd:ParameterBindings`, `ssd:Connections`, `ssd:DefaultExperiment` and OSP's
//! `osp:FixedStepAlgorithm baseStepSize` annotation (what libcosim reads for the step).
//! Anything outside it that would change the meaning (an external `.ssv` file, a nested
//! system, a signal dictionary) is refused with an error, never ignored.
//!
//! Files: the data model ([`model`]), the structural checks ([`checks`]), the reader
//! ([`read`]) and writer ([`write`]) of `.ssd` text, packages ([`package`]), and a fixed-step
//! master that runs any such system of FMI 2.0 CS FMUs through the harness importer
//! ([`master`]). The platoon (`crate::platoon`) is one system built on it.

pub mod checks;
pub mod master;
pub mod model;
pub mod package;
pub mod read;
pub mod write;

pub use model::{Binding, Component, Connection, Connector, Kind, SspError, System, Type, Value};
pub use package::{write_package, Package, SSD_NAME};
pub use write::PARAMETER_SET;

use crate::importer::ImportError;

/// Why an SSP package could not be written, read or run.
#[derive(Debug, thiserror::Error)]
pub enum SystemError {
    /// A problem located at an element of the `.ssd`.
    #[error(transparent)]
    Ssp(#[from] SspError),
    #[error(transparent)]
    Import(#[from] ImportError),
    /// Settings the master refuses (the message names them).
    #[error("{0}")]
    Invalid(String),
    #[error("initialising instance `{name}`")]
    Initialise { name: String, source: ImportError },
    /// A file operation (`context` names the file and what failed).
    #[error("{context}")]
    Io { context: String, source: std::io::Error },
    #[error("{context}")]
    Zip { context: String, source: zip::result::ZipError },
}

pub(crate) type Result<T, E = SystemError> = std::result::Result<T, E>;

/// The I/O error of the operation `context` describes.
pub(crate) fn io(context: String) -> impl FnOnce(std::io::Error) -> SystemError {
    move |source| SystemError::Io { context, source }
}

/// The zip error of the operation `context` describes.
pub(crate) fn zip_err(context: String) -> impl FnOnce(zip::result::ZipError) -> SystemError {
    move |source| SystemError::Zip { context, source }
}
