//! Proximal Policy Optimisation with the semantics of CleanRL's `ppo_continuous_action` and
//! Stable-Baselines3's `PPO`:
//!
//! - separate policy and value MLPs (tanh), orthogonal init with gains √2 (hidden), 0.01
//!   (policy head), 1 (value head), zero biases; a state-independent log σ;
//! - Gaussian actions in normalised units; the environment receives `clip(a, −1, 1)·scale`
//!   while the log-probability is that of the unclipped sample;
//! - GAE(γ, λ); on time-limit truncation the value of the final observation is bootstrapped
//!   into the last reward (`r += γ·V(s_T)`, as SB3 does);
//! - clipped surrogate, per-minibatch advantage normalisation, value loss `c_v·MSE`
//!   (optionally clipped), entropy bonus, one Adam (ε = 1e-5) over all parameters with a
//!   global gradient-norm clip;
//! - running observation normalisation (Gymnasium `NormalizeObservation`), frozen at export.

use crate::config::PpoConfig;
use crate::mlp::{Grads, Mlp};
use crate::rng::{Stream, StreamId};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// ln(2π)/2
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// An episodic environment with one continuous action.
pub trait Env {
    fn obs_dim(&self) -> usize;
    /// Physical action for a normalised action of 1 (the env gets `clip(a, −1, 1)·scale`).
    fn action_scale(&self) -> f64;
    /// Start an episode; writes the first observation.
    fn reset(&mut self, obs: &mut [f64]);
    /// Apply a physical action; writes the next observation.
    fn step(&mut self, action: f64, obs: &mut [f64]) -> StepResult;
    /// Inputs negated in the policy's mirrored evaluation: when non-empty the policy mean is
    /// the odd network `μ(o) − μ(o′)` (o′ = o with these entries negated). Default: none.
    fn mirror(&self) -> Vec<bool> {
        Vec::new()
    }
    /// Whether the env gets `clip(a, −1, 1)·scale` (true, the SB3 convention) or `a·scale`.
    fn clip_action(&self) -> bool {
        true
    }
}

/// Outcome of one environment step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// Reward as the environment defines it (the paper's, for the CAEV env): reported.
    pub reward: f64,
    /// Learning-only shaping term added to `reward` before scaling (never reported).
    pub shaping: f64,
    /// The episode ended in a terminal state (no bootstrapping).
    pub terminated: bool,
    /// The episode hit its time limit (the final value is bootstrapped).
    pub truncated: bool,
}

/// Running mean and variance (parallel-update form, as Gymnasium/SB3 `RunningMeanStd`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl RunningMeanStd {
    pub fn new(dim: usize) -> RunningMeanStd {
        RunningMeanStd { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4 }
    }
    pub fn update(&mut self, x: &[f64]) {
        let tot = self.count + 1.0;
        for ((m, v), &xi) in self.mean.iter_mut().zip(self.var.iter_mut()).zip(x) {
            let delta = xi - *m;
            let new_mean = *m + delta / tot;
            let m2 = *v * self.count + delta * delta * self.count / tot;
            *m = new_mean;
            *v = m2 / tot;
        }
        self.count = tot;
    }
}

/// Observation normaliser state (identity when disabled).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNorm {
    pub enabled: bool,
    pub rms: RunningMeanStd,
    pub clip: f64,
    pub eps: f64,
}

