//! Hyperparameters and environment settings, read from TOML or JSON. Every field has a
//! documented default; unknown fields are rejected so a typo never silently does nothing.
//! Plain configuration types only (the lowest module of the trainer: it imports neither the
//! environment nor PPO): PPO's hyperparameters ([`ppo`]), the environment's episodes and the
//! policy structure ([`env`]), the checkpoint selection and the file they are read from (here).

pub mod env;
pub mod ppo;

pub use env::{CaevEnvConfig, StructureSpec};
pub use ppo::PpoConfig;

use caev_core::leader::LeaderProfile as Leader;
use caev_core::policy::{Base, Structure};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Checkpoint selection on a validation set (disjoint from every reported case; see
/// `CaevEnv::validation_specs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectConfig {
    /// Validation episodes (0: keep the final weights, as the paper does).
    pub episodes: usize,
    /// Evaluate the deterministic policy every this many updates (and after the last).
    pub every: usize,
}

impl Default for SelectConfig {
    fn default() -> Self {
        SelectConfig { episodes: 0, every: 10 }
    }
}

/// A `caev train` configuration file: `[ppo]`, `[env]` and `[select]` tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    pub ppo: PpoConfig,
    pub env: CaevEnvConfig,
    pub select: SelectConfig,
}

impl TrainConfig {
    /// The paper's budget [SPEC §7]: 500 episodes × 300 agent steps (T_s = 0.1 s), the
    /// paper's reward scaled by 1e-3 for learning, one environment, 1500-step rollouts.
    pub fn paper() -> TrainConfig {
        let env = CaevEnvConfig::default();
        let ppo = PpoConfig {
            total_steps: env.episodes * env.episode_steps,
            // Rollouts of 5 whole episodes: exactly 100 updates for 500 × 300.
            n_steps: 5 * env.episode_steps,
            batch_size: 60,
            reward_scale: 1e-3,
            ..PpoConfig::default()
        };
        TrainConfig { ppo, env, select: SelectConfig::default() }
    }

    /// The recommended configuration (the deployed `defender.mode = "ppo"`): the
    /// incremental-odd structure on `[e, r_v, r_v_prev, u_prev]` on top of the baseline's
    /// increment (residual policy learning), trained on what the report tests: episodes
    /// anywhere along US06, UDDS and HWFET (stops after the onset, cruise, accelerations),
    /// onsets before and during stops, |Δa| ≤ 16 m/s² and |ΔI| ≤ 50 A of both signs, steps,
    /// ramps, sines and pulses that may end inside the episode, 15 % attack-free episodes.
    /// Shaping (learning only, paper reward units): `−100·e²` and the one-sided
    /// `−1000·min(0, d − d_r)²`; no `u²` term (it pays for under-cancelling). The checkpoint
    /// is the best of every 20th update (and the last) on 48 validation episodes.
    pub fn recommended() -> TrainConfig {
        let mut c = TrainConfig::paper();
        let e = &mut c.env;
        e.episodes = 1000;
        e.leaders = vec![Leader::Us06, Leader::Udds, Leader::Hwfet];
        e.time_offset_max = 10_000.0;
        e.delta_a_max = 16.0;
        e.delta_i_max = 50.0;
        e.p_nominal = 0.15;
        e.p_single_channel = 0.5;
        e.onset_max = 20.0;
        e.p_ramp = 0.15;
        e.p_sine = 0.15;
        e.p_pulse = 0.15;
        e.p_attack_end = 0.3;
        e.shaping_e2 = 100.0;
        e.shaping_margin2 = 1000.0;
        e.structure = Structure::IncrementalOdd;
        e.base = Base::Baseline;
        e.observation = vec!["e".into(), "r_v".into(), "r_v_prev".into(), "u_prev".into()];
        // Domain randomisation: the plant deviates from the defender's nominal model by up to
        // 20 % (lag, gain, capacity; film resistance up to 0.01 Ω, ±10 K), the sensors carry
        // up to twice the typical noise, and the detector's threshold is 0.3 m/s² at typical
        // noise (P(|r_v| > 0.3) < 1e-4 per sample there; SPEC §12.4).
        e.mismatch = 0.2;
        e.noise_max = 2.0;
        e.threshold = 0.3;
        // The further attack surfaces the plant has: the communicated speed and the voltage
        // sensor, in 30 % of the attacked episodes.
        e.p_extra_surface = 0.3;
        e.delta_w_max = 3.0;
        e.delta_v_max = 0.2;
        c.ppo.total_steps = e.episodes * e.episode_steps;
        c.ppo.log_std_init = -2.0;
        c.select = SelectConfig { episodes: 48, every: 20 };
        c
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.ppo.validate()?;
        self.env.validate()?;
        if self.select.episodes > 0 && self.select.every == 0 {
            return Err(ConfigError::Field { field: "select.every", why: "must be ≥ 1".into() });
        }
        Ok(())
    }

    /// Parse TOML, or JSON when `name` ends in `.json`.
    pub fn from_str_named(text: &str, name: &str) -> Result<TrainConfig, ConfigError> {
        let c: TrainConfig = if name.ends_with(".json") {
            serde_json::from_str(text)
                .map_err(|e| ConfigError::Parse { path: name.into(), message: e.to_string() })?
        } else {
            toml::from_str(text)
                .map_err(|e| ConfigError::Parse { path: name.into(), message: e.to_string() })?
        };
        c.validate().map_err(|e| ConfigError::Invalid { path: name.into(), source: Box::new(e) })?;
        Ok(c)
    }

    pub fn load(path: &Path) -> Result<TrainConfig, ConfigError> {
        let name = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| ConfigError::Io { path: name.clone(), source: e })?;
        TrainConfig::from_str_named(&text, &name)
    }
}

/// Why a configuration cannot be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: {source}")]
    Invalid { path: String, source: Box<ConfigError> },
    #[error("`{field}` {why}")]
    Field { field: &'static str, why: String },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_presets_are_valid() {
        TrainConfig::default().validate().unwrap();
        TrainConfig::paper().validate().unwrap();
        assert_eq!(TrainConfig::paper().ppo.total_steps, 150_000);
        PpoConfig::pendulum().validate().unwrap();
    }

    /// The documented files `configs/{paper,recommended}.toml` are exactly the presets.
    #[test]
    fn shipped_config_files_equal_the_presets() {
        for (name, preset) in [("paper", TrainConfig::paper()), ("recommended", TrainConfig::recommended())] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs").join(format!("{name}.toml"));
            assert_eq!(TrainConfig::load(&path).unwrap(), preset, "{}", path.display());
        }
    }

    #[test]
    fn toml_round_trip_and_errors_name_the_field() {
        let c = TrainConfig::paper();
        let text = toml::to_string(&c).unwrap();
        assert_eq!(TrainConfig::from_str_named(&text, "x.toml").unwrap(), c);
        let e = TrainConfig::from_str_named("[ppo]\ngamma = 1.5\n", "bad.toml").unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("ppo.gamma"), "{e}");
        let e = TrainConfig::from_str_named("[ppo]\ngama = 0.9\n", "typo.toml").unwrap_err().to_string();
        assert!(e.contains("typo.toml") && e.contains("gama"), "{e}");
        // The modes are the core's typed enumerations: an unknown name is refused with the allowed ones.
        let e =
            TrainConfig::from_str_named("[env]\nstructure = \"odd\"\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("structure") && e.contains("incremental-odd"), "{e}");
        let e = TrainConfig::from_str_named("[env]\nleaders = [\"constant\"]\n", "l.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("env.leaders") && e.contains("not a drive cycle"), "{e}");
    }
}
