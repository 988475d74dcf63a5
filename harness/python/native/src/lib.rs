//! # caev-py — the native extension of the `secure_caev` Python package
//!
//! `secure_caev._native` (built by the package's setup.py with setuptools-rust and the
//! `python` feature): the batched environment's plants, the core model stepped in Rust, and
//! the trainer's episode drawing for both Python environments. No physics here: the model is
//! [`caev_core`]'s, the episodes and the reward the trainer's and the core's.
//!
//! - [`episode`]: episode streams (the trainer's distribution), forced episodes;
//! - [`plant`]: one environment, stepped as `SecureCaev-v0` steps the FMU;
//! - [`batch`]: N environments on a thread pool, Gymnasium's autoreset;
//! - [`params`]: start values by name onto [`caev_core::Params`];
//! - [`bench`]: the core-limited rate (the core's own loop on the pool, no Python);
//! - `python` (feature `python`): the PyO3 module.

pub mod batch;
pub mod bench;
pub mod episode;
pub mod params;
pub mod plant;
#[cfg(feature = "python")]
mod python;
