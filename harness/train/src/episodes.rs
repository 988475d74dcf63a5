//! The episode vocabulary of the CAEV defender, in one place for the trainer, its validation
//! and test sets, the evaluation and any batched environment:
//!
//! - [`EpisodeSpec`] (alias [`Episode`]): leader, start, speed shift, attack, the plant's
//!   deviation from the defender's nominal model ([`PlantVariation`]) and the noise level;
//! - [`draw_episode`]`(rng, config)`: one episode of the training distribution; `Source`:
//!   where an environment's episodes come from (random draws, or a fixed list);
//! - [`validation_specs`], [`test_set`], [`evaluation_specs`]: the fixed sets;
//! - [`params_for`]: the model parameters an episode runs with;
//! - [`reward`]: the paper's reward and the learning-only shaping, [`EpisodeMetrics`] and
//!   [`MetricsAcc`]: what an episode is scored by.
//!
//! The test set cannot be produced by a training or validation draw: its leaders are the
//! constant leader and the drive cycles shifted up in speed (training: cycles at their own
//! speed), and a quarter of its mismatches lie beyond the training range.

use crate::config::CaevEnvConfig;
use crate::rng::Stream;
use caev_core::attack::{Attack, Profile};
use caev_core::leader::LeaderProfile as Leader;
use caev_core::noise::NoiseParams;
use caev_core::Params;
use serde::{Deserialize, Serialize};

/// How the plant differs from the defender's nominal model (which stays at its defaults):
/// the load on the powertrain (lag τ, u/P gain κ), and the cell's aging (active material,
/// film resistance) and temperature. The identity is the exact model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantVariation {
    /// Plant τ over the nominal τ.
    pub tau_ratio: f64,
    /// Plant κ over the nominal κ.
    pub kappa_ratio: f64,
    /// Plant active material (both electrodes) over the nominal (capacity fade < 1).
    pub capacity_ratio: f64,
    /// Plant film resistance added to the nominal [Ω].
    pub film_resistance: f64,
    /// Plant temperature minus the nominal [K].
    pub temperature_shift: f64,
}

impl Default for PlantVariation {
    fn default() -> Self {
        PlantVariation {
            tau_ratio: 1.0,
            kappa_ratio: 1.0,
            capacity_ratio: 1.0,
            film_resistance: 0.0,
            temperature_shift: 0.0,
        }
    }
}

/// Film resistance of an aged cell at mismatch level 1 [Ω] (the cell's own ohmic drop at
/// 20 A is then 1 V·… scaled by the level; the training range is `mismatch` times this).
pub const AGED_FILM_RESISTANCE: f64 = 0.05;
/// Temperature deviation at mismatch level 1 [K].
pub const TEMPERATURE_SPAN: f64 = 50.0;

