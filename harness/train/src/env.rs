//! The CAEV defender environment [paper §III, SPEC §7]: the core model driven one agent
//! interval T_s at a time.
//!
//! - Observation: the policy's inputs at the agent sample, chosen by `env.observation` from
//!   `[e, r_v, r_v_prev, u_prev]` (the paper's is `[e, r_v]`) — exactly the values
//!   [`caev_core::Observation`] gives a deployed defender.
//! - Action: the network's scaled output; [`caev_core::policy::compose`] turns it into u_RL
//!   inside the model's defender call (the same function the deployed policy runs), so the
//!   memoryless structure sends u_RL itself and the incremental-odd structure an increment on
//!   top of u_{k−1} (and of the baseline's increment with `base = "baseline"`).
//! - Reward: the paper's `+10 if |e| ≤ 1 m else −1000`, evaluated at the end of the interval
//!   (the state the action produced). Learning-only shaping terms are added before
//!   `ppo.reward_scale`; episode rewards are always reported unscaled and unshaped.
//! - Episodes: `episode_steps` agent steps from a random point of a random leader cycle
//!   (`env.leaders`, `env.time_offset_max`), with a random attack on each channel: a step,
//!   ramp, sine or pulse (`env.p_ramp`, `p_sine`, `p_pulse`) of random magnitude and sign,
//!   onset on the agent grid, optionally ending inside the episode (`env.p_attack_end`);
//!   some episodes attack one channel only and some are nominal.

pub use crate::config::{CaevEnvConfig, StructureSpec};
use crate::ppo::{Env, StepResult};
use crate::rng::Stream;
use caev_core::attack::{Attack, Profile};
use caev_core::defender::paper_reward;
use caev_core::leader::LeaderProfile as Leader;
use caev_core::policy::{compose, Base, Structure};
use caev_core::{Defender, DefenderMode, Inputs, Model, Observation, Params};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// One episode: the leader cycle, where in it the episode starts, and the attack (times
/// relative to the episode's start).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    pub leader: Leader,
    pub time_offset: f64,
    pub attack: Attack,
}

impl EpisodeSpec {
    /// Steps Δa, ΔI from `onset` on US06 from `time_offset` (the paper's attack shape).
    /// A channel of magnitude 0 has no profile (so `steps(0, 0, …)` is nominal).
    pub fn steps(delta_a: f64, delta_i: f64, onset: f64, time_offset: f64) -> EpisodeSpec {
        let mut attack = Attack::steps(delta_a, delta_i, onset);
        if delta_a == 0.0 {
            attack.delta_a.clear();
        }
        if delta_i == 0.0 {
            attack.delta_i.clear();
        }
        EpisodeSpec { leader: Leader::Us06, time_offset, attack }
    }
    /// Whether the episode has no attack at all.
    pub fn is_nominal(&self) -> bool {
        self.attack.delta_a.is_empty() && self.attack.delta_i.is_empty()
    }
}

/// The model's defender inside the environment: the action last stored (f64 bits in an
/// atomic) is the network's scaled output, composed into u_RL with the same function the
/// deployed policy uses. It is not the core's `DefenderMode::External` (u_RL = the `u_rl`
/// input): the incremental structure and the gate compose with the model's observation at the
/// sample (noisy r_v, u_{k−1}, the baseline's increment), which only exists inside the model's
/// defender call; External would see the network's output alone.
#[derive(Debug)]
pub struct SharedAction {
    pub net: AtomicU64,
    pub structure: Structure,
    pub base: Base,
    pub gate: Option<f64>,
    pub a_min: f64,
    pub a_max: f64,
}

impl SharedAction {
    pub fn set(&self, u: f64) {
        self.net.store(u.to_bits(), Ordering::Relaxed);
    }
}

impl Defender for SharedAction {
    fn act(&self, o: &Observation) -> f64 {
        let net = f64::from_bits(self.net.load(Ordering::Relaxed));
        compose(self.structure, self.base, self.gate, o, net, self.a_min, self.a_max)
    }
}

