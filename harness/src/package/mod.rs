//! Packing the FMU: the platforms and the check every binary passes ([`platform`]), the
//! builds and the archive ([`pack`]).

pub mod pack;
pub mod platform;
