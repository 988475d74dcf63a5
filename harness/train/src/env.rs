//! The CAEV defender environment [paper §III, SPEC §7]: the core model driven one agent
//! interval T_s at a time.
//!
//! - Observation: `[e, r_v]` at the agent sample (spacing error (m), scalar motion residual
//!   (m/s²)) — exactly what [`caev_core::Observation`] gives a deployed defender.
//! - Action: u_RL (m/s²) (the trainer sends `clip(a, −1, 1)·10`); the model holds it over the
//!   interval and saturates it at [a_min, a_max].
//! - Reward: the paper's `+10 if |e| ≤ 1 m else −1000`, evaluated at the end of the interval
//!   (the state the action produced). The trainer scales it by `ppo.reward_scale` for
//!   learning; episode rewards are always reported unscaled.
//! - Episodes: `episode_steps` agent steps from the start of US06 (or a random point of it),
//!   with a random step attack: magnitudes and signs of Δa and ΔI, onset time on the agent
//!   grid; some episodes attack one channel only and some are nominal.
//!
//! The action reaches the model through [`SharedAction`], a `Defender` whose `act` reads
//! an atomic cell that the environment sets before advancing one interval; the core calls
//! `act` exactly once, at the start of each interval, so its sampling is unchanged.

use crate::ppo::{Env, StepResult};
use crate::rng::Stream;
use caev_core::defender::paper_reward;
use caev_core::{Defender, DefenderMode, Inputs, Model, Observation, Params};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Episode and attack distribution of the CAEV environment.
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
    /// Probability that the attack starts at t = 0 (as in the paper's Case 1).
    pub p_onset_zero: f64,
    /// Otherwise the onset is uniform on the agent grid in (0, onset_max] (s).
    pub onset_max: f64,
    /// Learning-only shaping `−shaping_e2·e²` [reward units per m²] added to the paper's
    /// reward (0: the paper's reward alone). Reported rewards are always the paper's.
    pub shaping_e2: f64,
    /// Learning-only shaping `−shaping_u2·u_RL²` [reward units per (m/s²)²]: prefer the
    /// smallest intervention that keeps |e| small (0: none).
    pub shaping_u2: f64,
    /// Learning-only shaping `−shaping_du2·(u_k − u_{k−1})²` against chattering (0: none).
    pub shaping_du2: f64,
    /// Episode start in the US06 cycle ~ U(0, time_offset_max) (s) on a 1-s grid (0: always
    /// from the cycle's start, the standstill of Case 1).
    pub time_offset_max: f64,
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
        }
    }
}

impl CaevEnvConfig {
    pub fn validate(&self) -> Result<(), crate::config::ConfigError> {
        use crate::config::ConfigError::Field;
        let bad = |field: &'static str, why: String| Err(Field { field, why });
        if self.episodes == 0 || self.episode_steps == 0 {
            return bad("env.episodes/episode_steps", "must be ≥ 1".into());
        }
        for (f, v) in [
            ("env.p_nominal", self.p_nominal),
            ("env.p_single_channel", self.p_single_channel),
            ("env.p_onset_zero", self.p_onset_zero),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(f, format!("{v} is not a probability"));
            }
        }
        for (f, v) in [
            ("env.delta_a_max", self.delta_a_max),
            ("env.delta_i_max", self.delta_i_max),
            ("env.onset_max", self.onset_max),
            ("env.time_offset_max", self.time_offset_max),
            ("env.shaping_e2", self.shaping_e2),
            ("env.shaping_u2", self.shaping_u2),
            ("env.shaping_du2", self.shaping_du2),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("{v} must be finite and ≥ 0"));
            }
        }
        if !(self.sample_time.is_finite() && self.sample_time > 0.0) {
            return bad("env.sample_time", format!("{} must be > 0", self.sample_time));
        }
        Ok(())
    }
}

/// One episode's attack: steps Δa, ΔI from `onset` on; the episode starts `time_offset`
/// seconds into the drive cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    pub delta_a: f64,
    pub delta_i: f64,
    pub onset: f64,
    pub time_offset: f64,
}

/// A `Defender` that returns whatever action was last stored (f64 bits in an atomic).
#[derive(Debug, Default)]
pub struct SharedAction(pub AtomicU64);

impl SharedAction {
    pub fn set(&self, u: f64) {
        self.0.store(u.to_bits(), Ordering::Relaxed);
    }
}