/// One episode of `c`'s training distribution, drawn from `rng` (the trainer's environment and
/// the Python package's environments draw their episodes with this function).
pub fn draw_episode(rng: &mut Stream, c: &CaevEnvConfig) -> EpisodeSpec {
    let ts = c.sample_time;
    let duration = c.episode_steps as f64 * ts;
    let leader = Leader::from_name(&c.leaders[rng.below(c.leaders.len())]).unwrap_or(Leader::Us06);
    let cycle = leader.table().map_or(0.0, |t| t.len() as f64 - 1.0);
    let max_offset = c.time_offset_max.min(cycle - duration).max(0.0);
    let time_offset = if max_offset > 0.0 { rng.range(0.0, max_offset).floor() } else { 0.0 };
    let sign = |rng: &mut Stream| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let ma = sign(rng) * rng.range(0.0, c.delta_a_max);
    let mi = sign(rng) * rng.range(0.0, c.delta_i_max);
    let onset_zero = rng.uniform() < c.p_onset_zero;
    let steps = (c.onset_max / ts).floor().max(1.0) as usize;
    let onset = if onset_zero { 0.0 } else { (1 + rng.below(steps)) as f64 * ts };
    let end = if rng.uniform() < c.p_attack_end {
        let left = ((duration - onset) / ts).floor().max(1.0) as usize;
        Some(onset + (1 + rng.below(left)) as f64 * ts)
    } else {
        None
    };
    let (p_ramp, p_sine, p_pulse) = (c.p_ramp, c.p_sine, c.p_pulse);
    let profile = |m: f64, rng: &mut Stream| {
        let u = rng.uniform();
        if u < p_ramp {
            let t_r = rng.range(1.0, 10.0);
            Profile::Ramp { slope: m / t_r, onset, end, limit: Some(m.abs()) }
        } else if u < p_ramp + p_sine {
            let frequency = rng.range(0.02, 0.5);
            let phase = rng.range(0.0, 2.0 * std::f64::consts::PI);
            Profile::Sine { amplitude: m, frequency, phase, bias: 0.0, onset, end }
        } else if u < p_ramp + p_sine + p_pulse {
            let period = rng.range(2.0, 10.0);
            let width = period * rng.range(0.2, 0.8);
            Profile::Pulse { amplitude: m, period, width, onset, end }
        } else {
            Profile::Step { magnitude: m, onset, end }
        }
    };
    let pa = profile(ma, rng);
    let pi = profile(mi, rng);
    let u = rng.uniform();
    let mut attack = Attack { delta_a: vec![pa], delta_i: vec![pi], ..Default::default() };
    if u < c.p_nominal {
        attack = Attack::default();
    } else if u < c.p_nominal + (1.0 - c.p_nominal) * c.p_single_channel {
        if rng.uniform() < 0.5 {
            attack.delta_i.clear();
        } else {
            attack.delta_a.clear();
        }
    }
    EpisodeSpec { leader, time_offset, attack }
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
    pub structure: StructureSpec,
    params: Params,
    action: Arc<SharedAction>,
    builtin: Option<DefenderMode>,
    model: Option<Model>,
    model_key: Option<(Leader, u64)>,
    initial: Option<caev_core::State>,
    source: Source,
    pub spec: EpisodeSpec,
    step: usize,
    /// Errors of the model that ended episodes (reported in the summary).
    pub model_errors: usize,
    pub last_error: Option<String>,
    /// Action held over the previous interval (saturated) (m/s²).
    prev_action: f64,
    /// r_v at the previous agent sample (the core's `r_v_prev`).
    prev_r_v: f64,
    /// This episode's Σ|u_k − u_{k−1}| and Σ|u_k| (m/s²) (smoothness and effort).
    pub action_variation: f64,
    pub action_effort: f64,
    /// This episode's peak |I| (A) (chattering shows up in the current).
    pub peak_current: f64,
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
        // An invalid structure is rejected by `validate` before training; fall back to the
        // paper's so the environment stays usable.
        let structure = cfg.structure_spec().unwrap_or(StructureSpec {
            structure: Structure::Memoryless,
            base: Base::None,
            gate: None,
            features: vec![0, 1],
            odd: vec![false, false],
        });
        let action = Arc::new(SharedAction {
            net: AtomicU64::new(0),
            structure: structure.structure,
            base: structure.base,
            gate: structure.gate,
            a_min: params.defender.a_min,
            a_max: params.defender.a_max,
        });
        CaevEnv {
            cfg,
            structure,
            params,
            action,
            builtin,
            model: None,
            model_key: None,
            initial: None,
            source,
            spec: EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0),
            step: 0,
            model_errors: 0,
            last_error: None,
            prev_action: 0.0,
            prev_r_v: 0.0,
            action_variation: 0.0,
            action_effort: 0.0,
            peak_current: 0.0,
        }
    }

    /// The deterministic evaluation set: Δa ∈ {−8, −4, 0, 4, 8, 10} × ΔI ∈ {−4, −2, 0, 4} A,
    /// onsets 0 and 5 s, from the start of US06 (48 episodes; the paper-budget summary).
    pub fn evaluation_specs() -> Vec<EpisodeSpec> {
        let mut v = Vec::new();
        for onset in [0.0, 5.0] {
            for da in [-8.0, -4.0, 0.0, 4.0, 8.0, 10.0] {
                for di in [-4.0, -2.0, 0.0, 4.0] {
                    v.push(EpisodeSpec::steps(da, di, onset, 0.0));
                }
            }
        }
        v
    }

    /// The validation set the deployed checkpoint is chosen on: `n` episodes drawn with a
    /// fixed seed from `cfg`'s distribution, each starting at least 1 s into its cycle (so
    /// none is a case of the report: those start at t = 0 of US06 or HWFET, or run 600 s
    /// and more, and use attack magnitudes on the report's grids).
    pub fn validation_specs(cfg: &CaevEnvConfig, n: usize) -> Vec<EpisodeSpec> {
        let mut cfg = cfg.clone();
        cfg.time_offset_max = cfg.time_offset_max.max(10_000.0);
        let mut env = CaevEnv::new(cfg, Params::default(), Stream::from_u64(0x05EE_D0F7_A11D));
        (0..n)
            .map(|_| {
                let mut s = env.draw();
                s.time_offset = s.time_offset.max(1.0);
                s
            })
            .collect()
    }

    fn draw(&mut self) -> EpisodeSpec {
        let c = &self.cfg;
        match &mut self.source {
            Source::Fixed(list, k) => {
                // An empty list plays nominal episodes.
                let s = list
                    .get(*k % list.len().max(1))
                    .cloned()
                    .unwrap_or(EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0));
                *k += 1;
                s
            }
            Source::Random(rng) => draw_episode(rng, c),
        }
    }

    fn build_model(&mut self, leader: Leader, time_offset: f64) -> Result<(), String> {
        let mut p = self.params;
        p.leader.profile = leader;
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
        self.model_key = Some((leader, time_offset.to_bits()));
        Ok(())
    }

    /// Write the policy's inputs; returns (e, d − d_r).
    fn observe(&self, o: &caev_core::Outputs, obs: &mut [f64]) -> (f64, f64) {
        let f = [o.e, o.r_v, self.prev_r_v, o.u_rl];
        for (k, &i) in self.structure.features.iter().enumerate() {
            obs[k] = f[i];
        }
        let c = &self.params.cacc;
        (o.e, o.d - (c.dr + c.h * o.w))
    }

    /// Metrics of the current (or last) episode's model run.
    pub fn metrics(&self) -> Option<caev_core::Metrics> {
        self.model.as_ref().map(|m| *m.metrics())
    }

    /// Run one episode spec with the agent's `policy` (raw observation → network output),
    /// returning the paper's episode reward (used by evaluations and tests).
    pub fn run_episode(&mut self, policy: &dyn Fn(&[f64]) -> f64) -> f64 {
        self.run_episode_shaped(policy).0
    }

    /// As [`CaevEnv::run_episode`], also returning the learning-only shaping summed.
    pub fn run_episode_shaped(&mut self, policy: &dyn Fn(&[f64]) -> f64) -> (f64, f64) {
        let n = self.obs_dim();
        let mut obs = vec![0.0; n];
        let mut next = vec![0.0; n];
        self.reset(&mut obs);
        let (mut total, mut shaping) = (0.0, 0.0);
        loop {
            let r = self.step(policy(&obs), &mut next);
            total += r.reward;
            shaping += r.shaping;
            obs.copy_from_slice(&next);
            if r.terminated || r.truncated {
                return (total, shaping);
            }
        }
    }
}

