//! Defenders [paper §III, SPEC §7]: the additional control input u_RL.
//!
//! The model calls a [`Defender`] at every agent sample `t_k = t₀ + k·T_s` and holds its
//! action constant until the next sample (zero-order hold). The action is saturated at
//! `[a_min, a_max]`. Implementations here: [`Off`], the model-based [`Baseline`] and the
//! [`Oracle`] bound.
//!
//! Dependencies run one way: this module defines the interface ([`Defender`], [`Observation`],
//! [`DefenderMode`]) and imports no implementation. The learned policies (`policy/`, embedded
//! at build time or loaded at run time) import it and implement [`Defender`]; the model
//! (`model/`) imports both and picks the defender that runs. So `defender` ← `policy` ←
//! `model`, never back.

use serde::{Deserialize, Serialize};

crate::enumeration! {
    /// Which defender acts. The coded modes are the FMU's `defender.mode` codes.
    pub enum DefenderMode: "defender mode" {
        #[default]
        Off = "off": "u_RL = 0 (no defender).",
        Baseline = "baseline": "Model-based baseline: cancels the net disturbance estimated from the motion residual.",
        Oracle = "oracle": "Oracle bound: knows the attack exactly (what no defender can beat).",
        Ppo = "ppo": "The recommended embedded PPO policy (incremental, odd in the residuals, on the baseline).",
        External = "external": "u_RL from the u_rl input (an external agent), sampled at the agent sample times.",
        PpoPaper = "ppo_paper": "The paper-faithful embedded PPO policy (memoryless on [e, r_v]).",
        ;
        Policy = "policy": "A learned policy supplied by the caller of the model core (not selectable in the FMU).",
    }
}

/// Defender parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DefenderParams {
    pub mode: DefenderMode,
    /// Agent sample time T_s [s].
    pub sample_time: f64,
    /// Lower action bound a_min [m/s²].
    pub a_min: f64,
    /// Upper action bound a_max [m/s²].
    pub a_max: f64,
    /// Detector threshold θ on |r_v| [m/s²]: at a sample with |r_v| ≤ θ a defender with a
    /// [`Defender::quiet_action`] takes it instead of acting; 0 = off.
    pub threshold: f64,
}

impl Default for DefenderParams {
    fn default() -> Self {
        DefenderParams {
            mode: DefenderMode::Off,
            sample_time: 0.1,
            a_min: -10.0,
            a_max: 10.0,
            threshold: 0.0,
        }
    }
}

/// What a defender sees at an agent sample. The learned agent uses only `[e, r_v]` (the
/// paper's observation) and the residual memory its structure names; the baseline also uses its
/// own memory; the oracle reads the attack. The link and controller residuals, the link's state
/// and the sensed signals are what a learned defender of the further attack surfaces can read
/// (SPEC §17).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Observation {
    pub time: f64,
    /// Spacing error e [m].
    pub e: f64,
    /// Scalar motion residual r_v = a − â [m/s²].
    pub r_v: f64,
    /// Full motion residual [d − d̂, w − ŵ, a − â].
    pub r_v_vec: [f64; 3],
    /// Battery residual r_b = V_m − V̂ [V].
    pub r_b: f64,
    /// Terminal voltage as the sensor reads it, V_m = V + ΔV (+ noise) [V].
    pub voltage: f64,
    /// The action held over the previous interval.
    pub u_prev: f64,
    /// The scalar motion residual at the previous sample.
    pub r_v_prev: f64,
    /// The `u_rl` input (external mode).
    pub u_external: f64,
    /// Link residual: received − locally predicted predecessor [speed m/s, acceleration m/s²].
    pub r_link: [f64; 2],
    /// Controller residual: the issued request − the nominal law on the measured signals [m/s²].
    pub r_u: f64,
    /// The controller's issued request u_req' [m/s²].
    pub u_req: f64,
    /// Whether the receiver misses the current packet of the link.
    pub link_lost: bool,
    /// The current as the sensor reads it, I + ΔI (+ noise) [A].
    pub current_sensed: f64,
    /// Ground truth of the attack (only the oracle may read it).
    pub delta_a: f64,
    pub delta_i: f64,
    pub delta_w: f64,
    pub delta_v: f64,
    /// The attack-free request (true gains and leader data) [m/s²].
    pub u_nominal: f64,
    /// The issued request's deviation from `u_nominal` not due to Δa (tampering, the link),
    /// exactly 0 when neither is attacked [m/s²].
    pub request_error: f64,
    /// Constants a model-based defender may use.
    pub kappa: f64,
    /// exp(−λ·T_s): the motion residual's decay over one agent interval.
    pub residual_decay: f64,
    /// DC gain of the scalar residual to the disturbance, 1/(λτ).
    pub residual_gain: f64,
}

