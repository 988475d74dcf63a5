//! Cell and electrode parameters with their ranges, and the physical constants.

use crate::error::{check, ParamError, Range};
use serde::{Deserialize, Serialize};

/// Faraday constant F [C/mol].
pub const FARADAY: f64 = 96485.33;
/// Gas constant R [J/(mol·K)].
pub const GAS_CONSTANT: f64 = 8.314;
/// Largest radial resolution `M` the fixed-size state can hold.
pub const MAX_SHELLS: usize = 64;
/// How close to 0 or 1 an observer's stoichiometry may get before it is clamped.
pub const OBSERVER_THETA_CLAMP: f64 = 1e-4;
/// `h·|λ|max` RK4 may take on a particle's diffusion: a little inside RK4's real-axis stability
/// limit 2.785 (the operator's eigenvalues are real).
pub const PARTICLE_STEP_MARGIN: f64 = 2.7;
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

    /// The largest internal step [s] RK4 takes stably on this particle with `m` shells,
    /// `2.7·Δ²/(κ_M·D)` (Δ = R/M; [`super::Particle::unit_max_decay_rate`]).
    pub fn max_stable_step(&self, m: usize) -> f64 {
        let delta = self.radius / m as f64;
        PARTICLE_STEP_MARGIN / super::Particle::unit_max_decay_rate(m) * delta / self.diffusivity * delta
    }

    /// The largest diffusivity [m²/s] RK4 with step `h` takes stably with `m` shells.
    pub fn max_stable_diffusivity(&self, m: usize, h: f64) -> f64 {
        let delta = self.radius / m as f64;
        PARTICLE_STEP_MARGIN / super::Particle::unit_max_decay_rate(m) * delta / h * delta
    }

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
