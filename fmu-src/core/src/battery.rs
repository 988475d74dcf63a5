//! Battery cell: single particle model (SPM) with both electrodes as diffusing spheres
//! [paper Eq. 6–8, SPEC §4].
//!
//! One particle type ([`Particle`]) with two parameter sets ([`ElectrodeParams`]); the anode
//! surface concentration is the paper's state `c_a`. The radial diffusion
//! `∂c/∂t = (D/r²) ∂/∂r (r² ∂c/∂r)`, `∂c/∂r(0) = 0`, `D ∂c/∂r(R) = −j/F`
//! is discretised by a finite-volume scheme on `M` equal-width spherical shells: the
//! semi-discrete system conserves lithium exactly (to round-off, for any Runge–Kutta method),
//! which the SPEC prefers over the finite-difference form of Dey et al. 2015.
//! The surface concentration is reconstructed from the two outer shells and the boundary flux
//! by a quadratic, second-order accurate in `Δ = R/M`.
//!
//! Sign convention: `I > 0` is discharge; lithium leaves the anode and enters the cathode.
//! `j_n = +I/(a_n A L_n)`, `j_p = −I/(a_p A L_p)`, `a = 3ε_s/R_p`.

use crate::error::{check, Electrode, ModelError, ParamError, Range};
use serde::{Deserialize, Serialize};

/// Faraday constant F [C/mol].
pub const FARADAY: f64 = 96485.33;
/// Gas constant R [J/(mol·K)].
pub const GAS_CONSTANT: f64 = 8.314;
/// Largest radial resolution `M` the fixed-size state can hold.
pub const MAX_SHELLS: usize = 64;
/// How close to 0 or 1 an observer's stoichiometry may get before it is clamped.
pub const OBSERVER_THETA_CLAMP: f64 = 1e-4;
/// Smallest radial resolution `M` (the surface reconstruction needs two shells plus a centre).
pub const MIN_SHELLS: usize = 3;

/// Parameters of one electrode's particle and layer [src: Ramadass et al. 2004, PyBaMM `Ramadass2004`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElectrodeParams {
    /// Particle radius R_p [m].
    pub radius: f64,
    /// Solid-phase diffusivity D [m²/s].
    pub diffusivity: f64,
    /// Maximum lithium concentration c_max [mol/m³].
    pub c_max: f64,
    /// Electrode thickness L [m].
    pub thickness: f64,
    /// Active-material volume fraction ε_s [-].
    pub active_fraction: f64,
    /// Initial (uniform) lithium concentration [mol/m³].
    pub c_init: f64,
    /// Exchange-current constant m_ref [(A/m²)(m³/mol)^1.5]: i₀ = m_ref √(c_e c_s (c_max − c_s)).
    pub m_ref: f64,
}

impl ElectrodeParams {
    /// MCMB graphite anode of the Sony 18650 cell.
    pub const RAMADASS_ANODE: ElectrodeParams = ElectrodeParams {
        radius: 2.0e-6,
        diffusivity: 3.9e-14,
        c_max: 30555.0,
        thickness: 88e-6,
        active_fraction: 0.49,
        c_init: 22610.7,
        m_ref: 4.854e-6,
    };
    /// LiCoO₂ cathode of the Sony 18650 cell.
    pub const RAMADASS_CATHODE: ElectrodeParams = ElectrodeParams {
        radius: 2.0e-6,
        diffusivity: 1.0e-14,
        c_max: 51555.0,
        thickness: 80e-6,
        active_fraction: 0.59,
        c_init: 25777.5,
        m_ref: 2.252e-6,
    };

    /// Specific interfacial area a = 3ε_s/R_p [1/m].
    pub fn specific_area(&self) -> f64 {
        3.0 * self.active_fraction / self.radius
    }

    /// The cross-field check (the per-field ranges are in [`crate::parameters`]).
    fn check_consistency(&self, which: &str) -> Result<(), ParamError> {
        check(&format!("{which}.c_init"), self.c_init, Range::open(0.0, self.c_max))
    }
}

/// Cell parameters: both electrodes plus the cell-level quantities [SPEC §4].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CellParams {
    pub anode: ElectrodeParams,
    pub cathode: ElectrodeParams,
    /// Electrode plate area A [m²] (0.057 m × 1.060692 m).
    pub area: f64,
    /// Electrolyte concentration c_e [mol/m³] (uniform: SPM).
    pub c_electrolyte: f64,
    /// Temperature T [K] (isothermal).
    pub temperature: f64,
    /// Contact (film) resistance R_f [Ω].
    pub contact_resistance: f64,
    /// Lower end of the voltage window [V].
    pub v_min: f64,
    /// Upper end of the voltage window [V].
    pub v_max: f64,
    /// Radial resolution M: number of finite-volume shells per particle.
    pub shells: usize,
}

impl Default for CellParams {
    fn default() -> Self {
        CellParams {
            anode: ElectrodeParams::RAMADASS_ANODE,
            cathode: ElectrodeParams::RAMADASS_CATHODE,
            area: 0.057 * 1.060692,
            c_electrolyte: 1000.0,
            temperature: 298.15,
            contact_resistance: 0.0,
            v_min: 2.8,
            v_max: 4.2,
            shells: 20,
        }
    }
}

impl CellParams {
    /// Check every cell parameter: its range ([`crate::parameters`]), then the cross-field
    /// constraints.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = crate::Params { battery: *self, ..Default::default() };
        crate::parameters::check_ranges_of(&p, "battery.")?;
        self.check_consistency()
    }

    /// The cross-field constraints: c_init < c_max in each electrode, v_max > v_min.
    pub fn check_consistency(&self) -> Result<(), ParamError> {
        self.anode.check_consistency("battery.anode")?;
        self.cathode.check_consistency("battery.cathode")?;
        check("battery.v_max", self.v_max, Range::open(self.v_min, f64::INFINITY))
    }
}

/// Anode (MCMB) open-circuit potential U_n(θ) [V] and dU_n/dθ [SPEC §4].
#[inline]
pub fn ocp_anode(theta: f64) -> (f64, f64) {
    let s = theta.sqrt();
    let inv = 1.0 / theta;
    let rs = s * inv; // θ^−½
    let e1 = (0.9 - 15.0 * theta).exp();
    let e2 = (0.4465 * theta - 0.4108).exp();
    let u =
        0.7222 + 0.1387 * theta + 0.029 * s - 0.0172 * inv + 0.0019 * inv * rs + 0.2808 * e1 - 0.7984 * e2;
    let du = 0.1387 + 0.0145 * rs + 0.0172 * inv * inv
        - 0.00285 * inv * inv * rs
        - 15.0 * 0.2808 * e1
        - 0.4465 * 0.7984 * e2;
    (u, du)
}

