//! The defender's nominal model apart from the plant (SPEC §6): defaults equal the plant's
//! (the exact-model case, bitwise), an exact model of any plant keeps the residuals at zero,
//! and each kind of mismatch moves the residuals and the defenders as its closed form says.

mod common;
use approx::assert_relative_eq;
use caev_core::nominal::NominalParams;
use caev_core::scenario::Scenario;
use caev_core::DefenderMode;
use common::{constant_leader, trace};

fn bits(rows: &[caev_core::Outputs]) -> Vec<[u64; 4]> {
    rows.iter().map(|o| [o.r_v.to_bits(), o.r_b.to_bits(), o.u_rl.to_bits(), o.d.to_bits()]).collect()
}

/// The defaults are the plant's default values, and a nominal model set equal to the plant
/// (by `of_plant`) runs bitwise as the default run.
#[test]
fn defaults_are_the_plant_defaults_and_the_exact_model_is_bitwise() {
    let sc = Scenario::case1(DefenderMode::Baseline);
    let p = sc.params();
    assert_eq!(p.nominal, NominalParams::of_plant(&p));
    let mut sc2 = sc.clone();
    sc2.stop_time = 60.0;
    let mut sc1 = sc2.clone();
    sc1.nominal = NominalParams::of_plant(&sc1.params());
    assert_eq!(bits(&trace(&sc1).0), bits(&trace(&sc2).0));
}

/// An aged, heavier plant with an exact model: the residuals stay at round-off without an attack.
#[test]
fn an_exact_model_of_a_changed_plant_keeps_the_residuals_at_zero() {
    let mut sc = Scenario::nominal();
    sc.stop_time = 120.0;
    sc.vehicle.tau = 0.8;
    sc.bms.kappa = 12.0;
    sc.battery.anode.active_fraction = 0.42;
    sc.battery.cathode.active_fraction = 0.5;
    sc.battery.contact_resistance = 0.01;
    sc.battery.temperature = 308.15;
    sc.nominal = NominalParams::of_plant(&sc.params());
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let max_rv = rows.iter().map(|o| o.r_v.abs()).fold(0.0, f64::max);
    let max_rb = rows.iter().map(|o| o.r_b.abs()).fold(0.0, f64::max);
    assert!(max_rv < 1e-9 && max_rb < 1e-9, "r_v {max_rv}, r_b {max_rb}");
}

/// τ mismatch (plant τ_p, model τ_n), no attack: the estimator's third row differs by
/// (1/τ_p − 1/τ_n)(u_req − a) = (1 − τ_p/τ_n)·ȧ, so r_v obeys ṙ = −λ r + c·ȧ with
/// c = 1 − τ_p/τ_n, i.e. r_v(t) − c·(a(t) − a(0)) + λ∫₀ᵗ r_v = 0 (trapezoid on the 0.01-s trace).
#[test]
fn lag_mismatch_residual_follows_its_closed_form() {
    for tau_p in [0.48, 0.75] {
        let mut sc = Scenario::nominal();
        sc.stop_time = 120.0;
        sc.vehicle.tau = tau_p;
        let tau_n = sc.nominal.tau;
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none(), "{:?}", r.error);
        let (c, lambda) = (1.0 - tau_p / tau_n, 1.0 / tau_n);
        let (mut integral, mut worst, mut peak) = (0.0, 0.0_f64, 0.0_f64);
        for k in 1..rows.len() {
            let (o0, o1) = (&rows[k - 1], &rows[k]);
            integral += 0.5 * (o0.r_v + o1.r_v) * (o1.time - o0.time);
            let defect = o1.r_v - c * (o1.a - rows[0].a) + lambda * integral;
            worst = worst.max(defect.abs());
            peak = peak.max(o1.r_v.abs());
        }
        assert!(peak > 0.05, "τ_p = {tau_p}: the mismatch shows in r_v (peak {peak})");
        assert!(worst < 1e-3 * peak, "τ_p = {tau_p}: closed-form defect {worst} (peak r_v {peak})");
    }
}

