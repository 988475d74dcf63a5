//! The verification harness: a Rust importer for FMI 2.0 Co-Simulation FMUs, the FMI
//! cross-check file formats and comparison rules, and the golden reference traces.

// `!(x <= y)` is how NaN is counted as a failure along with out-of-tolerance values; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod boundary;
pub mod campaign;
pub mod crosscheck;
pub mod importer;
pub mod plots;
pub mod report;
pub mod sweep;
pub mod verify;