/// Cathode (LiCoO₂) open-circuit potential U_p(θ) [V] and dU_p/dθ, with y = 1.13θ [SPEC §4].
#[inline]
pub fn ocp_cathode(theta: f64) -> (f64, f64) {
    const N: [f64; 6] = [-4.656, 88.669, -401.119, 342.909, -462.471, 433.434];
    const D: [f64; 6] = [-1.0, 18.933, -79.532, 37.311, -73.083, 95.96];
    let y = 1.13 * theta;
    let z = y * y;
    // Horner in z = y² for the value and d/dz.
    let (mut n, mut dn, mut d, mut dd) = (N[5], 0.0, D[5], 0.0);
    for k in (0..5).rev() {
        dn = dn * z + n;
        n = n * z + N[k];
        dd = dd * z + d;
        d = d * z + D[k];
    }
    let rd = 1.0 / d;
    let u = n * rd;
    // dU/dθ = dU/dz · dz/dy · dy/dθ = (dn − u·dd)/d · 2y · 1.13
    let du = (dn - u * dd) * rd * (2.0 * 1.13) * y;
    (u, du)
}

/// asinh(x) and 1/√(1 + x²) (= d asinh/dx): ln(|x| + √(x²+1)) with a series near 0, where
/// the logarithm would lose relative accuracy. Cheaper than `f64::asinh` (no hypot, no log1p).
#[inline]
pub fn asinh_with_slope(x: f64) -> (f64, f64) {
    let a = x.abs();
    let r = (a * a + 1.0).sqrt();
    (asinh_of_abs(a, r).copysign(x), 1.0 / r)
}

/// asinh(a) for a = |x| ≥ 0 given r = √(1 + a²): ln(a + r), or its series below 10⁻³ where the
/// logarithm would lose relative accuracy.
#[inline(always)]
fn asinh_of_abs(a: f64, r: f64) -> f64 {
    if a < 1e-3 {
        let a2 = a * a;
        a * (1.0 - a2 * (1.0 / 6.0 - a2 * (3.0 / 40.0)))
    } else {
        (a + r).ln()
    }
}

/// The flux-independent part of the surface concentration from the two outer shells (the
/// quadratic through them and ∂c/∂r(R)): c_{M−1} + (c_{M−1} − c_{M−2})/8.
#[inline(always)]
fn surface_reconstruction(c: &[f64], m: usize) -> f64 {
    c[m - 1] + (c[m - 1] - c[m - 2]) / 8.0
}

/// asinh(x) (see [`asinh_with_slope`]).
#[inline]
pub fn asinh(x: f64) -> f64 {
    asinh_with_slope(x).0
}

/// One spherical particle discretised into `m` equal-width shells (finite volumes).
///
/// Shell `i` spans `[iΔ, (i+1)Δ]` with volume ∝ (i+1)³ − i³; the diffusive flux through the
/// face at `r = (i+1)Δ` is `−D (c_{i+1} − c_i)/Δ`, and the outer face carries the molar flux
/// `j/F` (outward positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    pub m: usize,
    /// Shell width Δ = R/M [m].
    pub delta: f64,
    pub diffusivity: f64,
    /// Coupling of shell i to shell i+1 [1/s].
    up: [f64; MAX_SHELLS],
    /// Coupling of shell i to shell i−1 [1/s].
    down: [f64; MAX_SHELLS],
    /// Outer-shell gain for the boundary flux j/F [1/m].
    boundary: f64,
    /// Normalised shell volumes ((i+1)³ − i³)/M³ (sum 1).
    weight: [f64; MAX_SHELLS],
}

impl Particle {
    pub fn new(radius: f64, diffusivity: f64, m: usize) -> Particle {
        let delta = radius / m as f64;
        let mut up = [0.0; MAX_SHELLS];
        let mut down = [0.0; MAX_SHELLS];
        let mut weight = [0.0; MAX_SHELLS];
        let m3 = (m * m * m) as f64;
        for i in 0..m {
            let fi = i as f64;
            let vol = (fi + 1.0).powi(3) - fi.powi(3);
            weight[i] = vol / m3;
            let k = 3.0 * diffusivity / (delta * delta * vol);
            if i + 1 < m {
                up[i] = k * (fi + 1.0).powi(2);
            }
            down[i] = k * fi * fi;
        }
        let fm = m as f64;
        let boundary = 3.0 * fm * fm / (delta * (fm.powi(3) - (fm - 1.0).powi(3)));
        Particle { m, delta, diffusivity, up, down, boundary, weight }
    }

    /// dc/dt of every shell for the outward molar flux density `flux` = j/F [mol/(m²·s)].
    #[inline]
    pub fn rate(&self, c: &[f64], flux: f64, out: &mut [f64]) {
        let m = self.m;
        let (c, out) = (&c[..m], &mut out[..m]);
        let (up, down) = (&self.up[..m], &self.down[..m]);
        out[0] = up[0] * (c[1] - c[0]);
        // Interior shells: the three-point stencil, written over zipped windows so it vectorises.
        let inner = &mut out[1..m - 1];
        for (k, o) in inner.iter_mut().enumerate() {
            let i = k + 1;
            *o = up[i] * (c[i + 1] - c[i]) - down[i] * (c[i] - c[i - 1]);
        }
        out[m - 1] = -down[m - 1] * (c[m - 1] - c[m - 2]) - self.boundary * flux;
    }

    /// The part of the surface concentration that does not depend on the flux:
    /// c_s = base + (3/8)·Δ·(−flux/D) (quadratic through the two outer shells and ∂c/∂r(R)).
    #[inline]
    pub fn surface_base(&self, c: &[f64]) -> f64 {
        surface_reconstruction(c, self.m)
    }

    /// dc_s/d(flux) [m·s]: the surface concentration's sensitivity to the boundary flux j/F.
    pub fn surface_per_flux(&self) -> f64 {
        -0.375 * self.delta / self.diffusivity
    }

    /// The largest decay rate |λ|max [1/s] of the discretised diffusion operator (its eigenvalues
    /// are real and ≤ 0: the operator is similar to a symmetric one), by power iteration.
    /// Explicit RK4 is stable for steps h ≤ 2.78/|λ|max.
    pub fn max_decay_rate(&self) -> f64 {
        let m = self.m;
        let mut v = [0.0; MAX_SHELLS];
        let mut w = [0.0; MAX_SHELLS];
        for (i, x) in v[..m].iter_mut().enumerate() {
            *x = if i % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + i as f64 / m as f64);
        }
        let mut lambda = 0.0;
        for _ in 0..2000 {
            self.rate(&v, 0.0, &mut w);
            let num: f64 = (0..m).map(|i| w[i] * w[i] * self.weight[i]).sum::<f64>().sqrt();
            let den: f64 = (0..m).map(|i| v[i] * v[i] * self.weight[i]).sum::<f64>().sqrt();
            let next = num / den;
            for i in 0..m {
                v[i] = -w[i] / num;
            }
            if (next - lambda).abs() <= 1e-12 * next {
                return next;
            }
            lambda = next;
        }
        lambda
    }

    /// Volume-averaged concentration c̄ [mol/m³].
    pub fn mean(&self, c: &[f64]) -> f64 {
        self.weight[..self.m].iter().zip(&c[..self.m]).map(|(w, c)| w * c).sum()
    }
}

