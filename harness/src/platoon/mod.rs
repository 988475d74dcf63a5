//! Platoons of SecureCaev FMUs as SSP 1.0 systems: the package writer and reader ([`ssp`]),
//! the platoon's system ([`system`]), a fixed-step Jacobi master over the harness importer
//! ([`master`]), recorded runs with the string-stability figures ([`study`]), the CACC's
//! theoretical string-stability condition ([`theory`]), the figures ([`figures`]), the
//! `caev platoon` command ([`cli`]) and the study of `caev reproduce` ([`reproduce`]).

pub mod cli;
pub mod figures;
pub mod master;
pub mod reproduce;
pub mod ssp;
pub mod study;
pub mod system;
pub mod theory;
