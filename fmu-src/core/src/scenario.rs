//! Scenario files: one run described as data (TOML or JSON) — leader, parameters, defender
//! mode and attack profiles — so no user writes code to try an attack.
//!
//! ```toml
//! name = "case1"
//! stop_time = 600.0
//! output_interval = 0.01
//! [leader]
//! profile = "us06"
//! [defender]
//! mode = "oracle"
//! [[attack.delta_a]]
//! kind = "step"
//! magnitude = 10.0
//! [[attack.delta_i]]
//! kind = "step"
//! magnitude = -2.0
//! ```
//! The attack profiles are sampled at the start of every output interval and held over it,
//! exactly as an FMI master sets inputs before each `fmi2DoStep`.

use crate::attack::Attack;
use crate::battery::{Cell, CellParams};
use crate::bms::BmsParams;
use crate::cacc::CaccParams;
use crate::defender::{DefenderMode, DefenderParams};
use crate::error::{check, ModelError, Range};
use crate::leader::{LeaderParams, LeaderProfile};
use crate::link::LinkParams;
use crate::metrics::Metrics;
use crate::model::{stiffness, Model, Outputs, Params, SolverParams, MAX_WORK_PER_CALL, MIN_INTERNAL_STEP};
use crate::noise::NoiseParams;
use crate::nominal::NominalParams;
use crate::residual::ResidualParams;
use crate::vehicle::VehicleParams;
use crate::Defender;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;
use thiserror::Error;

/// A run described as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    /// End of the run [s].
    pub stop_time: f64,
    /// Output (and input-sampling) interval [s].
    pub output_interval: f64,
    pub cacc: CaccParams,
    pub vehicle: VehicleParams,
    pub battery: CellParams,
    pub bms: BmsParams,
    pub leader: LeaderParams,
    pub residual: ResidualParams,
    pub defender: DefenderParams,
    pub solver: SolverParams,
    /// Measurement noise of the detection layer (off by default).
    pub noise: NoiseParams,
    /// The V2V link (packet slots, fallback, delay bound, coordinated attacker).
    pub link: LinkParams,
    /// The defender's model of the plant (defaults: the plant's default values).
    pub nominal: NominalParams,
    pub attack: Attack,
}

impl Default for Scenario {
    fn default() -> Self {
        let p = Params::default();
        Scenario {
            name: "scenario".into(),
            stop_time: 600.0,
            output_interval: 0.01,
            cacc: p.cacc,
            vehicle: p.vehicle,
            battery: p.battery,
            bms: p.bms,
            leader: p.leader,
            residual: p.residual,
            defender: p.defender,
            solver: p.solver,
            noise: p.noise,
            link: p.link,
            nominal: p.nominal,
            attack: Attack::default(),
        }
    }
}

/// The most output rows a scenario may ask for (stop_time / output_interval).
pub const MAX_OUTPUT_ROWS: f64 = 1e7;

/// Why a scenario file could not be used. The message carries the whole story (the I/O
/// error is also the source, for callers that walk the chain).
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("{path}: cannot read")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    /// A value out of range, a stiff combination, an input nothing drives.
    #[error("{path}: {error}")]
    Invalid { path: String, error: ModelError },
}

impl Scenario {
    /// The paper's Case 1: steps Δa = +10 m/s², ΔI = −2 A from t = 0 on US06.
    pub fn case1(mode: DefenderMode) -> Scenario {
        let mut s = Scenario { name: format!("case1-{}", mode.name()), ..Default::default() };
        s.defender.mode = mode;
        s.attack = Attack::steps(10.0, -2.0, 0.0);
        s
    }

    /// Attack-free US06.
    pub fn nominal() -> Scenario {
        Scenario { name: "nominal".into(), ..Default::default() }
    }

    /// All model parameters of the scenario.
    pub fn params(&self) -> Params {
        Params {
            cacc: self.cacc,
            vehicle: self.vehicle,
            battery: self.battery,
            bms: self.bms,
            leader: self.leader,
            residual: self.residual,
            defender: self.defender,
            solver: self.solver,
            noise: self.noise,
            link: self.link,
            nominal: self.nominal,
        }
    }