impl Env for CaevEnv {
    fn obs_dim(&self) -> usize {
        self.structure.features.len()
    }
    fn action_scale(&self) -> f64 {
        self.params.defender.a_max.max(-self.params.defender.a_min)
    }
    fn mirror(&self) -> Vec<bool> {
        if self.structure.structure == Structure::IncrementalOdd {
            self.structure.odd.clone()
        } else {
            Vec::new()
        }
    }
    fn clip_action(&self) -> bool {
        self.structure.structure == Structure::Memoryless
    }
    fn reset(&mut self, obs: &mut [f64]) {
        self.spec = self.draw();
        self.step = 0;
        self.action.set(0.0);
        self.prev_action = 0.0;
        self.prev_r_v = 0.0;
        self.action_variation = 0.0;
        self.action_effort = 0.0;
        self.peak_current = 0.0;
        let key = (self.spec.leader, self.spec.time_offset.to_bits());
        let ok = if self.model.is_none() || self.model_key != Some(key) {
            self.build_model(self.spec.leader, self.spec.time_offset)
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
            match m.outputs() {
                Ok(o) => {
                    self.observe(&o, obs);
                }
                Err(e) => self.last_error = Some(e.to_string()),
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
        let (da, di) = self.spec.attack.value(t - t0);
        // r_v at this sample becomes the next sample's r_v_prev.
        let r_now = model.outputs().map(|o| o.r_v).unwrap_or(0.0);
        self.action.set(action);
        let r = model
            .set_inputs(Inputs::attack(da, di))
            .and_then(|_| model.advance_to(t0 + (k + 1) as f64 * ts))
            .map_err(|e| e.to_string())
            .and_then(|_| model.outputs().map_err(|e| e.to_string()));
        match r {
            Ok(o) => {
                self.prev_r_v = r_now;
                let u = o.u_rl;
                let du = u - self.prev_action;
                self.prev_action = u;
                self.action_variation += du.abs();
                self.action_effort += u.abs();
                self.peak_current = self.peak_current.max(o.current.abs());
                let (e, margin) = self.observe(&o, obs);
                let c = &self.cfg;
                let shaping = -c.shaping_u2 * u * u
                    - c.shaping_du2 * du * du
                    - c.shaping_e2 * e * e
                    - c.shaping_margin2 * margin.min(0.0).powi(2);
                StepResult { reward: paper_reward(e), shaping, terminated: false, truncated }
            }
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
    use caev_core::policy::Policy;

    /// The agent's action really reaches the model as u_RL: a constant u_RL = c applied with no
    /// attack drives the residual like an attack of +c (SPEC §6: DC gain 1).
    #[test]
    fn action_reaches_the_model_as_u_rl() {
        let cfg = CaevEnvConfig { episode_steps: 100, ..Default::default() };
        let mut env =
            CaevEnv::fixed(cfg, Params::default(), vec![EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0)], None);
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

    /// The incremental structure integrates: a constant increment c per sample (no base)
    /// gives u_k = k·c until the bound, then stays at the bound (no wind-up); u_prev in the
    /// observation is the held, saturated action.
    #[test]
    fn incremental_structure_integrates_and_saturates() {
        let cfg = CaevEnvConfig {
            episode_steps: 40,
            structure: "incremental-odd".into(),
            observation: vec!["r_v".into(), "u_prev".into()],
            ..Default::default()
        };
        let mut env =
            CaevEnv::fixed(cfg, Params::default(), vec![EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0)], None);
        assert_eq!(env.mirror(), vec![true, false]);
        assert!(!env.clip_action());
        let mut o = [0.0; 2];
        env.reset(&mut o);
        for k in 1..=40 {
            env.step(0.5, &mut o);
            let want = (0.5 * k as f64).min(10.0);
            assert!((o[1] - want).abs() < 1e-12, "step {k}: u_prev {} vs {want}", o[1]);
        }
        // Back down from the bound at once: the state is the saturated action.
        env.step(-0.5, &mut o);
        assert!((o[1] - 9.5).abs() < 1e-12, "{}", o[1]);
    }

    /// A nominal episode with u_RL ≡ 0 keeps e ≡ 0: the full paper reward 10 per step.
    #[test]
    fn nominal_episode_earns_full_reward() {
        let cfg = CaevEnvConfig::default();
        let mut env =
            CaevEnv::fixed(cfg, Params::default(), vec![EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0)], None);
        assert_eq!(env.run_episode(&|_| 0.0), 3000.0);
    }

    /// The oracle through the env scores at least as well as no defender on Case-1-like
    /// attacks, and replaying the same fixed spec is exactly reproducible.
    #[test]
    fn builtin_defenders_and_reproducibility() {
        let cfg = CaevEnvConfig::default();
        let spec = EpisodeSpec::steps(4.0, -2.0, 0.0, 0.0);
        let score = |mode| {
            let mut env = CaevEnv::fixed(cfg.clone(), Params::default(), vec![spec.clone(); 2], Some(mode));
            (env.run_episode(&|_| 0.0), env.run_episode(&|_| 0.0))
        };
        let (off1, off2) = score(DefenderMode::Off);
        let (or1, _) = score(DefenderMode::Oracle);
        assert_eq!(off1, off2);
        assert!(off1 < 0.0, "undefended reward {off1}");
        assert!(or1 > off1, "oracle {or1} vs off {off1}");
    }

    /// Training sees what is deployed: a policy file of the incremental-odd structure run by
    /// the core (as `defender.mode = "policy"`) and the same network driven through the env
    /// (features tracked by the env, action composed in the model's defender call) give the
    /// same u_RL at every sample, bit for bit, on an attack with a stop and a ramp.
    #[test]
    fn env_and_deployed_policy_agree_bitwise() {
        let cfg = CaevEnvConfig {
            episode_steps: 200,
            structure: "incremental-odd".into(),
            base: "baseline".into(),
            observation: vec!["e".into(), "r_v".into(), "r_v_prev".into(), "u_prev".into()],
            ..Default::default()
        };
        let mut rng = Stream::new(4, StreamId::Init);
        let ppo = crate::PpoConfig { hidden: vec![8, 8], ..Default::default() };
        let mut agent = crate::ppo::Agent::new(4, 10.0, &ppo, &mut rng);
        agent.actor.w[2].apply(|w| *w *= 30.0);
        agent.mirror = vec![false, true, true, false];
        agent.clip = false;
        let spec_s = cfg.structure_spec().unwrap();
        let doc = crate::export::policy_json(&agent, &spec_s, -10.0, 10.0, serde_json::json!({}));
        let (_, policy) = crate::export::policy_text(&doc).expect("valid");
        let mut attack = Attack::steps(6.0, -8.0, 1.0);
        attack.delta_a.push(Profile::Ramp { slope: 0.5, onset: 5.0, end: Some(15.0), limit: Some(4.0) });
        let spec = EpisodeSpec { leader: Leader::Us06, time_offset: 20.0, attack: attack.clone() };
        let mut env = CaevEnv::fixed(cfg.clone(), Params::default(), vec![spec], None);
        let mut env_u = Vec::new();
        let n = env.obs_dim();
        let (mut obs, mut next) = (vec![0.0; n], vec![0.0; n]);
        env.reset(&mut obs);
        for _ in 0..200 {
            env.step(agent.act_deterministic(&obs), &mut next);
            env_u.push(next[3]);
            obs.copy_from_slice(&next);
        }
        let mut p = Params::default();
        p.leader.time_offset = 20.0;
        p.defender.mode = DefenderMode::Policy;
        p.solver.voltage_window = caev_core::model::WindowPolicy::Warn;
        let mut m = Model::with_defender(p, Arc::new(policy)).unwrap();
        let mut core_u = Vec::new();
        for k in 0..200 {
            let (da, di) = attack.value(k as f64 * 0.1);
            m.set_inputs(Inputs::attack(da, di)).unwrap();
            m.advance_to((k + 1) as f64 * 0.1).unwrap();
            core_u.push(m.outputs().unwrap().u_rl);
        }
        assert!(env_u.iter().any(|u| u.abs() > 1.0), "the attack is defended");
        for (k, (a, b)) in env_u.iter().zip(&core_u).enumerate() {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "sample {k}: env {a} vs core {b}");
        }
    }

    #[test]
    fn random_episodes_follow_the_distribution() {
        let cfg = CaevEnvConfig::default();
        let mut env = CaevEnv::new(cfg.clone(), Params::default(), Stream::new(3, StreamId::Env));
        let n = 2000;
        let (mut nominal, mut zero_onset) = (0, 0);
        for _ in 0..n {
            let s = env.draw();
            let (da, di) = s.attack.value(1e9);
            assert!(da.abs() <= cfg.delta_a_max && di.abs() <= cfg.delta_i_max);
            let onset = match s.attack.delta_a.first().or(s.attack.delta_i.first()) {
                Some(Profile::Step { onset, .. }) => *onset,
                None => 0.0,
                Some(p) => panic!("only steps by default: {p:?}"),
            };
            assert!((0.0..=cfg.onset_max + 1e-9).contains(&onset));
            let grid = onset / cfg.sample_time;
            assert!((grid - grid.round()).abs() < 1e-9);
            nominal += s.is_nominal() as usize;
            zero_onset += (onset == 0.0 && !s.is_nominal()) as usize;
        }
        let f = nominal as f64 / n as f64;
        assert!((f - 0.1).abs() < 0.03, "nominal fraction {f}");
        let f = zero_onset as f64 / (n - nominal) as f64;
        assert!((f - 0.3).abs() < 0.04, "zero-onset fraction {f}");
    }

    /// The recommended distribution covers what the report tests: all three cycles, starts
    /// anywhere (stops and cruise), every profile kind, magnitudes beyond the action bound of
    /// both signs, attacks that end, nominal episodes.
    #[test]
    fn recommended_distribution_covers_the_tested_cases() {
        let cfg = crate::TrainConfig::recommended().env;
        let mut env = CaevEnv::new(cfg.clone(), Params::default(), Stream::new(5, StreamId::Env));
        let mut leaders = std::collections::HashSet::new();
        let mut kinds = std::collections::HashSet::new();
        let (mut big_a, mut big_i, mut neg, mut ends, mut nominal, mut late_start) = (0, 0, 0, 0, 0, 0);
        for _ in 0..2000 {
            let s = env.draw();
            leaders.insert(s.leader.name());
            late_start += (s.time_offset > 300.0) as usize;
            nominal += s.is_nominal() as usize;
            for p in s.attack.delta_a.iter().chain(&s.attack.delta_i) {
                kinds.insert(std::mem::discriminant(p));
                let v = serde_json::to_value(p).unwrap();
                ends += v.get("end").is_some() as usize;
            }
            for p in &s.attack.delta_a {
                let m = serde_json::to_value(p).unwrap();
                let m = ["magnitude", "amplitude", "limit"].iter().find_map(|k| m[k].as_f64()).unwrap_or(0.0);
                big_a += (m.abs() > 10.0) as usize;
                neg += (serde_json::to_value(p).unwrap().to_string().contains(":-")) as usize;
            }
            for p in &s.attack.delta_i {
                let m = serde_json::to_value(p).unwrap();
                let m = ["magnitude", "amplitude", "limit"].iter().find_map(|k| m[k].as_f64()).unwrap_or(0.0);
                big_i += (m.abs() > 25.0) as usize;
            }
        }
        assert_eq!(leaders.len(), 3, "{leaders:?}");
        assert_eq!(kinds.len(), 4);
        for (what, n) in [("|Δa| > 10", big_a), ("|ΔI| > 25 A", big_i), ("negative", neg), ("ending", ends)]
        {
            assert!(n > 100, "{what}: {n} of 2000");
        }
        assert!((200..400).contains(&nominal), "nominal {nominal}");
        assert!(late_start > 500, "starts past 300 s: {late_start}");
    }

    /// The validation set is fixed (same episodes every run), none starts at t = 0 of a cycle.
    #[test]
    fn validation_set_is_fixed_and_off_the_report_cases() {
        let cfg = crate::TrainConfig::recommended().env;
        let a = CaevEnv::validation_specs(&cfg, 48);
        assert_eq!(a, CaevEnv::validation_specs(&cfg, 48));
        assert!(a.iter().all(|s| s.time_offset >= 1.0));
    }

    /// A run-time policy file and the core agree with what the exporter wrote.
    #[test]
    fn exported_memoryless_policy_loads() {
        let mut rng = Stream::new(6, StreamId::Init);
        let agent = crate::ppo::Agent::new(2, 10.0, &crate::PpoConfig::default(), &mut rng);
        let spec = CaevEnvConfig::default().structure_spec().unwrap();
        let doc = crate::export::policy_json(&agent, &spec, -10.0, 10.0, serde_json::json!({}));
        let text = serde_json::to_string(&doc).unwrap();
        let p = Policy::from_json(&text).unwrap();
        let o = Observation { e: 0.4, r_v: -1.0, ..Default::default() };
        assert!((p.action(&o) - agent.act_deterministic(&[0.4, -1.0])).abs() < 1e-12);
    }
}
