//! The verification harness: a Rust importer for FMI 2.0 Co-Simulation FMUs ([`importer`]),
//! the FMI cross-check formats, the golden traces and the references ([`verify`]), the FMU's
//! packer ([`package`]), the one attacked run ([`run`]) and the studies run through it
//! ([`sweep`], [`campaign`], [`ssp`] and [`platoon`], the reproduction [`report`]). The `caev`
//! binary (`main.rs`, `cli/`) is a thin command line over this library. `docs/ARCHITECTURE.md`
//! has the map of every file and the direction of the dependencies.

// `!(x <= y)` is how NaN is counted as a failure along with out-of-tolerance values; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod campaign;
pub mod csvout;
pub mod error;
pub mod importer;
pub mod limits;
pub mod modes;
pub mod package;
pub mod platoon;
pub mod plots;
pub mod report;
pub mod run;
pub mod ssp;
pub mod sweep;
pub mod verify;
