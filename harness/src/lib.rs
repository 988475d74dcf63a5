//! The verification harness: a Rust importer for FMI 2.0 Co-Simulation FMUs, the FMI
//! cross-check file formats and comparison rules, and the golden reference traces.

// `!(x <= y)` is how NaN is counted as a failure along with out-of-tolerance values; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod boundary;
pub mod campaign;
pub mod crosscheck;
pub mod fmi2;
pub mod importer;
pub mod modes;
pub mod platform;
pub mod platoon;
pub mod plots;
pub mod reference;
pub mod reference_loop;
pub mod report;
pub mod robustness;
pub mod sweep;
pub mod verify;
