//! The closed loop: leader → CACC → u/P → BMS ⇄ battery → P/u → vehicle, with the attack
//! inputs, the residual generators and the defender, integrated by fixed-step RK4.
//!
//! The whole model state is the plain-data [`State`] (`Copy`, fixed-size arrays), so a run can
//! be snapshotted and restored exactly. The internal step is independent of the caller's step:
//! [`Model::advance_to`] splits its interval at the internal step, at every leader breakpoint
//! (so RK4 never integrates across a kink of w_c) and at every agent sample time.

use crate::battery::{Cell, CellParams, CellStep, VoltageEval, MAX_SHELLS, SHELL_PAD};
use crate::bms::{solve_current_in, solve_limited, BmsParams, CurrentWindow, OperatingPoint, SolveFailure};
use crate::cacc::CaccParams;
use crate::defender::{paper_reward, DefenderImpl, DefenderMode, DefenderParams, Observation};
use crate::error::{check, Electrode, ModelError, ParamError, Range};
use crate::leader::{Leader, LeaderParams, Segment};
use crate::metrics::Metrics;
use crate::noise::{self, NoiseParams, NoiseState, CHANNELS};
use crate::residual::{MotionEstimator, ResidualParams};
use crate::vehicle::{self, VehicleParams, VehicleState};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

pub mod codec;

crate::enumeration! {
    /// What happens when the terminal voltage leaves [v_min, v_max]. The codes are the FMU's
    /// `solver.voltage_window` codes.
    pub enum WindowPolicy: "voltage-window policy" {
        #[default]
        Error = "error": "Stop the run with a voltage-window error.",
        Warn = "warn": "Keep going (the model counts the internal steps where V left the window).",
    }
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverParams {
    /// Internal RK4 step [s] (independent of the caller's communication step).
    pub internal_step: f64,
    pub voltage_window: WindowPolicy,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams { internal_step: 0.01, voltage_window: WindowPolicy::Error }
    }
}

/// Every parameter of the model, grouped by paper block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub cacc: CaccParams,
    pub vehicle: VehicleParams,
    pub battery: CellParams,
    pub bms: BmsParams,
    pub leader: LeaderParams,
    pub residual: ResidualParams,
    pub defender: DefenderParams,
    pub solver: SolverParams,
    pub noise: NoiseParams,
}

impl Params {
    /// Check every parameter against its range ([`crate::parameters`]), then the cross-field
    /// constraints of the blocks.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::parameters::check_ranges(self)?;
        self.battery.check_consistency()
    }
}

/// Inputs of a step, held constant over it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    /// Δa [m/s²]: added to the communicated acceleration a_c.
    pub delta_a: f64,
    /// ΔI [A]: added to the battery current-sensor reading.
    pub delta_i: f64,
    /// Predecessor speed w_c [m/s] (external leader mode only).
    pub w_c: f64,
    /// Predecessor acceleration a_c [m/s²] (external leader mode only).
    pub a_c: f64,
    /// Defender action u_RL [m/s²] (external defender mode only; sampled every T_s).
    pub u_rl: f64,
}

impl Inputs {
    pub fn attack(delta_a: f64, delta_i: f64) -> Inputs {
        Inputs { delta_a, delta_i, ..Default::default() }
    }
    fn validate(&self) -> Result<(), ModelError> {
        for (name, v) in [
            ("delta_a", self.delta_a),
            ("delta_i", self.delta_i),
            ("w_c", self.w_c),
            ("a_c", self.a_c),
            ("u_rl", self.u_rl),
        ] {
            if !v.is_finite() {
                return Err(ModelError::NonFiniteInput { name, value: v });
            }
        }
        Ok(())
    }
}

const VEH: usize = 0; // d, w, a
const EST: usize = 3; // d̂, ŵ, â
const CHARGE: usize = 6; // ∫ I dt [C]
/// The states RK4 integrates stage by stage (vehicle, estimator, charge); the particles, which
/// are linear in their shells, advance by their closed-form RK4 map ([`CellStep`]).
pub const FAST: usize = 7;
/// Then the particles' shells: plant anode, plant cathode, observer anode, observer cathode,
/// each with [`SHELL_PAD`] zeros on either side (shared between neighbours).
const PAD: usize = SHELL_PAD;
const PLANT_N: usize = 0;
const PLANT_P: usize = 1;
const OBS_N: usize = 2;
const OBS_P: usize = 3;
/// Length of the integrated state vector for the largest radial resolution.
pub const STATE_LEN: usize = FAST + PAD + 4 * (MAX_SHELLS + PAD);

/// Where particle `k`'s `m` shells start in the state vector.
#[inline]
const fn shell_start(m: usize, k: usize) -> usize {
    FAST + PAD + k * (m + PAD)
}