/// Film-resistance mismatch without injection (ℓ = 0) or attack: both cells' particles see
/// the same current, so r_b = V − V̂ = −(R_f,plant − R_f,model)·I.
#[test]
fn film_resistance_mismatch_gives_r_b_of_ohms_law() {
    let mut sc = Scenario::nominal();
    sc.stop_time = 60.0;
    sc.residual.observer_gain = 0.0;
    sc.battery.contact_resistance = 0.02;
    let (rows, _) = trace(&sc);
    let mut peak = 0.0_f64;
    for o in &rows {
        assert_relative_eq!(o.r_b, -0.02 * o.current, epsilon = 1e-9);
        peak = peak.max(o.r_b.abs());
    }
    assert!(peak > 1e-3, "peak |r_b| {peak}");
}

/// Capacity mismatch (active material lost in the plant, the observer nominal) without
/// injection: the observer's particles move by ε_plant/ε_model of the plant's, so its anode
/// surface drifts less and r_b grows with the charge drawn; with the exact model it stays 0.
#[test]
fn capacity_mismatch_shows_in_the_battery_residual() {
    let mut sc = Scenario::nominal();
    sc.stop_time = 200.0;
    sc.residual.observer_gain = 0.0;
    sc.battery.anode.active_fraction = 0.49 * 0.8;
    sc.battery.cathode.active_fraction = 0.59 * 0.8;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let peak = rows.iter().map(|o| o.r_b.abs()).fold(0.0, f64::max);
    assert!(peak > 1e-3, "peak |r_b| {peak}");
    assert!(rows.iter().all(|o| o.r_v.abs() < 1e-9), "the motion residual does not see the cell");
}

/// κ mismatch acts on the oracle only: at steady state on a constant leader under a current
/// attack, it cancels −(V/κ_model)·ΔI instead of −(V/κ_plant)·ΔI, leaving
/// e = −(V·ΔI·(1/κ_model − 1/κ_plant))/k_p.
#[test]
fn gain_mismatch_leaves_the_oracle_its_closed_form_error() {
    let mut sc = constant_leader(20.0, 0.0, -20.0, 200.0);
    sc.defender.mode = DefenderMode::Oracle;
    sc.bms.kappa = 12.5;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let o = rows.last().unwrap();
    let want = -(o.voltage * -20.0 * (1.0 / sc.nominal.kappa - 1.0 / sc.bms.kappa)) / sc.cacc.kp;
    assert!(want.abs() > 0.1, "the mismatch matters: {want}");
    assert_relative_eq!(o.e, want, epsilon = 1e-6, max_relative = 1e-6);
}

/// The detector (SPEC §7): threshold 0 is off (bitwise as before); with θ > 0 and no noise or
/// attack the residual is 0, so u_RL ≡ 0 for every defender with a detector, including the
/// memoryless policy, whose π(0, 0) ≠ 0 acts at t = 0 without it.
#[test]
fn detector_holds_at_quiet_samples() {
    let mut sc = Scenario::nominal();
    sc.stop_time = 30.0;
    sc.defender.mode = DefenderMode::PpoPaper;
    let (rows, _) = trace(&sc);
    assert!(rows.iter().any(|o| o.u_rl.abs() > 0.1), "the paper policy acts at zero residual");
    sc.defender.threshold = 0.05;
    let (rows, _) = trace(&sc);
    assert!(rows.iter().all(|o| o.u_rl == 0.0));
    // Under Case 1 the detector fires at the first sample with |r_v| > θ: the baseline then
    // acts as without it.
    let mut sc = Scenario::case1(DefenderMode::Baseline);
    sc.stop_time = 30.0;
    let off = trace(&sc).0;
    sc.defender.threshold = 1e-6;
    let on = trace(&sc).0;
    let first = |rows: &[caev_core::Outputs]| rows.iter().position(|o| o.u_rl != 0.0).unwrap();
    assert_eq!(first(&on), first(&off));
    let margin =
        |rows: &[caev_core::Outputs]| rows.iter().map(|o| o.min_margin).fold(f64::INFINITY, f64::min);
    assert!((margin(&on) - margin(&off)).abs() < 0.01, "{} vs {}", margin(&on), margin(&off));
}
