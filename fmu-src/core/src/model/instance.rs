//! A model instance: its derived constants ([`System`]), its state and scratch; construction,
//! (re)initialisation, accessors, snapshot/restore and the inputs.

use super::params::{Inputs, Params};
use super::state::{
    shell_start, shells, shells_mut, State, CHARGE, EST, PAD, PLANT_N, PLANT_P, STATE_LEN, VEH,
};
use crate::battery::{Cell, CellStep};
use crate::bms::CurrentWindow;
use crate::defender::{Baseline, Defender, DefenderMode, Observation, Off, Oracle};
use crate::error::{check, ModelError, Range};
use crate::leader::Leader;
use crate::metrics::Metrics;
use crate::noise::NoiseState;
use crate::policy::Ppo;
use crate::residual::MotionEstimator;
use crate::vehicle::VehicleState;
use std::sync::Arc;

/// The defender a model runs (chosen by `defender.mode`, or the caller's policy); cheap to
/// clone (policies are shared). Here, not in `defender.rs`, so that the defender interface does
/// not depend on the policies that implement it.
#[derive(Debug, Clone)]
pub(super) enum DefenderImpl {
    Off,
    Baseline,
    Oracle,
    External,
    Policy(Arc<dyn Defender>),
    Ppo(Ppo),
}

impl DefenderImpl {
    #[inline]
    pub(super) fn act(&self, obs: &Observation) -> f64 {
        match self {
            DefenderImpl::Off => Off.act(obs),
            DefenderImpl::Baseline => Baseline.act(obs),
            DefenderImpl::Oracle => Oracle.act(obs),
            DefenderImpl::External => obs.u_external,
            DefenderImpl::Policy(p) => p.act(obs),
            DefenderImpl::Ppo(p) => p.act(obs),
        }
    }

    /// The action at a sample the detector calls quiet ([`Defender::quiet_action`]); `None`
    /// for the defenders without a detector (off, oracle, external).
    #[inline]
    pub(super) fn quiet_action(&self, obs: &Observation) -> Option<f64> {
        match self {
            DefenderImpl::Off | DefenderImpl::Oracle | DefenderImpl::External => None,
            DefenderImpl::Baseline => Baseline.quiet_action(obs),
            DefenderImpl::Policy(p) => p.quiet_action(obs),
            DefenderImpl::Ppo(p) => p.quiet_action(obs),
        }
    }
}

/// Derived, immutable constants of a model instance.
#[derive(Debug, Clone)]
pub(super) struct System {
    pub(super) p: Params,
    pub(super) cell: Cell,
    /// The battery observer's cell: the defender's nominal model ([`crate::nominal`]).
    pub(super) obs_cell: Cell,
    /// Per electrode, the observer's flux per ampere over the plant's (1 without an aging
    /// mismatch): the observer's particles advance on the plant's step map at the sensed
    /// currents times this ratio.
    pub(super) obs_flux_ratio: (f64, f64),
    pub(super) leader: Leader,
    pub(super) est: MotionEstimator,
    pub(super) alpha: f64,
    pub(super) m: usize,
    pub(super) n: usize,
    pub(super) t_start: f64,
    pub(super) defender: DefenderImpl,
    pub(super) residual_decay: f64,
    pub(super) residual_gain: f64,
    /// The particles' RK4 map for the internal step.
    pub(super) step_map: CellStep,
    /// The BMS current window, when the limit is on.
    pub(super) window: Option<CurrentWindow>,
    /// Whether any noise channel is random (draws at every agent sample).
    pub(super) noise_random: bool,
}

/// Scratch of the integrator (not part of the state).
#[derive(Debug, Clone)]
pub(super) struct Work {
    /// The state after the step, before it is committed.
    pub(super) xs: [f64; STATE_LEN],
    /// The particles' RK4 map for the most recent step shorter than the internal step.
    pub(super) short: Option<CellStep>,
    /// Iterations of the last `advance_to` (agent samples and internal steps, stops included).
    pub(super) iterations: u64,
}

/// A model instance.
#[derive(Debug, Clone)]
pub struct Model {
    pub(super) sys: System,
    pub(super) s: State,
    pub(super) work: Box<Work>,
}

