//! The cell's terminal voltage: surface concentrations, Butler–Volmer overpotentials, the
//! current domain that keeps the stoichiometries in (0, 1), and the observer's clamped value.

use super::cell::Cell;
use super::ocp::{ocp_anode, ocp_cathode};
use super::params::OBSERVER_THETA_CLAMP;
use crate::error::Electrode;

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

/// asinh(a) for a = |x| ≥ 0 given r = √(1 + a²): ln(a + r), or its series below 10⁻³ where the
/// logarithm would lose relative accuracy. Cheaper than `f64::asinh` (no hypot, no log1p), and
/// the overpotentials already have r.
#[inline(always)]
fn asinh_of_abs(a: f64, r: f64) -> f64 {
    if a < 1e-3 {
        let a2 = a * a;
        a * (1.0 - a2 * (1.0 / 6.0 - a2 * (3.0 / 40.0)))
    } else {
        (a + r).ln()
    }
}

impl Cell {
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
}
