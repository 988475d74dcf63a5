//! PPO's hyperparameters (`[ppo]`), with their defaults and the Pendulum-v1 preset.

use super::ConfigError;
use serde::{Deserialize, Serialize};

/// The most parallel environments (one model instance each).
pub const MAX_ENVS: usize = 1024;
/// The most samples of one rollout (n_envs · n_steps, the length of the rollout's buffers).
pub const MAX_ROLLOUT: usize = 1 << 22;
/// The most agent steps of one training run.
pub const MAX_TOTAL_STEPS: usize = 1 << 40;
/// The most hidden layers, and units per layer, of the policy and value networks.
pub const MAX_LAYERS: usize = 16;
pub const MAX_WIDTH: usize = 4096;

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
        // Every size bounded before anything is allocated, the product without wrapping.
        if self.n_envs > MAX_ENVS {
            return bad("ppo.n_envs", &format!("{} is above the limit {MAX_ENVS}", self.n_envs));
        }
        let rollout = match self.n_envs.checked_mul(self.n_steps) {
            Some(r) if r <= MAX_ROLLOUT => r,
            _ => {
                return bad(
                    "ppo.n_steps",
                    &format!(
                        "n_envs·n_steps = {}·{} is above the limit {MAX_ROLLOUT}",
                        self.n_envs, self.n_steps
                    ),
                )
            }
        };
        if self.batch_size == 0 || self.batch_size > rollout {
            return bad("ppo.batch_size", "must be in 1..=n_envs·n_steps");
        }
        if self.total_steps < rollout {
            return bad("ppo.total_steps", "must be ≥ n_envs·n_steps (one rollout)");
        }
        if self.total_steps > MAX_TOTAL_STEPS {
            return bad(
                "ppo.total_steps",
                &format!("{} is above the limit {MAX_TOTAL_STEPS}", self.total_steps),
            );
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad("ppo.hidden", "needs at least one hidden layer, all widths ≥ 1");
        }
        if self.hidden.len() > MAX_LAYERS || self.hidden.iter().any(|&w| w > MAX_WIDTH) {
            return bad("ppo.hidden", &format!("at most {MAX_LAYERS} layers of at most {MAX_WIDTH} units"));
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
