//! One point of a sweep: a step attack of a given magnitude through a fresh instance, stopped
//! once unsafe ([`crate::run::run`] with the sweep's settings).

use super::Settings;
use crate::importer::{Fmu, ImportError};
use crate::run;
use caev_core::DefenderMode;

/// One finished run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub defender: DefenderMode,
    pub delta_a: f64,
    pub delta_i: f64,
    pub safe: bool,
    pub min_margin: f64,
    pub min_gap: f64,
    pub u_rl_min: f64,
    /// Time the run reached (earlier than stop_time when stopped as unsafe).
    pub t_end: f64,
    /// The FMU stopped the run with fmi2Discard/fmi2Error (the cell left its valid operating
    /// range, or no power-loop solution): counted as unsafe, reported separately.
    pub model_stop: bool,
}

/// Run one point of a sweep (a step attack on the settings' window, stopped once unsafe)
/// through a fresh instance.
pub fn run_point(
    fmu: &Fmu,
    defender: DefenderMode,
    delta_a: f64,
    delta_i: f64,
    s: &Settings,
) -> Result<Point, ImportError> {
    let attack = s.step_attack(delta_a, delta_i);
    let o = run::run(fmu, &s.setup(defender, &attack), |_, _| {})?;
    Ok(Point {
        defender,
        delta_a,
        delta_i,
        safe: o.safe,
        min_margin: o.min_margin,
        min_gap: o.min_gap,
        u_rl_min: o.u_rl_min,
        t_end: o.t_end,
        model_stop: o.model_stop,
    })
}