impl Defender for SharedAction {
    fn act(&self, _: &Observation) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// Where episodes come from.
#[derive(Debug, Clone)]
enum Source {
    Random(Box<Stream>),
    /// Fixed list, played in order (cyclically).
    Fixed(Vec<EpisodeSpec>, usize),
}

/// The CAEV environment. With `builtin = Some(mode)` the core's own defender acts and the
/// agent's action is ignored (to score baseline / oracle / off on the same episodes).
#[derive(Debug)]
pub struct CaevEnv {
    pub cfg: CaevEnvConfig,
    params: Params,
    action: Arc<SharedAction>,
    builtin: Option<DefenderMode>,
    model: Option<Model>,
    model_offset: f64,
    initial: Option<caev_core::State>,
    source: Source,
    pub spec: EpisodeSpec,
    step: usize,
    /// Errors of the model that ended episodes (reported in the summary).
    pub model_errors: usize,
    pub last_error: Option<String>,
    /// Action held over the previous interval (saturated) (m/s²).
    prev_action: f64,
    /// This episode's Σ|u_k − u_{k−1}| and Σ|u_k| (m/s²) (smoothness and effort).
    pub action_variation: f64,
    pub action_effort: f64,
}

impl CaevEnv {
    /// Random episodes from `cfg`'s distribution, drawn from `rng`.
    pub fn new(cfg: CaevEnvConfig, params: Params, rng: Stream) -> CaevEnv {
        CaevEnv::with_source(cfg, params, Source::Random(Box::new(rng)), None)
    }

    /// A fixed list of episodes (evaluation); `builtin` selects a core defender instead of
    /// the agent.
    pub fn fixed(
        cfg: CaevEnvConfig,
        params: Params,
        specs: Vec<EpisodeSpec>,
        builtin: Option<DefenderMode>,
    ) -> CaevEnv {
        CaevEnv::with_source(cfg, params, Source::Fixed(specs, 0), builtin)
    }

    fn with_source(
        cfg: CaevEnvConfig,
        mut params: Params,
        source: Source,
        builtin: Option<DefenderMode>,
    ) -> CaevEnv {
        params.defender.sample_time = cfg.sample_time;
        // Past the voltage window the run goes on (flagged) instead of stopping: a stop would
        // end the episode early and so cost the agent less than staying unsafe.
        params.solver.voltage_window = caev_core::model::WindowPolicy::Warn;
        CaevEnv {
            cfg,
            params,
            action: Arc::new(SharedAction::default()),
            builtin,
            model: None,
            model_offset: f64::NAN,
            initial: None,
            source,
            spec: EpisodeSpec { delta_a: 0.0, delta_i: 0.0, onset: 0.0, time_offset: 0.0 },
            step: 0,
            model_errors: 0,
            last_error: None,
            prev_action: 0.0,
            action_variation: 0.0,
            action_effort: 0.0,
        }
    }

    /// The deterministic evaluation set: Δa ∈ {−8, −4, 0, 4, 8, 10} × ΔI ∈ {−4, −2, 0, 4} A,
    /// onsets 0 and 5 s, from the start of US06 (48 episodes).
    pub fn evaluation_specs() -> Vec<EpisodeSpec> {
        let mut v = Vec::new();
        for onset in [0.0, 5.0] {
            for da in [-8.0, -4.0, 0.0, 4.0, 8.0, 10.0] {
                for di in [-4.0, -2.0, 0.0, 4.0] {
                    v.push(EpisodeSpec { delta_a: da, delta_i: di, onset, time_offset: 0.0 });
                }
            }
        }
        v
    }

    fn draw(&mut self) -> EpisodeSpec {
        let c = &self.cfg;
        match &mut self.source {
            Source::Fixed(list, k) => {
                // An empty list plays nominal episodes.
                let s = list.get(*k % list.len().max(1)).copied().unwrap_or(EpisodeSpec {
                    delta_a: 0.0,
                    delta_i: 0.0,
                    onset: 0.0,
                    time_offset: 0.0,
                });
                *k += 1;
                s
            }
            Source::Random(rng) => {
                let ts = c.sample_time;
                let time_offset =
                    if c.time_offset_max > 0.0 { rng.range(0.0, c.time_offset_max).floor() } else { 0.0 };
                let sign = |rng: &mut Stream| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                let mut da = sign(rng) * rng.range(0.0, c.delta_a_max);
                let mut di = sign(rng) * rng.range(0.0, c.delta_i_max);
                let onset_zero = rng.uniform() < c.p_onset_zero;
                let steps = (c.onset_max / ts).floor().max(1.0) as usize;
                let onset = if onset_zero { 0.0 } else { (1 + rng.below(steps)) as f64 * ts };
                let u = rng.uniform();
                if u < c.p_nominal {
                    da = 0.0;
                    di = 0.0;
                } else if u < c.p_nominal + (1.0 - c.p_nominal) * c.p_single_channel {
                    if rng.uniform() < 0.5 {
                        di = 0.0;
                    } else {
                        da = 0.0;
                    }
                }
                EpisodeSpec { delta_a: da, delta_i: di, onset, time_offset }
            }
        }
    }