/// Particle `k`'s shells.
#[inline]
fn shells(x: &[f64], m: usize, k: usize) -> &[f64] {
    let s = shell_start(m, k);
    &x[s..s + m]
}

/// Particle `k`'s shells with their padding.
#[inline]
fn padded(x: &[f64], m: usize, k: usize) -> &[f64] {
    let s = shell_start(m, k);
    &x[s - PAD..s + m + PAD]
}

/// All four particles' shells, mutably.
fn shells_mut(x: &mut [f64], m: usize) -> [&mut [f64]; 4] {
    let (_, rest) = x.split_at_mut(FAST + PAD);
    let (a, rest) = rest.split_at_mut(m);
    let (b, rest) = rest[PAD..].split_at_mut(m);
    let (c, rest) = rest[PAD..].split_at_mut(m);
    let d = &mut rest[PAD..PAD + m];
    [a, b, c, d]
}

/// Algebraic quantities at one point of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Aux {
    pub w_c: f64,
    pub a_c: f64,
    pub e: f64,
    pub e_dot: f64,
    pub u_req: f64,
    pub u_cmd: f64,
    pub p_req: f64,
    pub current: f64,
    pub current_sensed: f64,
    pub cell: VoltageEval,
    pub power: f64,
    pub u: f64,
    pub v_hat: f64,
    /// Observer output injection ℓ·(V_m − V̂), held over the following internal step.
    pub injection: f64,
    /// Realised acceleration ẇ [m/s²] (0 while the brakes hold the car at standstill).
    pub a_real: f64,
    /// Active side of the BMS current window: 0 none, +1 discharge, −1 charge.
    pub limit: f64,
}

/// The complete, plain-data state of a model instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Time [s].
    pub t: f64,
    /// Integrated states (see the layout constants); only the first `7 + 4(M + 4) + 4` are used,
    /// and the padding around the shells is zero.
    pub x: [f64; STATE_LEN],
    pub inputs: Inputs,
    /// Start of the current input interval (the external leader extrapolates from it).
    pub t_inputs: f64,
    /// Held defender action u_RL [m/s²].
    pub u_rl: f64,
    /// Scalar motion residual at the previous agent sample.
    pub r_v_prev: f64,
    /// Index k of the next agent sample t₀ + k·T_s.
    pub next_sample: u64,
    /// Warm start for the power-loop solve.
    pub i_guess: f64,
    /// dI/dt over the last internal step: predicts the current at the next RK4 stages.
    pub i_rate: f64,
    /// Derivative of the fast states and algebraic values at (t, x) for the current inputs
    /// and u_RL.
    pub k1: [f64; FAST],
    pub aux: Aux,
    pub aux_valid: bool,
    /// Count of internal steps where V left its window (policy `warn`).
    pub window_violations: u64,
    /// The measurement-noise generator and the held errors of the measured channels.
    pub noise: NoiseState,
    pub metrics: Metrics,
}

impl State {
    /// An all-zero state at time `t` (the model fills it in `initialize`; a deserializer
    /// overwrites every field).
    pub fn zeroed(t: f64) -> State {
        State {
            t,
            x: [0.0; STATE_LEN],
            inputs: Inputs::default(),
            t_inputs: t,
            u_rl: 0.0,
            r_v_prev: 0.0,
            next_sample: 0,
            i_guess: 0.0,
            i_rate: 0.0,
            k1: [0.0; FAST],
            aux: Aux::default(),
            aux_valid: false,
            window_violations: 0,
            noise: NoiseState::default(),
            metrics: Metrics::default(),
        }
    }
}

/// Everything a caller reads after a step. Names match the CSV columns and FMU outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Outputs {
    pub time: f64,
    pub d: f64,
    pub w: f64,
    pub a: f64,
    pub a_real: f64,
    pub e: f64,
    pub e_dot: f64,
    pub w_c: f64,
    pub a_c: f64,
    pub delta_a: f64,
    pub delta_i: f64,
    pub u_req: f64,
    pub u_rl: f64,
    pub u_cmd: f64,
    pub p_req: f64,
    pub current: f64,
    pub current_sensed: f64,
    pub voltage: f64,
    pub ocv: f64,
    pub power: f64,
    pub u: f64,
    pub bms_limit: f64,
    pub cs_anode: f64,
    pub cs_cathode: f64,
    pub soc: f64,
    pub r_v_d: f64,
    pub r_v_w: f64,
    pub r_v: f64,
    pub r_b: f64,
    pub v_hat: f64,
    pub charge: f64,
    pub unsafe_gap: f64,
    pub collision: f64,
    pub min_margin: f64,
}

