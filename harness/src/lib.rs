//! The verification harness: a Rust importer for FMI 2.0 Co-Simulation FMUs, the FMI
//! cross-check file formats and comparison rules, the golden reference traces, the FMU's
//! packer and the studies run through it (sweeps, campaigns, platoons, the reproduction
//! report). The `caev` binary (`main.rs`, `cli/`) is a thin command line over this library.

// `!(x <= y)` is how NaN is counted as a failure along with out-of-tolerance values; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod campaign;
pub mod csvout;
pub mod error;
pub mod importer;
pub mod modes;
pub mod package;
pub mod platoon;
pub mod plots;
pub mod report;
pub mod run;
pub mod ssp;
pub mod sweep;
pub mod verify;