/// Half-bandwidth of the one-step RK4 map of a particle (z⁴ of a tridiagonal z).
const BAND: usize = 4;
/// Zeros [`Rk4Map::advance`] needs on either side of a particle's shells (so that every row
/// reads the whole band without a copy or a clipped loop).
pub const SHELL_PAD: usize = BAND;
/// Number of diagonals of that map.
const DIAGS: usize = 2 * BAND + 1;
/// Outer shells that the surface reconstruction of an RK4 stage state depends on.
const TAIL: usize = 5;

/// One classical RK4 step of length `dt` of a particle's linear ODE `dc/dt = A c + b u(t)`
/// (A: the finite-volume diffusion operator, b: the boundary-flux gain per unit input, u: the
/// cell current at each stage), in closed form. With z = dt·A and the inputs u₁…u₄ at the four
/// stages, classical RK4 gives exactly
///
/// ```text
/// c_new = R(z) c + dt (P₁ b u₁ + P₂ b u₂ + P₃ b u₃ + P₄ b u₄)
/// R  = I + z + z²/2 + z³/6 + z⁴/24        P₁ = (I + z + z²/2 + z³/4)/6
/// P₂ = (2I + z + z²/2)/6   P₃ = (2I + z)/6   P₄ = I/6
/// ```
///
/// and the stage states `X₂ = (I + z/2) c + (dt/2) b u₁`,
/// `X₃ = (I + z/2 + z²/4) c + (dt/4) z b u₁ + (dt/2) b u₂`,
/// `X₄ = (I + z + z²/2 + z³/4) c + (dt/4) z² b u₁ + (dt/2) z b u₂ + dt b u₃`.
/// The algebraic power loop needs only each stage's surface concentration, a functional of the
/// outer five shells, so a step costs one banded (9-diagonal) product per particle instead of
/// four stencil passes and the stage vectors. The result is the same RK4 step (to round-off:
/// the operations are grouped differently), with the same stability limit. The map is stored
/// and applied as the increment `R − I` (and the stage functionals as increments on the
/// surface reconstruction), so round-off scales with the change over the step, as in the stage
/// form, and lithium stays conserved to round-off.
#[derive(Debug, Clone, PartialEq)]
pub struct Rk4Map {
    /// Step length [s].
    pub dt: f64,
    m: usize,
    /// The increment R(z) − I by diagonals: `r[k][i] = (R − I)(i, i + k − 4)`, zero outside
    /// the matrix.
    r: [[f64; MAX_SHELLS]; DIAGS],
    /// dt·P_j(z)·b for the stages j = 1…4 (nonzero on the outer four shells only).
    g: [[f64; MAX_SHELLS]; 4],
    /// Surface-base functionals of stages 2…4, as increments on the reconstruction s of the
    /// initial shells: base(X_k) = s·c + σ_k·c + Σ_{j<k} β_kj u_j.
    sigma: [[f64; MAX_SHELLS]; 3],
    beta: [[f64; 3]; 3],
    /// First shell where `g` or `sigma` can be nonzero.
    tail: usize,
}

impl Rk4Map {
    /// The map for step `dt` of `particle` with input gain `b_gain` on the outer shell
    /// (dc_{M−1}/dt gets `b_gain·u`).
    pub fn new(particle: &Particle, dt: f64, b_gain: f64) -> Rk4Map {
        let m = particle.m;
        // z = dt·A, tridiagonal: z(i, i−1) = lo[i], z(i, i) = di[i], z(i, i+1) = hi[i].
        let (mut lo, mut di, mut hi) = ([0.0; MAX_SHELLS], [0.0; MAX_SHELLS], [0.0; MAX_SHELLS]);
        for i in 0..m {
            lo[i] = dt * particle.down[i];
            hi[i] = dt * particle.up[i];
            di[i] = -(lo[i] + hi[i]);
        }
        let z_vec = |v: &[f64; MAX_SHELLS]| -> [f64; MAX_SHELLS] {
            let mut out = [0.0; MAX_SHELLS];
            for i in 0..m {
                let mut s = di[i] * v[i];
                if i > 0 {
                    s += lo[i] * v[i - 1];
                }
                if i + 1 < m {
                    s += hi[i] * v[i + 1];
                }
                out[i] = s;
            }
            out
        };
        // Row vector times z: (v z)[j] = Σ_i v[i] z(i, j).
        let vec_z = |v: &[f64; MAX_SHELLS]| -> [f64; MAX_SHELLS] {
            let mut out = [0.0; MAX_SHELLS];
            for j in 0..m {
                let mut s = v[j] * di[j];
                if j > 0 {
                    s += v[j - 1] * hi[j - 1];
                }
                if j + 1 < m {
                    s += v[j + 1] * lo[j + 1];
                }
                out[j] = s;
            }
            out
        };
        // R − I by Horner, B ← I + (z/q)·B for q = 4, 3, 2, then z·B, on rows of diagonals
        // (b[i][k] = B(i, i + k − BAND)).
        let mut b = [[0.0; DIAGS]; MAX_SHELLS];
        for row in b[..m].iter_mut() {
            row[BAND] = 1.0;
        }
        for q in [4.0, 3.0, 2.0, 1.0] {
            let mut next = [[0.0; DIAGS]; MAX_SHELLS];
            for (i, row) in next[..m].iter_mut().enumerate() {
                for (k, slot) in row.iter_mut().enumerate() {
                    let j = i as isize + k as isize - BAND as isize;
                    if j < 0 || j >= m as isize {
                        continue;
                    }
                    // (zB)(i, j) = Σ_{l = i−1..i+1} z(i, l) B(l, j)
                    let mut s = 0.0;
                    for (l, zil) in [(i as isize - 1, lo[i]), (i as isize, di[i]), (i as isize + 1, hi[i])] {
                        if l < 0 || l >= m as isize {
                            continue;
                        }
                        let kk = j - l + BAND as isize;
                        if (0..DIAGS as isize).contains(&kk) {
                            s += zil * b[l as usize][kk as usize];
                        }
                    }
                    *slot = s / q + if k == BAND && q > 1.0 { 1.0 } else { 0.0 };
                }
            }
            b = next;
        }
        let mut r = [[0.0; MAX_SHELLS]; DIAGS];
        for (i, row) in b[..m].iter().enumerate() {
            for k in 0..DIAGS {
                r[k][i] = row[k];
            }
        }
        // Input vectors.
        let mut bv = [0.0; MAX_SHELLS];
        bv[m - 1] = b_gain;
        let zb = z_vec(&bv);
        let z2b = z_vec(&zb);
        let z3b = z_vec(&z2b);
        let mut g = [[0.0; MAX_SHELLS]; 4];
        for i in 0..m {
            g[0][i] = dt * (bv[i] + zb[i] + 0.5 * z2b[i] + 0.25 * z3b[i]) / 6.0;
            g[1][i] = dt * (2.0 * bv[i] + zb[i] + 0.5 * z2b[i]) / 6.0;
            g[2][i] = dt * (2.0 * bv[i] + zb[i]) / 6.0;
            g[3][i] = dt * bv[i] / 6.0;
        }
        // Stage functionals from the surface reconstruction as a row vector,
        // s·c = (9/8)c_{M−1} − (1/8)c_{M−2} (see `surface_reconstruction`).
        let mut s = [0.0; MAX_SHELLS];
        s[m - 1] = 9.0 / 8.0;
        s[m - 2] = -1.0 / 8.0;
        let sz = vec_z(&s);
        let sz2 = vec_z(&sz);
        let sz3 = vec_z(&sz2);
        let mut sigma = [[0.0; MAX_SHELLS]; 3];
        for j in 0..m {
            sigma[0][j] = 0.5 * sz[j];
            sigma[1][j] = 0.5 * sz[j] + 0.25 * sz2[j];
            sigma[2][j] = sz[j] + 0.5 * sz2[j] + 0.25 * sz3[j];
        }
        let dot = |a: &[f64; MAX_SHELLS], b: &[f64; MAX_SHELLS]| -> f64 { (0..m).map(|i| a[i] * b[i]).sum() };
        let (sb, szb, sz2b) = (dot(&s, &bv), dot(&s, &zb), dot(&s, &z2b));
        let beta = [
            [0.5 * dt * sb, 0.0, 0.0],
            [0.25 * dt * szb, 0.5 * dt * sb, 0.0],
            [0.25 * dt * sz2b, 0.5 * dt * szb, dt * sb],
        ];
        Rk4Map { dt, m, r, g, sigma, beta, tail: m.saturating_sub(TAIL) }
    }