    fn build_model(&mut self, time_offset: f64) -> Result<(), String> {
        let mut p = self.params;
        p.leader.time_offset = time_offset;
        let model = match self.builtin {
            Some(mode) => {
                p.defender.mode = mode;
                Model::new(p)
            }
            None => {
                p.defender.mode = DefenderMode::Policy;
                Model::with_defender(p, self.action.clone())
            }
        }
        .map_err(|e| e.to_string())?;
        self.initial = Some(model.snapshot());
        self.model = Some(model);
        self.model_offset = time_offset;
        Ok(())
    }

    fn observe(model: &mut Model, obs: &mut [f64]) -> Result<f64, String> {
        let o = model.outputs().map_err(|e| e.to_string())?;
        obs[0] = o.e;
        obs[1] = o.r_v;
        Ok(o.e)
    }

    /// Metrics of the current (or last) episode's model run.
    pub fn metrics(&self) -> Option<caev_core::Metrics> {
        self.model.as_ref().map(|m| *m.metrics())
    }

    /// Run one episode spec with the agent's `policy` (raw observation → u_RL), returning
    /// the paper's episode reward (used by evaluations and tests).
    pub fn run_episode(&mut self, policy: &dyn Fn(&[f64]) -> f64) -> f64 {
        let mut obs = [0.0; 2];
        let mut next = [0.0; 2];
        self.reset(&mut obs);
        let mut total = 0.0;
        loop {
            let r = self.step(policy(&obs), &mut next);
            total += r.reward;
            obs = next;
            if r.terminated || r.truncated {
                return total;
            }
        }
    }
}

impl Env for CaevEnv {
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_scale(&self) -> f64 {
        self.params.defender.a_max.max(-self.params.defender.a_min)
    }
    fn reset(&mut self, obs: &mut [f64]) {
        self.spec = self.draw();
        self.step = 0;
        self.action.set(0.0);
        self.prev_action = 0.0;
        self.action_variation = 0.0;
        self.action_effort = 0.0;
        let ok = if self.model.is_none() || self.model_offset != self.spec.time_offset {
            self.build_model(self.spec.time_offset)
        } else {
            Ok(())
        };
        if let Err(e) = ok {
            // Invalid parameters are caught before training; keep the env usable anyway.
            self.last_error = Some(e);
            obs.fill(0.0);
            return;
        }
        if let (Some(m), Some(s)) = (self.model.as_mut(), self.initial.as_ref()) {
            m.restore(s);
            if let Err(e) = CaevEnv::observe(m, obs) {
                self.last_error = Some(e);
            }
        }
    }
    fn step(&mut self, action: f64, obs: &mut [f64]) -> StepResult {
        let ts = self.cfg.sample_time;
        let k = self.step;
        self.step += 1;
        let truncated = self.step >= self.cfg.episode_steps;
        let Some(model) = self.model.as_mut() else {
            return StepResult {
                reward: paper_reward(f64::INFINITY),
                shaping: 0.0,
                terminated: true,
                truncated: false,
            };
        };
        let t0 = model.start_time();
        let t = t0 + k as f64 * ts;
        let attacked = t >= self.spec.onset - 1e-9;
        let (da, di) = if attacked { (self.spec.delta_a, self.spec.delta_i) } else { (0.0, 0.0) };
        self.action.set(action);
        let u = action.clamp(self.params.defender.a_min, self.params.defender.a_max);
        let du = u - self.prev_action;
        self.prev_action = u;
        self.action_variation += du.abs();
        self.action_effort += u.abs();
        let c = &self.cfg;
        let shaping_u = -c.shaping_u2 * u * u - c.shaping_du2 * du * du;
        let r = model
            .set_inputs(Inputs::attack(da, di))
            .and_then(|_| model.advance_to(t0 + (k + 1) as f64 * ts))
            .map_err(|e| e.to_string())
            .and_then(|_| CaevEnv::observe(model, obs));
        match r {
            Ok(e) => StepResult {
                reward: paper_reward(e),
                shaping: shaping_u - self.cfg.shaping_e2 * e * e,
                terminated: false,
                truncated,
            },
            Err(e) => {
                // The model stopped (e.g. a particle surface reached its stoichiometry limit):
                // a terminal failure that costs the paper's −1000 for every remaining step,
                // so ending an episode this way is never cheaper than staying unsafe.
                self.model_errors += 1;
                self.last_error = Some(e);
                let remaining = (self.cfg.episode_steps - k) as f64;
                StepResult {
                    reward: remaining * paper_reward(f64::INFINITY),
                    shaping: 0.0,
                    terminated: true,
                    truncated: false,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamId;

    /// The agent's action really reaches the model: a constant u_RL = c applied with no
    /// attack drives the residual like an attack of +c (SPEC §6: DC gain 1).
    #[test]
    fn action_reaches_the_model_as_u_rl() {
        let cfg = CaevEnvConfig { episode_steps: 100, ..Default::default() };
        let spec = EpisodeSpec { delta_a: 0.0, delta_i: 0.0, onset: 0.0, time_offset: 0.0 };
        let mut env = CaevEnv::fixed(cfg, Params::default(), vec![spec], None);
        let mut o = [0.0; 2];
        env.reset(&mut o);
        assert_eq!(o, [0.0, 0.0]);
        for _ in 0..100 {
            env.step(2.0, &mut o);
        }
        assert!((o[1] - 2.0).abs() < 0.05, "r_v = {}", o[1]);
        let u = env.model.as_mut().unwrap().outputs().unwrap().u_rl;
        assert_eq!(u, 2.0);
    }

    /// A nominal episode with u_RL ≡ 0 keeps e ≡ 0: the full paper reward 10 per step.
    #[test]
    fn nominal_episode_earns_full_reward() {
        let cfg = CaevEnvConfig::default();
        let spec = EpisodeSpec { delta_a: 0.0, delta_i: 0.0, onset: 0.0, time_offset: 0.0 };
        let mut env = CaevEnv::fixed(cfg, Params::default(), vec![spec], None);
        assert_eq!(env.run_episode(&|_| 0.0), 3000.0);
    }

    /// The oracle through the env scores at least as well as no defender on Case-1-like
    /// attacks, and replaying the same fixed spec is exactly reproducible.
    #[test]
    fn builtin_defenders_and_reproducibility() {
        let cfg = CaevEnvConfig::default();
        let spec = EpisodeSpec { delta_a: 4.0, delta_i: -2.0, onset: 0.0, time_offset: 0.0 };
        let score = |mode| {
            let mut env = CaevEnv::fixed(cfg.clone(), Params::default(), vec![spec; 2], Some(mode));
            (env.run_episode(&|_| 0.0), env.run_episode(&|_| 0.0))
        };
        let (off1, off2) = score(DefenderMode::Off);
        let (or1, _) = score(DefenderMode::Oracle);
        assert_eq!(off1, off2);
        assert!(off1 < 0.0, "undefended reward {off1}");
        assert!(or1 > off1, "oracle {or1} vs off {off1}");
    }

    #[test]
    fn random_episodes_follow_the_distribution() {
        let cfg = CaevEnvConfig::default();
        let mut env = CaevEnv::new(cfg.clone(), Params::default(), Stream::new(3, StreamId::Env));
        let n = 2000;
        let (mut nominal, mut zero_onset) = (0, 0);
        for _ in 0..n {
            let s = env.draw();
            assert!(s.delta_a.abs() <= cfg.delta_a_max && s.delta_i.abs() <= cfg.delta_i_max);
            assert!(s.onset >= 0.0 && s.onset <= cfg.onset_max + 1e-9);
            let grid = s.onset / cfg.sample_time;
            assert!((grid - grid.round()).abs() < 1e-9);
            nominal += (s.delta_a == 0.0 && s.delta_i == 0.0) as usize;
            zero_onset += (s.onset == 0.0) as usize;
        }
        let f = nominal as f64 / n as f64;
        assert!((f - 0.1).abs() < 0.03, "nominal fraction {f}");
        let f = zero_onset as f64 / n as f64;
        assert!((f - 0.3).abs() < 0.04, "zero-onset fraction {f}");
    }
}