    /// Check everything before a run: the times (at most [`MAX_OUTPUT_ROWS`] output rows, an
    /// output interval of at least [`MIN_INTERNAL_STEP`] whose work fits one call, a stop time
    /// the time grid resolves), every parameter and attack profile, the inputs that nothing in
    /// a scenario drives, and the stiffness limits of the integration (SPEC §9).
    pub fn validate(&self) -> Result<(), ModelError> {
        check("stop_time", self.stop_time, Range::positive())?;
        let shortest = (self.stop_time / MAX_OUTPUT_ROWS).max(MIN_INTERNAL_STEP);
        check("output_interval", self.output_interval, Range::closed(shortest, self.stop_time))?;
        let p = self.params();
        p.validate()?;
        self.attack.validate()?;
        self.check_driven()?;
        let finest = p.solver.internal_step.min(p.defender.sample_time);
        if self.output_interval / finest > MAX_WORK_PER_CALL {
            let (from, to, limit) = (0.0, self.output_interval, MAX_WORK_PER_CALL);
            return Err(ModelError::TooMuchWork { from, to, step: finest, limit });
        }
        let tolerance = 1e-12 * (1.0 + self.stop_time);
        if tolerance > 0.01 * finest {
            return Err(ModelError::TimeResolution { time: self.stop_time, step: finest, tolerance });
        }
        stiffness::check(&p, &Cell::new(p.battery)?)?;
        Ok(())
    }

    /// A scenario drives only the attack inputs: an external leader or defender would read
    /// inputs that nothing sets (w_c = a_c = 0, u_RL = 0) and run a different model under its
    /// name.
    fn check_driven(&self) -> Result<(), ModelError> {
        if self.leader.profile == LeaderProfile::External {
            return Err(ModelError::Undriven {
                parameter: "leader.profile",
                inputs: "leader.w_c and leader.a_c",
                instead: "the leader would stand still at w_c = 0; use a drive cycle or \"constant\", \
                          or run the FMU under a master that connects those inputs (caev platoon)",
            });
        }
        if self.defender.mode == DefenderMode::External {
            return Err(ModelError::Undriven {
                parameter: "defender.mode",
                inputs: "defender.u_rl",
                instead: "u_RL would stay 0, the run of mode \"off\" under another name; use another \
                          mode, or drive the FMU's defender.u_rl from an agent (the Gymnasium \
                          environment SecureCaev-v0)",
            });
        }
        Ok(())
    }

    /// Parse TOML (or JSON when `path` ends in `.json`); errors name the file and line.
    pub fn from_str_named(text: &str, path: &str) -> Result<Scenario, ScenarioError> {
        let parsed: Result<Scenario, String> = if path.ends_with(".json") {
            serde_json::from_str(text).map_err(|e| format!("line {}, column {}: {e}", e.line(), e.column()))
        } else {
            // toml's message carries "at line L, column C" and the offending snippet.
            toml::from_str(text).map_err(|e| e.to_string().trim_end().replace("TOML parse error at ", ""))
        };
        let s = parsed.map_err(|message| ScenarioError::Parse { path: path.into(), message })?;
        s.validate().map_err(|error| ScenarioError::Invalid { path: path.into(), error })?;
        Ok(s)
    }

    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { path: name.clone(), source })?;
        Scenario::from_str_named(&text, &name)
    }
}

/// The outcome of a run: metrics so far, and the error that stopped it, if any.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub metrics: Metrics,
    pub error: Option<ModelError>,
    /// Time reached [s].
    pub end_time: f64,
}

/// Run a scenario, calling `sink` with the outputs at t = 0 and after every output interval.
/// A learned policy may be supplied for `defender.mode = "policy"` (without one that mode is
/// [`ModelError::NoPolicyAttached`]).
pub fn run(
    sc: &Scenario,
    policy: Option<Arc<dyn Defender>>,
    mut sink: impl FnMut(&Outputs),
) -> Result<RunResult, ModelError> {
    sc.validate()?;
    let mut model = Model::with_start(sc.params(), 0.0, policy)?;
    let dt = sc.output_interval;
    let n = (sc.stop_time / dt - 1e-9).ceil() as u64;
    let mut error = None;
    let apply = |model: &mut Model, t: f64| model.set_inputs(sc.attack.inputs(t));
    let first = apply(&mut model, 0.0).and_then(|_| model.outputs());
    match first {
        Ok(o) => sink(&o),
        Err(e) => error = Some(e),
    }
    if error.is_none() {
        for k in 0..n {
            let t = k as f64 * dt;
            let t_next = ((k + 1) as f64 * dt).min(sc.stop_time);
            let r = apply(&mut model, t).and_then(|_| model.advance_to(t_next)).and_then(|_| model.outputs());
            match r {
                Ok(o) => sink(&o),
                Err(e) => {
                    error = Some(e);
                    break;
                }
            }
        }
    }
    Ok(RunResult { metrics: *model.metrics(), error, end_time: model.time() })
}
