//! The fixed episode sets: the evaluation set of the paper-budget summary, the validation set
//! checkpoints, seeds and the linear ablation's gain are chosen on, and the held-out test set
//! every reported figure is measured on.

use super::plant::{PlantVariation, AGED_FILM_RESISTANCE, TEMPERATURE_SPAN};
use super::{add_extra_surface, draw_attack, draw_episode, EpisodeSpec};
use crate::config::CaevEnvConfig;
use crate::rng::Stream;
use caev_core::leader::LeaderProfile as Leader;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The validation set is fixed (same episodes every run), none starts at t = 0 of a cycle.
    #[test]
    fn validation_set_is_fixed_and_off_the_report_cases() {
        let cfg = crate::TrainConfig::recommended().env;
        let a = validation_specs(&cfg, 48);
        assert_eq!(a, validation_specs(&cfg, 48));
        assert!(a.iter().all(|s| s.time_offset >= 1.0));
    }

    /// docs/results/defenders/README.md states the test set's attack caps and the training
    /// distribution's, which differ (the caps were chosen after the validation run).
    #[test]
    fn the_results_readme_states_the_attack_caps() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/results/defenders/README.md");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let train = crate::TrainConfig::recommended().env;
        assert!(train.delta_a_max != TEST_DELTA_A_MAX && train.delta_i_max != TEST_DELTA_I_MAX);
        for quoted in [
            format!("|Δa| ≤ {} m/s² and |ΔI| ≤ {} A", train.delta_a_max, train.delta_i_max),
            format!("**|Δa| ≤ {} m/s² and |ΔI| ≤ {} A**", TEST_DELTA_A_MAX, TEST_DELTA_I_MAX),
        ] {
            assert!(text.contains(&quoted), "{path} does not say {quoted:?}");
        }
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
}
