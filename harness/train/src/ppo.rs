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
//!
//! The agent is in [`crate::agent`], its loss in [`crate::loss`], the optimiser in
//! [`crate::adam`] and the normaliser in [`crate::normalize`]; this file is the training loop
//! ([`train`]: rollout, advantages, optimisation, one named step each) and the evaluation.

use crate::adam::Adam;
use crate::agent::{log_prob, Agent, AgentGrads};
use crate::config::PpoConfig;
use crate::loss::{loss_and_grad, LossStats, Minibatch};
use crate::normalize::RunningMeanStd;
use crate::rng::{Stream, StreamId};
use nalgebra::DMatrix;
use serde::Serialize;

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

/// The rollout buffer of one update: `n_envs · n_steps` samples, column k = step·n_envs + env
/// (normalised observations as columns).
struct Rollout {
    obs: DMatrix<f64>,
    /// The mirrored observations, normalised (empty without a mirror).
    obs_m: DMatrix<f64>,
    act: Vec<f64>,
    logp: Vec<f64>,
    val: Vec<f64>,
    rew: Vec<f64>,
    done: Vec<bool>,
    adv: Vec<f64>,
    ret: Vec<f64>,
}

impl Rollout {
    fn new(obs_dim: usize, batch: usize, odd: bool) -> Rollout {
        Rollout {
            obs: DMatrix::zeros(obs_dim, batch),
            obs_m: DMatrix::zeros(if odd { obs_dim } else { 0 }, if odd { batch } else { 0 }),
            act: vec![0.0; batch],
            logp: vec![0.0; batch],
            val: vec![0.0; batch],
            rew: vec![0.0; batch],
            done: vec![false; batch],
            adv: vec![0.0; batch],
            ret: vec![0.0; batch],
        }
    }
}

/// The environments' state carried from one rollout to the next, and the episodes finished.
struct Episodes {
    /// Each environment's current raw observation.
    raw_obs: Vec<Vec<f64>>,
    /// Scratch: a normalised observation, its mirror, the next raw observation.
    norm_obs: Vec<f64>,
    norm_obs_m: Vec<f64>,
    next_raw: Vec<f64>,
    /// Running statistics of the discounted return (reward normalisation).
    ret_rms: RunningMeanStd,
    disc_return: Vec<f64>,
    ep_reward: Vec<f64>,
    ep_len: Vec<usize>,
    records: Vec<EpisodeRecord>,
    /// Agent steps collected so far (all environments).
    total: usize,
}

impl Episodes {
    /// Reset every environment (the normaliser sees each first observation).
    fn start<E: Env>(cfg: &PpoConfig, envs: &mut [E], agent: &mut Agent, obs_dim: usize) -> Episodes {
        let ne = cfg.n_envs;
        let mut raw_obs = vec![vec![0.0; obs_dim]; ne];
        for (env, o) in envs.iter_mut().zip(raw_obs.iter_mut()) {
            env.reset(o);
            if cfg.norm_obs {
                agent.obs_norm.rms.update(o);
            }
        }
        Episodes {
            raw_obs,
            norm_obs: vec![0.0; obs_dim],
            norm_obs_m: vec![0.0; obs_dim],
            next_raw: vec![0.0; obs_dim],
            ret_rms: RunningMeanStd::new(1),
            disc_return: vec![0.0; ne],
            ep_reward: vec![0.0; ne],
            ep_len: vec![0usize; ne],
            records: Vec::new(),
            total: 0,
        }
    }
}

