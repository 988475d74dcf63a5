//! The learned PPO defender's inference [SPEC §7]: deterministic (the mean action, clipped to
//! the bounds), allocation-free, and bit-reproducible across platforms — the hidden
//! activation is the pure-Rust [`tanh`] below, never the platform's libm.
//!
//! Two sources of a policy:
//! - [`Policy::from_json`]: a `caev-ppo-policy` v1 file read at run time (tests, the
//!   trainer, `defender.mode = "policy"` callers); any defect is a [`PolicyError`] naming the
//!   field, so a half-valid policy is never used.
//! - [`Ppo::embedded`]: the deployed policy compiled into the crate (`defender.mode = "ppo"`).
//!   `build.rs` reads `policy/ppo_defender.json` — or the file named by the environment
//!   variable `CAEV_POLICY` at build time (`CAEV_POLICY=/path/file.json cargo build`) — runs
//!   the same validation and generates constants; a corrupted or mismatched file fails the
//!   build with the validation message.

mod format;

pub use format::{
    parse, PolicyData, PolicyError, FORMAT_TAG, FORMAT_VERSION, MAX_LAYERS, MAX_WIDTH, OBSERVATION,
};

use crate::defender::{Defender, Observation};

/// tanh(x) from a pure-Rust exp (absolute error ≤ 4e-16 against libm), identical on every
/// platform: only IEEE +, −, ×, ÷ and exact bit operations, no platform tanh/exp. Branch-free
/// (selects only), so a layer's activations vectorise.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    // tanh saturates to 1 in f64 beyond |x| ≈ 19.1.
    let ax = x.abs().min(20.0);
    let e = exp_0_40(2.0 * ax);
    let t = (e - 1.0) / (e + 1.0);
    // Below 1e-9, tanh x = x to the last bit (x³/3 is below half an ulp).
    let t = if ax < 1e-9 { ax } else { t };
    let t = t.copysign(x);
    if x.is_nan() {
        x
    } else {
        t
    }
}

/// 1/k! for k = 0…13.
const INV_FACT: [f64; 14] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
];

/// e^x for 0 ≤ x ≤ 40: x = k ln2 + r, |r| ≤ ln2/2, e^r by its Taylor polynomial to r¹³
/// (truncation < 5e-17 relative), scaled by 2^k exactly. k is rounded with the 1.5·2⁵²
/// shift, so there is no float→int conversion and no branch.
#[inline(always)]
fn exp_0_40(x: f64) -> f64 {
    const LN2_HI: f64 = 0.693_147_180_369_123_8; // 0x3FE62E42FEE00000: k·LN2_HI is exact
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10; // ln 2 − LN2_HI
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let kd = x * std::f64::consts::LOG2_E + SHIFT;
    let kf = kd - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let mut p = INV_FACT[13];
    for c in INV_FACT[..13].iter().rev() {
        p = p * r + c;
    }
    // The low mantissa bits of kd hold k (0 ≤ k ≤ 58); (k + 1023) << 52 is 2^k.
    p * f64::from_bits(kd.to_bits().wrapping_add(1023) << 52)
}

/// A borrowed view of a validated policy, in inference layout.
#[derive(Debug, Clone, Copy)]
pub struct PolicyRef<'a> {
    /// `[2, hidden…, 1]`.
    pub widths: &'a [usize],
    /// Each layer's weights transposed (`inputs × outputs`, row-major), concatenated.
    pub weights_t: &'a [f64],
    pub biases: &'a [f64],
    pub obs_mean: [f64; 2],
    pub obs_var: [f64; 2],
    pub obs_eps: f64,
    pub obs_clip: f64,
    pub action_scale: f64,
    pub action_min: f64,
    pub action_max: f64,
}

impl PolicyRef<'_> {
    /// The deterministic action u_RL for the observation `[e, r_v]` (no allocation).
    ///
    /// On x86-64 CPUs with AVX2 the same code runs in 4-wide vectors. The result is
    /// bit-identical to the baseline SSE2 build: only IEEE +, −, ×, ÷, min and sign/bit
    /// operations, each in the same order (Rust never fuses a multiply-add, and FMA is not
    /// enabled).
    #[inline]
    pub fn action(&self, e: f64, r_v: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above), the only requirement
                // of a `#[target_feature(enable = "avx2")]` function.
                return unsafe { self.action_avx2(e, r_v) };
            }
        }
        self.action_portable(e, r_v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn action_avx2(&self, e: f64, r_v: f64) -> f64 {
        self.action_portable(e, r_v)
    }

    /// [`PolicyRef::action`] compiled for the build's baseline target.
    #[inline(always)]
    pub fn action_portable(&self, e: f64, r_v: f64) -> f64 {
        // Two activation buffers used alternately (no copies between layers).
        let mut bufs = [[0.0f64; MAX_WIDTH]; 2];
        for (k, o) in [e, r_v].into_iter().enumerate() {
            bufs[0][k] = ((o - self.obs_mean[k]) / (self.obs_var[k] + self.obs_eps).sqrt())
                .clamp(-self.obs_clip, self.obs_clip);
        }
        let n_layers = self.widths.len() - 1;
        let (mut wo, mut bo) = (0, 0);
        for l in 0..n_layers {
            let (n_in, n_out) = (self.widths[l], self.widths[l + 1]);
            let (lo, hi) = bufs.split_at_mut(1);
            let (a, b) = if l % 2 == 0 { (&lo[0], &mut hi[0]) } else { (&hi[0], &mut lo[0]) };
            let out = &mut b[..n_out];
            let (w, bias) = (&self.weights_t[wo..wo + n_in * n_out], &self.biases[bo..bo + n_out]);
            // Blocks of 8 outputs accumulate in registers over the inputs in index order
            // (bias first), so the sum order — and the result — never depends on the target.
            let mut i0 = 0;
            while i0 + 8 <= n_out {
                let mut acc = [0.0f64; 8];
                acc.copy_from_slice(&bias[i0..i0 + 8]);
                for (j, &x) in a[..n_in].iter().enumerate() {
                    let wj = &w[j * n_out + i0..j * n_out + i0 + 8];
                    for t in 0..8 {
                        acc[t] += wj[t] * x;
                    }
                }
                out[i0..i0 + 8].copy_from_slice(&acc);
                i0 += 8;
            }
            for i in i0..n_out {
                let mut acc = bias[i];
                for (j, &x) in a[..n_in].iter().enumerate() {
                    acc += w[j * n_out + i] * x;
                }
                out[i] = acc;
            }
            if l + 1 < n_layers {
                out.iter_mut().for_each(|v| *v = tanh(*v));
            }
            wo += n_in * n_out;
            bo += n_out;
        }
        let mu = bufs[n_layers % 2][0];
        (self.action_scale * mu).clamp(self.action_min, self.action_max)
    }
}

