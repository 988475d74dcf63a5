//! The finite-volume spherical particle: shell couplings, rates, surface reconstruction.

use super::params::MAX_SHELLS;

/// The flux-independent part of the surface concentration from the two outer shells (the
/// quadratic through them and ∂c/∂r(R)): c_{M−1} + (c_{M−1} − c_{M−2})/8.
#[inline(always)]
pub(super) fn surface_reconstruction(c: &[f64], m: usize) -> f64 {
    c[m - 1] + (c[m - 1] - c[m - 2]) / 8.0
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
    pub(super) up: [f64; MAX_SHELLS],
    /// Coupling of shell i to shell i−1 [1/s].
    pub(super) down: [f64; MAX_SHELLS],
    /// Outer-shell gain for the boundary flux j/F [1/m].
    pub(super) boundary: f64,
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

    /// |λ|max of the particle of `m` shells with D = 1 and Δ = 1: the discrete operator scales
    /// as D/Δ², so any particle's is `unit_max_decay_rate(m)·D/Δ²` (κ_M ≈ 4.12), a form that
    /// cannot overflow where D/Δ² does.
    pub fn unit_max_decay_rate(m: usize) -> f64 {
        Particle::new(m as f64, 1.0, m).max_decay_rate()
    }

    /// Volume-averaged concentration c̄ [mol/m³].
    pub fn mean(&self, c: &[f64]) -> f64 {
        self.weight[..self.m].iter().zip(&c[..self.m]).map(|(w, c)| w * c).sum()
    }
}
