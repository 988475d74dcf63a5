//! Hyperparameters and environment settings, read from TOML or JSON. Every field has a
//! documented default; unknown fields are rejected so a typo never silently does nothing.
//! Plain configuration types only (the lowest module of the trainer: it imports neither the
//! environment nor PPO).

use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile as Leader;
use caev_core::policy::{Base, Structure, FEATURES, RESIDUAL_FEATURES};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// PPO hyperparameters (names and meaning as in Stable-Baselines3 / CleanRL).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Seed of every random stream (init, sampling, shuffling, environment).
    pub seed: u64,
    /// Agent steps to collect in total (over all environments).
    pub total_steps: usize,
    /// Environments stepped in lockstep per rollout.
    pub n_envs: usize,
    /// Steps per environment per rollout (rollout size = n_envs · n_steps).
    pub n_steps: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the run (CleanRL's `anneal_lr`).
    pub anneal_lr: bool,
    /// Adam ε (1e-5 as in CleanRL and SB3's PPO).
    pub adam_eps: f64,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// Surrogate clip ε.
    pub clip_range: f64,
    /// Value-function clip (None: unclipped value loss, SB3's default).
    pub clip_range_vf: Option<f64>,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value-loss coefficient (loss = pg − c_e·H + c_v·MSE).
    pub vf_coef: f64,
    /// Global gradient-norm clip over all parameters.
    pub max_grad_norm: f64,
    /// Stop an update's epochs early when the approximate KL exceeds 1.5 × this (SB3).
    pub target_kl: Option<f64>,
    /// Normalise advantages within each minibatch.
    pub norm_adv: bool,
    /// Hidden widths of both the policy and the value network (tanh).
    pub hidden: Vec<usize>,
    /// Initial state-independent log σ (in normalised action units).
    pub log_std_init: f64,
    /// Running observation normalisation (frozen and exported with the weights).
    pub norm_obs: bool,
    /// Clip of normalised observations.
    pub obs_clip: f64,
    /// Constant factor on the environment reward before learning.
    pub reward_scale: f64,
    /// Divide rewards by the running std of the discounted return (Gymnasium NormalizeReward).
    pub norm_reward: bool,
    /// Clip of normalised rewards.
    pub reward_clip: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            seed: 1,
            total_steps: 150_000,
            n_envs: 1,
            n_steps: 2048,
            batch_size: 64,
            n_epochs: 10,
            learning_rate: 3e-4,
            anneal_lr: false,
            adam_eps: 1e-5,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_range: 0.2,
            clip_range_vf: None,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            target_kl: None,
            norm_adv: true,
            hidden: vec![64, 64],
            log_std_init: 0.0,
            norm_obs: true,
            obs_clip: 10.0,
            reward_scale: 1.0,
            norm_reward: false,
            reward_clip: 10.0,
        }
    }
}

impl PpoConfig {
    /// Pendulum-v1, 100 k steps: the rl-baselines3-zoo settings (n_envs 4, n_steps 1024,
    /// γ 0.9, λ 0.95, 10 epochs, lr 1e-3, clip 0.2, no entropy) with plain Gaussian actions
    /// instead of gSDE; see `pendulum_benchmark` in the crate docs for the measured return.
    pub fn pendulum() -> PpoConfig {
        PpoConfig {
            total_steps: 100_000,
            n_envs: 4,
            n_steps: 1024,
            batch_size: 64,
            n_epochs: 10,
            learning_rate: 1e-3,
            gamma: 0.9,
            gae_lambda: 0.95,
            ent_coef: 0.0,
            reward_scale: 0.1,
            ..PpoConfig::default()
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &'static str, why: &str| Err(ConfigError::Field { field, why: why.into() });
        if self.n_envs == 0 {
            return bad("ppo.n_envs", "must be ≥ 1");
        }
        if self.n_steps == 0 {
            return bad("ppo.n_steps", "must be ≥ 1");
        }
        if self.batch_size == 0 || self.batch_size > self.n_envs * self.n_steps {
            return bad("ppo.batch_size", "must be in 1..=n_envs·n_steps");
        }
        if self.total_steps < self.n_envs * self.n_steps {
            return bad("ppo.total_steps", "must be ≥ n_envs·n_steps (one rollout)");
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad("ppo.hidden", "needs at least one hidden layer, all widths ≥ 1");
        }
        for (field, v, lo, hi) in [
            ("ppo.learning_rate", self.learning_rate, 0.0, 1.0),
            ("ppo.gamma", self.gamma, 0.0, 1.0),
            ("ppo.gae_lambda", self.gae_lambda, 0.0, 1.0),
            ("ppo.clip_range", self.clip_range, 0.0, 1.0),
        ] {
            if !(v > lo && v <= hi) {
                return bad(field, &format!("{v} is outside ({lo}, {hi}]"));
            }
        }
        for (field, v) in [
            ("ppo.adam_eps", self.adam_eps),
            ("ppo.max_grad_norm", self.max_grad_norm),
            ("ppo.obs_clip", self.obs_clip),
            ("ppo.reward_scale", self.reward_scale),
            ("ppo.reward_clip", self.reward_clip),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, &format!("{v} must be finite and > 0"));
            }
        }
        for (field, v) in [("ppo.ent_coef", self.ent_coef), ("ppo.vf_coef", self.vf_coef)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, &format!("{v} must be finite and ≥ 0"));
            }
        }
        if !self.log_std_init.is_finite() {
            return bad("ppo.log_std_init", "must be finite");
        }
        Ok(())
    }
}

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

