//! The closed-form RK4 step of a particle (a fixed banded matrix map, with its AVX2 path) and
//! the maps of both electrodes for one step length. `README.md` derives it.

use super::params::MAX_SHELLS;
use super::particle::{surface_reconstruction, Particle};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::battery::{Cell, CellParams};

    /// The AVX2 kernel and the baseline build give the same bits, so results do not depend on
    /// the machine the FMU runs on. Says so, and checks nothing, where the CPU lacks AVX2.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn rk4_map_paths_agree_bitwise() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("skipped: no AVX2 on this CPU");
            return;
        }
        for m in [3, 4, 7, 20, 33, 64] {
            let cell = Cell::new(CellParams { shells: m, ..Default::default() }).unwrap();
            let map = cell.anode.step_map(0.7 * cell.max_stable_step());
            let mut padded = vec![0.0; m + 2 * SHELL_PAD];
            for (i, v) in padded[SHELL_PAD..SHELL_PAD + m].iter_mut().enumerate() {
                *v = 1.0e4 + 37.0 * ((i * 13 % 7) as f64) - 0.5 * i as f64;
            }
            let u = [2.0, -3.5, 7.25, 0.125];
            let (mut a, mut b, mut c) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
            // SAFETY: the CPU has AVX2 (checked above).
            unsafe { map.advance_avx2(&padded, &u, 0.3, &mut a) };
            map.advance_in(&padded, &u, 0.3, &mut b);
            map.advance(&padded, &u, 0.3, &mut c);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "M = {m}: AVX2 vs baseline");
            assert_eq!(bits(&c), bits(&b), "M = {m}: dispatched vs baseline");
        }
    }

    #[cfg(not(target_arch = "x86_64"))]
    #[test]
    fn rk4_map_paths_agree_bitwise() {
        eprintln!("skipped: no AVX2 on this CPU");
    }
}
