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

mod plant;
mod score;
mod sets;

pub use plant::{PlantVariation, AGED_FILM_RESISTANCE, TEMPERATURE_SPAN};
pub use score::{reward, EpisodeMetrics, MetricsAcc};
pub use sets::{
    evaluation_specs, test_set, validation_specs, TEST_DELTA_A_MAX, TEST_DELTA_I_MAX, TEST_EPISODES,
    TEST_NOISE,
};

use crate::config::CaevEnvConfig;
use crate::rng::Stream;
use caev_core::attack::{Attack, Profile};
use caev_core::leader::LeaderProfile as Leader;
use caev_core::noise::NoiseParams;
use caev_core::Params;
use serde::{Deserialize, Serialize};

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
pub(super) fn add_extra_surface(rng: &mut Stream, c: &CaevEnvConfig, attack: &mut Attack) {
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
pub(super) fn draw_attack(rng: &mut Stream, c: &CaevEnvConfig, a_max: f64, i_max: f64) -> Attack {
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
