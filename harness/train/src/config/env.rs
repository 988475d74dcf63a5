//! The CAEV environment's settings (`[env]`): the episode and attack distribution and the
//! policy structure, checked.

use super::ConfigError;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile as Leader;
use caev_core::policy::{Base, Structure, FEATURES, RESIDUAL_FEATURES};
use serde::{Deserialize, Serialize};

/// Episode and attack distribution of the CAEV environment, and the policy structure.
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
    /// Probability that the attack starts at the episode's first sample (as in Case 1).
    pub p_onset_zero: f64,
    /// Otherwise the onset is uniform on the agent grid in (0, onset_max] (s).
    pub onset_max: f64,
    /// Learning-only shaping `−shaping_e2·e²` [reward units per m²] added to the paper's
    /// reward (0: the paper's reward alone). Reported rewards are always the paper's.
    pub shaping_e2: f64,
    /// Learning-only shaping `−shaping_u2·u_RL²` [reward units per (m/s²)²] (0: none). It pays
    /// the agent to cancel less, so the recommended preset leaves it at 0.
    pub shaping_u2: f64,
    /// Learning-only shaping `−shaping_du2·(u_k − u_{k−1})²` against chattering (0: none).
    pub shaping_du2: f64,
    /// Learning-only one-sided shaping `−shaping_margin2·min(0, d − d_r)²` [reward units per
    /// m²]: penalises only d < d_r (the paper's safety criterion), never a larger gap.
    pub shaping_margin2: f64,
    /// Episode start in the cycle ~ U(0, min(time_offset_max, cycle length − episode)) (s)
    /// on a 1-s grid (0: always from the cycle's start, the standstill of Case 1).
    pub time_offset_max: f64,
    /// Leader cycles episodes are drawn from (uniformly): `us06`, `udds`, `hwfet`.
    pub leaders: Vec<Leader>,
    /// Probability that a channel's profile is a ramp `±m/T_r·t` capped at m (T_r ~ U(1, 10) s).
    pub p_ramp: f64,
    /// … a sine of amplitude m, frequency ~ U(0.02, 0.5) Hz, random phase.
    pub p_sine: f64,
    /// … a pulse train of amplitude m, period ~ U(2, 10) s, duty ~ U(0.2, 0.8) (else a step).
    pub p_pulse: f64,
    /// Probability that an attack ends inside the episode (end uniform after the onset).
    pub p_attack_end: f64,
    /// Policy structure: `memoryless` (the paper's) or `incremental-odd`.
    pub structure: Structure,
    /// Increment the incremental structure adds to: `none` or `baseline`.
    pub base: Base,
    /// The policy's inputs, distinct names from `e`, `r_v`, `r_v_prev`, `u_prev`.
    pub observation: Vec<String>,
    /// The paper's gate "if r_v = 0 the agent takes u_RL = 0" (u = 0 when |r_v| ≤ gate);
    /// none: off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<f64>,
    /// Domain randomisation over the plant–model mismatch: each episode's plant deviates from
    /// the defender's nominal model by up to this level (`episodes::PlantVariation::draw`:
    /// τ, κ ratios in 1 ± m, capacity in [1 − m, 1], film resistance up to m·0.05 Ω,
    /// temperature ± m·50 K). 0: the exact model.
    pub mismatch: f64,
    /// Noise level per episode ~ U(0, noise_max) × the typical sensor σ (0: no noise).
    pub noise_max: f64,
    /// Detector threshold θ at typical noise [m/s²]: an episode at noise level k runs with
    /// `defender.threshold` = k·θ (SPEC §7; 0 without noise, the detector off).
    pub threshold: f64,
    /// Probability that an attacked episode also attacks the communicated speed (Δw, up to
    /// `delta_w_max`) or the voltage sensor (ΔV, up to `delta_v_max`), 50/50, with a profile of
    /// the same families (0: Δa and ΔI only).
    pub p_extra_surface: f64,
    /// |Δw| ~ U(0, delta_w_max) [m/s].
    pub delta_w_max: f64,
    /// |ΔV| ~ U(0, delta_v_max) [V] (the input's range is ±1 V).
    pub delta_v_max: f64,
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
            shaping_margin2: 0.0,
            leaders: vec![Leader::Us06],
            p_ramp: 0.0,
            p_sine: 0.0,
            p_pulse: 0.0,
            p_attack_end: 0.0,
            structure: Structure::Memoryless,
            base: Base::None,
            observation: vec!["e".into(), "r_v".into()],
            gate: None,
            mismatch: 0.0,
            noise_max: 0.0,
            threshold: 0.0,
            p_extra_surface: 0.0,
            delta_w_max: 0.0,
            delta_v_max: 0.0,
        }
    }
}