/// Episode and attack distribution of the CAEV environment, and the policy structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CaevEnvConfig {
    /// Training episodes (the run's budget is `episodes · episode_steps` agent steps).
    pub episodes: usize,
    /// Agent steps per episode (300 in the paper).
    pub episode_steps: usize,
    /// Agent sample time T_s (s).
    pub sample_time: f64,
    /// Probability of an attack-free episode.
    pub p_nominal: f64,
    /// Probability (of the attacked episodes) that only one channel is attacked, chosen 50/50.
    pub p_single_channel: f64,
    /// |Δa| ~ U(0, delta_a_max) (m/s²), sign ±1 with equal probability.
    pub delta_a_max: f64,
    /// |ΔI| ~ U(0, delta_i_max) (A), sign ±1 with equal probability.
    pub delta_i_max: f64,
    /// Probability that the attack starts at the episode's first sample (as in Case 1).
    pub p_onset_zero: f64,
    /// Otherwise the onset is uniform on the agent grid in (0, onset_max] (s).
    pub onset_max: f64,
    /// Learning-only shaping `−shaping_e2·e²` [reward units per m²] added to the paper's
    /// reward (0: the paper's reward alone). Reported rewards are always the paper's.
    pub shaping_e2: f64,
    /// Learning-only shaping `−shaping_u2·u_RL²` [reward units per (m/s²)²] (0: none). It pays
    /// the agent to cancel less, so the recommended preset leaves it at 0.
    pub shaping_u2: f64,
    /// Learning-only shaping `−shaping_du2·(u_k − u_{k−1})²` against chattering (0: none).
    pub shaping_du2: f64,
    /// Learning-only one-sided shaping `−shaping_margin2·min(0, d − d_r)²` [reward units per
    /// m²]: penalises only d < d_r (the paper's safety criterion), never a larger gap.
    pub shaping_margin2: f64,
    /// Episode start in the cycle ~ U(0, min(time_offset_max, cycle length − episode)) (s)
    /// on a 1-s grid (0: always from the cycle's start, the standstill of Case 1).
    pub time_offset_max: f64,
    /// Leader cycles episodes are drawn from (uniformly): `us06`, `udds`, `hwfet`.
    pub leaders: Vec<Leader>,
    /// Probability that a channel's profile is a ramp `±m/T_r·t` capped at m (T_r ~ U(1, 10) s).
    pub p_ramp: f64,
    /// … a sine of amplitude m, frequency ~ U(0.02, 0.5) Hz, random phase.
    pub p_sine: f64,
    /// … a pulse train of amplitude m, period ~ U(2, 10) s, duty ~ U(0.2, 0.8) (else a step).
    pub p_pulse: f64,
    /// Probability that an attack ends inside the episode (end uniform after the onset).
    pub p_attack_end: f64,
    /// Policy structure: `memoryless` (the paper's) or `incremental-odd`.
    pub structure: Structure,
    /// Increment the incremental structure adds to: `none` or `baseline`.
    pub base: Base,
    /// The policy's inputs, distinct names from `e`, `r_v`, `r_v_prev`, `u_prev`.
    pub observation: Vec<String>,
    /// The paper's gate "if r_v = 0 the agent takes u_RL = 0" (u = 0 when |r_v| ≤ gate);
    /// none: off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<f64>,
}

impl Default for CaevEnvConfig {
    fn default() -> Self {
        CaevEnvConfig {
            episodes: 500,
            episode_steps: 300,
            sample_time: 0.1,
            p_nominal: 0.1,
            p_single_channel: 0.3,
            delta_a_max: 10.0,
            delta_i_max: 5.0,
            p_onset_zero: 0.3,
            onset_max: 10.0,
            time_offset_max: 0.0,
            shaping_e2: 0.0,
            shaping_u2: 0.0,
            shaping_du2: 0.0,
            shaping_margin2: 0.0,
            leaders: vec![Leader::Us06],
            p_ramp: 0.0,
            p_sine: 0.0,
            p_pulse: 0.0,
            p_attack_end: 0.0,
            structure: Structure::Memoryless,
            base: Base::None,
            observation: vec!["e".into(), "r_v".into()],
            gate: None,
        }
    }
}

