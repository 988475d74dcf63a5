//! One environment of the batch: the core model with its external defender, driven exactly as
//! `SecureCaev-v0` drives the FMU (so the two agree bit for bit), and its episode stream.
//!
//! The FMU's call sequence, reproduced: the model is built from the parameters at t = 0, its
//! inputs set and its state initialized, the outputs evaluated, and that state kept (the
//! FMU state saved after initialization); a reset restores it and evaluates the outputs; an
//! agent step sets u_RL, then for each of its communication steps k sets the attack's value at
//! t = k·h and advances to (k + 1)·h (the FMU's drift-free clock), and finally evaluates the
//! outputs. The outputs are evaluated where the FMU environment reads them and nowhere else:
//! an evaluation refines the model's current iterate, so an extra one would change later bits.

use crate::episode::Episodes;
use caev_core::defender::paper_reward;
use caev_core::leader::LeaderProfile;
use caev_core::{DefenderMode, Inputs, Model, Outputs, Params, State};
use caev_train::episodes::EpisodeSpec;

/// What every environment of a batch shares.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The parameters (start values applied, `defender.mode` the environment's: `external`,
    /// the agent's u_RL, or a built-in defender of the core that ignores the action, to score
    /// it on the same episodes); each episode sets its leader profile and time offset.
    pub params: Params,
    /// Communication step h [s] and agent steps' communication steps T_s / h.
    pub comm_step: f64,
    pub substeps: usize,
    /// Agent steps after which an episode is truncated.
    pub max_steps: usize,
    /// The returned reward is the paper's times this.
    pub reward_scale: f64,
    /// Observations are clipped to ±obs_high.
    pub obs_high: [f32; 2],
    /// u_RL = a_min + (a + 1)·(a_max − a_min)/2 of an action a ∈ [−1, 1].
    pub a_min: f64,
    pub a_max: f64,
}

impl Settings {
    pub fn new(
        mut params: Params,
        defender: DefenderMode,
        comm_step: f64,
        max_steps: usize,
        reward_scale: f64,
        obs_high: [f32; 2],
    ) -> Result<Settings, String> {
        if defender == DefenderMode::Policy {
            return Err("defender `policy` needs the caller's policy; use external and act".into());
        }
        params.defender.mode = defender;
        params.validate().map_err(|e| e.to_string())?;
        let ts = params.defender.sample_time;
        if !(comm_step.is_finite() && comm_step > 0.0) {
            return Err(format!("comm_step = {comm_step} must be finite and > 0"));
        }
        let substeps = (ts / comm_step).round();
        if substeps < 1.0 || (substeps * comm_step - ts).abs() > 1e-12 {
            return Err(format!("defender.sample_time {ts} is not a multiple of comm_step {comm_step}"));
        }
        if max_steps < 1 {
            return Err("max_episode_steps must be >= 1".into());
        }
        if !reward_scale.is_finite() {
            return Err(format!("reward_scale = {reward_scale} must be finite"));
        }
        if !obs_high.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(format!(
                "obs_high {obs_high:?}: need two finite positive bounds (|e| [m], |r_v| [m/s2])"
            ));
        }
        let (a_min, a_max) = (params.defender.a_min, params.defender.a_max);
        Ok(Settings {
            params,
            comm_step,
            substeps: substeps as usize,
            max_steps,
            reward_scale,
            obs_high,
            a_min,
            a_max,
        })
    }

    /// u_RL [m/s²] of a normalised action (clipped to [−1, 1] first).
    pub fn u_of(&self, action: f32) -> f64 {
        let a = (action as f64).clamp(-1.0, 1.0);
        self.a_min + (a + 1.0) * 0.5 * (self.a_max - self.a_min)
    }
}

/// What an agent step or a reset returns for one environment.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// [e, r_v], clipped, as float32 (the observation).
    pub obs: [f32; 2],
    /// The paper's reward of the step (0 after a reset).
    pub paper_reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// Unclipped outputs: e, r_v, d, min_margin, u_rl.
    pub e: f64,
    pub r_v: f64,
    pub d: f64,
    pub min_margin: f64,
    pub u_rl: f64,
    /// The step could not be completed (the model's error ended the episode).
    pub failed: bool,
}