/// One output signal: name, unit, description, accessor. The single list the CSV writer,
/// the FMU's variable table and the docs are built from.
#[derive(Clone, Copy)]
pub struct Signal {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub get: fn(&Outputs) -> f64,
}

macro_rules! signals {
    ($($field:ident, $unit:expr, $desc:expr;)*) => {
        /// Every output signal, in CSV column order (time first).
        pub const SIGNALS: &[Signal] = &[
            $(Signal { name: stringify!($field), unit: $unit, description: $desc, get: |o: &Outputs| o.$field }),*
        ];
    };
}

signals! {
    time, "s", "Simulation time";
    d, "m", "Gap to the predecessor d";
    w, "m/s", "Ego speed w";
    a, "m/s2", "Ego acceleration a (the powertrain/brake actuator's, first-order lag of u)";
    a_real, "m/s2", "Realised acceleration dw/dt (0 while the brakes hold the car at standstill)";
    e, "m", "Spacing error e = d - h*w - d_r";
    e_dot, "m/s", "Spacing-error rate de/dt = w_c - w - h*a";
    w_c, "m/s", "Predecessor speed w_c";
    a_c, "m/s2", "Predecessor acceleration a_c (true, before the attack)";
    delta_a, "m/s2", "Acceleration attack Delta_a on the communicated a_c";
    delta_i, "A", "Current-sensor attack Delta_I";
    u_req, "m/s2", "CACC request u_req' = kp*e + kd*de/dt + a_c + Delta_a";
    u_rl, "m/s2", "Defender action u_RL (zero-order hold)";
    u_cmd, "m/s2", "Command to the u/P converter u_cmd = u_req' + u_RL";
    p_req, "W", "Power request P_req = kappa*u_cmd";
    current, "A", "Battery current I (> 0 discharge)";
    current_sensed, "A", "Sensed current I + Delta_I";
    voltage, "V", "Terminal voltage V";
    ocv, "V", "Open-circuit voltage at the surface stoichiometries";
    power, "W", "Delivered power P = V*I";
    u, "m/s2", "Powertrain input u = P/kappa";
    bms_limit, "1", "BMS current window active: 0 none, +1 discharge side (I_dis or V = v_min), -1 charge side (-I_ch or V = v_max)";
    cs_anode, "mol/m3", "Anode surface concentration c_a (the paper's anode concentration)";
    cs_cathode, "mol/m3", "Cathode surface concentration";
    soc, "1", "State of charge (anode mean stoichiometry on its 0-100 % window)";
    r_v_d, "m", "Motion residual, gap component d_m - d_hat (measured gap)";
    r_v_w, "m/s", "Motion residual, speed component w_m - w_hat (measured speed)";
    r_v, "m/s2", "Motion residual r_v = a_m - a_hat (measured acceleration; the agent's observation)";
    r_b, "V", "Battery residual r_b = V_m - V_hat (measured voltage)";
    v_hat, "V", "Battery observer's voltage V_hat";
    charge, "C", "Charge delivered since the start, integral of I dt";
    unsafe_gap, "1", "1 while d < d_r";
    collision, "1", "1 once d <= 0 has occurred";
    min_margin, "m", "Running min(d - d_r)";
}

/// Derived, immutable constants of a model instance.
#[derive(Debug, Clone)]
struct System {
    p: Params,
    cell: Cell,
    leader: Leader,
    est: MotionEstimator,
    alpha: f64,
    m: usize,
    n: usize,
    t_start: f64,
    defender: DefenderImpl,
    residual_decay: f64,
    residual_gain: f64,
    /// The particles' RK4 map for the internal step.
    step_map: CellStep,
    /// The BMS current window, when the limit is on.
    window: Option<CurrentWindow>,
    /// Whether any noise channel is random (draws at every agent sample).
    noise_random: bool,
}

/// Scratch of the integrator (not part of the state).
#[derive(Debug, Clone)]
struct Work {
    /// The state after the step, before it is committed.
    xs: [f64; STATE_LEN],
    /// The particles' RK4 map for the most recent step shorter than the internal step.
    short: Option<CellStep>,
}

/// A model instance.
#[derive(Debug, Clone)]
pub struct Model {
    sys: System,
    s: State,
    work: Box<Work>,
}

impl Model {
    /// A model at t = 0 with the built-in defender selected by `params.defender.mode`.
    pub fn new(params: Params) -> Result<Model, ParamError> {
        Model::with_start(params, 0.0, None)
    }

    /// A model with a caller-supplied defender (used for learned policies).
    pub fn with_defender(params: Params, defender: Arc<dyn crate::Defender>) -> Result<Model, ParamError> {
        Model::with_start(params, 0.0, Some(defender))
    }

