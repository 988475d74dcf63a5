//! How an episode's plant differs from the defender's nominal model ([`PlantVariation`]).

use crate::rng::Stream;
use caev_core::Params;
use serde::{Deserialize, Serialize};

/// How the plant differs from the defender's nominal model (which stays at its defaults):
/// the load on the powertrain (lag τ, u/P gain κ), and the cell's aging (active material,
/// film resistance) and temperature. The identity is the exact model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantVariation {
    /// Plant τ over the nominal τ.
    pub tau_ratio: f64,
    /// Plant κ over the nominal κ.
    pub kappa_ratio: f64,
    /// Plant active material (both electrodes) over the nominal (capacity fade < 1).
    pub capacity_ratio: f64,
    /// Plant film resistance added to the nominal [Ω].
    pub film_resistance: f64,
    /// Plant temperature minus the nominal [K].
    pub temperature_shift: f64,
}

impl Default for PlantVariation {
    fn default() -> Self {
        PlantVariation {
            tau_ratio: 1.0,
            kappa_ratio: 1.0,
            capacity_ratio: 1.0,
            film_resistance: 0.0,
            temperature_shift: 0.0,
        }
    }
}

/// Film resistance of an aged cell at mismatch level 1 [Ω] (the cell's own ohmic drop at
/// 20 A is then 1 V·… scaled by the level; the training range is `mismatch` times this).
pub const AGED_FILM_RESISTANCE: f64 = 0.05;
/// Temperature deviation at mismatch level 1 [K].
pub const TEMPERATURE_SPAN: f64 = 50.0;

impl PlantVariation {
    /// The exact model.
    pub fn exact() -> PlantVariation {
        PlantVariation::default()
    }
    /// Whether the plant equals the nominal model.
    pub fn is_exact(&self) -> bool {
        *self == PlantVariation::default()
    }
    /// The largest relative deviation (τ, κ, capacity; resistance and temperature relative
    /// to their level-1 spans): the episode's mismatch level.
    pub fn level(&self) -> f64 {
        [
            (self.tau_ratio - 1.0).abs(),
            (self.kappa_ratio - 1.0).abs(),
            (1.0 - self.capacity_ratio).abs(),
            self.film_resistance / AGED_FILM_RESISTANCE,
            self.temperature_shift.abs() / TEMPERATURE_SPAN,
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
    /// A uniform draw at mismatch level `m` (each deviation up to `m` of its span).
    pub fn draw(rng: &mut Stream, m: f64) -> PlantVariation {
        PlantVariation {
            tau_ratio: rng.range(1.0 - m, 1.0 + m),
            kappa_ratio: rng.range(1.0 - m, 1.0 + m),
            capacity_ratio: rng.range(1.0 - m, 1.0),
            film_resistance: rng.range(0.0, m * AGED_FILM_RESISTANCE),
            temperature_shift: rng.range(-m, m) * TEMPERATURE_SPAN,
        }
    }
    /// Change the plant's parameters of `p` (its `nominal` block is left as it is).
    pub fn apply(&self, p: &mut Params) {
        let n = p.nominal;
        p.vehicle.tau = n.tau * self.tau_ratio;
        p.bms.kappa = n.kappa * self.kappa_ratio;
        p.battery.anode.active_fraction = n.anode_active_fraction * self.capacity_ratio;
        p.battery.cathode.active_fraction = n.cathode_active_fraction * self.capacity_ratio;
        p.battery.contact_resistance = n.contact_resistance + self.film_resistance;
        p.battery.temperature = n.temperature + self.temperature_shift;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant variation changes the plant, never the nominal model, and the identity leaves
    /// the parameters as they are.
    #[test]
    fn plant_variation_changes_only_the_plant() {
        let base = Params::default();
        let mut p = base;
        PlantVariation::exact().apply(&mut p);
        assert_eq!(p, base);
        let v = PlantVariation {
            tau_ratio: 1.2,
            kappa_ratio: 0.9,
            capacity_ratio: 0.8,
            film_resistance: 0.01,
            temperature_shift: -5.0,
        };
        v.apply(&mut p);
        assert_eq!(p.nominal, base.nominal);
        assert!((p.vehicle.tau - 0.72).abs() < 1e-12 && (p.bms.kappa - 9.0).abs() < 1e-12);
        assert!((p.battery.anode.active_fraction - 0.392).abs() < 1e-12);
        assert!((v.level() - 0.2).abs() < 1e-12);
    }
}
