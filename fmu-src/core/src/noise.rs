//! Measurement noise of the detection layer [SPEC §12.3].
//!
//! The residual generators and the defenders read measured signals, not the plant's states:
//! `y_m = y + b + σ·n_k`, with `n_k ~ N(0, 1)` drawn independently per channel at every agent
//! sample `t_k` (the sensor period T_s) and held until the next one, and `b` a constant bias.
//! Off by default (σ = b = 0: the measured signals are the true ones, bitwise).
//!
//! The generator is xoshiro256** (Blackman & Vigna, 2018) seeded through SplitMix64, with the
//! normals from the Box–Muller transform; its whole state is four `u64`, part of the model's
//! plain-data state, so a snapshot reproduces the continuation of a noisy run bitwise.

use serde::{Deserialize, Serialize};

/// One measured channel: standard deviation and constant bias, in the channel's unit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseChannel {
    pub sigma: f64,
    pub bias: f64,
}

/// Index of each channel in [`NoiseState::held`].
pub const GAP: usize = 0;
pub const SPEED: usize = 1;
pub const ACCEL: usize = 2;
pub const PRED_SPEED: usize = 3;
pub const PRED_ACCEL: usize = 4;
pub const VOLTAGE: usize = 5;
pub const CURRENT: usize = 6;
/// Number of channels.
pub const CHANNELS: usize = 7;

/// Noise parameters, per channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseParams {
    /// Seed of the generator (0 … 2³¹ − 1, the FMI Integer range).
    pub seed: u64,
    /// Gap d [m] (radar range).
    pub gap: NoiseChannel,
    /// Ego speed w [m/s].
    pub speed: NoiseChannel,
    /// Ego acceleration a [m/s²].
    pub accel: NoiseChannel,
    /// Predecessor speed w_c as received [m/s].
    pub pred_speed: NoiseChannel,
    /// Predecessor acceleration a_c as received [m/s²] (before the attack adds Δa).
    pub pred_accel: NoiseChannel,
    /// Terminal voltage V [V].
    pub voltage: NoiseChannel,
    /// Battery current sensor [A] (on top of the attack ΔI).
    pub current: NoiseChannel,
}

impl Default for NoiseParams {
    fn default() -> Self {
        NoiseParams {
            seed: 1,
            gap: NoiseChannel::default(),
            speed: NoiseChannel::default(),
            accel: NoiseChannel::default(),
            pred_speed: NoiseChannel::default(),
            pred_accel: NoiseChannel::default(),
            voltage: NoiseChannel::default(),
            current: NoiseChannel::default(),
        }
    }
}

/// The largest seed (FMI Integer is a 32-bit signed integer).
pub const MAX_SEED: u64 = i32::MAX as u64;