/// A policy loaded at run time; implements [`Defender`] (use it with `defender.mode =
/// "policy"` and [`crate::Model::with_defender`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Policy {
    widths: Vec<usize>,
    weights_t: Vec<f64>,
    biases: Vec<f64>,
    data: PolicyData,
}

impl Policy {
    /// Parse and validate a `caev-ppo-policy` v1 document.
    pub fn from_json(text: &str) -> Result<Policy, PolicyError> {
        let data = parse(text)?;
        Ok(Policy {
            widths: data.widths.clone(),
            weights_t: data.weights_transposed(),
            biases: data.biases_flat(),
            data,
        })
    }

    /// Read a policy file; errors name the file.
    pub fn load(path: &std::path::Path) -> Result<Policy, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        Policy::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn data(&self) -> &PolicyData {
        &self.data
    }

    pub fn as_ref(&self) -> PolicyRef<'_> {
        let d = &self.data;
        PolicyRef {
            widths: &self.widths,
            weights_t: &self.weights_t,
            biases: &self.biases,
            obs_mean: d.obs_mean,
            obs_var: d.obs_var,
            obs_eps: d.obs_eps,
            obs_clip: d.obs_clip,
            action_scale: d.action_scale,
            action_min: d.action_min,
            action_max: d.action_max,
        }
    }

    #[inline]
    pub fn action(&self, e: f64, r_v: f64) -> f64 {
        self.as_ref().action(e, r_v)
    }
}

impl Defender for Policy {
    fn act(&self, obs: &Observation) -> f64 {
        self.action(obs.e, obs.r_v)
    }
}

/// The deployed policy's constants, generated by `build.rs`.
mod embedded {
    include!(concat!(env!("OUT_DIR"), "/ppo_policy.rs"));
}

/// The PPO defender with the policy embedded at build time (`defender.mode = "ppo"`).
/// Deterministic: the mean action for `[e, r_v]`, clipped to the policy's bounds (the model
/// then saturates at [a_min, a_max]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ppo;

impl Ppo {
    pub const fn embedded() -> Ppo {
        Ppo
    }
    /// The embedded policy in inference layout.
    pub fn policy(self) -> PolicyRef<'static> {
        PolicyRef {
            widths: &embedded::WIDTHS,
            weights_t: &embedded::WEIGHTS_T,
            biases: &embedded::BIASES,
            obs_mean: embedded::OBS_MEAN,
            obs_var: embedded::OBS_VAR,
            obs_eps: embedded::OBS_EPS,
            obs_clip: embedded::OBS_CLIP,
            action_scale: embedded::ACTION_SCALE,
            action_min: embedded::ACTION_MIN,
            action_max: embedded::ACTION_MAX,
        }
    }
    /// The file the policy was embedded from (build time).
    pub fn source(self) -> &'static str {
        embedded::SOURCE
    }
    /// The policy file's `provenance` object as JSON text (seed, config, steps, date).
    pub fn provenance(self) -> &'static str {
        embedded::PROVENANCE
    }
    #[inline]
    pub fn action(self, e: f64, r_v: f64) -> f64 {
        self.policy().action(e, r_v)
    }
}

impl Defender for Ppo {
    #[inline]
    fn act(&self, obs: &Observation) -> f64 {
        self.action(obs.e, obs.r_v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_tanh_matches_std_closely() {
        let mut worst: f64 = 0.0;
        let mut x = -25.0;
        while x <= 25.0 {
            worst = worst.max((tanh(x) - x.tanh()).abs());
            x += 0.000_731;
        }
        for x in [0.0, -0.0, 1e-300, 1e-8, 0.4999999, 0.5, 19.99, 20.0, 1e10, f64::INFINITY, -f64::INFINITY] {
            worst = worst.max((tanh(x) - x.tanh()).abs());
        }
        assert!(worst <= 4e-16, "max |tanh − std tanh| = {worst:e}");
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(-0.3), -tanh(0.3));
    }
}
