//! The learned PPO defender's inference [SPEC §7]: deterministic (the mean action, clipped to
//! the bounds), allocation-free, and bit-reproducible across platforms — the hidden
//! activation is the pure-Rust [`tanh`] below, never the platform's libm.
//!
//! Two sources of a policy:
//! - [`Policy::from_json`]: a `caev-ppo-policy` v1 file read at run time (tests, the
//!   trainer, `defender.mode = "policy"` callers); any defect is a [`PolicyError`] naming the
//!   field, so a half-valid policy is never used.
//! - [`Ppo::embedded`] / [`Ppo::paper`]: the deployed policies compiled into the crate
//!   (`defender.mode = "ppo"`, FMU code 3, and `"ppo_paper"`, code 5). `build.rs` reads
//!   `policy/ppo_defender.json` and `policy/ppo_paper.json` — or the files named by the
//!   environment variables `CAEV_POLICY` and `CAEV_POLICY_PAPER` at build time — runs the
//!   same validation and generates constants; a corrupted or mismatched file fails the
//!   build with the validation message.

mod format;

pub use format::{
    parse, Base, PolicyData, PolicyError, Structure, FEATURES, FORMAT_TAG, FORMAT_VERSION, MAX_INPUTS,
    MAX_LAYERS, MAX_WIDTH, OBSERVATION, RESIDUAL_FEATURES,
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

/// The value of every [`FEATURES`] entry in an observation.
#[inline(always)]
pub fn features(o: &Observation) -> [f64; MAX_INPUTS] {
    [o.e, o.r_v, o.r_v_prev, o.u_prev]
}

/// The model-based baseline's increment `−(r_v − φ·r_v,prev)/((1 − φ)·g)` (exactly 0 when
/// both residuals are 0): [`crate::defender::Baseline`] is `u_{k−1}` plus this.
#[inline(always)]
pub fn baseline_increment(o: &Observation) -> f64 {
    -(o.r_v - o.residual_decay * o.r_v_prev) / ((1.0 - o.residual_decay) * o.residual_gain)
}

/// `x` with the entries flagged in `odd` negated (the odd structure's mirrored input).
#[inline(always)]
pub fn mirror(x: &[f64; MAX_INPUTS], odd: &[bool]) -> [f64; MAX_INPUTS] {
    let mut m = *x;
    for (k, &flip) in odd.iter().enumerate() {
        if flip {
            m[k] = -m[k];
        }
    }
    m
}

/// The action from the network's scaled output `net` (`s·μ(o)`, or `s·(μ(o) − μ(o′))` for
/// the odd structure), as `format.rs` defines it. The trainer's environment calls this same
/// function, so what is trained is what is deployed.
#[inline(always)]
pub fn compose(
    structure: Structure,
    base: Base,
    gate: Option<f64>,
    o: &Observation,
    net: f64,
    action_min: f64,
    action_max: f64,
) -> f64 {
    if let Some(g) = gate {
        if o.r_v.abs() <= g {
            return 0.0;
        }
    }
    match structure {
        Structure::Memoryless => net.clamp(action_min, action_max),
        Structure::IncrementalOdd => {
            let b = match base {
                Base::None => 0.0,
                Base::Baseline => baseline_increment(o),
            };
            (o.u_prev + (b + net)).clamp(action_min, action_max)
        }
    }
}

/// A structure's action at a sample the detector calls quiet: the incremental structure
/// holds u_{k−1}, the memoryless one gives 0.
#[inline]
pub fn quiet_action(structure: Structure, o: &Observation) -> f64 {
    match structure {
        Structure::Memoryless => 0.0,
        Structure::IncrementalOdd => o.u_prev,
    }
}

/// A borrowed view of a validated policy, in inference layout.
#[derive(Debug, Clone, Copy)]
pub struct PolicyRef<'a> {
    pub structure: Structure,
    pub base: Base,
    pub gate: Option<f64>,
    /// Each input's index in [`FEATURES`].
    pub features: &'a [usize],
    /// Inputs negated in the odd structure's mirrored evaluation.
    pub odd: &'a [bool],
    /// `[inputs, hidden…, 1]`.
    pub widths: &'a [usize],
    /// Each layer's weights transposed (`inputs × outputs`, row-major), concatenated.
    pub weights_t: &'a [f64],
    pub biases: &'a [f64],
    pub obs_mean: &'a [f64],
    pub obs_var: &'a [f64],
    pub obs_eps: f64,
    pub obs_clip: f64,
    pub action_scale: f64,
    pub action_min: f64,
    pub action_max: f64,
}