    /// A model starting at `t_start` [s].
    pub fn with_start(
        params: Params,
        t_start: f64,
        policy: Option<Arc<dyn crate::Defender>>,
    ) -> Result<Model, ParamError> {
        params.validate()?;
        check("start_time", t_start, Range::finite())?;
        let cell = Cell::new(params.battery)?;
        // Explicit RK4 is stable on the particles' diffusion only up to 2.78/|λ|max.
        check(
            "solver.internal_step",
            params.solver.internal_step,
            Range::left_open(0.0, cell.max_stable_step()),
        )?;
        let defender = match (params.defender.mode, policy) {
            (_, Some(p)) => DefenderImpl::Policy(p),
            (DefenderMode::Off, None) => DefenderImpl::Off,
            (DefenderMode::Baseline, None) => DefenderImpl::Baseline,
            (DefenderMode::Oracle, None) => DefenderImpl::Oracle,
            (DefenderMode::External, None) => DefenderImpl::External,
            (DefenderMode::Ppo, None) => DefenderImpl::Ppo(crate::policy::Ppo::embedded()),
            (DefenderMode::PpoPaper, None) => DefenderImpl::Ppo(crate::policy::Ppo::paper()),
            (DefenderMode::Policy, None) => {
                // A caller-supplied policy mode without a policy: nothing to run.
                return Err(ParamError {
                    name: "defender.mode (policy needs a defender from Model::with_defender)".into(),
                    value: f64::NAN,
                    range: Range::closed(0.0, 2.0),
                });
            }
        };
        let tau = params.vehicle.tau;
        let lambda = params.residual.effective_lambda(tau);
        let m = params.battery.shells;
        let sys = System {
            p: params,
            cell,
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
        let work = Box::new(Work { xs: [0.0; STATE_LEN], short: None });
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

    /// Set the inputs for the following steps. Non-finite values are rejected.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), ModelError> {
        inputs.validate()?;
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

    /// Set the inputs and advance by `dt`.
    pub fn step(&mut self, dt: f64, inputs: Inputs) -> Result<(), ModelError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModelError::BadStep { dt });
        }
        self.set_inputs(inputs)?;
        self.advance_to(self.s.t + dt)
    }

    /// Advance to absolute time `t_end` with the current inputs. On error the state stays at
    /// the last successful internal step.
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), ModelError> {
        if !t_end.is_finite() || t_end < self.s.t {
            return Err(ModelError::BadStep { dt: t_end - self.s.t });
        }
        let h = self.sys.p.solver.internal_step;
        let ts = self.sys.p.defender.sample_time;
        let tol = 1e-12 * (1.0 + t_end.abs());
        while t_end - self.s.t > tol {
            let t = self.s.t;
            let next_sample = self.sys.t_start + self.s.next_sample as f64 * ts;
            if t >= next_sample - 1e-9 {
                self.sample_defender()?;
                continue;
            }
            let seg = self.segment(t);
            let mut t_next = (t + h).min(seg.end).min(next_sample).min(t_end);
            if t_end - t_next <= tol {
                t_next = t_end;
            }
            if let Some(t_stop) = self.rk4_step(t, t_next, &seg, false)? {
                // The car comes to rest inside the step: integrate up to the located crossing of
                // w = 0, then hold it there (the next step starts in the standstill mode).
                if t_stop - t > tol {
                    self.rk4_step(t, t_stop, &seg, true)?;
                }
                self.s.x[VEH + 1] = 0.0;
                self.s.aux_valid = false;
                self.s.metrics.stops += 1;
            }
        }
        // Land exactly on the requested time (drift-free bookkeeping for the caller).
        self.s.t = t_end;
        Ok(())
    }

    /// Outputs at the current time (solves the power loop if inputs changed since the step).
    pub fn outputs(&mut self) -> Result<Outputs, ModelError> {
        self.ensure_aux()?;
        Ok(self.outputs_from_aux())
    }

    fn segment(&self, t: f64) -> Segment {
        let s = &self.s;
        if self.sys.leader.is_external() {
            // w_c(t) = w_c,k + a_c,k·(t − t_k) over the input interval.
            Segment { t0: s.t_inputs, w0: s.inputs.w_c, slope: s.inputs.a_c, end: f64::INFINITY }
        } else {
            self.sys.leader.segment(t, (s.inputs.w_c, s.inputs.a_c))
        }
    }

    fn ensure_aux(&mut self) -> Result<(), ModelError> {
        if !self.s.aux_valid {
            let seg = self.segment(self.s.t);
            let (sys, s) = (&self.sys, &mut self.s);
            let hold = vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&s.x[VEH..VEH + 3]));
            let at = Loop { sys, seg, inp: s.inputs, u_rl: s.u_rl, hold, noise: s.noise.held };
            let aux = at.point(s.t, &s.x, &mut s.i_guess, &mut s.k1)?;
            s.aux = aux;
            s.aux_valid = true;
        }
        Ok(())
    }

    fn sample_defender(&mut self) -> Result<(), ModelError> {
        if self.sys.noise_random {
            // A new sensor sample: fresh noise on every measured channel, held until the next.
            self.s.noise.sample(&self.sys.p.noise);
            self.s.aux_valid = false;
        }
        self.ensure_aux()?;
        let (sys, s) = (&self.sys, &mut self.s);
        let aux = &s.aux;
        let nz = &s.noise.held;
        let r = residual_vec(&s.x, nz);
        // The spacing error from the measured gap and speed.
        let e_m = aux.e + nz[noise::GAP] - sys.p.cacc.h * nz[noise::SPEED];
        let v_m = aux.cell.v + nz[noise::VOLTAGE];
        let obs = Observation {
            time: s.t,
            e: e_m,
            r_v: r[2],
            r_v_vec: r,
            r_b: v_m - aux.v_hat,
            voltage: v_m,
            u_prev: s.u_rl,
            r_v_prev: s.r_v_prev,
            u_external: s.inputs.u_rl,
            delta_a: s.inputs.delta_a,
            delta_i: s.inputs.delta_i,
            kappa: sys.p.bms.kappa,
            residual_decay: sys.residual_decay,
            residual_gain: sys.residual_gain,
        };
        let raw = sys.defender.act(&obs);
        if !raw.is_finite() {
            return Err(ModelError::NonFinite { time: s.t, quantity: "u_RL (defender action)", value: raw });
        }
        let u = raw.clamp(sys.p.defender.a_min, sys.p.defender.a_max);
        s.metrics.reward += paper_reward(aux.e);
        s.metrics.agent_steps += 1;
        s.r_v_prev = r[2];
        s.next_sample += 1;
        if u != s.u_rl {
            s.u_rl = u;
            s.aux_valid = false;
        }
        if self.s.metrics.agent_steps == 1 {
            // The initial point of the run, with the first action applied.
            self.ensure_aux()?;
            let s = &mut self.s;
            let d = s.x[VEH];
            let dr = self.sys.p.cacc.dr;
            s.metrics.record(s.t, 0.0, d - dr, d, s.aux.e, s.aux.current, s.aux.limit);
        }
        Ok(())
    }

    /// One RK4 step from `t` to `t_next`, committed unless the car, moving at the start, would
    /// end it with w < 0 with brakes that hold: then nothing is committed and the located time
    /// of the crossing of w = 0 is returned (`to_stop`: this is the step to that crossing;
    /// commit it whatever the sign of w at its end).
    fn rk4_step(
        &mut self,
        t: f64,
        t_next: f64,
        seg: &Segment,
        to_stop: bool,
    ) -> Result<Option<f64>, ModelError> {
        self.ensure_aux()?;
        let (sys, s, w) = (&self.sys, &mut self.s, &mut *self.work);
        let h = sys.p.solver.internal_step;
        // A full internal step (its length off h only by the rounding of the time grid) uses the
        // precomputed particle map; a shorter one (at a breakpoint, a sample time or the caller's
        // end time) a map built for it, kept for the next such step.
        // "Up to rounding": a few ulps of the time, the resolution of the time grid itself.
        let grid = 8.0 * f64::EPSILON * t.abs().max(t_next.abs());
        let len = t_next - t;
        let (dt, map) = if (len - h).abs() <= grid {
            (h, &sys.step_map)
        } else {
            if w.short.as_ref().is_none_or(|m| (m.dt() - len).abs() > grid) {
                w.short = Some(sys.cell.step_map(len));
            }
            let map = w.short.as_ref().expect("built above");
            (map.dt(), map)
        };
        let m = sys.m;
        let (inp, u_rl) = (s.inputs, s.u_rl);
        let x = &s.x;
        let hold = vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&x[VEH..VEH + 3]));
        let nz = s.noise.held;
        let (cn, cp) = (shells(x, m, PLANT_N), shells(x, m, PLANT_P));
        let k1 = &s.k1;
        // Predict each stage's current from the last step's dI/dt, so that one Newton
        // evaluation usually suffices.
        let i1 = s.aux.current;
        let mut guess = i1 + s.i_rate * 0.5 * dt;
        let half = 0.5 * dt;
        let mut xf = [0.0; FAST];
        let (mut k2, mut k3, mut k4) = ([0.0; FAST], [0.0; FAST], [0.0; FAST]);
        axpy(&mut xf, &x[..FAST], half, k1);
        let surf = map.stage_surfaces(cn, cp);
        let bases = map.stage_bases(2, &surf, &[i1, 0.0, 0.0]);
        let lp = Loop { sys, seg: *seg, inp, u_rl, hold, noise: nz };
        let i2 = lp.stage(t + half, &xf, bases, &mut guess, &mut k2)?;
        axpy(&mut xf, &x[..FAST], half, &k2);
        let bases = map.stage_bases(3, &surf, &[i1, i2, 0.0]);
        let i3 = lp.stage(t + half, &xf, bases, &mut guess, &mut k3)?;
        axpy(&mut xf, &x[..FAST], dt, &k3);
        let bases = map.stage_bases(4, &surf, &[i1, i2, i3]);
        guess = i1 + 2.0 * (guess - i1);
        let i4 = lp.stage(t_next, &xf, bases, &mut guess, &mut k4)?;
        let sixth = dt / 6.0;
        let xs = &mut w.xs;
        for j in 0..FAST {
            xs[j] = x[j] + sixth * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
        if sys.p.vehicle.brake_hold && !hold && !to_stop && xs[VEH + 1] < 0.0 {
            // Moving at the start, w < 0 at the end: locate w = 0 on the cubic Hermite
            // interpolant of w (ẇ = a at both ends in the moving mode).
            let theta = hermite_root(x[VEH + 1], k1[VEH + 1] * dt, xs[VEH + 1], xs[VEH + 2] * dt);
            return Ok(Some(t + theta * (t_next - t)));
        }
        // Particles: the plant at the stage currents; the observer at the sensed currents, with
        // its output injection ℓ·(V − V̂) held over the step (a uniform source on its shells).
        let [new_pn, new_pp, new_on, new_op] = shells_mut(xs, m);
        let currents = [i1, i2, i3, i4];
        let (pn, pp) = (padded(x, m, PLANT_N), padded(x, m, PLANT_P));
        map.advance((pn, pp), &currents, (0.0, 0.0), (new_pn, new_pp));
        // The observer's current sensor: the attack and the sensor's noise.
        let di = inp.delta_i + nz[noise::CURRENT];
        let sensed = [i1 + di, i2 + di, i3 + di, i4 + di];
        let inj = dt * s.aux.injection;
        let shifts = (inj * sys.cell.params.anode.c_max, -inj * sys.cell.params.cathode.c_max);
        let (on, op) = (padded(x, m, OBS_N), padded(x, m, OBS_P));
        map.advance((on, op), &sensed, shifts, (&mut *new_on, &mut *new_op));
        // The observer's shells stay inside the valid range.
        sys.cell.clamp_observer(new_on, new_op);
        // Algebraic values at the new point: outputs, metrics, and the next step's k1.
        let seg_next =
            if self_is_external(sys) { *seg } else { sys.leader.segment(t_next, (inp.w_c, inp.a_c)) };
        let mut k1_next = [0.0; FAST];
        let hold_next = vehicle::holds(&sys.p.vehicle, &VehicleState::from_slice(&xs[VEH..VEH + 3]));
        let at = Loop { seg: seg_next, hold: hold_next, ..lp };
        let aux = at.point(t_next, xs, &mut guess, &mut k1_next)?;
        for (q, name) in
            [(aux.current, "battery current I"), (aux.cell.v, "terminal voltage V"), (xs[VEH], "gap d")]
        {
            if !q.is_finite() {
                return Err(ModelError::NonFinite { time: t_next, quantity: name, value: q });
            }
        }
        // With the current limit on, V stays in the window up to the edge solve's round-off.
        let tol = if sys.window.is_some() { 1e-9 } else { 0.0 };
        let out_of_window =
            aux.cell.v < sys.cell.params.v_min - tol || aux.cell.v > sys.cell.params.v_max + tol;
        if out_of_window {
            match sys.p.solver.voltage_window {
                WindowPolicy::Error => sys.cell.check_window(t_next, aux.cell.v)?,
                WindowPolicy::Warn => s.window_violations += 1,
            }
        }
        // Commit.
        let n = sys.n;
        s.x[..n].copy_from_slice(&xs[..n]);
        s.k1 = k1_next;
        s.aux = aux;
        s.aux_valid = true;
        s.i_guess = aux.current;
        s.i_rate = (aux.current - i1) / dt;
        s.t = t_next;
        let d = s.x[VEH];
        s.metrics.record(t_next, t_next - t, d - sys.p.cacc.dr, d, aux.e, aux.current, aux.limit);
        Ok(None)
    }

    fn outputs_from_aux(&self) -> Outputs {
        let (sys, s) = (&self.sys, &self.s);
        let a = &s.aux;
        let x = VehicleState::from_slice(&s.x[VEH..VEH + 3]);
        let r = residual_vec(&s.x, &s.noise.held);
        let margin = x.d - sys.p.cacc.dr;
        let m = sys.m;
        Outputs {
            time: s.t,
            d: x.d,
            w: x.w,
            a: x.a,
            a_real: a.a_real,
            e: a.e,
            e_dot: a.e_dot,
            w_c: a.w_c,
            a_c: a.a_c,
            delta_a: s.inputs.delta_a,
            delta_i: s.inputs.delta_i,
            u_req: a.u_req,
            u_rl: s.u_rl,
            u_cmd: a.u_cmd,
            p_req: a.p_req,
            current: a.current,
            current_sensed: a.current_sensed,
            voltage: a.cell.v,
            ocv: a.cell.ocv,
            power: a.power,
            u: a.u,
            bms_limit: a.limit,
            cs_anode: a.cell.cs_n,
            cs_cathode: a.cell.cs_p,
            soc: sys.cell.soc(shells(&s.x, m, PLANT_N)),
            r_v_d: r[0],
            r_v_w: r[1],
            r_v: r[2],
            r_b: a.cell.v + s.noise.held[noise::VOLTAGE] - a.v_hat,
            v_hat: a.v_hat,
            charge: s.x[CHARGE],
            unsafe_gap: if margin < 0.0 { 1.0 } else { 0.0 },
            collision: if s.metrics.collision { 1.0 } else { 0.0 },
            min_margin: s.metrics.min_margin.min(margin),
        }
    }

    /// Number of internal steps whose voltage left the window (policy `warn`).
    pub fn window_violations(&self) -> u64 {
        self.s.window_violations
    }
}