impl ObsNorm {
    pub fn apply(&self, raw: &[f64], out: &mut [f64]) {
        for (k, (o, &r)) in out.iter_mut().zip(raw).enumerate() {
            *o = if self.enabled {
                ((r - self.rms.mean[k]) / (self.rms.var[k] + self.eps).sqrt()).clamp(-self.clip, self.clip)
            } else {
                r
            };
        }
    }
}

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
    fn norm(&self) -> f64 {
        (self.actor.sum_sq() + self.critic.sum_sq() + self.log_std * self.log_std).sqrt()
    }
    fn scale(&mut self, s: f64) {
        self.actor.scale(s);
        self.critic.scale(s);
        self.log_std *= s;
    }
    fn tensors(&self) -> Vec<&[f64]> {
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

    fn tensors_mut(&mut self) -> Vec<&mut [f64]> {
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
fn log_prob(a: f64, mu: f64, log_std: f64) -> f64 {
    let z = (a - mu) / log_std.exp();
    -0.5 * z * z - log_std - HALF_LN_2PI
}

/// One minibatch of rollout data (normalised observations as columns).
#[derive(Debug, Clone)]
pub struct Minibatch {
    pub obs: DMatrix<f64>,
    /// The mirrored observations, normalised (used only when the agent has a mirror).
    pub obs_m: DMatrix<f64>,
    pub actions: Vec<f64>,
    pub old_log_prob: Vec<f64>,
    pub advantages: Vec<f64>,
    pub returns: Vec<f64>,
    pub old_values: Vec<f64>,
}

/// Loss terms of one minibatch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LossStats {
    pub loss: f64,
    pub pg_loss: f64,
    pub v_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_frac: f64,
}

/// PPO loss of a minibatch and its gradient with respect to every agent parameter (added
/// into `g`). `loss = pg − c_e·H + c_v·L_V`.
pub fn loss_and_grad(agent: &Agent, mb: &Minibatch, cfg: &PpoConfig, g: &mut AgentGrads) -> LossStats {
    let n = mb.actions.len();
    let nf = n as f64;
    let (mut mu, a_cache) = agent.actor.forward(&mb.obs);
    let odd = !agent.mirror.is_empty();
    let m_cache = if odd {
        let (mu_m, cache) = agent.actor.forward(&mb.obs_m);
        mu -= mu_m;
        Some(cache)
    } else {
        None
    };
    let (v, c_cache) = agent.critic.forward(&mb.obs);
    let ls = agent.log_std;
    let var = (2.0 * ls).exp();

    // Advantage normalisation (constants for the gradient; std unbiased as torch's).
    let mut adv = mb.advantages.clone();
    if cfg.norm_adv && n > 1 {
        let mean = adv.iter().sum::<f64>() / nf;
        let std = (adv.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
        adv.iter_mut().for_each(|a| *a = (*a - mean) / (std + 1e-8));
    }

    let eps = cfg.clip_range;
    let mut d_mu = DMatrix::zeros(1, n);
    let mut d_v = DMatrix::zeros(1, n);
    let mut st = LossStats::default();
    let mut d_ls = 0.0;
    for i in 0..n {
        let a = mb.actions[i];
        let m = mu[(0, i)];
        let logp = log_prob(a, m, ls);
        let logratio = logp - mb.old_log_prob[i];
        let ratio = logratio.exp();
        st.approx_kl += (ratio - 1.0) - logratio;
        if (ratio - 1.0).abs() > eps {
            st.clip_frac += 1.0;
        }
        let unclipped = -adv[i] * ratio;
        let clipped = -adv[i] * ratio.clamp(1.0 - eps, 1.0 + eps);
        st.pg_loss += unclipped.max(clipped);
        // The gradient flows through the unclipped branch when it is the max (inside the
        // clip range both branches coincide).
        if unclipped >= clipped {
            let d_logp = -adv[i] * ratio / nf;
            d_mu[(0, i)] = d_logp * (a - m) / var;
            d_ls += d_logp * ((a - m) * (a - m) / var - 1.0);
        }
        // Value loss.
        let vi = v[(0, i)];
        let r = mb.returns[i];
        match cfg.clip_range_vf {
            None => {
                st.v_loss += (vi - r).powi(2);
                d_v[(0, i)] = cfg.vf_coef * 2.0 * (vi - r) / nf;
            }
            Some(c) => {
                let vc = mb.old_values[i] + (vi - mb.old_values[i]).clamp(-c, c);
                let (lu, lc) = ((vi - r).powi(2), (vc - r).powi(2));
                st.v_loss += lu.max(lc);
                let inside = (vi - mb.old_values[i]).abs() < c;
                d_v[(0, i)] = if lu >= lc {
                    cfg.vf_coef * 2.0 * (vi - r) / nf
                } else if inside {
                    cfg.vf_coef * 2.0 * (vc - r) / nf
                } else {
                    0.0
                };
            }
        }
    }
    st.pg_loss /= nf;
    st.v_loss /= nf;
    st.approx_kl /= nf;
    st.clip_frac /= nf;
    st.entropy = 0.5 + HALF_LN_2PI + ls;
    st.loss = st.pg_loss - cfg.ent_coef * st.entropy + cfg.vf_coef * st.v_loss;
    d_ls -= cfg.ent_coef;
    agent.actor.backward(&a_cache, &d_mu, &mut g.actor);
    if let Some(cache) = m_cache {
        agent.actor.backward(&cache, &(-d_mu), &mut g.actor);
    }
    agent.critic.backward(&c_cache, &d_v, &mut g.critic);
    g.log_std += d_ls;
    st
}

/// Adam with PyTorch's update form.
#[derive(Debug, Clone)]
struct Adam {
    m: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    t: i32,
    eps: f64,
}

impl Adam {
    fn new(agent: &mut Agent, eps: f64) -> Adam {
        let shapes: Vec<usize> = agent.tensors_mut().iter().map(|t| t.len()).collect();
        Adam {
            m: shapes.iter().map(|&n| vec![0.0; n]).collect(),
            v: shapes.iter().map(|&n| vec![0.0; n]).collect(),
            t: 0,
            eps,
        }
    }
    fn step(&mut self, agent: &mut Agent, g: &AgentGrads, lr: f64) {
        let (b1, b2) = (0.9f64, 0.999f64);
        self.t += 1;
        let bc1 = 1.0 - b1.powi(self.t);
        let bc2_sqrt = (1.0 - b2.powi(self.t)).sqrt();
        let step = lr / bc1;
        for (k, (p, gr)) in agent.tensors_mut().into_iter().zip(g.tensors()).enumerate() {
            let (m, v) = (&mut self.m[k], &mut self.v[k]);
            for j in 0..p.len() {
                m[j] = b1 * m[j] + (1.0 - b1) * gr[j];
                v[j] = b2 * v[j] + (1.0 - b2) * gr[j] * gr[j];
                p[j] -= step * m[j] / (v[j].sqrt() / bc2_sqrt + self.eps);
            }
        }
    }
}

/// One finished training episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpisodeRecord {
    pub episode: usize,
    /// Agent steps collected (all envs) when the episode ended.
    pub total_steps: usize,
    pub length: usize,
    /// Sum of the environment's reward (the paper's for the CAEV env).
    pub reward: f64,
}

/// Statistics of one update (for the progress bar and the summary).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct UpdateStats {
    pub update: usize,
    pub total_steps: usize,
    pub learning_rate: f64,
    pub loss: LossStats,
    pub std: f64,
    pub explained_variance: f64,
    pub epochs_run: usize,
}