impl Model {
    /// A model at t = 0 with the built-in defender selected by `params.defender.mode`.
    pub fn new(params: Params) -> Result<Model, ModelError> {
        Model::with_start(params, 0.0, None)
    }

    /// A model with a caller-supplied defender (used for learned policies).
    pub fn with_defender(params: Params, defender: Arc<dyn Defender>) -> Result<Model, ModelError> {
        Model::with_start(params, 0.0, Some(defender))
    }

    /// A model starting at `t_start` [s].
    pub fn with_start(
        params: Params,
        t_start: f64,
        policy: Option<Arc<dyn Defender>>,
    ) -> Result<Model, ModelError> {
        params.validate()?;
        check("start_time", t_start, Range::finite())?;
        let cell = Cell::new(params.battery)?;
        // Fixed-step RK4 must be stable on every fast mode the model integrates (SPEC §9).
        super::stiffness::check(&params, &cell)?;
        let defender = match (params.defender.mode, policy) {
            (_, Some(p)) => DefenderImpl::Policy(p),
            (DefenderMode::Off, None) => DefenderImpl::Off,
            (DefenderMode::Baseline, None) => DefenderImpl::Baseline,
            (DefenderMode::Oracle, None) => DefenderImpl::Oracle,
            (DefenderMode::External, None) => DefenderImpl::External,
            (DefenderMode::Ppo, None) => DefenderImpl::Ppo(Ppo::embedded()),
            (DefenderMode::PpoPaper, None) => DefenderImpl::Ppo(Ppo::paper()),
            (DefenderMode::Policy, None) => {
                // A caller-supplied policy mode without a policy: nothing to run.
                return Err(ModelError::NoPolicyAttached);
            }
        };
        // The detection layer's model: the nominal τ, not the plant's.
        let tau = params.nominal.tau;
        let lambda = params.residual.effective_lambda(tau);
        let obs_cell = Cell::new(params.nominal.observer_cell(&params.battery))?;
        let obs_flux_ratio = (
            obs_cell.anode.j_per_amp / cell.anode.j_per_amp,
            obs_cell.cathode.j_per_amp / cell.cathode.j_per_amp,
        );
        let m = params.battery.shells;
        let sys = System {
            p: params,
            cell,
            obs_cell,
            obs_flux_ratio,
            leader: Leader::new(params.leader, t_start),
            est: MotionEstimator::new(&params.cacc, tau, lambda),
            alpha: params.bms.alpha(),
            m,
            n: shell_start(m, 4),
            t_start,
            defender,
            residual_decay: (-lambda * params.defender.sample_time).exp(),
            residual_gain: 1.0 / (lambda * tau),
            step_map: cell.step_map(params.solver.internal_step),
            window: params.bms.current_limit.then_some(CurrentWindow {
                i_lo: -params.bms.i_charge_max,
                i_hi: params.bms.i_discharge_max,
                v_min: params.battery.v_min,
                v_max: params.battery.v_max,
            }),
            noise_random: params.noise.random(),
        };
        let s = State::zeroed(t_start);
        let work = Box::new(Work { xs: [0.0; STATE_LEN], short: None, iterations: 0 });
        let mut model = Model { sys, s, work };
        model.initialize();
        Ok(model)
    }

    /// (Re)set the state to the start of the run: e = ė = 0 behind the leader, uniform
    /// initial concentrations, estimator and observer equal to the plant. Uses the current
    /// inputs (the external leader's initial speed).
    pub fn initialize(&mut self) {
        let sys = &self.sys;
        let s = &mut self.s;
        let w0 = sys.leader.initial_speed((s.inputs.w_c, s.inputs.a_c));
        let v = sys.p.cacc.initial_state(w0).as_array();
        s.x = [0.0; STATE_LEN];
        s.x[VEH..VEH + 3].copy_from_slice(&v);
        s.x[EST..EST + 3].copy_from_slice(&v);
        let [pn, pp, on, op] = shells_mut(&mut s.x, sys.m);
        sys.cell.initial_state(pn, pp);
        sys.cell.initial_state(on, op);
        s.t = sys.t_start;
        s.t_inputs = sys.t_start;
        s.u_rl = 0.0;
        s.r_v_prev = 0.0;
        s.next_sample = 0;
        s.i_guess = 0.0;
        s.i_rate = 0.0;
        s.aux_valid = false;
        s.window_violations = 0;
        s.noise = NoiseState::new(&sys.p.noise);
        s.metrics = Metrics::default();
        self.link_initialize();
    }