impl PolicyRef<'_> {
    /// The deterministic action u_RL at an agent sample (no allocation): the structure of
    /// `format.rs` around the network's mean output.
    ///
    /// On x86-64 CPUs with AVX2 the network runs in 4-wide vectors. The result is
    /// bit-identical to the baseline SSE2 build: only IEEE +, −, ×, ÷, min and sign/bit
    /// operations, each in the same order (Rust never fuses a multiply-add, and FMA is not
    /// enabled).
    #[inline]
    pub fn action(&self, o: &Observation) -> f64 {
        let x = self.inputs(o);
        let net = match self.structure {
            Structure::Memoryless => self.action_scale * self.mu(&x),
            Structure::IncrementalOdd => self.action_scale * (self.mu(&x) - self.mu(&mirror(&x, self.odd))),
        };
        compose(self.structure, self.base, self.gate, o, net, self.action_min, self.action_max)
    }

    /// The network's raw inputs for an observation (first `widths[0]` entries used).
    #[inline]
    pub fn inputs(&self, o: &Observation) -> [f64; MAX_INPUTS] {
        let f = features(o);
        let mut x = [0.0; MAX_INPUTS];
        for (k, &i) in self.features.iter().enumerate() {
            x[k] = f[i];
        }
        x
    }

    /// The network's mean output μ for raw inputs `x` (first `widths[0]` entries).
    #[inline]
    pub fn mu(&self, x: &[f64; MAX_INPUTS]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above), the only requirement
                // of a `#[target_feature(enable = "avx2")]` function.
                return unsafe { self.mu_avx2(x) };
            }
        }
        self.mu_portable(x)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mu_avx2(&self, x: &[f64; MAX_INPUTS]) -> f64 {
        self.mu_portable(x)
    }

    /// [`PolicyRef::mu`] compiled for the build's baseline target.
    #[inline(always)]
    pub fn mu_portable(&self, x: &[f64; MAX_INPUTS]) -> f64 {
        // Two activation buffers used alternately (no copies between layers).
        let mut bufs = [[0.0f64; MAX_WIDTH]; 2];
        for k in 0..self.widths[0] {
            bufs[0][k] = ((x[k] - self.obs_mean[k]) / (self.obs_var[k] + self.obs_eps).sqrt())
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
        bufs[n_layers % 2][0]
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
            structure: d.structure,
            base: d.base,
            gate: d.gate,
            features: &d.features,
            odd: &d.odd,
            widths: &self.widths,
            weights_t: &self.weights_t,
            biases: &self.biases,
            obs_mean: &d.obs_mean,
            obs_var: &d.obs_var,
            obs_eps: d.obs_eps,
            obs_clip: d.obs_clip,
            action_scale: d.action_scale,
            action_min: d.action_min,
            action_max: d.action_max,
        }
    }

    #[inline]
    pub fn action(&self, o: &Observation) -> f64 {
        self.as_ref().action(o)
    }
}

impl Defender for Policy {
    fn act(&self, obs: &Observation) -> f64 {
        self.action(obs)
    }
    fn quiet_action(&self, obs: &Observation) -> Option<f64> {
        Some(quiet_action(self.as_ref().structure, obs))
    }
}

/// The deployed policies' constants, generated by `build.rs` (one module per policy).
mod embedded {
    include!(concat!(env!("OUT_DIR"), "/ppo_policy.rs"));
}

/// Which embedded policy.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Embedded {
    /// `policy/ppo_defender.json` (`defender.mode = "ppo"`, FMU code 3): the recommended
    /// structure.
    #[default]
    Recommended,
    /// `policy/ppo_paper.json` (`defender.mode = "ppo_paper"`, FMU code 5): the paper-faithful
    /// memoryless policy of `[e, r_v]`.
    Paper,
}

macro_rules! policy_ref {
    ($m:ident) => {
        PolicyRef {
            structure: embedded::$m::STRUCTURE,
            base: embedded::$m::BASE,
            gate: embedded::$m::GATE,
            features: &embedded::$m::FEATURES,
            odd: &embedded::$m::ODD,
            widths: &embedded::$m::WIDTHS,
            weights_t: &embedded::$m::WEIGHTS_T,
            biases: &embedded::$m::BIASES,
            obs_mean: &embedded::$m::OBS_MEAN,
            obs_var: &embedded::$m::OBS_VAR,
            obs_eps: embedded::$m::OBS_EPS,
            obs_clip: embedded::$m::OBS_CLIP,
            action_scale: embedded::$m::ACTION_SCALE,
            action_min: embedded::$m::ACTION_MIN,
            action_max: embedded::$m::ACTION_MAX,
        }
    };
}

/// A PPO defender with a policy embedded at build time (`defender.mode = "ppo"` or
/// `"ppo_paper"`). Deterministic: the structure around the mean action (the model then
/// saturates at [a_min, a_max]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ppo(pub Embedded);

impl Ppo {
    /// The recommended policy (`defender.mode = "ppo"`).
    pub const fn embedded() -> Ppo {
        Ppo(Embedded::Recommended)
    }
    /// The paper-faithful policy (`defender.mode = "ppo_paper"`).
    pub const fn paper() -> Ppo {
        Ppo(Embedded::Paper)
    }
    /// The embedded policy in inference layout.
    pub fn policy(self) -> PolicyRef<'static> {
        match self.0 {
            Embedded::Recommended => policy_ref!(recommended),
            Embedded::Paper => policy_ref!(paper),
        }
    }
    /// The file the policy was embedded from (build time).
    pub fn source(self) -> &'static str {
        match self.0 {
            Embedded::Recommended => embedded::recommended::SOURCE,
            Embedded::Paper => embedded::paper::SOURCE,
        }
    }
    /// The policy file's `provenance` object as JSON text (seed, config, steps, date).
    pub fn provenance(self) -> &'static str {
        match self.0 {
            Embedded::Recommended => embedded::recommended::PROVENANCE,
            Embedded::Paper => embedded::paper::PROVENANCE,
        }
    }
    #[inline]
    pub fn action(self, o: &Observation) -> f64 {
        self.policy().action(o)
    }
}

impl Defender for Ppo {
    #[inline]
    fn act(&self, obs: &Observation) -> f64 {
        self.action(obs)
    }
    fn quiet_action(&self, obs: &Observation) -> Option<f64> {
        Some(quiet_action(self.policy().structure, obs))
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
