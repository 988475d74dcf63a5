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

/// What each fast state is, in layout order (for error messages).
const FAST_NAMES: [&str; FAST] = [
    "gap d",
    "speed w",
    "acceleration a",
    "estimated gap d_hat",
    "estimated speed w_hat",
    "estimated acceleration a_hat",
    "charge (integral of I dt)",
];

/// Whether every value is finite, up to overflow: their sum is finite when they all are (and
/// do not overflow it), non-finite when one is not; four partial sums keep the chain short.
/// A `false` is confirmed value by value by the caller.
#[inline]
pub(super) fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k];
        }
    }
    for &x in rest {
        acc[0] += x;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])).is_finite()
}

/// The first non-finite value among the fast states `fast` (`None`: not checked), the
/// algebraic values `aux` at the same point and the fast states' derivative `k1` there, named;
/// `None` when all are finite (a sum that overflows is confirmed value by value).
///
/// The particles' shells need no pass of their own: every input of a particle (the stage
/// currents, the observer's injection) enters its outer shells, whose surface value is among
/// the algebraic values of the same point, and the RK4 map's coefficients are finite (§9.1); so
/// a non-finite shell shows there in the step that makes it. (Restored states are checked shell
/// by shell, `codec::check_consistent`.)
#[inline(always)]
pub(super) fn first_non_finite(
    fast: Option<&[f64]>,
    aux: &Aux,
    k1: &[f64; FAST],
) -> Option<(&'static str, f64)> {
    let fast_ok = fast.is_none_or(|x| all_finite(&x[..FAST]));
    if fast_ok && aux.all_finite() && all_finite(k1) {
        return None;
    }
    name_non_finite(fast.unwrap_or(&[]), &aux.values(), k1)
}

#[cold]
fn name_non_finite(fast: &[f64], aux: &[f64; 20], k1: &[f64; FAST]) -> Option<(&'static str, f64)> {
    let fast = FAST_NAMES.iter().zip(fast.iter().take(FAST)).map(|(name, v)| (*name, *v));
    let algebraic = Aux::NAMES.iter().zip(aux).map(|(name, v)| (*name, *v));
    let rates = K1_NAMES.iter().zip(k1).map(|(name, v)| (*name, *v));
    fast.chain(algebraic).chain(rates).find(|(_, v)| !v.is_finite())
}

/// What each entry of the fast states' derivative is.
const K1_NAMES: [&str; FAST] = [
    "rate of the gap",
    "rate of the speed",
    "rate of the acceleration",
    "rate of the estimated gap",
    "rate of the estimated speed",
    "rate of the estimated acceleration",
    "rate of the charge",
];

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

impl Aux {
    /// What each of [`Aux::values`] is (for error messages).
    pub(super) const NAMES: [&'static str; 20] = [
        "predecessor speed w_c",
        "predecessor acceleration a_c",
        "spacing error e",
        "spacing-error rate de/dt",
        "CACC request u_req",
        "command u_cmd",
        "power request P_req",
        "battery current I",
        "sensed current",
        "terminal voltage V",
        "dV/dI",
        "anode surface concentration",
        "cathode surface concentration",
        "open-circuit voltage",
        "delivered power P",
        "powertrain input u",
        "battery observer's voltage V_hat",
        "observer injection",
        "realised acceleration",
        "BMS limit side",
    ];

    /// Whether every value is finite, up to overflow ([`all_finite`]), without a copy.
    #[inline]
    pub(super) fn all_finite(&self) -> bool {
        let c = &self.cell;
        let a = self.w_c + self.a_c + self.e + self.e_dot + self.u_req;
        let b = self.u_cmd + self.p_req + self.current + self.current_sensed + c.v;
        let d = c.dv_di + c.cs_n + c.cs_p + c.ocv + self.power;
        let e = self.u + self.v_hat + self.injection + self.a_real + self.limit;
        ((a + b) + (d + e)).is_finite()
    }

    /// Every value, in [`Aux::NAMES`] order.
    #[inline]
    pub(super) fn values(&self) -> [f64; 20] {
        let c = &self.cell;
        [
            self.w_c,
            self.a_c,
            self.e,
            self.e_dot,
            self.u_req,
            self.u_cmd,
            self.p_req,
            self.current,
            self.current_sensed,
            c.v,
            c.dv_di,
            c.cs_n,
            c.cs_p,
            c.ocv,
            self.power,
            self.u,
            self.v_hat,
            self.injection,
            self.a_real,
            self.limit,
        ]
    }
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
