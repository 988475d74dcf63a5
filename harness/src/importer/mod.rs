//! A Rust importer for any FMI 2.0 Co-Simulation FMU, over `libloading` (the function types in
//! [`fmi2`]) and `quick-xml` (the model description): it builds with Rust alone. Files: the
//! model description ([`description`]), the archive and the loaded binary ([`archive`]), the
//! platforms of the `binaries/` layout ([`platform`]), the callbacks an instance gets
//! ([`callbacks`]) and the instance itself ([`slave`]).
//!
//! [`Fmu::open`] unpacks the archive, reads the model description, checks the FMI version,
//! the Co-Simulation interface, the platform binary, and that **every** FMI 2.0 function a
//! co-simulation master may call is exported — before the first call into the library.
//! [`Fmu::instantiate`] returns a [`Slave`], whose drop calls `fmi2FreeInstance` on every path.
//! Every error names the FMU, and where it applies the function, the variable, the status and
//! the FMU's last log message.

pub mod archive;
pub mod callbacks;
pub mod description;
pub mod fmi2;
pub mod platform;
pub mod slave;

pub use archive::Fmu;
pub use description::{Causality, VarType, Variable};
pub use fmi2::REQUIRED_SYMBOLS;
pub use slave::Slave;

use thiserror::Error;

/// Why an FMU could not be used.
#[derive(Debug, Error)]
pub enum ImportError {
    #[error("{fmu}: cannot read: {source}")]
    Io { fmu: String, source: std::io::Error },
    #[error("{fmu}: not a valid FMU archive (zip): {message}")]
    Archive { fmu: String, message: String },
    #[error("{fmu}: modelDescription.xml: {message}")]
    ModelDescription { fmu: String, message: String },
    #[error("{fmu}: FMI version {found} is not supported (this importer reads FMI 2.0)")]
    Version { fmu: String, found: String },
    #[error("{fmu}: the FMU has no Co-Simulation interface")]
    NoCoSimulation { fmu: String },
    #[error("{fmu}: no binary for this platform ({expected}); the archive has: {found}")]
    Platform { fmu: String, expected: String, found: String },
    #[error("{fmu}: {library}: cannot load the shared library: {message}")]
    Load { fmu: String, library: String, message: String },
    #[error("{fmu}: the binary does not export `{symbol}` (an FMI 2.0 CS FMU must export all 34 functions)")]
    MissingSymbol { fmu: String, symbol: String },
    #[error("{fmu}: fmi2Instantiate returned NULL for instance `{instance}`")]
    Instantiate { fmu: String, instance: String },
    #[error("{fmu}: unknown variable `{name}`")]
    UnknownVariable { fmu: String, name: String },
    #[error("{fmu}: variable `{name}` is a {kind} variable; cannot set or get it as Real/Integer")]
    VariableType { fmu: String, name: String, kind: String },
    #[error("{fmu}: `{name}` = {value}: this mode has no FMU code (it cannot be set through the FMU)")]
    NoCode { fmu: String, name: String, value: &'static str },
    #[error("{fmu}: {function} returned {status}{context}")]
    Call { fmu: String, function: &'static str, status: String, context: String },
}
