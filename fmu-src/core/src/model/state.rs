//! The plain-data [`State`] of a model instance and the layout of its integrated vector:
//! the fast states (vehicle, estimator, charge), then the four particles' padded shells.

use super::params::Inputs;
use crate::battery::{VoltageEval, MAX_SHELLS, SHELL_PAD};
use crate::link::LinkState;
use crate::metrics::Metrics;
use crate::noise::{self, NoiseState, CHANNELS};

pub(super) const VEH: usize = 0; // d, w, a
pub(super) const EST: usize = 3; // d̂, ŵ, â
pub(super) const CHARGE: usize = 6; // ∫ I dt [C]
/// The states RK4 integrates stage by stage (vehicle, estimator, charge); the particles, which
/// are linear in their shells, advance by their closed-form RK4 map ([`CellStep`]).
pub const FAST: usize = 7;
/// Then the particles' shells: plant anode, plant cathode, observer anode, observer cathode,
/// each with [`SHELL_PAD`] zeros on either side (shared between neighbours).
pub(super) const PAD: usize = SHELL_PAD;
pub(super) const PLANT_N: usize = 0;
pub(super) const PLANT_P: usize = 1;
pub(super) const OBS_N: usize = 2;
pub(super) const OBS_P: usize = 3;
/// Length of the integrated state vector for the largest radial resolution.
pub const STATE_LEN: usize = FAST + PAD + 4 * (MAX_SHELLS + PAD);

/// Where particle `k`'s `m` shells start in the state vector.
#[inline]
pub(super) const fn shell_start(m: usize, k: usize) -> usize {
    FAST + PAD + k * (m + PAD)
}

/// Particle `k`'s shells.
#[inline]
pub(super) fn shells(x: &[f64], m: usize, k: usize) -> &[f64] {
    let s = shell_start(m, k);
    &x[s..s + m]
}

/// Particle `k`'s shells with their padding.
#[inline]
pub(super) fn padded(x: &[f64], m: usize, k: usize) -> &[f64] {
    let s = shell_start(m, k);
    &x[s - PAD..s + m + PAD]
}

/// All four particles' shells, mutably.
pub(super) fn shells_mut(x: &mut [f64], m: usize) -> [&mut [f64]; 4] {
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
    pub(crate) w_c: f64,
    pub(crate) a_c: f64,
    pub(crate) e: f64,
    pub(crate) e_dot: f64,
    pub(crate) u_req: f64,
    pub(crate) u_cmd: f64,
    pub(crate) p_req: f64,
    pub(crate) current: f64,
    pub(crate) current_sensed: f64,
    pub(crate) cell: VoltageEval,
    pub(crate) power: f64,
    pub(crate) u: f64,
    pub(crate) v_hat: f64,
    /// Observer output injection ℓ·(V_m − V̂), held over the following internal step.
    pub(crate) injection: f64,
    /// Realised acceleration ẇ [m/s²] (0 while the brakes hold the car at standstill).
    pub(crate) a_real: f64,
    /// Active side of the BMS current window: 0 none, +1 discharge, −1 charge.
    pub(crate) limit: f64,
}

/// The complete, plain-data state of a model instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Time [s].
    pub(crate) t: f64,
    /// Integrated states (see the layout constants); only the first `7 + 4(M + 4) + 4` are used,
    /// and the padding around the shells is zero.
    pub(crate) x: [f64; STATE_LEN],
    pub(crate) inputs: Inputs,
    /// Start of the current input interval (the external leader extrapolates from it).
    pub(crate) t_inputs: f64,
    /// Held defender action u_RL [m/s²].
    pub(crate) u_rl: f64,
    /// Scalar motion residual at the previous agent sample.
    pub(crate) r_v_prev: f64,
    /// Index k of the next agent sample t₀ + k·T_s.
    pub(crate) next_sample: u64,
    /// Warm start for the power-loop solve.
    pub(crate) i_guess: f64,
    /// dI/dt over the last internal step: predicts the current at the next RK4 stages.
    pub(crate) i_rate: f64,
    /// Derivative of the fast states and algebraic values at (t, x) for the current inputs
    /// and u_RL.
    pub(crate) k1: [f64; FAST],
    pub(crate) aux: Aux,
    pub(crate) aux_valid: bool,
    /// Count of internal steps where V left its window (policy `warn`).
    pub(crate) window_violations: u64,
    /// The measurement-noise generator and the held errors of the measured channels.
    pub(crate) noise: NoiseState,
    pub(crate) metrics: Metrics,
    /// The V2V link: packet-loss generator and slots, the held packet, the coordinated
    /// attacker's accumulated offset, the external leader's input history.
    pub(crate) link: LinkState,
}

impl State {
    /// The model time of this state [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The same trajectory with the algebraic values marked stale, so the model re-derives them
    /// from its parameters on the next use (after a tunable parameter changed).
    pub fn with_stale_aux(mut self) -> State {
        self.aux_valid = false;
        self
    }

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
            link: LinkState::default(),
        }
    }
}

/// The motion residual from the measured state: x + (held noise) − x̂.
#[inline]
pub(super) fn residual_vec(x: &[f64], nz: &[f64; CHANNELS]) -> [f64; 3] {
    [
        x[VEH] + nz[noise::GAP] - x[EST],
        x[VEH + 1] + nz[noise::SPEED] - x[EST + 1],
        x[VEH + 2] + nz[noise::ACCEL] - x[EST + 2],
    ]
}
