//! # caev-train — PPO for the CAEV defender
//!
//! A self-contained PPO trainer (hand-written 2 → 64 → 64 → 1 tanh MLPs with manual
//! backprop on `nalgebra`, every gradient checked against finite differences), its
//! correctness anchor (a port of Gymnasium's Pendulum-v1), the CAEV environment over the
//! core model, and the `caev train` command. Seeded and deterministic: the same seed and
//! configuration give bit-identical weights.
//!
//! - [`mlp`]: the networks; [`ppo`]: the algorithm (CleanRL / SB3 semantics), over the
//!   [`agent`], its [`loss`], the [`adam`] optimiser and the observation normaliser
//!   ([`normalize`]);
//! - [`env`](mod@env): the CAEV environment, its [`episodes`] (drawing, the validation and
//!   test sets, the reward and the metrics); [`pendulum`]: Pendulum-v1;
//! - [`config`]: hyperparameters (TOML/JSON, documented defaults, presets);
//! - [`export`]: the `caev-ppo-policy` file the core embeds; [`defender`]: training the CAEV
//!   defender end to end; [`study`]: the defenders' study (`caev train --study`: seeds,
//!   ablations, the held-out test set); [`cli`]: `caev train`.

pub mod adam;
pub mod agent;
pub mod cli;
pub mod config;
pub mod defender;
pub mod env;
pub mod episodes;
pub mod export;
pub mod loss;
pub mod mlp;
pub mod normalize;
pub mod pendulum;
pub mod plot;
pub mod ppo;
pub mod rng;
pub mod study;

pub use cli::{run as cli_main, TrainArgs};
pub use config::{PpoConfig, TrainConfig};
