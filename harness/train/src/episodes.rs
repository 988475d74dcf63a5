//! The episodes of the CAEV environment: what one is ([`EpisodeSpec`]), where they come from
//! (random draws from the configured distribution, or a fixed list), and the fixed evaluation
//! and validation sets.

use crate::config::CaevEnvConfig;
use crate::rng::Stream;
use caev_core::attack::{Attack, Profile};
use caev_core::leader::LeaderProfile as Leader;
use serde::{Deserialize, Serialize};

/// One episode: the leader cycle, where in it the episode starts, and the attack (times
/// relative to the episode's start).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    pub leader: Leader,
    pub time_offset: f64,
    pub attack: Attack,
}

impl EpisodeSpec {
    /// Steps Δa, ΔI from `onset` on US06 from `time_offset` (the paper's attack shape).
    /// A channel of magnitude 0 has no profile (so `steps(0, 0, …)` is nominal).
    pub fn steps(delta_a: f64, delta_i: f64, onset: f64, time_offset: f64) -> EpisodeSpec {
        let mut attack = Attack::steps(delta_a, delta_i, onset);
        if delta_a == 0.0 {
            attack.delta_a.clear();
        }
        if delta_i == 0.0 {
            attack.delta_i.clear();
        }
        EpisodeSpec { leader: Leader::Us06, time_offset, attack }
    }
    /// Whether the episode has no attack at all.
    pub fn is_nominal(&self) -> bool {
        self.attack.delta_a.is_empty() && self.attack.delta_i.is_empty()
    }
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
            Source::Random(rng) => random(c, rng),
        }
    }
}

/// An episode drawn from `c`'s distribution.
/// One episode of `c`'s training distribution, drawn from `rng` (the trainer's environment and
/// the Python package's environments draw their episodes with this function).
pub fn draw_episode(rng: &mut Stream, c: &CaevEnvConfig) -> EpisodeSpec {
    random(c, rng)
}

fn random(c: &CaevEnvConfig, rng: &mut Stream) -> EpisodeSpec {
    let ts = c.sample_time;
    let duration = c.episode_steps as f64 * ts;
    let leader = c.leaders[rng.below(c.leaders.len())];
    let cycle = leader.table().map_or(0.0, |t| t.len() as f64 - 1.0);
    let max_offset = c.time_offset_max.min(cycle - duration).max(0.0);
    let time_offset = if max_offset > 0.0 { rng.range(0.0, max_offset).floor() } else { 0.0 };
    let sign = |rng: &mut Stream| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let ma = sign(rng) * rng.range(0.0, c.delta_a_max);
    let mi = sign(rng) * rng.range(0.0, c.delta_i_max);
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
    let mut attack = Attack { delta_a: vec![pa], delta_i: vec![pi], ..Attack::default() };
    if u < c.p_nominal {
        attack = Attack::default();
    } else if u < c.p_nominal + (1.0 - c.p_nominal) * c.p_single_channel {
        if rng.uniform() < 0.5 {
            attack.delta_i.clear();
        } else {
            attack.delta_a.clear();
        }
    }
    EpisodeSpec { leader, time_offset, attack }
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

/// The validation set the deployed checkpoint is chosen on: `n` episodes drawn with a
/// fixed seed from `cfg`'s distribution, each starting at least 1 s into its cycle (so
/// none is a case of the report: those start at t = 0 of US06 or HWFET, or run 600 s
/// and more, and use attack magnitudes on the report's grids).
pub fn validation_specs(cfg: &CaevEnvConfig, n: usize) -> Vec<EpisodeSpec> {
    let mut cfg = cfg.clone();
    cfg.time_offset_max = cfg.time_offset_max.max(10_000.0);
    let mut source = Source::Random(Box::new(Stream::from_u64(0x05EE_D0F7_A11D)));
    (0..n)
        .map(|_| {
            let mut s = source.next(&cfg);
            s.time_offset = s.time_offset.max(1.0);
            s
        })
        .collect()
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
}