    /// The parts of the surface bases of RK4 stages 2…4 that the step's initial shells `c`
    /// fix (one pass over the outer shells).
    #[inline]
    pub fn stage_surfaces(&self, c: &[f64]) -> StageSurfaces {
        let (t, m) = (self.tail, self.m);
        let mut ds = [0.0; 3];
        for j in t..m {
            for (d, sig) in ds.iter_mut().zip(&self.sigma) {
                *d += sig[j] * c[j];
            }
        }
        StageSurfaces { base: surface_reconstruction(c, m), ds }
    }

    /// Surface base (see [`Particle::surface_base`]) of RK4 stage `k` ∈ {2, 3, 4} from the
    /// step's [`StageSurfaces`] and the inputs of the earlier stages.
    #[inline]
    pub fn stage_base(&self, k: usize, s: &StageSurfaces, u: &[f64; 3]) -> f64 {
        let beta = &self.beta[k - 2];
        s.base + (s.ds[k - 2] + beta[0] * u[0] + beta[1] * u[1] + beta[2] * u[2])
    }

    /// c_new = R c + dt Σ_j P_j b u_j, plus `shift` on every shell (a uniform source held over
    /// the step: A·1 = 0, so it adds dt·source exactly), written into `out` (M values).
    /// `padded` holds the shells with [`SHELL_PAD`] zeros on either side.
    #[inline]
    pub fn advance(&self, padded: &[f64], u: &[f64; 4], shift: f64, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above). Same operations in the same order
            // (no FMA): the result is bitwise that of the baseline path.
            return unsafe { self.advance_avx2(padded, u, shift, out) };
        }
        self.advance_in(padded, u, shift, out)
    }

    /// [`Rk4Map::advance`] compiled for AVX2 (wider vectors, the same arithmetic).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn advance_avx2(&self, padded: &[f64], u: &[f64; 4], shift: f64, out: &mut [f64]) {
        self.advance_in(padded, u, shift, out)
    }

    #[inline(always)]
    fn advance_in(&self, padded: &[f64], u: &[f64; 4], shift: f64, out: &mut [f64]) {
        let m = self.m;
        let (xp, out) = (&padded[..m + 2 * BAND], &mut out[..m]);
        debug_assert!(xp[..BAND].iter().chain(&xp[m + BAND..]).all(|&v| v == 0.0), "padding must be zero");
        // The increments (R − I)c in blocks of W rows, their sums held in registers (the map's
        // entries outside the matrix are zero, so the padding contributes nothing).
        const W: usize = 4;
        let mut i = 0;
        while i + W <= m {
            let mut acc = [0.0; W];
            for (k, r) in self.r.iter().enumerate() {
                let (r, x) = (&r[i..i + W], &xp[i + k..i + k + W]);
                for l in 0..W {
                    acc[l] += r[l] * x[l];
                }
            }
            out[i..i + W].copy_from_slice(&acc);
            i += W;
        }
        for (j, o) in out.iter_mut().enumerate().skip(i) {
            *o = self.r.iter().enumerate().fold(0.0, |acc, (k, r)| acc + r[j] * xp[j + k]);
        }
        // The inputs reach the outer four shells (z³b).
        let g = &self.g;
        let lo = m.saturating_sub(4);
        if let Ok(o) = <&mut [f64; 4]>::try_from(&mut out[lo..]) {
            let gs: [&[f64; 4]; 4] = std::array::from_fn(|j| g[j][lo..lo + 4].try_into().expect("4 rows"));
            for l in 0..4 {
                o[l] += gs[0][l] * u[0] + gs[1][l] * u[1] + gs[2][l] * u[2] + gs[3][l] * u[3];
            }
        } else {
            for (i, o) in out.iter_mut().enumerate() {
                *o += g[0][i] * u[0] + g[1][i] * u[1] + g[2][i] * u[2] + g[3][i] * u[3];
            }
        }
        for (o, c) in out.iter_mut().zip(&xp[BAND..BAND + m]) {
            *o = c + (*o + shift);
        }
    }
}

/// One electrode: the particle plus the layer constants that turn the cell current into flux.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElectrodeModel {
    pub params: ElectrodeParams,
    pub particle: Particle,
    /// dj/dI [1/m²]: j_n = +I/(a_n A L_n), j_p = −I/(a_p A L_p).
    pub j_per_amp: f64,
    /// dc_s/dI [mol/(m³·A)] through the boundary flux.
    pub cs_per_amp: f64,
    /// Its inverse dI/dc_s.
    pub amps_per_cs: f64,
    /// Active-material volume ε_s A L [m³] (stored lithium = volume · c̄).
    pub active_volume: f64,
    /// j_per_amp/(2 m_ref √c_e): x = j/(2 i₀) = I·x_per_amp/√(c_s (c_max − c_s)).
    x_per_amp: f64,
    /// 1/c_max (θ = c·inv_c_max).
    inv_c_max: f64,
    /// dθ/dI = cs_per_amp/c_max.
    theta_per_amp: f64,
}

impl ElectrodeModel {
    fn new(params: ElectrodeParams, area: f64, c_e: f64, m: usize, sign: f64) -> ElectrodeModel {
        let particle = Particle::new(params.radius, params.diffusivity, m);
        let j_per_amp = sign / (params.specific_area() * area * params.thickness);
        let cs_per_amp = particle.surface_per_flux() * j_per_amp / FARADAY;
        ElectrodeModel {
            params,
            particle,
            j_per_amp,
            cs_per_amp,
            amps_per_cs: 1.0 / cs_per_amp,
            active_volume: params.active_fraction * area * params.thickness,
            x_per_amp: j_per_amp / (2.0 * params.m_ref * c_e.sqrt()),
            inv_c_max: 1.0 / params.c_max,
            theta_per_amp: cs_per_amp / params.c_max,
        }
    }