/// Train a fresh agent on `envs` (one per `cfg.n_envs`). `on_update` sees each update's
/// statistics, the episodes finished so far and the agent after the update (progress
/// reporting, checkpoint selection). Each update: [`collect`] a rollout, compute its
/// [`advantages`], [`optimise`] on it.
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

    let batch = cfg.n_envs * cfg.n_steps;
    // As SB3: whole rollouts until at least total_steps were collected.
    let n_updates = cfg.total_steps.div_ceil(batch);
    let mut st = Episodes::start(cfg, envs, &mut agent, obs_dim);
    let mut buf = Rollout::new(obs_dim, batch, odd);
    let mut updates = Vec::with_capacity(n_updates);
    let mut idx: Vec<usize> = (0..batch).collect();
    for update in 0..n_updates {
        let lr = if cfg.anneal_lr {
            cfg.learning_rate * (1.0 - update as f64 / n_updates as f64)
        } else {
            cfg.learning_rate
        };
        collect(cfg, envs, &mut agent, &mut sample_rng, &mut st, &mut buf);
        advantages(cfg, &agent, &mut st, &mut buf);
        let (last, epochs_run) = optimise(cfg, &mut agent, &mut adam, &buf, &mut idx, &mut shuffle_rng, lr);
        let explained_variance = explained_variance(&buf.val, &buf.ret);
        let stats = UpdateStats {
            update,
            total_steps: st.total,
            learning_rate: lr,
            loss: last,
            std: agent.log_std.exp(),
            explained_variance,
            epochs_run,
        };
        updates.push(stats);
        on_update(&stats, &st.records, &agent);
    }
    Outcome { agent, episodes: st.records, updates, total_steps: st.total }
}

/// One rollout of `n_steps` per environment with the current policy into `buf`: sampled
/// actions and their log-probabilities, values, rewards (scaled, optionally normalised, the
/// time-limit bootstrap added), episode ends; the observation normaliser is updated as it goes.
fn collect<E: Env>(
    cfg: &PpoConfig,
    envs: &mut [E],
    agent: &mut Agent,
    sample_rng: &mut Stream,
    st: &mut Episodes,
    buf: &mut Rollout,
) {
    let (ne, scale, odd) = (cfg.n_envs, agent.action_scale, !agent.mirror.is_empty());
    for step in 0..cfg.n_steps {
        for (e, env) in envs.iter_mut().enumerate() {
            let k = step * ne + e;
            agent.obs_norm.apply(&st.raw_obs[e], &mut st.norm_obs);
            buf.obs.column_mut(k).copy_from_slice(&st.norm_obs);
            let mut mu = agent.actor.eval(&st.norm_obs)[0];
            if odd {
                agent.obs_norm.apply(&agent.mirrored(&st.raw_obs[e]), &mut st.norm_obs_m);
                buf.obs_m.column_mut(k).copy_from_slice(&st.norm_obs_m);
                mu -= agent.actor.eval(&st.norm_obs_m)[0];
            }
            let val = agent.critic.eval(&st.norm_obs)[0];
            let a = mu + agent.log_std.exp() * sample_rng.normal();
            buf.act[k] = a;
            buf.logp[k] = log_prob(a, mu, agent.log_std);
            buf.val[k] = val;
            let sent = if agent.clip { a.clamp(-1.0, 1.0) } else { a };
            let r = env.step(sent * scale, &mut st.next_raw);
            st.total += 1;
            st.ep_reward[e] += r.reward;
            st.ep_len[e] += 1;
            if cfg.norm_obs {
                agent.obs_norm.rms.update(&st.next_raw);
            }
            let mut rew = (r.reward + r.shaping) * cfg.reward_scale;
            if cfg.norm_reward {
                st.disc_return[e] = st.disc_return[e] * cfg.gamma + rew;
                st.ret_rms.update(&[st.disc_return[e]]);
                rew = (rew / (st.ret_rms.var[0] + 1e-8).sqrt()).clamp(-cfg.reward_clip, cfg.reward_clip);
            }
            let done = r.terminated || r.truncated;
            if r.truncated && !r.terminated {
                agent.obs_norm.apply(&st.next_raw, &mut st.norm_obs);
                rew += cfg.gamma * agent.critic.eval(&st.norm_obs)[0];
            }
            buf.rew[k] = rew;
            buf.done[k] = done;
            if done {
                st.records.push(EpisodeRecord {
                    episode: st.records.len(),
                    total_steps: st.total,
                    length: st.ep_len[e],
                    reward: st.ep_reward[e],
                });
                st.ep_reward[e] = 0.0;
                st.ep_len[e] = 0;
                st.disc_return[e] = 0.0;
                env.reset(&mut st.next_raw);
                if cfg.norm_obs {
                    agent.obs_norm.rms.update(&st.next_raw);
                }
            }
            st.raw_obs[e].copy_from_slice(&st.next_raw);
        }
    }
}