/// The policy structure named by a configuration, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureSpec {
    pub structure: Structure,
    pub base: Base,
    pub gate: Option<f64>,
    /// Each input's index in [`FEATURES`].
    pub features: Vec<usize>,
    /// Inputs negated in the odd structure's mirrored evaluation.
    pub odd: Vec<bool>,
}

impl CaevEnvConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError::Field;
        let bad = |field: &'static str, why: String| Err(Field { field, why });
        if self.episodes == 0 || self.episode_steps == 0 {
            return bad("env.episodes/episode_steps", "must be ≥ 1".into());
        }
        for (f, v) in [
            ("env.p_nominal", self.p_nominal),
            ("env.p_single_channel", self.p_single_channel),
            ("env.p_onset_zero", self.p_onset_zero),
            ("env.p_ramp", self.p_ramp),
            ("env.p_sine", self.p_sine),
            ("env.p_pulse", self.p_pulse),
            ("env.p_attack_end", self.p_attack_end),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(f, format!("{v} is not a probability"));
            }
        }
        if self.p_ramp + self.p_sine + self.p_pulse > 1.0 {
            return bad("env.p_ramp + p_sine + p_pulse", "must be ≤ 1 (the rest are steps)".into());
        }
        for (f, v) in [
            ("env.delta_a_max", self.delta_a_max),
            ("env.delta_i_max", self.delta_i_max),
            ("env.onset_max", self.onset_max),
            ("env.time_offset_max", self.time_offset_max),
            ("env.shaping_e2", self.shaping_e2),
            ("env.shaping_u2", self.shaping_u2),
            ("env.shaping_du2", self.shaping_du2),
            ("env.shaping_margin2", self.shaping_margin2),
            ("env.gate", self.gate.unwrap_or(0.0)),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("{v} must be finite and ≥ 0"));
            }
        }
        if !(self.sample_time.is_finite() && self.sample_time > 0.0) {
            return bad("env.sample_time", format!("{} must be > 0", self.sample_time));
        }
        if self.leaders.is_empty() {
            return bad("env.leaders", "needs at least one of us06, udds, hwfet".into());
        }
        for l in &self.leaders {
            if l.table().is_none() {
                let cycles: Vec<&str> =
                    Leader::all().filter(|p| p.table().is_some()).map(|p| p.name()).collect();
                return bad(
                    "env.leaders",
                    format!("`{l}` is not a drive cycle (allowed: {})", cycles.join(", ")),
                );
            }
        }
        self.structure_spec().map(|_| ())
    }

    /// The structure, base, gate and inputs, checked.
    pub fn structure_spec(&self) -> Result<StructureSpec, ConfigError> {
        use ConfigError::Field;
        let (structure, base) = (self.structure, self.base);
        if base == Base::Baseline && structure != Structure::IncrementalOdd {
            return Err(Field {
                field: "env.base",
                why: "`baseline` needs structure = incremental-odd".into(),
            });
        }
        let mut features = Vec::new();
        for name in &self.observation {
            match FEATURES.iter().position(|f| f == name) {
                Some(i) if !features.contains(&i) => features.push(i),
                _ => {
                    return Err(Field {
                        field: "env.observation",
                        why: format!("`{name}` is unknown or repeated (allowed, distinct: {FEATURES:?})"),
                    })
                }
            }
        }
        if features.is_empty() {
            return Err(Field { field: "env.observation", why: "needs at least one input".into() });
        }
        let odd: Vec<bool> = features
            .iter()
            .map(|f| structure == Structure::IncrementalOdd && RESIDUAL_FEATURES.contains(f))
            .collect();
        if structure == Structure::IncrementalOdd && !odd.contains(&true) {
            return Err(Field {
                field: "env.observation",
                why: "the incremental-odd structure needs r_v or r_v_prev".into(),
            });
        }
        Ok(StructureSpec { structure, base, gate: self.gate, features, odd })
    }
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
        let e = TrainConfig::from_str_named("[env]\nstructure = \"odd\"\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("structure") && e.contains("incremental-odd"), "{e}");
        let e = TrainConfig::from_str_named("[env]\nleaders = [\"constant\"]\n", "l.toml").unwrap_err().to_string();
        assert!(e.contains("env.leaders") && e.contains("not a drive cycle"), "{e}");
    }
}