impl NoiseParams {
    /// The channels in [`NoiseState::held`] order, with their parameter names.
    pub fn channels(&self) -> [(&'static str, NoiseChannel); CHANNELS] {
        [
            ("noise.gap", self.gap),
            ("noise.speed", self.speed),
            ("noise.accel", self.accel),
            ("noise.pred_speed", self.pred_speed),
            ("noise.pred_accel", self.pred_accel),
            ("noise.voltage", self.voltage),
            ("noise.current", self.current),
        ]
    }

    /// Typical automotive sensor noise (sources in SPEC §12.3), scaled by `k`.
    pub fn typical(k: f64, seed: u64) -> NoiseParams {
        let ch = |sigma: f64| NoiseChannel { sigma: k * sigma, bias: 0.0 };
        NoiseParams {
            seed,
            gap: ch(TYPICAL_SIGMA[GAP]),
            speed: ch(TYPICAL_SIGMA[SPEED]),
            accel: ch(TYPICAL_SIGMA[ACCEL]),
            pred_speed: ch(TYPICAL_SIGMA[PRED_SPEED]),
            pred_accel: ch(TYPICAL_SIGMA[PRED_ACCEL]),
            voltage: ch(TYPICAL_SIGMA[VOLTAGE]),
            current: ch(TYPICAL_SIGMA[CURRENT]),
        }
    }

    /// Whether any channel draws random numbers.
    pub fn random(&self) -> bool {
        self.channels().iter().any(|(_, c)| c.sigma > 0.0)
    }

    /// The held values when nothing is random: the biases.
    pub fn biases(&self) -> [f64; CHANNELS] {
        self.channels().map(|(_, c)| c.bias)
    }
}

/// Typical σ per channel (gap m, speed m/s, accel m/s², predecessor speed m/s and accel m/s²,
/// voltage V, current A); where each comes from is in SPEC §12.3.
pub const TYPICAL_SIGMA: [f64; CHANNELS] = [0.1, 0.05, 0.05, 0.05, 0.05, 0.002, 0.1];

/// The generator's state and the held noise (plain data, part of the model state).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoiseState {
    /// xoshiro256** state.
    pub(crate) rng: [u64; 4],
    /// The held additive error of each channel (bias + σ·n) since the last agent sample.
    pub(crate) held: [f64; CHANNELS],
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A xoshiro256** state seeded through SplitMix64 (never all zero).
pub(crate) fn seeded(seed: u64) -> [u64; 4] {
    let mut sm = seed;
    [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)]
}

/// xoshiro256**: the next 64 random bits of the state `s`.
#[inline]
pub(crate) fn next_u64(s: &mut [u64; 4]) -> u64 {
    let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    result
}

impl NoiseState {
    /// The state at the start of a run: the generator seeded, the biases held.
    pub fn new(p: &NoiseParams) -> NoiseState {
        NoiseState { rng: seeded(p.seed), held: p.biases() }
    }

    /// Whether the generator state is one xoshiro256** can be in (not all zero).
    pub fn valid(&self) -> bool {
        self.rng != [0; 4]
    }

    /// xoshiro256**: the next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        next_u64(&mut self.rng)
    }

    /// Uniform on (0, 1]: 53 random bits, never 0 (Box–Muller takes its logarithm).
    #[inline]
    fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normals (Box–Muller).
    #[inline]
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = self.uniform_open0();
        let u2 = self.uniform_open0();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        (r * c, r * s)
    }

    /// Draw the held values for a new sensor sample: bias + σ·n per channel (four normal
    /// pairs per sample whatever the σ, so a channel's σ does not shift the others' draws).
    pub fn sample(&mut self, p: &NoiseParams) {
        let ch = p.channels();
        let mut n = [0.0; CHANNELS + 1];
        for k in 0..n.len() / 2 {
            let (a, b) = self.normal_pair();
            n[2 * k] = a;
            n[2 * k + 1] = b;
        }
        for (k, (_, c)) in ch.iter().enumerate() {
            self.held[k] = c.bias + c.sigma * n[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_matches_the_reference_sequence() {
        // Reference: xoshiro256starstar.c with s = {1, 2, 3, 4}: 11520, 0, 1509978240, 1215971899390074240.
        let mut s = NoiseState { rng: [1, 2, 3, 4], held: [0.0; CHANNELS] };
        let got: Vec<u64> = (0..4).map(|_| s.next_u64()).collect();
        assert_eq!(got, vec![11520, 0, 1509978240, 1215971899390074240]);
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut s = NoiseState::new(&NoiseParams { seed: 42, ..Default::default() });
        let n = 200_000;
        let (mut m1, mut m2, mut m4) = (0.0, 0.0, 0.0);
        for _ in 0..n / 2 {
            let (a, b) = s.normal_pair();
            for x in [a, b] {
                m1 += x;
                m2 += x * x;
                m4 += x * x * x * x;
            }
        }
        let nf = n as f64;
        let (mean, var, kurt) = (m1 / nf, m2 / nf, m4 / nf);
        // Standard errors: 1/√n ≈ 0.0022 for the mean, √(2/n) ≈ 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.08, "fourth moment {kurt}");
    }
}