/// A training run's result.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub agent: Agent,
    pub episodes: Vec<EpisodeRecord>,
    pub updates: Vec<UpdateStats>,
    pub total_steps: usize,
}

/// Train a fresh agent on `envs` (one per `cfg.n_envs`). `on_update` sees each update's
/// statistics, the episodes finished so far and the agent after the update (progress
/// reporting, checkpoint selection).
pub fn train<E: Env>(
    cfg: &PpoConfig,
    envs: &mut [E],
    mut on_update: impl FnMut(&UpdateStats, &[EpisodeRecord], &Agent),
) -> Outcome {
    assert_eq!(envs.len(), cfg.n_envs, "one environment per n_envs");
    let obs_dim = envs[0].obs_dim();
    let scale = envs[0].action_scale();
    let mut init_rng = Stream::new(cfg.seed, StreamId::Init);
    let mut sample_rng = Stream::new(cfg.seed, StreamId::Sampling);
    let mut shuffle_rng = Stream::new(cfg.seed, StreamId::Shuffle);
    let mut agent = Agent::new(obs_dim, scale, cfg, &mut init_rng);
    agent.mirror = envs[0].mirror();
    agent.clip = envs[0].clip_action();
    let odd = !agent.mirror.is_empty();
    let mut adam = Adam::new(&mut agent, cfg.adam_eps);

    let ne = cfg.n_envs;
    let batch = ne * cfg.n_steps;
    // As SB3: whole rollouts until at least total_steps were collected.
    let n_updates = cfg.total_steps.div_ceil(batch);
    let mut raw_obs = vec![vec![0.0; obs_dim]; ne];
    let mut norm_obs = vec![0.0; obs_dim];
    let mut next_raw = vec![0.0; obs_dim];
    for (env, o) in envs.iter_mut().zip(raw_obs.iter_mut()) {
        env.reset(o);
        if cfg.norm_obs {
            agent.obs_norm.rms.update(o);
        }
    }
    let mut ret_rms = RunningMeanStd::new(1);
    let mut disc_return = vec![0.0; ne];
    let mut ep_reward = vec![0.0; ne];
    let mut ep_len = vec![0usize; ne];

    let mut buf_obs = DMatrix::zeros(obs_dim, batch);
    let mut buf_obs_m = DMatrix::zeros(if odd { obs_dim } else { 0 }, if odd { batch } else { 0 });
    let mut norm_obs_m = vec![0.0; obs_dim];
    let mut buf_act = vec![0.0; batch];
    let mut buf_logp = vec![0.0; batch];
    let mut buf_val = vec![0.0; batch];
    let mut buf_rew = vec![0.0; batch];
    let mut buf_done = vec![false; batch];
    let mut adv = vec![0.0; batch];
    let mut ret = vec![0.0; batch];
    let mut episodes = Vec::new();
    let mut updates = Vec::with_capacity(n_updates);
    let mut total = 0usize;
    let mut idx: Vec<usize> = (0..batch).collect();

    for update in 0..n_updates {
        let lr = if cfg.anneal_lr {
            cfg.learning_rate * (1.0 - update as f64 / n_updates as f64)
        } else {
            cfg.learning_rate
        };
        // Rollout.
        for step in 0..cfg.n_steps {
            for e in 0..ne {
                let k = step * ne + e;
                agent.obs_norm.apply(&raw_obs[e], &mut norm_obs);
                buf_obs.column_mut(k).copy_from_slice(&norm_obs);
                let mut mu = agent.actor.eval(&norm_obs)[0];
                if odd {
                    agent.obs_norm.apply(&agent.mirrored(&raw_obs[e]), &mut norm_obs_m);
                    buf_obs_m.column_mut(k).copy_from_slice(&norm_obs_m);
                    mu -= agent.actor.eval(&norm_obs_m)[0];
                }
                let val = agent.critic.eval(&norm_obs)[0];
                let a = mu + agent.log_std.exp() * sample_rng.normal();
                buf_act[k] = a;
                buf_logp[k] = log_prob(a, mu, agent.log_std);
                buf_val[k] = val;
                let sent = if agent.clip { a.clamp(-1.0, 1.0) } else { a };
                let r = envs[e].step(sent * scale, &mut next_raw);
                total += 1;
                ep_reward[e] += r.reward;
                ep_len[e] += 1;
                if cfg.norm_obs {
                    agent.obs_norm.rms.update(&next_raw);
                }
                let mut rew = (r.reward + r.shaping) * cfg.reward_scale;
                if cfg.norm_reward {
                    disc_return[e] = disc_return[e] * cfg.gamma + rew;
                    ret_rms.update(&[disc_return[e]]);
                    rew = (rew / (ret_rms.var[0] + 1e-8).sqrt()).clamp(-cfg.reward_clip, cfg.reward_clip);
                }
                let done = r.terminated || r.truncated;
                if r.truncated && !r.terminated {
                    agent.obs_norm.apply(&next_raw, &mut norm_obs);
                    rew += cfg.gamma * agent.critic.eval(&norm_obs)[0];
                }
                buf_rew[k] = rew;
                buf_done[k] = done;
                if done {
                    episodes.push(EpisodeRecord {
                        episode: episodes.len(),
                        total_steps: total,
                        length: ep_len[e],
                        reward: ep_reward[e],
                    });
                    ep_reward[e] = 0.0;
                    ep_len[e] = 0;
                    disc_return[e] = 0.0;
                    envs[e].reset(&mut next_raw);
                    if cfg.norm_obs {
                        agent.obs_norm.rms.update(&next_raw);
                    }
                }
                raw_obs[e].copy_from_slice(&next_raw);
            }
        }
        // GAE.
        let last_val: Vec<f64> = raw_obs
            .iter()
            .map(|o| {
                agent.obs_norm.apply(o, &mut norm_obs);
                agent.critic.eval(&norm_obs)[0]
            })
            .collect();
        let mut gae = vec![0.0; ne];
        for step in (0..cfg.n_steps).rev() {
            for e in 0..ne {
                let k = step * ne + e;
                let non_terminal = if buf_done[k] { 0.0 } else { 1.0 };
                let next_v = if step + 1 == cfg.n_steps { last_val[e] } else { buf_val[k + ne] };
                let delta = buf_rew[k] + cfg.gamma * next_v * non_terminal - buf_val[k];
                gae[e] = delta + cfg.gamma * cfg.gae_lambda * non_terminal * gae[e];
                adv[k] = gae[e];
                ret[k] = gae[e] + buf_val[k];
            }
        }
        // Optimisation.
        let mut last = LossStats::default();
        let mut epochs_run = 0;
        let mut mb = Minibatch {
            obs: DMatrix::zeros(obs_dim, cfg.batch_size),
            obs_m: DMatrix::zeros(if odd { obs_dim } else { 0 }, if odd { cfg.batch_size } else { 0 }),
            actions: Vec::new(),
            old_log_prob: Vec::new(),
            advantages: Vec::new(),
            returns: Vec::new(),
            old_values: Vec::new(),
        };
        let mut g = AgentGrads::zeros_like(&agent);
        'epochs: for _ in 0..cfg.n_epochs {
            epochs_run += 1;
            shuffle_rng.shuffle(&mut idx);
            let mut kl_sum = 0.0;
            let mut n_mb = 0;
            for chunk in idx.chunks(cfg.batch_size) {
                let m = chunk.len();
                if mb.obs.ncols() != m {
                    mb.obs = DMatrix::zeros(obs_dim, m);
                    if odd {
                        mb.obs_m = DMatrix::zeros(obs_dim, m);
                    }
                }
                for (j, &i) in chunk.iter().enumerate() {
                    mb.obs.set_column(j, &buf_obs.column(i));
                    if odd {
                        mb.obs_m.set_column(j, &buf_obs_m.column(i));
                    }
                }
                mb.actions.clear();
                mb.actions.extend(chunk.iter().map(|&i| buf_act[i]));
                mb.old_log_prob.clear();
                mb.old_log_prob.extend(chunk.iter().map(|&i| buf_logp[i]));
                mb.advantages.clear();
                mb.advantages.extend(chunk.iter().map(|&i| adv[i]));
                mb.returns.clear();
                mb.returns.extend(chunk.iter().map(|&i| ret[i]));
                mb.old_values.clear();
                mb.old_values.extend(chunk.iter().map(|&i| buf_val[i]));
                g.scale(0.0);
                last = loss_and_grad(&agent, &mb, cfg, &mut g);
                let norm = g.norm();
                if norm > cfg.max_grad_norm {
                    g.scale(cfg.max_grad_norm / (norm + 1e-6));
                }
                adam.step(&mut agent, &g, lr);
                kl_sum += last.approx_kl;
                n_mb += 1;
                if let Some(t) = cfg.target_kl {
                    if last.approx_kl > 1.5 * t {
                        break 'epochs;
                    }
                }
            }
            let _ = kl_sum / n_mb.max(1) as f64;
        }
        let explained_variance = explained_variance(&buf_val, &ret);
        let st = UpdateStats {
            update,
            total_steps: total,
            learning_rate: lr,
            loss: last,
            std: agent.log_std.exp(),
            explained_variance,
            epochs_run,
        };
        updates.push(st);
        on_update(&st, &episodes, &agent);
    }
    Outcome { agent, episodes, updates, total_steps: total }
}

