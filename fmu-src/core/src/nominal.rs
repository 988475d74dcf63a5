//! The defender's nominal model [SPEC §6]: the plant parameters the detection and defence layer
//! *assumes* — the motion estimator and its residual gain, the model-based baseline, the learned
//! policies' base, the battery observer and the oracle read these, never the plant's.
//!
//! A real defender is designed for a nominal vehicle and cell: load changes the powertrain's
//! lag and the power path's gain, the cell ages (active material is lost, the film resistance
//! grows) and its temperature drifts while the BMS model stays nominal. The defaults are the
//! plant's default values, so a default run is the exact-model case (bitwise as before the
//! split), and changing a plant parameter alone (say `vehicle.tau`) creates a plant–model
//! mismatch. [`NominalParams::of_plant`] gives the defender an exact model of a given plant.
//!
//! What each field changes (the plant is untouched):
//! - `tau`: the estimator's matrices A, B (SPEC §6), λ = 1/τ_nom when `residual.lambda` = 0, and
//!   the residual's DC gain g = 1/(λ·τ_nom) the baseline divides by.
//! - `kappa`: the u/P gain the oracle converts the current attack with (−(V/κ_nom)·ΔI).
//! - `anode_active_fraction`, `cathode_active_fraction`: the observer cell's active material
//!   (its particles' flux per ampere and its overpotentials), i.e. the capacity it assumes.
//! - `contact_resistance`, `temperature`: the observer cell's film resistance and its
//!   temperature (overpotentials' 2RT/F).

use crate::battery::CellParams;
use crate::bms::BmsParams;
use crate::vehicle::VehicleParams;
use crate::Params;
use serde::{Deserialize, Serialize};

/// The defender's nominal model of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NominalParams {
    /// Powertrain lag τ the estimator assumes [s].
    pub tau: f64,
    /// u/P converter gain κ the oracle assumes [W·s²/m].
    pub kappa: f64,
    /// Anode active volume fraction ε_s,n of the observer's cell [-].
    pub anode_active_fraction: f64,
    /// Cathode active volume fraction ε_s,p of the observer's cell [-].
    pub cathode_active_fraction: f64,
    /// Film resistance R_f of the observer's cell [Ω].
    pub contact_resistance: f64,
    /// Temperature of the observer's cell [K].
    pub temperature: f64,
}

impl Default for NominalParams {
    /// The plant's default values: a defender designed for the default plant.
    fn default() -> Self {
        let cell = CellParams::default();
        NominalParams {
            tau: VehicleParams::default().tau,
            kappa: BmsParams::default().kappa,
            anode_active_fraction: cell.anode.active_fraction,
            cathode_active_fraction: cell.cathode.active_fraction,
            contact_resistance: cell.contact_resistance,
            temperature: cell.temperature,
        }
    }
}

impl NominalParams {
    /// The exact model of plant `p`: every nominal value equal to the plant's.
    pub fn of_plant(p: &Params) -> NominalParams {
        NominalParams {
            tau: p.vehicle.tau,
            kappa: p.bms.kappa,
            anode_active_fraction: p.battery.anode.active_fraction,
            cathode_active_fraction: p.battery.cathode.active_fraction,
            contact_resistance: p.battery.contact_resistance,
            temperature: p.battery.temperature,
        }
    }

    /// The battery observer's cell: the plant's cell with the nominal active fractions, film
    /// resistance and temperature.
    pub fn observer_cell(&self, plant: &CellParams) -> CellParams {
        let mut c = *plant;
        c.anode.active_fraction = self.anode_active_fraction;
        c.cathode.active_fraction = self.cathode_active_fraction;
        c.contact_resistance = self.contact_resistance;
        c.temperature = self.temperature;
        c
    }
}