/// The policy structure named by a configuration, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureSpec {
    pub structure: Structure,
    pub base: Base,
    pub gate: Option<f64>,
    /// Each input's index in [`FEATURES`].
    pub features: Vec<usize>,
    /// Inputs negated in the odd structure's mirrored evaluation.
    pub odd: Vec<bool>,
}

impl CaevEnvConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError::Field;
        let bad = |field: &'static str, why: String| Err(Field { field, why });
        if self.episodes == 0 || self.episode_steps == 0 {
            return bad("env.episodes/episode_steps", "must be ≥ 1".into());
        }
        for (f, v) in [
            ("env.p_nominal", self.p_nominal),
            ("env.p_single_channel", self.p_single_channel),
            ("env.p_onset_zero", self.p_onset_zero),
            ("env.p_ramp", self.p_ramp),
            ("env.p_sine", self.p_sine),
            ("env.p_pulse", self.p_pulse),
            ("env.p_attack_end", self.p_attack_end),
            ("env.p_extra_surface", self.p_extra_surface),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(f, format!("{v} is not a probability"));
            }
        }
        if self.p_ramp + self.p_sine + self.p_pulse > 1.0 {
            return bad("env.p_ramp + p_sine + p_pulse", "must be ≤ 1 (the rest are steps)".into());
        }
        for (f, v) in [
            ("env.delta_a_max", self.delta_a_max),
            ("env.delta_i_max", self.delta_i_max),
            ("env.onset_max", self.onset_max),
            ("env.time_offset_max", self.time_offset_max),
            ("env.shaping_e2", self.shaping_e2),
            ("env.shaping_u2", self.shaping_u2),
            ("env.shaping_du2", self.shaping_du2),
            ("env.shaping_margin2", self.shaping_margin2),
            ("env.gate", self.gate.unwrap_or(0.0)),
            ("env.noise_max", self.noise_max),
            ("env.threshold", self.threshold),
            ("env.delta_w_max", self.delta_w_max),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("{v} must be finite and ≥ 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.delta_v_max) {
            return bad(
                "env.delta_v_max",
                format!("{} must be in [0, 1] V (the input's range)", self.delta_v_max),
            );
        }
        if !(0.0..0.5).contains(&self.mismatch) {
            return bad("env.mismatch", format!("{} must be in [0, 0.5)", self.mismatch));
        }
        if !(self.sample_time.is_finite() && self.sample_time > 0.0) {
            return bad("env.sample_time", format!("{} must be > 0", self.sample_time));
        }
        if self.leaders.is_empty() {
            return bad("env.leaders", "needs at least one of us06, udds, hwfet".into());
        }
        for l in &self.leaders {
            if l.table().is_none() {
                let cycles: Vec<&str> =
                    Leader::all().filter(|p| p.table().is_some()).map(|p| p.name()).collect();
                return bad(
                    "env.leaders",
                    format!("`{l}` is not a drive cycle (allowed: {})", cycles.join(", ")),
                );
            }
        }
        self.structure_spec().map(|_| ())
    }

    /// The structure, base, gate and inputs, checked.
    pub fn structure_spec(&self) -> Result<StructureSpec, ConfigError> {
        use ConfigError::Field;
        let (structure, base) = (self.structure, self.base);
        if base == Base::Baseline && structure != Structure::IncrementalOdd {
            return Err(Field {
                field: "env.base",
                why: "`baseline` needs structure = incremental-odd".into(),
            });
        }
        let mut features = Vec::new();
        for name in &self.observation {
            match FEATURES.iter().position(|f| f == name) {
                Some(i) if !features.contains(&i) => features.push(i),
                _ => {
                    return Err(Field {
                        field: "env.observation",
                        why: format!("`{name}` is unknown or repeated (allowed, distinct: {FEATURES:?})"),
                    })
                }
            }
        }
        if features.is_empty() {
            return Err(Field { field: "env.observation", why: "needs at least one input".into() });
        }
        let odd: Vec<bool> = features
            .iter()
            .map(|f| structure == Structure::IncrementalOdd && RESIDUAL_FEATURES.contains(f))
            .collect();
        if structure == Structure::IncrementalOdd && !odd.contains(&true) {
            return Err(Field {
                field: "env.observation",
                why: "the incremental-odd structure needs r_v or r_v_prev".into(),
            });
        }
        Ok(StructureSpec { structure, base, gate: self.gate, features, odd })
    }
}