    pub fn params(&self) -> &Params {
        &self.sys.p
    }
    pub fn cell(&self) -> &Cell {
        &self.sys.cell
    }
    pub fn time(&self) -> f64 {
        self.s.t
    }
    pub fn start_time(&self) -> f64 {
        self.sys.t_start
    }
    pub fn metrics(&self) -> &Metrics {
        &self.s.metrics
    }
    pub fn inputs(&self) -> Inputs {
        self.s.inputs
    }

    /// A copy of the complete state.
    pub fn snapshot(&self) -> State {
        self.s
    }
    /// Restore a state taken from a model with the same parameters.
    pub fn restore(&mut self, s: &State) {
        self.s = *s;
        // The padding around the shells carries nothing: keep it zero whatever was restored.
        let m = self.sys.m;
        for k in 0..=4 {
            let end = shell_start(m, k);
            self.s.x[end - PAD..end].fill(0.0);
        }
        self.s.x[shell_start(m, 4)..].fill(0.0);
    }

    /// Vehicle state [d, w, a].
    pub fn vehicle(&self) -> VehicleState {
        VehicleState::from_slice(&self.s.x[VEH..VEH + 3])
    }
    /// Plant anode and cathode shell concentrations.
    pub fn concentrations(&self) -> (&[f64], &[f64]) {
        let m = self.sys.m;
        (shells(&self.s.x, m, PLANT_N), shells(&self.s.x, m, PLANT_P))
    }
    /// Lithium stored in the anode and the cathode [mol].
    pub fn lithium(&self) -> (f64, f64) {
        let (n, p) = self.concentrations();
        (self.sys.cell.anode.lithium(n), self.sys.cell.cathode.lithium(p))
    }
    /// ∫ I dt since the start [C], integrated by the same RK4 as the concentrations.
    pub fn charge(&self) -> f64 {
        self.s.x[CHARGE]
    }

    /// Set the inputs for the following steps. Non-finite and out-of-range values are rejected.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), ModelError> {
        // Inputs equal to the held ones were checked when they were set (or decoded).
        if inputs != self.s.inputs {
            inputs.validate()?;
            self.check_delay(&inputs)?;
            let (old, new) = (&self.s.inputs, &inputs);
            if (new.delta_kp, new.delta_kd, new.delta_h) != (old.delta_kp, old.delta_kd, old.delta_h) {
                // A tampered controller must stay integrable by RK4 (SPEC §17.4).
                let delta = [new.delta_kp, new.delta_kd, new.delta_h];
                super::stiffness::check_tampered(&self.sys.p, delta)
                    .map_err(|e| ModelError::Stiff(Box::new(e)))?;
            }
        }
        self.link_inputs(&inputs);
        if inputs != self.s.inputs {
            self.s.inputs = inputs;
            self.s.aux_valid = false;
        }
        // The external leader extrapolates from the input interval's start: a new anchor
        // changes w_c even when the values are the same.
        if self.sys.leader.is_external() && self.s.t_inputs != self.s.t {
            self.s.aux_valid = false;
        }
        self.s.t_inputs = self.s.t;
        Ok(())
    }

    /// The work of the last [`Model::advance_to`] (or [`Model::step`]): its loop's iterations,
    /// each an agent sample or one internal step (a step split at a located stop counts once).
    /// Bounded by `2·(span/h + 2·span/T_s + span/1 s + 4)` for a call of length `span`.
    pub fn last_call_iterations(&self) -> u64 {
        self.work.iterations
    }

    /// Number of internal steps whose voltage left the window (policy `warn`).
    pub fn window_violations(&self) -> u64 {
        self.s.window_violations
    }
}