#[inline]
fn self_is_external(sys: &System) -> bool {
    sys.leader.is_external()
}

/// out = x + h·k
#[inline]
fn axpy(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
    for ((o, x), k) in out.iter_mut().zip(x).zip(k) {
        *o = x + h * k;
    }
}

/// The motion residual from the measured state: x + (held noise) − x̂.
#[inline]
fn residual_vec(x: &[f64], nz: &[f64; CHANNELS]) -> [f64; 3] {
    [
        x[VEH] + nz[noise::GAP] - x[EST],
        x[VEH + 1] + nz[noise::SPEED] - x[EST + 1],
        x[VEH + 2] + nz[noise::ACCEL] - x[EST + 2],
    ]
}

/// The root θ ∈ [0, 1] of the cubic Hermite interpolant with values `w0 ≥ 0`, `w1 < 0` and
/// slopes (per unit θ) `s0`, `s1`, by bisection on its sign change (to round-off).
fn hermite_root(w0: f64, s0: f64, w1: f64, s1: f64) -> f64 {
    let h = |th: f64| {
        let (t2, t3) = (th * th, th * th * th);
        (2.0 * t3 - 3.0 * t2 + 1.0) * w0
            + (t3 - 2.0 * t2 + th) * s0
            + (3.0 * t2 - 2.0 * t3) * w1
            + (t3 - t2) * s1
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if h(mid) >= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // The last point where the interpolant is still ≥ 0: the step to it ends with w ≈ 0.
    lo
}

/// What the closed loop is evaluated with over one step: the instance's constants, the leader's
/// piece, the inputs and the held defender action.
#[derive(Clone, Copy)]
struct Loop<'a> {
    sys: &'a System,
    seg: Segment,
    inp: Inputs,
    u_rl: f64,
    /// The vehicle's mode over the step (brakes holding at standstill).
    hold: bool,
    /// The held measurement errors of the detection layer's channels.
    noise: [f64; CHANNELS],
}