impl PlantVariation {
    /// The exact model.
    pub fn exact() -> PlantVariation {
        PlantVariation::default()
    }
    /// Whether the plant equals the nominal model.
    pub fn is_exact(&self) -> bool {
        *self == PlantVariation::default()
    }
    /// The largest relative deviation (τ, κ, capacity; resistance and temperature relative
    /// to their level-1 spans): the episode's mismatch level.
    pub fn level(&self) -> f64 {
        [
            (self.tau_ratio - 1.0).abs(),
            (self.kappa_ratio - 1.0).abs(),
            (1.0 - self.capacity_ratio).abs(),
            self.film_resistance / AGED_FILM_RESISTANCE,
            self.temperature_shift.abs() / TEMPERATURE_SPAN,
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
    /// A uniform draw at mismatch level `m` (each deviation up to `m` of its span).
    pub fn draw(rng: &mut Stream, m: f64) -> PlantVariation {
        PlantVariation {
            tau_ratio: rng.range(1.0 - m, 1.0 + m),
            kappa_ratio: rng.range(1.0 - m, 1.0 + m),
            capacity_ratio: rng.range(1.0 - m, 1.0),
            film_resistance: rng.range(0.0, m * AGED_FILM_RESISTANCE),
            temperature_shift: rng.range(-m, m) * TEMPERATURE_SPAN,
        }
    }
    /// Change the plant's parameters of `p` (its `nominal` block is left as it is).
    pub fn apply(&self, p: &mut Params) {
        let n = p.nominal;
        p.vehicle.tau = n.tau * self.tau_ratio;
        p.bms.kappa = n.kappa * self.kappa_ratio;
        p.battery.anode.active_fraction = n.anode_active_fraction * self.capacity_ratio;
        p.battery.cathode.active_fraction = n.cathode_active_fraction * self.capacity_ratio;
        p.battery.contact_resistance = n.contact_resistance + self.film_resistance;
        p.battery.temperature = n.temperature + self.temperature_shift;
    }
}

/// One episode: the leader, where in its cycle the episode starts, the speed added to it, the
/// attack (times relative to the episode's start), the plant's deviation from the nominal
/// model and the noise level (factor on `noise::TYPICAL_SIGMA`, with its seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    pub leader: Leader,
    pub time_offset: f64,
    pub attack: Attack,
    /// Speed added to the cycle (the constant leader's speed) [m/s].
    #[serde(default)]
    pub speed: f64,
    #[serde(default)]
    pub plant: PlantVariation,
    #[serde(default)]
    pub noise: f64,
    #[serde(default)]
    pub noise_seed: u64,
}

/// The episode of the shared API (`draw_episode(rng, config) -> Episode`).
pub type Episode = EpisodeSpec;

impl EpisodeSpec {
    /// Steps Δa, ΔI from `onset` on US06 from `time_offset` (the paper's attack shape), exact
    /// model, no noise. A channel of magnitude 0 has no profile (so `steps(0, 0, …)` is nominal).
    pub fn steps(delta_a: f64, delta_i: f64, onset: f64, time_offset: f64) -> EpisodeSpec {
        let mut attack = Attack::steps(delta_a, delta_i, onset);
        if delta_a == 0.0 {
            attack.delta_a.clear();
        }
        if delta_i == 0.0 {
            attack.delta_i.clear();
        }
        EpisodeSpec {
            leader: Leader::Us06,
            time_offset,
            attack,
            speed: 0.0,
            plant: PlantVariation::exact(),
            noise: 0.0,
            noise_seed: 1,
        }
    }
    /// Whether the episode has no attack at all.
    pub fn is_nominal(&self) -> bool {
        let a = &self.attack;
        a.delta_a.is_empty() && a.delta_i.is_empty() && a.delta_w.is_empty() && a.delta_v.is_empty()
    }
    /// The attack family of the episode (for the tables): `none`, or the profile kinds of
    /// the attacked channels (`step`, `ramp`, …; two channels joined by `+`).
    pub fn family(&self) -> String {
        let kind = |p: &Profile| match p {
            Profile::Step { .. } => "step",
            Profile::Ramp { .. } => "ramp",
            Profile::Sine { .. } => "sine",
            Profile::Pulse { .. } => "pulse",
        };
        let a = &self.attack;
        let mut names: Vec<String> =
            a.delta_a.iter().chain(&a.delta_i).map(|p| kind(p).to_string()).collect();
        names.extend(a.delta_w.iter().map(|p| format!("Δw {}", kind(p))));
        names.extend(a.delta_v.iter().map(|p| format!("ΔV {}", kind(p))));
        if names.is_empty() {
            "none".into()
        } else {
            names.join("+")
        }
    }
}

/// The model parameters of an episode: `base` with the episode's leader, plant deviation,
/// noise (typical σ × level, its seed) and the detector threshold `threshold` × the noise
/// level (0, the detector off, without noise).
pub fn params_for(base: &Params, ep: &EpisodeSpec, threshold: f64) -> Params {
    let mut p = *base;
    p.leader.profile = ep.leader;
    p.leader.time_offset = ep.time_offset;
    p.leader.initial_speed = ep.speed;
    ep.plant.apply(&mut p);
    if ep.noise > 0.0 {
        p.noise = NoiseParams::typical(ep.noise, ep.noise_seed);
        p.defender.threshold = threshold * ep.noise;
    }
    p
}

/// Where episodes come from.
#[derive(Debug, Clone)]
pub(crate) enum Source {
    Random(Box<Stream>),
    /// Fixed list, played in order (cyclically).
    Fixed(Vec<EpisodeSpec>, usize),
}

impl Source {
    /// The next episode.
    pub(crate) fn next(&mut self, c: &CaevEnvConfig) -> EpisodeSpec {
        match self {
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
}

/// One episode of the training distribution `c` (see [`CaevEnvConfig`]). The mismatch and
/// noise draws come last and only when enabled, so a configuration without them draws the
/// same episodes as before they existed.
pub fn draw_episode(rng: &mut Stream, c: &CaevEnvConfig) -> EpisodeSpec {
    let ts = c.sample_time;
    let duration = c.episode_steps as f64 * ts;
    let leader = c.leaders[rng.below(c.leaders.len())];
    let cycle = leader.table().map_or(0.0, |t| t.len() as f64 - 1.0);
    let max_offset = c.time_offset_max.min(cycle - duration).max(0.0);
    let time_offset = if max_offset > 0.0 { rng.range(0.0, max_offset).floor() } else { 0.0 };
    let attack = draw_attack(rng, c, c.delta_a_max, c.delta_i_max);
    let mut ep = EpisodeSpec { leader, time_offset, attack, ..EpisodeSpec::steps(0.0, 0.0, 0.0, 0.0) };
    if c.mismatch > 0.0 {
        ep.plant = PlantVariation::draw(rng, c.mismatch);
    }
    if c.p_extra_surface > 0.0 {
        add_extra_surface(rng, c, &mut ep.attack);
    }
    if c.noise_max > 0.0 {
        ep.noise = rng.range(0.0, c.noise_max);
        ep.noise_seed = 1 + rng.below(1 << 30) as u64;
    }
    ep
}

/// With probability `c.p_extra_surface` (attacked episodes only) a Δw or a ΔV profile (50/50)
/// of the same families, up to `delta_w_max` or `delta_v_max`.
fn add_extra_surface(rng: &mut Stream, c: &CaevEnvConfig, attack: &mut Attack) {
    let attacked = !(attack.delta_a.is_empty() && attack.delta_i.is_empty());
    if !(attacked && rng.uniform() < c.p_extra_surface) {
        return;
    }
    let on_speed = rng.uniform() < 0.5;
    let one = CaevEnvConfig { p_nominal: 0.0, p_single_channel: 1.0, ..c.clone() };
    let m = if on_speed { c.delta_w_max } else { c.delta_v_max };
    let extra = draw_attack(rng, &one, m, m);
    if let Some(p) = extra.delta_a.into_iter().chain(extra.delta_i).next() {
        if on_speed {
            attack.delta_w.push(p);
        } else {
            attack.delta_v.push(p);
        }
    }
}

/// An attack of the distribution `c` with magnitudes up to `a_max`, `i_max`.
fn draw_attack(rng: &mut Stream, c: &CaevEnvConfig, a_max: f64, i_max: f64) -> Attack {
    let ts = c.sample_time;
    let duration = c.episode_steps as f64 * ts;
    let sign = |rng: &mut Stream| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let ma = sign(rng) * rng.range(0.0, a_max);
    let mi = sign(rng) * rng.range(0.0, i_max);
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
    attack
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

/// The validation set checkpoints, seeds and the linear ablation's gain are chosen on: `n`
/// episodes drawn with a fixed seed from `cfg`'s distribution (mismatch and noise included),
/// each starting at least 1 s into its cycle (so none is a case of the report: those start at
/// t = 0 of US06 or HWFET, or run 600 s and more, and use attack magnitudes on the report's
/// grids).
pub fn validation_specs(cfg: &CaevEnvConfig, n: usize) -> Vec<EpisodeSpec> {
    let mut cfg = cfg.clone();
    cfg.time_offset_max = cfg.time_offset_max.max(10_000.0);
    let mut rng = Stream::from_u64(0x05EE_D0F7_A11D);
    (0..n)
        .map(|_| {
            let mut s = draw_episode(&mut rng, &cfg);
            s.time_offset = s.time_offset.max(1.0);
            s
        })
        .collect()
}

/// Size of the held-out test set.
pub const TEST_EPISODES: usize = 240;
/// The test set's noise level (typical sensors).
pub const TEST_NOISE: f64 = 1.0;
/// The test set's largest attacks: within what the ±10 m/s² action can cancel one channel at
/// a time (20 A is about 7.4 m/s² of net disturbance at 3.7 V), where defenders can differ;
/// beyond it every defender saturates alike.
pub const TEST_DELTA_A_MAX: f64 = 8.0;
pub const TEST_DELTA_I_MAX: f64 = 20.0;

/// The held-out test set ([`TEST_EPISODES`] episodes of 30 s, fixed seed, typical noise):
/// - leaders no training draw has: half the constant leader at U(8, 30) m/s, half a drive
///   cycle (US06, UDDS, HWFET) from a random point shifted up by U(2, 6) m/s;
/// - mismatch: a quarter exact, half inside the training range (level U(0, `train_mismatch`)),
///   a quarter beyond it (level U(1, 1.5)·`train_mismatch`, at least 0.05);
/// - attacks of the training families (steps, ramps, sines, pulses; one or both channels;
///   15 % none) with |Δa| ≤ [`TEST_DELTA_A_MAX`], |ΔI| ≤ [`TEST_DELTA_I_MAX`], onsets 0 or
///   in (0, 10] s; 30 % of the attacked ones also attack Δw (≤ 3 m/s) or ΔV (≤ 0.2 V).
pub fn test_set(cfg: &CaevEnvConfig, train_mismatch: f64) -> Vec<EpisodeSpec> {
    let mut rng = Stream::from_u64(0x0007_E575_E70F_F1CE);
    let mut c = cfg.clone();
    c.p_nominal = 0.15;
    c.p_single_channel = 0.5;
    c.p_onset_zero = 0.2;
    c.onset_max = 10.0;
    c.p_ramp = 0.2;
    c.p_sine = 0.2;
    c.p_pulse = 0.2;
    c.p_attack_end = 0.3;
    let duration = c.episode_steps as f64 * c.sample_time;
    (0..TEST_EPISODES)
        .map(|k| {
            let (leader, time_offset, speed) = if k % 2 == 0 {
                (Leader::Constant, 0.0, rng.range(8.0, 30.0))
            } else {
                let leader = [Leader::Us06, Leader::Udds, Leader::Hwfet][rng.below(3)];
                let cycle = leader.table().map_or(0.0, |t| t.len() as f64 - 1.0);
                (leader, rng.range(1.0, cycle - duration).floor(), rng.range(2.0, 6.0))
            };
            let mut attack = draw_attack(&mut rng, &c, TEST_DELTA_A_MAX, TEST_DELTA_I_MAX);
            let extra =
                CaevEnvConfig { p_extra_surface: 0.3, delta_w_max: 3.0, delta_v_max: 0.2, ..c.clone() };
            add_extra_surface(&mut rng, &extra, &mut attack);
            let m = train_mismatch.max(0.05);
            let plant = match k % 4 {
                0 => PlantVariation::exact(),
                3 => held_out(&mut rng, m),
                _ => {
                    let level = rng.range(0.0, m);
                    PlantVariation::draw(&mut rng, level)
                }
            };
            let noise_seed = 1 + rng.below(1 << 30) as u64;
            EpisodeSpec { leader, time_offset, attack, speed, plant, noise: TEST_NOISE, noise_seed }
        })
        .collect()
}

/// A mismatch beyond the training range `m`: τ and κ ratios at 1 ± U(1, 1.5)·m (random
/// signs), capacity 1 − U(1, 1.5)·m, the film resistance and temperature at the edge.
fn held_out(rng: &mut Stream, m: f64) -> PlantVariation {
    let dev = |rng: &mut Stream| rng.range(1.0, 1.5) * m;
    let sign = |rng: &mut Stream| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    PlantVariation {
        tau_ratio: 1.0 + sign(rng) * dev(rng),
        kappa_ratio: 1.0 + sign(rng) * dev(rng),
        capacity_ratio: 1.0 - dev(rng),
        film_resistance: dev(rng) * AGED_FILM_RESISTANCE,
        temperature_shift: sign(rng) * dev(rng) * TEMPERATURE_SPAN,
    }
}

/// The per-step rewards: the paper's (`+10 if |e| ≤ 1 m else −1000`, what is reported) and the
/// learning-only shaping of `c` for spacing error `e`, margin to the desired gap `margin`,
/// action `u` and its change `du`.
pub mod reward {
    use crate::config::CaevEnvConfig;
    pub use caev_core::defender::paper_reward as paper;

    /// `−shaping_u2·u² − shaping_du2·Δu² − shaping_e2·e² − shaping_margin2·min(0, margin)²`.
    pub fn shaping(c: &CaevEnvConfig, e: f64, margin: f64, u: f64, du: f64) -> f64 {
        -c.shaping_u2 * u * u
            - c.shaping_du2 * du * du
            - c.shaping_e2 * e * e
            - c.shaping_margin2 * margin.min(0.0).powi(2)
    }
}

/// What one episode is scored by (the metrics; the paper's reward beside them).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// ∫e² dt at the agent samples [m²·s].
    pub ise: f64,
    /// max |e| over the internal steps [m].
    pub max_abs_e: f64,
    /// min(d − d_r) over the internal steps [m].
    pub min_margin: f64,
    /// Time with d < d_r [s].
    pub unsafe_time: f64,
    /// max |I| [A].
    pub peak_current: f64,
    /// Mean |u_k − u_{k−1}| per agent sample [m/s²] (comfort).
    pub mean_abs_du: f64,
    /// RMS of u_RL over the agent samples [m/s²].
    pub rms_u: f64,
    /// Net charge drawn ∫I dt [Ah].
    pub charge_ah: f64,
    /// The paper's reward summed over the agent steps.
    pub paper_reward: f64,
}

/// Accumulates an episode's [`EpisodeMetrics`] sample by sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct MetricsAcc {
    sum_e2: f64,
    sum_du: f64,
    sum_u2: f64,
    u_prev: f64,
    paper: f64,
    n: usize,
    ts: f64,
}

impl MetricsAcc {
    pub fn new(sample_time: f64) -> MetricsAcc {
        MetricsAcc { ts: sample_time, ..Default::default() }
    }
    /// One agent step ended with spacing error `e` and the held action `u`.
    pub fn push(&mut self, e: f64, u: f64) {
        self.sum_e2 += e * e * self.ts;
        self.sum_du += (u - self.u_prev).abs();
        self.sum_u2 += u * u;
        self.u_prev = u;
        self.paper += reward::paper(e);
        self.n += 1;
    }
    /// The metrics, with the run's internal-step metrics and its charge [C].
    pub fn finish(&self, m: &caev_core::Metrics, charge_c: f64) -> EpisodeMetrics {
        let n = self.n.max(1) as f64;
        EpisodeMetrics {
            ise: self.sum_e2,
            max_abs_e: m.max_abs_e,
            min_margin: m.min_margin,
            unsafe_time: m.unsafe_time,
            peak_current: m.peak_abs_current,
            mean_abs_du: self.sum_du / n,
            rms_u: (self.sum_u2 / n).sqrt(),
            charge_ah: charge_c / 3600.0,
            paper_reward: self.paper,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamId;

    #[test]
    fn random_episodes_follow_the_distribution() {
        let cfg = CaevEnvConfig::default();
        let mut source = Source::Random(Box::new(Stream::new(3, StreamId::Env)));
        let n = 2000;
        let (mut nominal, mut zero_onset) = (0, 0);
        for _ in 0..n {
            let s = source.next(&cfg);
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
        let mut source = Source::Random(Box::new(Stream::new(5, StreamId::Env)));
        let mut leaders = std::collections::HashSet::new();
        let mut kinds = std::collections::HashSet::new();
        let (mut big_a, mut big_i, mut neg, mut ends, mut nominal, mut late_start) = (0, 0, 0, 0, 0, 0);
        for _ in 0..2000 {
            let s = source.next(&cfg);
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
        let a = validation_specs(&cfg, 48);
        assert_eq!(a, validation_specs(&cfg, 48));
        assert!(a.iter().all(|s| s.time_offset >= 1.0));
    }

    /// The test set is fixed, has the promised size and composition, and no episode of it can
    /// come from the training distribution (its leaders: constant or speed-shifted cycles).
    #[test]
    fn test_set_is_fixed_and_held_out() {
        let cfg = crate::TrainConfig::recommended().env;
        let t = test_set(&cfg, cfg.mismatch);
        assert_eq!(t.len(), TEST_EPISODES);
        assert_eq!(t, test_set(&cfg, cfg.mismatch));
        assert!(t.iter().all(|e| e.leader == Leader::Constant || e.speed >= 2.0));
        assert!(t.iter().all(|e| e.noise == TEST_NOISE));
        let mut rng = Stream::from_u64(11);
        for _ in 0..500 {
            let d = draw_episode(&mut rng, &cfg);
            assert!(d.leader != Leader::Constant && d.speed == 0.0);
            assert!(d.plant.level() <= cfg.mismatch + 1e-12);
        }
        let beyond = t.iter().filter(|e| e.plant.level() > cfg.mismatch).count();
        let exact = t.iter().filter(|e| e.plant.is_exact()).count();
        assert_eq!((exact, beyond), (TEST_EPISODES / 4, TEST_EPISODES / 4));
        let nominal = t.iter().filter(|e| e.is_nominal()).count();
        assert!((20..60).contains(&nominal), "attack-free test episodes: {nominal}");
    }

    /// A plant variation changes the plant, never the nominal model, and the identity leaves
    /// the parameters as they are.
    #[test]
    fn plant_variation_changes_only_the_plant() {
        let base = Params::default();
        let mut p = base;
        PlantVariation::exact().apply(&mut p);
        assert_eq!(p, base);
        let v = PlantVariation {
            tau_ratio: 1.2,
            kappa_ratio: 0.9,
            capacity_ratio: 0.8,
            film_resistance: 0.01,
            temperature_shift: -5.0,
        };
        v.apply(&mut p);
        assert_eq!(p.nominal, base.nominal);
        assert!((p.vehicle.tau - 0.72).abs() < 1e-12 && (p.bms.kappa - 9.0).abs() < 1e-12);
        assert!((p.battery.anode.active_fraction - 0.392).abs() < 1e-12);
        assert!((v.level() - 0.2).abs() < 1e-12);
    }

    /// Without mismatch and noise the draw is the old one (the mismatch and noise draws come
    /// last): same leader, offset and attack as a draw with them, for the same stream.
    #[test]
    fn mismatch_and_noise_draws_do_not_shift_the_attack_draws() {
        let mut with = crate::TrainConfig::recommended().env;
        with.mismatch = 0.2;
        with.noise_max = 2.0;
        let without = CaevEnvConfig { mismatch: 0.0, noise_max: 0.0, ..with.clone() };
        let (a, b) =
            (draw_episode(&mut Stream::from_u64(3), &with), draw_episode(&mut Stream::from_u64(3), &without));
        assert_eq!((a.leader, a.time_offset, &a.attack), (b.leader, b.time_offset, &b.attack));
        assert!(b.plant.is_exact() && b.noise == 0.0);
        assert!(!a.plant.is_exact() && a.noise > 0.0);
    }
}