    /// Boundary molar flux j/F [mol/(m²·s)] at cell current `i`.
    #[inline]
    pub fn flux(&self, i: f64) -> f64 {
        self.j_per_amp * i / FARADAY
    }

    /// Stored lithium [mol] of a concentration profile.
    pub fn lithium(&self, c: &[f64]) -> f64 {
        self.active_volume * self.particle.mean(c)
    }

    /// The RK4 step map of this electrode's particle for step `dt`, with the cell current [A]
    /// as its input (the outer shell's rate gets −(boundary gain)·j/F).
    pub fn step_map(&self, dt: f64) -> Rk4Map {
        Rk4Map::new(&self.particle, dt, -self.particle.boundary * self.j_per_amp / FARADAY)
    }
}

/// What a step's initial shells contribute to the surface bases of its RK4 stages 2…4: the
/// reconstruction `s·c` and the increments `σ_k·c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageSurfaces {
    base: f64,
    ds: [f64; 3],
}

/// The RK4 step maps of both electrodes for one step length.
#[derive(Debug, Clone, PartialEq)]
pub struct CellStep {
    pub anode: Rk4Map,
    pub cathode: Rk4Map,
}

impl CellStep {
    pub fn dt(&self) -> f64 {
        self.anode.dt
    }

    /// [`Rk4Map::stage_surfaces`] of both electrodes.
    #[inline]
    pub fn stage_surfaces(&self, n: &[f64], p: &[f64]) -> [StageSurfaces; 2] {
        [self.anode.stage_surfaces(n), self.cathode.stage_surfaces(p)]
    }

    /// Surface bases of both electrodes at RK4 stage `k` ∈ {2, 3, 4} (see [`Rk4Map::stage_base`]).
    #[inline]
    pub fn stage_bases(&self, k: usize, s: &[StageSurfaces; 2], currents: &[f64; 3]) -> (f64, f64) {
        (self.anode.stage_base(k, &s[0], currents), self.cathode.stage_base(k, &s[1], currents))
    }

    /// Advance both particles (shells padded by [`SHELL_PAD`] zeros) over the step with the
    /// stage currents `currents` and uniform shifts `(shift_n, shift_p)` (see
    /// [`Rk4Map::advance`]).
    #[inline]
    pub fn advance(
        &self,
        (n, p): (&[f64], &[f64]),
        currents: &[f64; 4],
        (shift_n, shift_p): (f64, f64),
        (out_n, out_p): (&mut [f64], &mut [f64]),
    ) {
        self.anode.advance(n, currents, shift_n, out_n);
        self.cathode.advance(p, currents, shift_p, out_p);
    }
}

/// Terminal voltage and its derivative with respect to the current at one operating point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VoltageEval {
    /// Terminal voltage V [V].
    pub v: f64,
    /// dV/dI [V/A] (through overpotentials, surface concentrations and R_f).
    pub dv_di: f64,
    /// Surface concentrations [mol/m³].
    pub cs_n: f64,
    pub cs_p: f64,
    /// Open-circuit voltage at the surface stoichiometries, U_p − U_n [V].
    pub ocv: f64,
}

/// The cell: two electrodes and the voltage equation
/// `V = U_p(θ_p) − U_n(θ_n) + η_p − η_n − R_f·I`, `η = (2RT/F)·asinh(j/(2 i₀))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub params: CellParams,
    pub anode: ElectrodeModel,
    pub cathode: ElectrodeModel,
    /// 2RT/F [V].
    thermal: f64,
    /// Per electrode (anode, cathode), side by side for the overpotentials: c_max,
    /// x_per_amp = j_per_amp/(2 m_ref √c_e) and dc_s/dI.
    c_max: [f64; 2],
    x_per_amp: [f64; 2],
    cs_per_amp: [f64; 2],
    sqrt_ce: f64,
    /// Anode stoichiometries at 0 % and 100 % state of charge (OCV = v_min, v_max along the
    /// cell's lithium-inventory line through the initial state).
    pub theta_n_empty: f64,
    pub theta_n_full: f64,
}

impl Cell {
    pub fn new(params: CellParams) -> Result<Cell, ParamError> {
        params.validate()?;
        let m = params.shells;
        let anode = ElectrodeModel::new(params.anode, params.area, params.c_electrolyte, m, 1.0);
        let cathode = ElectrodeModel::new(params.cathode, params.area, params.c_electrolyte, m, -1.0);
        let mut cell = Cell {
            params,
            anode,
            cathode,
            thermal: 2.0 * GAS_CONSTANT * params.temperature / FARADAY,
            c_max: [anode.params.c_max, cathode.params.c_max],
            x_per_amp: [anode.x_per_amp, cathode.x_per_amp],
            cs_per_amp: [anode.cs_per_amp, cathode.cs_per_amp],
            sqrt_ce: params.c_electrolyte.sqrt(),
            theta_n_empty: 0.0,
            theta_n_full: 1.0,
        };
        cell.theta_n_empty = cell.inventory_theta_at_ocv(params.v_min);
        cell.theta_n_full = cell.inventory_theta_at_ocv(params.v_max);
        Ok(cell)
    }

    /// The RK4 step maps of both particles for step `dt`.
    pub fn step_map(&self, dt: f64) -> CellStep {
        CellStep { anode: self.anode.step_map(dt), cathode: self.cathode.step_map(dt) }
    }

    /// The largest internal step [s] explicit RK4 takes stably for this cell's particles
    /// (2.7/|λ|max, a little inside RK4's real-axis limit 2.785).
    pub fn max_stable_step(&self) -> f64 {
        2.7 / self.anode.particle.max_decay_rate().max(self.cathode.particle.max_decay_rate())
    }

    /// Cathode stoichiometry on the lithium-inventory line through the initial state.
    pub fn inventory_theta_p(&self, theta_n: f64) -> f64 {
        let (a, c) = (&self.params.anode, &self.params.cathode);
        let cap_n = a.active_fraction * a.thickness * a.c_max;
        let cap_p = c.active_fraction * c.thickness * c.c_max;
        c.c_init / c.c_max + (a.c_init / a.c_max - theta_n) * cap_n / cap_p
    }

    /// Open-circuit voltage U_p − U_n at uniform stoichiometries.
    pub fn ocv(&self, theta_n: f64, theta_p: f64) -> f64 {
        ocp_cathode(theta_p).0 - ocp_anode(theta_n).0
    }

