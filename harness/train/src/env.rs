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
use crate::episodes::{self, reward, EpisodeSpec, Source};
use crate::ppo::{Env, StepResult};
use crate::rng::Stream;
use caev_core::policy::{compose, quiet_action, Base, Structure};
use caev_core::{Defender, DefenderMode, Model, Observation, Params};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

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
    fn quiet_action(&self, o: &Observation) -> Option<f64> {
        Some(quiet_action(self.structure, o))
    }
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
    model_key: Option<String>,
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

    fn draw(&mut self) -> EpisodeSpec {
        self.source.next(&self.cfg)
    }

    /// What identifies the model an episode needs (all but the attack, which is an input).
    fn model_key(spec: &EpisodeSpec) -> String {
        format!(
            "{:?}|{}|{}|{:?}|{}|{}",
            spec.leader,
            spec.time_offset.to_bits(),
            spec.speed.to_bits(),
            spec.plant,
            spec.noise.to_bits(),
            spec.noise_seed
        )
    }

    fn build_model(&mut self, spec: &EpisodeSpec) -> Result<(), String> {
        let mut p = episodes::params_for(&self.params, spec, self.cfg.threshold);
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
        self.model_key = Some(Self::model_key(spec));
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
        let key = Self::model_key(&self.spec);
        let ok = if self.model.is_none() || self.model_key.as_ref() != Some(&key) {
            let spec = self.spec.clone();
            self.build_model(&spec)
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
                reward: reward::paper(f64::INFINITY),
                shaping: 0.0,
                terminated: true,
                truncated: false,
            };
        };
        let t0 = model.start_time();
        let t = t0 + k as f64 * ts;
        let inputs = self.spec.attack.inputs(t - t0);
        // r_v at this sample becomes the next sample's r_v_prev.
        let r_now = model.outputs().map(|o| o.r_v).unwrap_or(0.0);
        self.action.set(action);
        let r = model
            .set_inputs(inputs)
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
                let shaping = reward::shaping(&self.cfg, e, margin, u, du);
                StepResult { reward: reward::paper(e), shaping, terminated: false, truncated }
            }
            Err(e) => {
                // The model stopped (e.g. a particle surface reached its stoichiometry limit):
                // a terminal failure that costs the paper's −1000 for every remaining step,
                // so ending an episode this way is never cheaper than staying unsafe.
                self.model_errors += 1;
                self.last_error = Some(e);
                let remaining = (self.cfg.episode_steps - k) as f64;
                StepResult {
                    reward: remaining * reward::paper(f64::INFINITY),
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
    use caev_core::attack::{Attack, Profile};
    use caev_core::leader::LeaderProfile as Leader;
    use caev_core::policy::Policy;
    use caev_core::Inputs;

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
            structure: Structure::IncrementalOdd,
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
            structure: Structure::IncrementalOdd,
            base: Base::Baseline,
            observation: vec!["e".into(), "r_v".into(), "r_v_prev".into(), "u_prev".into()],
            ..Default::default()
        };
        let mut rng = Stream::new(4, StreamId::Init);
        let ppo = crate::PpoConfig { hidden: vec![8, 8], ..Default::default() };
        let mut agent = crate::agent::Agent::new(4, 10.0, &ppo, &mut rng);
        agent.actor.w[2].apply(|w| *w *= 30.0);
        agent.mirror = vec![false, true, true, false];
        agent.clip = false;
        let spec_s = cfg.structure_spec().unwrap();
        let doc = crate::export::policy_json(&agent, &spec_s, -10.0, 10.0, serde_json::json!({}));
        let (_, policy) = crate::export::policy_text(&doc).expect("valid");
        let mut attack = Attack::steps(6.0, -8.0, 1.0);
        attack.delta_a.push(Profile::Ramp { slope: 0.5, onset: 5.0, end: Some(15.0), limit: Some(4.0) });
        let spec = EpisodeSpec {
            time_offset: 20.0,
            attack: attack.clone(),
            ..EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0)
        };
        assert_eq!(spec.leader, Leader::Us06);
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

    /// A run-time policy file and the core agree with what the exporter wrote.
    #[test]
    fn exported_memoryless_policy_loads() {
        let mut rng = Stream::new(6, StreamId::Init);
        let agent = crate::agent::Agent::new(2, 10.0, &crate::PpoConfig::default(), &mut rng);
        let spec = CaevEnvConfig::default().structure_spec().unwrap();
        let doc = crate::export::policy_json(&agent, &spec, -10.0, 10.0, serde_json::json!({}));
        let text = serde_json::to_string(&doc).unwrap();
        let p = Policy::from_json(&text).unwrap();
        let o = Observation { e: 0.4, r_v: -1.0, ..Default::default() };
        assert!((p.action(&o) - agent.act_deterministic(&[0.4, -1.0])).abs() < 1e-12);
    }
}