/// One environment.
pub struct Plant {
    model: Option<Model>,
    initial: Option<State>,
    key: Option<(LeaderProfile, u64)>,
    inputs: Inputs,
    /// Communication steps since t = 0, agent steps in this episode.
    k: u64,
    steps: usize,
    pub episodes: Episodes,
    pub spec: EpisodeSpec,
    /// The last error of the model (construction or step).
    pub last_error: Option<String>,
}

impl Plant {
    pub fn new(episodes: Episodes) -> Plant {
        Plant {
            model: None,
            initial: None,
            key: None,
            inputs: Inputs::default(),
            k: 0,
            steps: 0,
            episodes,
            spec: EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0),
            last_error: None,
        }
    }

    /// Build the model of `spec`'s leader and start unless the current one is it.
    fn build(&mut self, s: &Settings) -> Result<(), String> {
        let key = (self.spec.leader, self.spec.time_offset.to_bits());
        if self.key == Some(key) {
            return Ok(());
        }
        self.key = None;
        let mut p = s.params;
        p.leader.profile = self.spec.leader;
        p.leader.time_offset = s.params.leader.time_offset + self.spec.time_offset;
        let mut model = Model::with_start(p, 0.0, None).map_err(|e| e.to_string())?;
        model.set_inputs(Inputs::default()).map_err(|e| e.to_string())?;
        model.initialize();
        model.outputs().map_err(|e| format!("the initial state cannot be evaluated: {e}"))?;
        self.initial = Some(model.snapshot());
        self.model = Some(model);
        self.key = Some(key);
        Ok(())
    }

    /// Start the episode `spec`; returns the first observation.
    pub fn start(&mut self, s: &Settings, spec: EpisodeSpec) -> Result<Sample, String> {
        self.spec = spec;
        self.k = 0;
        self.steps = 0;
        self.inputs = Inputs::default();
        self.build(s)?;
        let (Some(m), Some(init)) = (self.model.as_mut(), self.initial.as_ref()) else {
            return Err("no model".into());
        };
        m.restore(init);
        let o = m.outputs().map_err(|e| e.to_string())?;
        Ok(sample(s, &o, 0.0, false, false))
    }

    /// One agent step with the normalised action `action`.
    pub fn step(&mut self, s: &Settings, action: f32) -> Sample {
        let Some(m) = self.model.as_mut() else {
            return Sample { terminated: true, failed: true, ..Default::default() };
        };
        self.inputs.u_rl = s.u_of(action);
        let h = s.comm_step;
        let mut error = None;
        for _ in 0..s.substeps {
            let t = self.k as f64 * h;
            let (da, di) = self.spec.attack.value(t);
            self.inputs.delta_a = da;
            self.inputs.delta_i = di;
            let r = m.set_inputs(self.inputs).and_then(|_| m.advance_to((self.k + 1) as f64 * h));
            if let Err(e) = r {
                error = Some(format!("the step to {} s failed: {e}", (self.k + 1) as f64 * h));
                break;
            }
            self.k += 1;
        }
        self.steps += 1;
        let truncated = self.steps >= s.max_steps;
        match (m.outputs(), error) {
            (Ok(o), None) => {
                let reward = paper_reward(o.e);
                sample(s, &o, reward, o.d <= 0.0, truncated)
            }
            (Ok(o), Some(e)) => {
                self.last_error = Some(e);
                Sample { failed: true, ..sample(s, &o, paper_reward(o.e), true, truncated) }
            }
            (Err(e), _) => {
                self.last_error = Some(e.to_string());
                Sample {
                    terminated: true,
                    truncated,
                    failed: true,
                    paper_reward: paper_reward(f64::INFINITY),
                    ..Default::default()
                }
            }
        }
    }
}

fn sample(s: &Settings, o: &Outputs, paper_reward: f64, terminated: bool, truncated: bool) -> Sample {
    let clip = |x: f64, h: f32| (x as f32).clamp(-h, h);
    Sample {
        obs: [clip(o.e, s.obs_high[0]), clip(o.r_v, s.obs_high[1])],
        paper_reward,
        terminated,
        truncated,
        e: o.e,
        r_v: o.r_v,
        d: o.d,
        min_margin: o.min_margin,
        u_rl: o.u_rl,
        failed: false,
    }
}