impl Loop<'_> {
    /// The closed loop at one point: CACC, u/P, the power loop solved for the plant's surface
    /// `bases`, the vehicle and the estimator. Writes the fast states' derivative into `dx`.
    #[inline(always)]
    fn closed_loop(
        &self,
        t: f64,
        xf: &[f64],
        bases: (f64, f64),
        guess: &mut f64,
        dx: &mut [f64; FAST],
    ) -> Result<(Aux, OperatingPoint), ModelError> {
        let (sys, inp, u_rl) = (self.sys, &self.inp, self.u_rl);
        let p = &sys.p;
        let cell = &sys.cell;
        let veh = VehicleState::from_slice(&xf[VEH..VEH + 3]);
        let (w_c, a_c) = self.seg.eval(t);

        // CACC and the u/P converter.
        let e = p.cacc.spacing_error(&veh);
        let e_dot = p.cacc.spacing_error_rate(&veh, w_c);
        let u_req = p.cacc.control(e, e_dot, a_c, inp.delta_a);
        let u_cmd = u_req + u_rl;
        let p_req = p.bms.kappa * u_cmd;

        // BMS ⇄ battery: the algebraic power loop.
        let domain = cell.current_domain(bases);
        if !(domain.0 < domain.1) {
            return Err(stoichiometry_error(cell, bases, t));
        }
        let (op_point, limit) = match &sys.window {
            Some(w) => solve_limited(cell, bases, domain, p_req, inp.delta_i, sys.alpha, *guess, w),
            None => (
                solve_current_in(cell, bases, domain, p_req, inp.delta_i, sys.alpha, *guess).map_err(
                    |f| match f {
                        SolveFailure::NoRoot { p_max } => {
                            ModelError::NoPowerSolution { time: t, p_req, p_max, mode: p.bms.mode.name() }
                        }
                    },
                )?,
                0,
            ),
        };
        let current = op_point.current;
        *guess = current;
        let ev = op_point.eval;
        let power = ev.v * current;
        let u = power * (1.0 / p.bms.kappa);

        // Vehicle.
        let dv = vehicle::rate(&p.vehicle, &veh, w_c, u, self.hold);
        dx[VEH..VEH + 3].copy_from_slice(&dv);

        // Motion estimator on the measured state, driven by the attack-free leader prediction as
        // received (û = [w_c, a_c, d_r]), in the plant's mode.
        let nz = &self.noise;
        let xv = [veh.d + nz[noise::GAP], veh.w + nz[noise::SPEED], veh.a + nz[noise::ACCEL]];
        let xh = [xf[EST], xf[EST + 1], xf[EST + 2]];
        let (w_m, a_m) = (w_c + nz[noise::PRED_SPEED], a_c + nz[noise::PRED_ACCEL]);
        dx[EST..EST + 3].copy_from_slice(&sys.est.rate(&xv, &xh, w_m, a_m, self.hold));
        dx[CHARGE] = current;

        let aux = Aux {
            w_c,
            a_c,
            e,
            e_dot,
            u_req,
            u_cmd,
            p_req,
            current,
            current_sensed: current + inp.delta_i,
            cell: ev,
            power,
            u,
            v_hat: f64::NAN,
            injection: 0.0,
            a_real: dv[1],
            limit: limit as f64,
        };
        Ok((aux, op_point))
    }

    /// An RK4 stage: the fast states' derivative at (t, xf) for the stage's surface bases; returns
    /// the battery current there.
    #[inline]
    fn stage(
        &self,
        t: f64,
        xf: &[f64; FAST],
        bases: (f64, f64),
        guess: &mut f64,
        dx: &mut [f64; FAST],
    ) -> Result<f64, ModelError> {
        Ok(self.closed_loop(t, xf, bases, guess, dx)?.0.current)
    }

    /// The closed loop at a step point (t, x), with the battery observer's voltage V̂ and its
    /// output injection ℓ·(V − V̂) (sampled here and held over the following step: a digital
    /// observer). Writes the fast states' derivative into `dx`.
    #[inline]
    fn point(&self, t: f64, x: &[f64], guess: &mut f64, dx: &mut [f64; FAST]) -> Result<Aux, ModelError> {
        let (sys, inp) = (self.sys, &self.inp);
        let cell = &sys.cell;
        let m = sys.m;
        let (cn, cp) = (shells(x, m, PLANT_N), shells(x, m, PLANT_P));
        let (on, op) = (shells(x, m, OBS_N), shells(x, m, OBS_P));
        let bases = cell.surface_bases(cn, cp);
        let (mut aux, op_point) = self.closed_loop(t, &x[..FAST], bases, guess, dx)?;
        // The same operations as the plant's solve (evaluate at its last iterate, extrapolate by its
        // Newton step), so without a current attack V̂ equals V bitwise. An estimate driven to the
        // edge of the range by a biased sensor is clamped, not an error.
        let obases = cell.surface_bases(on, op);
        let n_i = self.noise[noise::CURRENT];
        let at = op_point.evaluated_at + inp.delta_i + n_i;
        let v_hat = match cell.voltage(obases, at) {
            Ok(e) => e.v + e.dv_di * op_point.step,
            Err(_) => cell.voltage_value_clamped(obases, aux.current_sensed + n_i),
        };
        aux.v_hat = v_hat;
        let v_m = aux.cell.v + self.noise[noise::VOLTAGE];
        aux.injection = sys.p.residual.observer_gain * (v_m - v_hat);
        Ok(aux)
    }
}

fn stoichiometry_error(cell: &Cell, bases: (f64, f64), t: f64) -> ModelError {
    // No current keeps both surfaces inside (0, 1): name the electrode nearest to its limit.
    let th_n = bases.0 / cell.params.anode.c_max;
    let th_p = bases.1 / cell.params.cathode.c_max;
    let edge = |th: f64| th.min(1.0 - th);
    let (electrode, theta) =
        if edge(th_n) <= edge(th_p) { (Electrode::Anode, th_n) } else { (Electrode::Cathode, th_p) };
    ModelError::Stoichiometry { time: t, electrode, theta }
}