fn explained_variance(pred: &[f64], target: &[f64]) -> f64 {
    let n = target.len() as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let var = |v: &[f64], m: f64| v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    let vt = var(target, mean(target));
    let diff: Vec<f64> = pred.iter().zip(target).map(|(p, t)| t - p).collect();
    if vt == 0.0 {
        f64::NAN
    } else {
        1.0 - var(&diff, mean(&diff)) / vt
    }
}

/// Mean return over episodes with the deterministic policy; each episode resets `env`.
pub fn evaluate<E: Env>(agent: &Agent, env: &mut E, episodes: usize, max_steps: usize) -> Vec<f64> {
    let d = env.obs_dim();
    let mut obs = vec![0.0; d];
    let mut next = vec![0.0; d];
    (0..episodes)
        .map(|_| {
            env.reset(&mut obs);
            let mut total = 0.0;
            for _ in 0..max_steps {
                let r = env.step(agent.act_deterministic(&obs), &mut next);
                total += r.reward;
                obs.copy_from_slice(&next);
                if r.terminated || r.truncated {
                    break;
                }
            }
            total
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every gradient of the full PPO loss (policy, value, log σ; clipped and unclipped
    /// samples) against central finite differences.
    fn check_loss_gradient(cfg: &PpoConfig, mirror: Vec<bool>) {
        let mut rng = Stream::new(21, StreamId::Init);
        let small = PpoConfig { hidden: vec![6, 5], log_std_init: -0.3, ..cfg.clone() };
        let mut agent = Agent::new(3, 1.0, &small, &mut rng);
        agent.mirror = mirror;
        // Larger heads than the 0.01 init so the ratios spread over both clip sides.
        agent.actor.w[2].apply(|w| *w *= 50.0);
        let n = 9;
        let obs = DMatrix::from_fn(3, n, |_, _| rng.normal());
        let (mut mu, _) = agent.actor.forward(&obs);
        let (v, _) = agent.critic.forward(&obs);
        let obs_m = if agent.mirror.is_empty() {
            DMatrix::zeros(0, 0)
        } else {
            let m = DMatrix::from_fn(3, n, |i, j| if agent.mirror[i] { -obs[(i, j)] } else { obs[(i, j)] });
            mu -= agent.actor.forward(&m).0;
            m
        };
        let actions: Vec<f64> = (0..n).map(|i| mu[(0, i)] + 0.8 * rng.normal()).collect();
        // Old log-probs perturbed by ±0.4 so some ratios are outside [1 − ε, 1 + ε].
        let old_log_prob: Vec<f64> =
            (0..n).map(|i| log_prob(actions[i], mu[(0, i)], agent.log_std) + 0.4 * rng.normal()).collect();
        let mb = Minibatch {
            obs,
            obs_m,
            actions,
            old_log_prob,
            advantages: (0..n).map(|_| rng.normal()).collect(),
            returns: (0..n).map(|_| rng.normal()).collect(),
            old_values: (0..n).map(|i| v[(0, i)] + 0.3 * rng.normal()).collect(),
        };
        let mut g = AgentGrads::zeros_like(&agent);
        let st = loss_and_grad(&agent, &mb, &small, &mut g);
        assert!(st.clip_frac > 0.0 && st.clip_frac < 1.0, "clip fraction {}", st.clip_frac);
        let analytic: Vec<f64> = g.tensors().into_iter().flat_map(|t| t.iter().copied()).collect();
        let loss = |a: &Agent| {
            let mut scratch = AgentGrads::zeros_like(a);
            loss_and_grad(a, &mb, &small, &mut scratch).loss
        };
        let eps = 1e-6;
        let mut k = 0;
        let n_tensors = agent.tensors_mut().len();
        for ti in 0..n_tensors {
            let len = agent.tensors_mut()[ti].len();
            for j in 0..len {
                let orig = agent.tensors_mut()[ti][j];
                agent.tensors_mut()[ti][j] = orig + eps;
                let lp = loss(&agent);
                agent.tensors_mut()[ti][j] = orig - eps;
                let lm = loss(&agent);
                agent.tensors_mut()[ti][j] = orig;
                let fd = (lp - lm) / (2.0 * eps);
                let a = analytic[k];
                assert!(
                    (fd - a).abs() <= 1e-6 * (1.0 + fd.abs().max(a.abs())),
                    "tensor {ti}[{j}]: analytic {a} vs finite difference {fd}"
                );
                k += 1;
            }
        }
        assert_eq!(k, agent.actor.n_params() + agent.critic.n_params() + 1);
    }

    #[test]
    fn ppo_loss_gradient_matches_finite_differences() {
        check_loss_gradient(&PpoConfig { ent_coef: 0.01, ..PpoConfig::default() }, Vec::new());
    }

    /// The odd mean μ(o) − μ(o′) (the incremental-odd defender): both evaluations' gradients.
    #[test]
    fn ppo_loss_gradient_with_odd_mean() {
        check_loss_gradient(&PpoConfig { ent_coef: 0.01, ..PpoConfig::default() }, vec![true, true, false]);
    }

    #[test]
    fn ppo_loss_gradient_with_clipped_value_loss() {
        check_loss_gradient(
            &PpoConfig { ent_coef: 0.0, clip_range_vf: Some(0.2), ..PpoConfig::default() },
            Vec::new(),
        );
    }

    #[test]
    fn running_mean_std_matches_batch_moments() {
        let mut r = RunningMeanStd::new(1);
        let xs = [1.0, 4.0, -2.0, 7.5, 0.5];
        for x in xs {
            r.update(&[x]);
        }
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0;
        assert!((r.mean[0] - mean).abs() < 1e-3);
        assert!((r.var[0] - var).abs() < 1e-3 * var);
    }
}
