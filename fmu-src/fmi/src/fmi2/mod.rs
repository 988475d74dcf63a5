//! FMI 2.0 Co-Simulation: the C types ([`types`], re-exported here), the 34 exported functions
//! ([`exports`]), their allowed-state masks ([`mask`]) and the `modelDescription.xml` dialect
//! ([`xml`]).

pub mod exports;
pub mod mask;
pub mod types;
pub mod xml;

pub use types::*;