    /// θ_n where the OCV along the inventory line first reaches `v`, going outward from the
    /// initial state (down for v below the initial OCV, up for v above it). The fitted OCPs are
    /// not monotonic near the ends of their range, so the first crossing is the one that counts.
    /// Clamped to the valid range when there is none.
    fn inventory_theta_at_ocv(&self, v: f64) -> f64 {
        // θ_p = θ_p0 + (θ_n0 − θ_n)·r is linear in θ_n: the interval where both lie in (0, 1)
        // follows in closed form.
        let r = self.inventory_theta_p(0.0) - self.inventory_theta_p(1.0);
        let tp_at0 = self.inventory_theta_p(0.0);
        let eps = 1e-9_f64;
        let lo_valid = eps.max((tp_at0 - 1.0) / r + eps);
        let hi_valid = (1.0 - eps).min(tp_at0 / r - eps);
        let f = |tn: f64| self.ocv(tn, self.inventory_theta_p(tn)) - v;
        let t0 = self.params.anode.c_init / self.params.anode.c_max;
        let (end, dir) = if f(t0) > 0.0 { (lo_valid, -1.0) } else { (hi_valid, 1.0) };
        let sign0 = f(t0) > 0.0;
        let step = 1e-3;
        let mut a = t0;
        loop {
            let b = a + dir * step;
            if (b - end) * dir >= 0.0 {
                return end;
            }
            if (f(b) > 0.0) != sign0 {
                // Bracket [a, b] (in either order): bisect.
                let (mut x0, mut x1) = (a, b);
                while (x1 - x0).abs() > 1e-15 {
                    let mid = 0.5 * (x0 + x1);
                    if (f(mid) > 0.0) == sign0 {
                        x0 = mid
                    } else {
                        x1 = mid
                    }
                }
                return 0.5 * (x0 + x1);
            }
            a = b;
        }
    }

    /// Uniform initial concentrations of both particles, written into `n` and `p`.
    pub fn initial_state(&self, n: &mut [f64], p: &mut [f64]) {
        n[..self.params.shells].fill(self.params.anode.c_init);
        p[..self.params.shells].fill(self.params.cathode.c_init);
    }

    /// Concentration rates of both particles at cell current `i`.
    #[inline]
    pub fn rates(&self, n: &[f64], p: &[f64], i: f64, dn: &mut [f64], dp: &mut [f64]) {
        self.anode.particle.rate(n, self.anode.flux(i), dn);
        self.cathode.particle.rate(p, self.cathode.flux(i), dp);
    }

    /// Flux-independent parts of both surface concentrations for a state.
    #[inline]
    pub fn surface_bases(&self, n: &[f64], p: &[f64]) -> (f64, f64) {
        (self.anode.particle.surface_base(n), self.cathode.particle.surface_base(p))
    }

    /// Whether both surface stoichiometries stay inside (0, 1) at current `i`.
    #[inline]
    pub fn current_in_domain(&self, bases: (f64, f64), i: f64) -> bool {
        let cn = bases.0 + self.anode.cs_per_amp * i;
        let cp = bases.1 + self.cathode.cs_per_amp * i;
        cn > 0.0 && cn < self.params.anode.c_max && cp > 0.0 && cp < self.params.cathode.c_max
    }

    /// The open interval of currents for which both surface stoichiometries stay in (0, 1).
    #[inline]
    pub fn current_domain(&self, bases: (f64, f64)) -> (f64, f64) {
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        for (base, e) in [(bases.0, &self.anode), (bases.1, &self.cathode)] {
            // base + k·I ∈ (0, cmax)
            let (a, b) = (-base * e.amps_per_cs, (e.params.c_max - base) * e.amps_per_cs);
            let (l, h) = if e.cs_per_amp > 0.0 { (a, b) } else { (b, a) };
            lo = lo.max(l);
            hi = hi.min(h);
        }
        (lo, hi)
    }

    /// Terminal voltage and dV/dI at current `i` for surface bases `bases`.
    /// Returns the offending electrode and stoichiometry when one leaves (0, 1).
    #[inline]
    pub fn voltage(&self, bases: (f64, f64), i: f64) -> Result<VoltageEval, (Electrode, f64)> {
        let (a, c) = (&self.anode, &self.cathode);
        let cs_n = bases.0 + a.cs_per_amp * i;
        let cs_p = bases.1 + c.cs_per_amp * i;
        let th_n = cs_n * a.inv_c_max;
        let th_p = cs_p * c.inv_c_max;
        if !(th_n > 0.0 && th_n < 1.0) {
            return Err((Electrode::Anode, th_n));
        }
        if !(th_p > 0.0 && th_p < 1.0) {
            return Err((Electrode::Cathode, th_p));
        }
        let (un, dun) = ocp_anode(th_n);
        let (up, dup) = ocp_cathode(th_p);
        let ([eta_n, eta_p], [deta_n, deta_p]) = self.overpotentials([cs_n, cs_p], i);
        let rf = self.params.contact_resistance;
        let v = up - un + eta_p - eta_n - rf * i;
        let dv_di = dup * c.theta_per_amp - dun * a.theta_per_amp + deta_p - deta_n - rf;
        Ok(VoltageEval { v, dv_di, cs_n, cs_p, ocv: up - un })
    }

    /// Butler–Volmer overpotentials η = (2RT/F) asinh(j/(2 i₀)) of both electrodes (anode,
    /// cathode) at surface concentrations `cs` and their derivatives dη/dI. The two electrodes
    /// go through the same operations side by side (two-lane vector arithmetic).
    #[inline]
    fn overpotentials(&self, cs: [f64; 2], i: f64) -> ([f64; 2], [f64; 2]) {
        let (cmax, xpa, cpa) = (self.c_max, self.x_per_amp, self.cs_per_amp);
        let lanes = |f: &dyn Fn(usize) -> f64| [f(0), f(1)];
        let prod = lanes(&|l| cs[l] * (cmax[l] - cs[l]));
        // x = j/(2 i₀) = k/√prod with i₀ = m_ref √c_e √(cs (cmax − cs)); √(1 + x²) is
        // √(prod + k²)/√prod, so both square roots start from prod at once.
        let k = lanes(&|l| xpa[l] * i);
        let sq = lanes(&|l| prod[l].sqrt());
        let q = lanes(&|l| (prod[l] + k[l] * k[l]).sqrt());
        let inv_sq = lanes(&|l| 1.0 / sq[l]);
        let x = lanes(&|l| k[l] * inv_sq[l]);
        let r = lanes(&|l| q[l] * inv_sq[l]);
        let eta = lanes(&|l| self.thermal * asinh_of_abs(x[l].abs(), r[l]).copysign(x[l]));
        // d asinh/dx = 1/√(1 + x²) = √prod/q. dx/dI = x/I − x·(di₀/dI)/i₀ with
        // di₀/dcs = i₀ (cmax − 2cs)/(2 prod); written so that I = 0 needs no division by I.
        let dx = lanes(&|l| {
            xpa[l] * inv_sq[l] - x[l] * (cmax[l] - 2.0 * cs[l]) * 0.5 * inv_sq[l] * inv_sq[l] * cpa[l]
        });
        let slope = lanes(&|l| sq[l] / q[l]);
        (eta, lanes(&|l| self.thermal * dx[l] * slope[l]))
    }

