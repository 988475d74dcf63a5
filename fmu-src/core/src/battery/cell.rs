//! The cell: both electrodes' models, construction, the lithium-inventory line and state of
//! charge, initial state, rates, and the observer's clamp.

use super::ocp::{ocp_anode, ocp_cathode};
use super::params::{
    CellParams, ElectrodeParams, FARADAY, GAS_CONSTANT, OBSERVER_THETA_CLAMP, PARTICLE_STEP_MARGIN,
};
use super::particle::Particle;
use super::rk4_map::{CellStep, Rk4Map};
use crate::error::{round_sig, sig4, ModelError, ParamError, Remedy, StiffnessError};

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
    pub(super) x_per_amp: f64,
    /// 1/c_max (θ = c·inv_c_max).
    pub(super) inv_c_max: f64,
    /// dθ/dI = cs_per_amp/c_max.
    pub(super) theta_per_amp: f64,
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

/// The cell: two electrodes and the voltage equation
/// `V = U_p(θ_p) − U_n(θ_n) + η_p − η_n − R_f·I`, `η = (2RT/F)·asinh(j/(2 i₀))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub params: CellParams,
    pub anode: ElectrodeModel,
    pub cathode: ElectrodeModel,
    /// 2RT/F [V].
    pub(super) thermal: f64,
    /// Per electrode (anode, cathode), side by side for the overpotentials: c_max,
    /// x_per_amp = j_per_amp/(2 m_ref √c_e) and dc_s/dI.
    pub(super) c_max: [f64; 2],
    pub(super) x_per_amp: [f64; 2],
    pub(super) cs_per_amp: [f64; 2],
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
            theta_n_empty: 0.0,
            theta_n_full: 1.0,
        };
        cell.theta_n_empty = cell.inventory_theta_at_ocv(params.v_min);
        cell.theta_n_full = cell.inventory_theta_at_ocv(params.v_max);
        Ok(cell)
    }

    /// Check both particles' diffusion against RK4 with step `h` (SPEC §9): `h·|λ|max ≤ 2.7`.
    /// The message names the diffusivity, its bound and, when one of at least `min_step`
    /// exists, the longest stable step.
    pub fn check_particles(&self, h: f64, min_step: f64) -> Result<(), StiffnessError> {
        let p = &self.params;
        let m = p.shells;
        let electrodes = [
            ("anode", &p.anode, "battery.anode.diffusivity", "battery.anode.radius"),
            ("cathode", &p.cathode, "battery.cathode.diffusivity", "battery.cathode.radius"),
        ];
        for (which, e, diffusivity, radius) in electrodes {
            let h_max = e.max_stable_step(m);
            if h <= h_max {
                continue;
            }
            let delta = e.radius / m as f64;
            let rate = Particle::unit_max_decay_rate(m) * (e.diffusivity / delta / delta);
            let detail = if h_max < min_step {
                format!(
                    "its fastest diffusion mode decays at {} 1/s, which needs h ≤ {} s, shorter \
                     than any allowed internal step (≥ {min_step:?} s)",
                    sig4(rate),
                    sig4(h_max)
                )
            } else {
                format!(
                    "its fastest diffusion mode decays at {} 1/s: h·|λ|max = {} > {PARTICLE_STEP_MARGIN}",
                    sig4(rate),
                    sig4(h * rate)
                )
            };
            let d_max = round_sig(e.max_stable_diffusivity(m, h), false);
            let mut remedies = vec![Remedy::at_most(diffusivity, d_max, "m2/s")];
            remedies.extend(Remedy::internal_step(h_max, min_step, f64::INFINITY));
            return Err(StiffnessError {
                subsystem: if which == "anode" {
                    "anode particle's diffusion"
                } else {
                    "cathode particle's diffusion"
                },
                parameters: vec![
                    (diffusivity, e.diffusivity, "m2/s"),
                    (radius, e.radius, "m"),
                    ("battery.shells", m as f64, ""),
                ],
                internal_step: h,
                method: "RK4",
                detail,
                remedies,
            });
        }
        Ok(())
    }

    /// The RK4 step maps of both particles for step `dt`.
    pub fn step_map(&self, dt: f64) -> CellStep {
        CellStep { anode: self.anode.step_map(dt), cathode: self.cathode.step_map(dt) }
    }

    /// The largest internal step [s] explicit RK4 takes stably for this cell's particles
    /// (2.7/|λ|max, a little inside RK4's real-axis limit 2.785; never overflows).
    pub fn max_stable_step(&self) -> f64 {
        let m = self.params.shells;
        self.params.anode.max_stable_step(m).min(self.params.cathode.max_stable_step(m))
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
