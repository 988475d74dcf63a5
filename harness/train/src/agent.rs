//! The agent: policy (mean) and value MLPs (tanh), a state-independent log σ, the observation
//! normaliser, and the Gaussian log-density of its actions; with the gradients of every
//! parameter.

use crate::config::PpoConfig;
use crate::mlp::{Grads, Mlp};
use crate::normalize::{ObsNorm, RunningMeanStd};
use crate::rng::Stream;

/// ln(2π)/2
pub(crate) const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Policy (mean) network, value network, log σ and the observation normaliser.
#[derive(Debug, Clone, PartialEq)]
pub struct Agent {
    pub actor: Mlp,
    pub critic: Mlp,
    pub log_std: f64,
    pub obs_norm: ObsNorm,
    pub action_scale: f64,
    /// Raw inputs negated in the odd mean `μ(o) − μ(o′)` (empty: the plain mean `μ(o)`).
    pub mirror: Vec<bool>,
    /// The env receives `clip(a, −1, 1)·scale` (else `a·scale`).
    pub clip: bool,
}

/// Gradients of every parameter of an [`Agent`].
#[derive(Debug, Clone, PartialEq)]
pub struct AgentGrads {
    pub actor: Grads,
    pub critic: Grads,
    pub log_std: f64,
}

impl AgentGrads {
    pub fn zeros_like(a: &Agent) -> AgentGrads {
        AgentGrads { actor: Grads::zeros_like(&a.actor), critic: Grads::zeros_like(&a.critic), log_std: 0.0 }
    }
    pub(crate) fn norm(&self) -> f64 {
        (self.actor.sum_sq() + self.critic.sum_sq() + self.log_std * self.log_std).sqrt()
    }
    pub(crate) fn scale(&mut self, s: f64) {
        self.actor.scale(s);
        self.critic.scale(s);
        self.log_std *= s;
    }
    pub(crate) fn tensors(&self) -> Vec<&[f64]> {
        let mut v = self.actor.tensors();
        v.extend(self.critic.tensors());
        v.push(std::slice::from_ref(&self.log_std));
        v
    }
}

impl Agent {
    pub fn new(obs_dim: usize, action_scale: f64, cfg: &PpoConfig, rng: &mut Stream) -> Agent {
        let mut sizes = vec![obs_dim];
        sizes.extend(&cfg.hidden);
        let mut a_sizes = sizes.clone();
        a_sizes.push(1);
        sizes.push(1);
        let g = 2f64.sqrt();
        let actor = Mlp::new(&a_sizes, g, 0.01, rng);
        let critic = Mlp::new(&sizes, g, 1.0, rng);
        Agent {
            actor,
            critic,
            log_std: cfg.log_std_init,
            obs_norm: ObsNorm {
                enabled: cfg.norm_obs,
                rms: RunningMeanStd::new(obs_dim),
                clip: cfg.obs_clip,
                eps: 1e-8,
            },
            action_scale,
            mirror: Vec::new(),
            clip: true,
        }
    }

    /// The raw observation with the mirrored entries negated.
    pub fn mirrored(&self, raw: &[f64]) -> Vec<f64> {
        raw.iter().enumerate().map(|(k, &x)| if self.mirror.get(k) == Some(&true) { -x } else { x }).collect()
    }

    /// The policy mean (normalised action units) for a raw observation.
    pub fn mean(&self, raw_obs: &[f64]) -> f64 {
        let mut o = vec![0.0; raw_obs.len()];
        self.obs_norm.apply(raw_obs, &mut o);
        let mu = self.actor.eval(&o)[0];
        if self.mirror.is_empty() {
            mu
        } else {
            self.obs_norm.apply(&self.mirrored(raw_obs), &mut o);
            mu - self.actor.eval(&o)[0]
        }
    }

    pub(crate) fn tensors_mut(&mut self) -> Vec<&mut [f64]> {
        let mut v = self.actor.tensors_mut();
        v.extend(self.critic.tensors_mut());
        v.push(std::slice::from_mut(&mut self.log_std));
        v
    }

    /// Deterministic physical action for a raw observation: `clip(μ, −1, 1)·scale` (or
    /// `μ·scale` without clipping).
    pub fn act_deterministic(&self, raw_obs: &[f64]) -> f64 {
        let mu = self.mean(raw_obs);
        if self.clip {
            mu.clamp(-1.0, 1.0) * self.action_scale
        } else {
            mu * self.action_scale
        }
    }
}

/// Gaussian log-density of `a` under N(μ, e^{2 log σ}).
#[inline]
pub(crate) fn log_prob(a: f64, mu: f64, log_std: f64) -> f64 {
    let z = (a - mu) / log_std.exp();
    -0.5 * z * z - log_std - HALF_LN_2PI
}