/// GAE(γ, λ) over the rollout, bootstrapped from the value of each environment's current
/// observation: the advantages and the returns (advantage + value).
fn advantages(cfg: &PpoConfig, agent: &Agent, st: &mut Episodes, buf: &mut Rollout) {
    let ne = cfg.n_envs;
    let last_val: Vec<f64> = st
        .raw_obs
        .iter()
        .map(|o| {
            agent.obs_norm.apply(o, &mut st.norm_obs);
            agent.critic.eval(&st.norm_obs)[0]
        })
        .collect();
    let mut gae = vec![0.0; ne];
    for step in (0..cfg.n_steps).rev() {
        for e in 0..ne {
            let k = step * ne + e;
            let non_terminal = if buf.done[k] { 0.0 } else { 1.0 };
            let next_v = if step + 1 == cfg.n_steps { last_val[e] } else { buf.val[k + ne] };
            let delta = buf.rew[k] + cfg.gamma * next_v * non_terminal - buf.val[k];
            gae[e] = delta + cfg.gamma * cfg.gae_lambda * non_terminal * gae[e];
            buf.adv[k] = gae[e];
            buf.ret[k] = gae[e] + buf.val[k];
        }
    }
}

/// `n_epochs` passes over the shuffled rollout in minibatches: each the loss gradient, clipped
/// to the global norm, one Adam step; stopped early past 1.5 × `target_kl`. Returns the last
/// minibatch's loss terms and the epochs run.
fn optimise(
    cfg: &PpoConfig,
    agent: &mut Agent,
    adam: &mut Adam,
    buf: &Rollout,
    idx: &mut [usize],
    shuffle_rng: &mut Stream,
    lr: f64,
) -> (LossStats, usize) {
    let (obs_dim, odd) = (buf.obs.nrows(), !agent.mirror.is_empty());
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
    let mut g = AgentGrads::zeros_like(agent);
    'epochs: for _ in 0..cfg.n_epochs {
        epochs_run += 1;
        shuffle_rng.shuffle(idx);
        for chunk in idx.chunks(cfg.batch_size) {
            fill(&mut mb, buf, chunk, odd);
            g.scale(0.0);
            last = loss_and_grad(agent, &mb, cfg, &mut g);
            let norm = g.norm();
            if norm > cfg.max_grad_norm {
                g.scale(cfg.max_grad_norm / (norm + 1e-6));
            }
            adam.step(agent, &g, lr);
            if let Some(t) = cfg.target_kl {
                if last.approx_kl > 1.5 * t {
                    break 'epochs;
                }
            }
        }
    }
    (last, epochs_run)
}

/// The minibatch of the rollout's samples `chunk`.
fn fill(mb: &mut Minibatch, buf: &Rollout, chunk: &[usize], odd: bool) {
    let (obs_dim, m) = (buf.obs.nrows(), chunk.len());
    if mb.obs.ncols() != m {
        mb.obs = DMatrix::zeros(obs_dim, m);
        if odd {
            mb.obs_m = DMatrix::zeros(obs_dim, m);
        }
    }
    for (j, &i) in chunk.iter().enumerate() {
        mb.obs.set_column(j, &buf.obs.column(i));
        if odd {
            mb.obs_m.set_column(j, &buf.obs_m.column(i));
        }
    }
    mb.actions.clear();
    mb.actions.extend(chunk.iter().map(|&i| buf.act[i]));
    mb.old_log_prob.clear();
    mb.old_log_prob.extend(chunk.iter().map(|&i| buf.logp[i]));
    mb.advantages.clear();
    mb.advantages.extend(chunk.iter().map(|&i| buf.adv[i]));
    mb.returns.clear();
    mb.returns.extend(chunk.iter().map(|&i| buf.ret[i]));
    mb.old_values.clear();
    mb.old_values.extend(chunk.iter().map(|&i| buf.val[i]));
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
