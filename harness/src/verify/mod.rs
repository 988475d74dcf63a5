//! Verification: the FMI cross-check formats and comparison rules, the master that runs a
//! cross-check experiment, the golden regression traces and the references from outside
//! this code (the cell against PyBaMM, the closed loop against an independent solver).

pub mod cell;
pub mod closed_loop;
pub mod crosscheck;
pub mod golden;
pub mod master;
pub mod reference;
