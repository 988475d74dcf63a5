//! The verification harness: a Rust importer for FMI 2.0 Co-Simulation FMUs, the FMI
//! cross-check file formats and comparison rules, and the golden reference traces.

pub mod crosscheck;
pub mod importer;
pub mod plots;
pub mod report;
pub mod sweep;
pub mod verify;