    /// [`Cell::voltage`]'s value with both surface stoichiometries clamped into
    /// [θ_clamp, 1 − θ_clamp]: for an observer, whose estimate may be driven to the edge of the
    /// range by a biased sensor (a real BMS clamps its estimates the same way).
    #[inline]
    pub fn voltage_value_clamped(&self, bases: (f64, f64), i: f64) -> f64 {
        let (a, c) = (&self.anode, &self.cathode);
        let clamp =
            |cs: f64, cmax: f64| cs.clamp(OBSERVER_THETA_CLAMP * cmax, (1.0 - OBSERVER_THETA_CLAMP) * cmax);
        let cs_n = clamp(bases.0 + a.cs_per_amp * i, a.params.c_max);
        let cs_p = clamp(bases.1 + c.cs_per_amp * i, c.params.c_max);
        let un = ocp_anode(cs_n / a.params.c_max).0;
        let up = ocp_cathode(cs_p / c.params.c_max).0;
        let [eta_n, eta_p] = self.overpotentials([cs_n, cs_p], i).0;
        up - un + eta_p - eta_n - self.params.contact_resistance * i
    }

    /// Clamp every shell of an observer's particles into [θ_clamp, 1 − θ_clamp]·c_max.
    pub fn clamp_observer(&self, n: &mut [f64], p: &mut [f64]) {
        let m = self.params.shells;
        for (c, cmax) in [(&mut n[..m], self.anode.params.c_max), (&mut p[..m], self.cathode.params.c_max)] {
            for v in c.iter_mut() {
                *v = v.clamp(OBSERVER_THETA_CLAMP * cmax, (1.0 - OBSERVER_THETA_CLAMP) * cmax);
            }
        }
    }

    /// State of charge from the anode's mean stoichiometry on the [θ_n,0%, θ_n,100%] window.
    pub fn soc(&self, n: &[f64]) -> f64 {
        let th = self.anode.particle.mean(n) / self.params.anode.c_max;
        (th - self.theta_n_empty) / (self.theta_n_full - self.theta_n_empty)
    }

    /// Check the terminal voltage against the window.
    pub fn check_window(&self, time: f64, v: f64) -> Result<(), ModelError> {
        if v < self.params.v_min || v > self.params.v_max {
            Err(ModelError::VoltageWindow {
                time,
                voltage: v,
                v_min: self.params.v_min,
                v_max: self.params.v_max,
            })
        } else {
            Ok(())
        }
    }
}

/// A piecewise-linear current-vs-time profile [A] (> 0 discharge), e.g. from a cell test.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentProfile {
    pub time: Vec<f64>,
    pub current: Vec<f64>,
}

/// Why a current profile file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}:{line}: {message}")]
pub struct ProfileError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

impl CurrentProfile {
    /// A constant current from t = 0 on.
    pub fn constant(i: f64) -> CurrentProfile {
        CurrentProfile { time: vec![0.0], current: vec![i] }
    }

    /// Parse CSV text with a header naming a time column (`time`, `time_s`, `t`) and a
    /// current column (`current`, `current_a`, `i`, `I`), in either order; extra columns are
    /// ignored. Time starts at ≥ 0 and does not decrease; a time stamp given twice is an
    /// instantaneous step (the value before, then after it — PyBaMM's drive cycles, FMPy's
    /// input signals), a third row at that time is an error.
    pub fn parse(text: &str, path: &str) -> Result<CurrentProfile, ProfileError> {
        let err = |line: usize, message: String| ProfileError { path: path.into(), line, message };
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (hl, header) =
            lines.next().ok_or_else(|| err(1, "empty file: expected a header `time,current`".into()))?;
        let cols: Vec<String> =
            header.split(',').map(|c| c.trim().trim_matches('"').to_ascii_lowercase()).collect();
        let find = |names: &[&str]| cols.iter().position(|c| names.contains(&c.as_str()));
        let ti = find(&["time", "time_s", "t"]);
        let ii = find(&["current", "current_a", "i"]);
        let (Some(ti), Some(ii)) = (ti, ii) else {
            return Err(err(hl + 1, format!("header `{header}` must name a time column (time, time_s, t) and a current column (current, current_a, i)")));
        };
        let mut p = CurrentProfile { time: vec![], current: vec![] };
        for (ln, l) in lines {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            let get = |k: usize, what: &str| -> Result<f64, ProfileError> {
                let s = f.get(k).ok_or_else(|| err(ln + 1, format!("missing {what} column")))?;
                let v: f64 = s.parse().map_err(|_| err(ln + 1, format!("{what} `{s}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(ln + 1, format!("{what} `{s}` is not finite")));
                }
                Ok(v)
            };
            let t = get(ti, "time")?;
            let i = get(ii, "current")?;
            if let Some(&prev) = p.time.last() {
                let n = p.time.len();
                if t < prev {
                    return Err(err(
                        ln + 1,
                        format!("time {t} is before the previous time {prev} (time must not decrease)"),
                    ));
                }
                if t == prev && n >= 2 && p.time[n - 2] == t {
                    return Err(err(
                        ln + 1,
                        format!(
                            "time {t} appears a third time (a repeated time is one step: the value before, then after)"
                        ),
                    ));
                }
            } else if t < 0.0 {
                return Err(err(ln + 1, format!("time {t} must be >= 0")));
            }
            p.time.push(t);
            p.current.push(i);
        }
        if p.time.is_empty() {
            return Err(err(hl + 1, "no data rows after the header".into()));
        }
        Ok(p)
    }

    /// Index of the piece containing t (the last breakpoint ≤ t).
    fn piece(&self, t: f64) -> usize {
        self.time.partition_point(|&x| x <= t + 1e-12).saturating_sub(1)
    }

    /// Current at t: linear between samples, held before the first and after the last.
    pub fn at(&self, t: f64) -> f64 {
        self.on_piece(self.piece(t), t)
    }

    fn on_piece(&self, k: usize, t: f64) -> f64 {
        let n = self.time.len();
        if n == 1 || t <= self.time[0] {
            return self.current[0];
        }
        if k + 1 >= n {
            return self.current[n - 1];
        }
        let (t0, t1) = (self.time[k], self.time[k + 1]);
        let (i0, i1) = (self.current[k], self.current[k + 1]);
        i0 + (i1 - i0) * (t - t0) / (t1 - t0)
    }

    /// The next breakpoint strictly after t (or +inf).
    fn next_break(&self, t: f64) -> f64 {
        let k = self.time.partition_point(|&x| x <= t + 1e-12);
        self.time.get(k).copied().unwrap_or(f64::INFINITY)
    }

    /// Last sample time.
    pub fn end(&self) -> f64 {
        *self.time.last().unwrap_or(&0.0)
    }
}

/// One sample of a standalone cell run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CellSample {
    pub time: f64,
    pub current: f64,
    pub voltage: f64,
    pub cs_anode: f64,
    pub cs_cathode: f64,
    pub soc: f64,
}

/// How a standalone cell run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellRunEnd {
    /// Reached the requested end time.
    Completed { time: f64 },
    /// The terminal voltage reached v_min (discharge) or v_max (charge); `time` located to 1e-6 s.
    CutOff { time: f64, voltage: f64 },
}