/// A defender: maps an observation to an (unsaturated) action; the model saturates it.
/// Implementations must be deterministic and pure: everything they remember between samples
/// comes from the observation, so a model snapshot captures the whole closed loop.
pub trait Defender: Send + Sync + std::fmt::Debug {
    fn act(&self, obs: &Observation) -> f64;
    /// What the defender does at a sample its detector calls quiet (|r_v| ≤
    /// `defender.threshold` > 0) instead of acting: an incremental defender holds u_{k−1}, a
    /// memoryless one gives 0. `None` (the default): no detector, it acts at every sample.
    fn quiet_action(&self, _obs: &Observation) -> Option<f64> {
        None
    }
}

/// Whether the detector calls a sample quiet: threshold θ > 0 and |r_v| ≤ θ.
#[inline]
pub fn is_quiet(threshold: f64, r_v: f64) -> bool {
    threshold > 0.0 && r_v.abs() <= threshold
}

/// u_RL ≡ 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Off;

impl Defender for Off {
    fn act(&self, _: &Observation) -> f64 {
        0.0
    }
}

/// Model-based disturbance canceller. Between samples the scalar residual obeys
/// `r_{k+1} = φ r_k + (1 − φ)·g·(D + u_k)` (φ = e^{−λT_s}, g = 1/(λτ)), with D the net attack
/// disturbance, so `D̂ = (r_k − φ r_{k−1}) / ((1 − φ) g) − u_{k−1}` and the action is `−D̂`.
/// It uses only the residual, never the attack.
#[derive(Debug, Clone, Copy, Default)]
pub struct Baseline;

impl Defender for Baseline {
    fn act(&self, o: &Observation) -> f64 {
        let phi = o.residual_decay;
        let d_hat = (o.r_v - phi * o.r_v_prev) / ((1.0 - phi) * o.residual_gain) - o.u_prev;
        -d_hat
    }
    fn quiet_action(&self, o: &Observation) -> Option<f64> {
        Some(o.u_prev)
    }
}

/// Cancels the true disturbance at the sample (SPEC §7, §17.7). In the ideal power loop the
/// BMS delivers `u = u_cmd·V/(V + ΔV) − (V/κ)ΔI`; making it the attack-free request u_nom, with
/// `u_cmd = u_req' + u_RL` and `u_req' = u_nom + Δa + ε` (ε the request error of tampering and
/// the link), gives `u_RL = −(Δa − (V/κ)ΔI) − ε + (u_nom + (V/κ)ΔI)·ΔV/V`: the paper's
/// `−(Δa − (V/κ)ΔI)` when only Δa and ΔI attack (exact then), the rest held over the sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct Oracle;

impl Defender for Oracle {
    fn act(&self, o: &Observation) -> f64 {
        // The true voltage: the oracle knows what the attack adds to the sensor.
        let v = o.voltage - o.delta_v;
        let mut u = -(o.delta_a - v / o.kappa * o.delta_i);
        if o.request_error != 0.0 {
            u -= o.request_error;
        }
        if o.delta_v != 0.0 {
            u += (o.u_nominal + v / o.kappa * o.delta_i) * o.delta_v / v;
        }
        u
    }
}

/// The paper's reward for one agent step: +10 if |e| ≤ 1 m, else −1000.
#[inline]
pub fn paper_reward(e: f64) -> f64 {
    if e.abs() <= 1.0 {
        10.0
    } else {
        -1000.0
    }
}
