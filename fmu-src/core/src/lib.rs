//! # caev-core — secure control of a connected autonomous electric vehicle
//!
//! The model core of the project (no FMI here): the ego follower of a CACC platoon whose
//! single-particle-model battery feeds the powertrain through a BMS current loop, attacked on
//! the communicated acceleration (Δa) and on the battery current sensor (ΔI), and defended by
//! residual generators plus a defender that adds u_RL. One module per block of the paper
//! (Vyas & Dey, "Secure Control of Connected and Autonomous Electrified Vehicles Under
//! Adversarial Cyber-Attacks"); `docs/SPEC.md` is the authority on what is computed.

// `!(x > y)` is how this crate rejects NaN along with out-of-range values; keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod attack;
pub mod battery;
pub mod bms;
pub mod cacc;
pub mod defender;
pub mod enumeration;
mod enumeration_clap;
pub mod error;
pub mod inputs;
pub mod leader;
pub mod link;
pub mod metrics;
pub mod model;
pub mod noise;
pub mod nominal;
pub mod parameters;
pub mod policy;
pub mod residual;
pub mod scenario;
pub mod vehicle;

pub use attack::Attack;
pub use defender::{Defender, DefenderMode, Observation};
pub use enumeration::Enumeration;
pub use error::{ModelError, ParamError, Range, StiffnessError};
pub use metrics::Metrics;
pub use model::{Inputs, Model, Outputs, Params, State, SIGNALS};