/// The cell driven by a current profile, integrated by RK4 with steps split at the
/// profile's breakpoints (the cell alone, as people validate SPMs against cell data).
#[derive(Debug, Clone)]
pub struct CellRun {
    pub cell: Cell,
    pub t: f64,
    /// Anode shells, cathode shells, then ∫I dt.
    x: Vec<f64>,
}

impl CellRun {
    pub fn new(cell: Cell) -> CellRun {
        let m = cell.params.shells;
        let mut x = vec![0.0; 2 * m + 1];
        let (n, p) = x.split_at_mut(m);
        cell.initial_state(n, &mut p[..m]);
        CellRun { cell, t: 0.0, x }
    }

    pub fn anode(&self) -> &[f64] {
        &self.x[..self.cell.params.shells]
    }
    pub fn cathode(&self) -> &[f64] {
        let m = self.cell.params.shells;
        &self.x[m..2 * m]
    }
    /// ∫ I dt [C] by the same quadrature as the concentrations.
    pub fn charge(&self) -> f64 {
        self.x[2 * self.cell.params.shells]
    }
    /// Lithium stored in (anode, cathode) [mol].
    pub fn lithium(&self) -> (f64, f64) {
        (self.cell.anode.lithium(self.anode()), self.cell.cathode.lithium(self.cathode()))
    }

    /// Voltage and surface values at the current state for current `i`.
    pub fn sample(&self, i: f64) -> Result<CellSample, ModelError> {
        let bases = self.cell.surface_bases(self.anode(), self.cathode());
        let ev = self.cell.voltage(bases, i).map_err(|(electrode, theta)| ModelError::Stoichiometry {
            time: self.t,
            electrode,
            theta,
        })?;
        Ok(CellSample {
            time: self.t,
            current: i,
            voltage: ev.v,
            cs_anode: ev.cs_n,
            cs_cathode: ev.cs_p,
            soc: self.cell.soc(self.anode()),
        })
    }

    fn deriv(&self, x: &[f64], i: f64, dx: &mut [f64]) {
        let m = self.cell.params.shells;
        let (n, rest) = x.split_at(m);
        let (dn, drest) = dx.split_at_mut(m);
        let (dp, dq) = drest.split_at_mut(m);
        self.cell.rates(n, &rest[..m], i, dn, dp);
        dq[0] = i;
    }

    fn rk4(&self, x0: &[f64], t: f64, h: f64, prof: &CurrentProfile, k: usize) -> Vec<f64> {
        let n = x0.len();
        let mut k1 = vec![0.0; n];
        let mut k2 = vec![0.0; n];
        let mut k3 = vec![0.0; n];
        let mut k4 = vec![0.0; n];
        let mut xs = vec![0.0; n];
        self.deriv(x0, prof.on_piece(k, t), &mut k1);
        xs.iter_mut().zip(x0).zip(&k1).for_each(|((s, x), d)| *s = x + 0.5 * h * d);
        self.deriv(&xs, prof.on_piece(k, t + 0.5 * h), &mut k2);
        xs.iter_mut().zip(x0).zip(&k2).for_each(|((s, x), d)| *s = x + 0.5 * h * d);
        self.deriv(&xs, prof.on_piece(k, t + 0.5 * h), &mut k3);
        xs.iter_mut().zip(x0).zip(&k3).for_each(|((s, x), d)| *s = x + h * d);
        self.deriv(&xs, prof.on_piece(k, t + h), &mut k4);
        (0..n).map(|j| x0[j] + h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])).collect()
    }

    /// Run to `t_end` with internal step `dt`, calling `sink` at t = 0 and after every
    /// `output_every`-th step; stop at the voltage window (the cut-off) if `cutoff`.
    pub fn run(
        &mut self,
        prof: &CurrentProfile,
        t_end: f64,
        dt: f64,
        output_every: usize,
        cutoff: bool,
        mut sink: impl FnMut(&CellSample),
    ) -> Result<CellRunEnd, ModelError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModelError::BadStep { dt });
        }
        let (v_min, v_max) = (self.cell.params.v_min, self.cell.params.v_max);
        // Explicit RK4 on the diffusion operator: never exceed the stability limit.
        let dt = dt.min(self.cell.max_stable_step());
        sink(&self.sample(prof.at(self.t))?);
        let mut steps = 0usize;
        while t_end - self.t > 1e-12 * (1.0 + t_end.abs()) {
            let k = prof.piece(self.t);
            let t_next = (self.t + dt).min(prof.next_break(self.t)).min(t_end);
            let h = t_next - self.t;
            let x1 = self.rk4(&self.x, self.t, h, prof, k);
            let trial = CellRun { cell: self.cell, t: t_next, x: x1 };
            let s1 = trial.sample(prof.on_piece(k, t_next));
            let crossed = match &s1 {
                Ok(s) => cutoff && (s.voltage < v_min || s.voltage > v_max),
                Err(_) => cutoff,
            };
            if crossed {
                // Locate the crossing by bisection on the step length.
                let target =
                    if s1.as_ref().map(|s| s.voltage > v_max).unwrap_or(false) { v_max } else { v_min };
                let (mut lo, mut hi) = (0.0, h);
                while hi - lo > 1e-7 {
                    let mid = 0.5 * (lo + hi);
                    let xm = self.rk4(&self.x, self.t, mid, prof, k);
                    let probe = CellRun { cell: self.cell, t: self.t + mid, x: xm };
                    let outside = match probe.sample(prof.on_piece(k, self.t + mid)) {
                        Ok(s) => {
                            (s.voltage < v_min && target == v_min) || (s.voltage > v_max && target == v_max)
                        }
                        Err(_) => true,
                    };
                    if outside {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                self.x = self.rk4(&self.x, self.t, lo, prof, k);
                self.t += lo;
                let s = self.sample(prof.on_piece(k, self.t))?;
                sink(&s);
                return Ok(CellRunEnd::CutOff { time: self.t, voltage: s.voltage });
            }
            let s1 = s1?;
            self.x = trial.x;
            self.t = t_next;
            steps += 1;
            if output_every > 0 && steps.is_multiple_of(output_every) {
                sink(&s1);
            }
        }
        Ok(CellRunEnd::Completed { time: self.t })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispatched kernel (AVX2 where the CPU has it) and the baseline build give the same
    /// bits, so results do not depend on the machine the FMU runs on.
    #[test]
    fn rk4_map_paths_agree_bitwise() {
        for m in [3, 4, 7, 20, 33, 64] {
            let cell = Cell::new(CellParams { shells: m, ..Default::default() }).unwrap();
            let map = cell.anode.step_map(0.7 * cell.max_stable_step());
            let mut padded = vec![0.0; m + 2 * SHELL_PAD];
            for (i, v) in padded[SHELL_PAD..SHELL_PAD + m].iter_mut().enumerate() {
                *v = 1.0e4 + 37.0 * ((i * 13 % 7) as f64) - 0.5 * i as f64;
            }
            let u = [2.0, -3.5, 7.25, 0.125];
            let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
            map.advance(&padded, &u, 0.3, &mut a);
            map.advance_in(&padded, &u, 0.3, &mut b);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "M = {m}");
        }
    }
}
