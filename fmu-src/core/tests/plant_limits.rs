//! The plant's limits: the BMS current window, brakes that hold at standstill, and measurement noise.

mod common;

use caev_core::battery::{Cell, CellParams, FARADAY};
use caev_core::bms::{solve_limited, CurrentWindow, Sensors};
use caev_core::leader::LeaderProfile as Profile;
use caev_core::noise::NoiseParams;
use caev_core::scenario::Scenario;
use caev_core::{Attack, DefenderMode, ModelError};
use common::*;

fn fresh_cell() -> (Cell, (f64, f64)) {
    let cell = Cell::new(CellParams::default()).unwrap();
    let m = cell.params.shells;
    let (mut n, mut p) = (vec![0.0; m], vec![0.0; m]);
    cell.initial_state(&mut n, &mut p);
    let b = cell.surface_bases(&n, &p);
    (cell, b)
}

fn window(i_ch: f64, i_dis: f64, v_min: f64, v_max: f64) -> CurrentWindow {
    CurrentWindow { i_lo: -i_ch, i_hi: i_dis, v_min, v_max }
}

/// Delivered power P = V·I and the side for a request (ideal loop, no attack).
fn deliver(cell: &Cell, b: (f64, f64), w: &CurrentWindow, p_req: f64, delta_i: f64) -> (f64, f64, f64, i8) {
    let (op, side) =
        solve_limited(cell, b, cell.current_domain(b), p_req, Sensors::current(delta_i), 0.0, 0.0, w);
    (op.current, op.eval.v, op.eval.v * op.current, side)
}

#[test]
fn discharge_limit_engages_exactly_at_the_limit_and_power_is_continuous() {
    let (cell, b) = fresh_cell();
    let w = window(15.0, 30.0, 2.8, 4.2);
    // The request whose root is exactly I_dis.
    let p_edge = cell.voltage(b, 30.0).unwrap().v * 30.0;
    let below = deliver(&cell, b, &w, p_edge * (1.0 - 1e-9), 0.0);
    let above = deliver(&cell, b, &w, p_edge * (1.0 + 1e-9), 0.0);
    assert_eq!(below.3, 0, "inside the window just below the edge");
    assert!(below.0 < 30.0 && below.0 > 30.0 - 1e-6, "I = {}", below.0);
    assert_eq!(above.3, 1, "saturated just above the edge");
    assert_eq!(above.0, 30.0, "the current is the limit itself");
    // Delivered power continuous across the switch: the jump is the request's change (1e-9 relative).
    assert!((above.2 - below.2).abs() <= 2e-9 * p_edge, "P {} vs {}", below.2, above.2);
    // Far above the limit the delivered power stays at the edge's.
    let far = deliver(&cell, b, &w, 10.0 * p_edge, 0.0);
    assert_eq!((far.0, far.3), (30.0, 1));
    assert_eq!(far.2, above.2);
}

#[test]
fn charge_limit_engages_exactly_at_the_limit() {
    let (cell, b) = fresh_cell();
    let w = window(15.0, 30.0, 2.8, 4.2);
    let p_edge = cell.voltage(b, -15.0).unwrap().v * -15.0;
    let inside = deliver(&cell, b, &w, p_edge * (1.0 - 1e-9), 0.0);
    let beyond = deliver(&cell, b, &w, p_edge * (1.0 + 1e-9), 0.0);
    assert_eq!(inside.3, 0);
    assert_eq!((beyond.0, beyond.3), (-15.0, -1));
    assert!((beyond.2 - inside.2).abs() <= 2e-9 * p_edge.abs());
}

#[test]
fn voltage_edges_hold_v_at_the_window_when_they_come_first() {
    let (cell, b) = fresh_cell();
    // Current limits out of the way: the voltage window binds (V(I) = 3.9 V near 24 A, 4.15 V
    // near −21 A at the initial state).
    let w = window(1000.0, 1000.0, 3.9, 4.15);
    let (i, v, p, side) = deliver(&cell, b, &w, 1000.0, 0.0);
    assert_eq!(side, 1);
    assert!((v - 3.9).abs() < 1e-9, "V = {v}");
    assert!(i > 20.0 && i < 40.0, "I = {i}");
    // Continuity: the request that V = 3.9 V answers exactly is met inside the window.
    let (i2, _, p2, side2) = deliver(&cell, b, &w, p * (1.0 - 1e-9), 0.0);
    assert_eq!(side2, 0);
    assert!((i2 - i).abs() < 1e-6 && (p2 - p).abs() <= 2e-9 * p);
    let (i, v, _, side) = deliver(&cell, b, &w, -1000.0, 0.0);
    assert_eq!(side, -1);
    assert!((v - 4.15).abs() < 1e-9, "V = {v}");
    assert!(i < -10.0, "I = {i}");
}

#[test]
fn an_infeasible_request_under_a_sensor_attack_saturates_instead_of_failing() {
    let (cell, b) = fresh_cell();
    let w = window(15.0, 30.0, 2.8, 4.2);
    // ΔI = −30 A: the BMS must discharge 30 A before the sensed power is even positive.
    let (op, side) =
        solve_limited(&cell, b, cell.current_domain(b), 21.15, Sensors::current(-30.0), 0.0, 0.0, &w);
    assert_eq!((op.current, side), (30.0, 1));
    assert!(op.eval.v > 2.8 && op.eval.v < 4.2);
}

#[test]
fn sustained_current_attack_ending_at_cruise_runs_to_the_end_and_conserves_lithium() {
    // HWFET, ΔI = −40 A on 30…740 s, defaults: the regenerative current after the attack would
    // drive V above 4.2 V; the BMS limits it instead.
    let mut sc =
        Scenario { name: "di40".into(), stop_time: 765.0, output_interval: 0.1, ..Default::default() };
    sc.leader.profile = Profile::Hwfet;
    sc.attack.delta_i =
        vec![caev_core::attack::Profile::Step { magnitude: -40.0, onset: 30.0, end: Some(740.0) }];
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!((r.end_time - 765.0).abs() < 1e-9);
    assert!(rows.iter().any(|o| o.bms_limit == -1.0), "the charge side engages after the attack");
    assert!(rows.iter().any(|o| o.bms_limit == 1.0), "the discharge side engages during it");
    for o in &rows {
        assert!(o.voltage >= 2.8 - 1e-9 && o.voltage <= 4.2 + 1e-9, "V = {} at {}", o.voltage, o.time);
        assert!(o.current <= 30.0 + 1e-12 && o.current >= -15.0 - 1e-12, "I = {}", o.current);
    }
    assert!(r.metrics.limit_engagements >= 2 && r.metrics.limit_time > 0.0);
    // Lithium: what leaves the anode arrives in the cathode, and equals ∫I dt / F.
    let mut m = caev_core::Model::new(sc.params()).unwrap();
    let (n0, p0) = m.lithium();
    for k in 0..7650 {
        let t = k as f64 * 0.1;
        let (da, di) = sc.attack.value(t);
        m.step(0.1, caev_core::Inputs::attack(da, di)).unwrap();
    }
    let (n1, p1) = m.lithium();
    let moved = m.charge() / FARADAY;
    assert!(((n0 - n1) - moved).abs() <= 1e-12 * n0, "anode {} vs ∫I/F {moved}", n0 - n1);
    assert!(((p1 - p0) - moved).abs() <= 1e-12 * p0, "cathode {} vs ∫I/F {moved}", p1 - p0);

    // The limit switched off: the old behaviour, the step at 740 s fails on the voltage window.
    sc.bms.current_limit = false;
    let (_, r) = trace(&sc);
    match r.error {
        Some(ModelError::VoltageWindow { time, voltage, .. }) => {
            assert!((740.0..740.2).contains(&time) && voltage > 4.2, "{time} {voltage}")
        }
        e => panic!("expected the voltage-window failure, got {e:?}"),
    }
}

#[test]
fn attack_free_cycles_never_touch_the_limit() {
    for profile in [Profile::Us06, Profile::Udds, Profile::Hwfet] {
        let mut sc = Scenario {
            name: "nominal".into(),
            stop_time: 1370.0,
            output_interval: 0.5,
            ..Default::default()
        };
        sc.leader.profile = profile;
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none());
        assert_eq!(r.metrics.limit_engagements, 0, "{profile:?}");
        assert!(rows.iter().all(|o| o.bms_limit == 0.0));
        // Headroom: the attack-free peak is well inside I_dis = 30 A.
        assert!(r.metrics.peak_abs_current < 0.5 * sc.bms.i_discharge_max, "{}", r.metrics.peak_abs_current);
    }
}

#[test]
fn the_literal_paper_loop_stays_reachable() {
    let mut sc = Scenario::nominal();
    sc.bms.mode = caev_core::bms::PowerLoop::Literal;
    sc.stop_time = 60.0;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none());
    // Paper Eq. 10 with K_b = 0.1: I = K_b(P_req − V(I)·I) at every output (no attack).
    for o in rows.iter().skip(1) {
        let lhs = o.current;
        let rhs = sc.bms.kb * (o.p_req - o.voltage * o.current);
        assert!((lhs - rhs).abs() <= 1e-9 * (1.0 + lhs.abs()), "{lhs} vs {rhs} at {}", o.time);
        assert_eq!(o.bms_limit, 0.0);
    }
}

/// Case 1 without a defender: the linear model reverses, the brakes that hold do not.
#[test]
fn case1_brakes_hold_instead_of_reversing() {
    let mut sc = Scenario::case1(DefenderMode::Off);
    sc.output_interval = 0.01;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none());
    let w_min = rows.iter().map(|o| o.w).fold(f64::INFINITY, f64::min);
    assert_eq!(w_min, 0.0, "w ≥ 0 with brakes that hold");
    assert!(r.metrics.stops >= 1);
    // While held with the actuator braking, the realised acceleration is exactly 0.
    let held: Vec<_> = rows.iter().filter(|o| o.w == 0.0 && o.a < 0.0).collect();
    assert!(!held.is_empty(), "the car is held with a braking command");
    assert!(held.iter().all(|o| o.a_real == 0.0));
    let mut lin = sc.clone();
    lin.vehicle.brake_hold = false;
    let (rows_lin, _) = trace(&lin);
    let w_min_lin = rows_lin.iter().map(|o| o.w).fold(f64::INFINITY, f64::min);
    assert!(w_min_lin < -0.3, "the paper's linear model reverses: w_min = {w_min_lin}");
}

/// A braking attack stops the car behind a slow leader; it is held, then drives off. The step
/// that would end with w < 0 is split at the located crossing of w = 0, so the stop costs no
/// order; the release (ẇ = max(a, 0) has a kink where a crosses 0 at rest, not located) leaves
/// third order: halving the internal step cuts the error by ≈ 7.4 (first or second order would
/// give 2 or 4). No chattering: one stop, one release.
#[test]
fn stop_and_go_is_located_within_the_step_and_converges_at_fourth_order() {
    let run = |h: f64| {
        let mut sc = constant_leader(3.0, 0.0, 0.0, 40.0);
        sc.attack.delta_a =
            vec![caev_core::attack::Profile::Step { magnitude: -6.0, onset: 0.0, end: Some(12.0) }];
        sc.solver.internal_step = h;
        sc.output_interval = 0.1;
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none());
        (rows, r)
    };
    let (ref_rows, _) = run(0.00125);
    let (rows, r) = run(0.01);
    assert_eq!(r.metrics.stops, 1, "one stop, no chattering");
    let held: Vec<_> = rows.iter().filter(|o| o.w == 0.0).collect();
    assert!(
        !held.is_empty() && held.iter().all(|o| o.a_real == 0.0 && o.a <= 0.0),
        "held with the brakes applied"
    );
    assert!(rows.iter().all(|o| o.w >= 0.0));
    // Released: moving again at the end.
    assert!(rows.last().unwrap().w > 1.0);
    let err = |h: f64| {
        let (rows, _) = run(h);
        rows.iter().zip(&ref_rows).map(|(a, b)| (a.d - b.d).abs()).fold(0.0, f64::max)
    };
    let (e1, e2) = (err(0.01), err(0.005));
    assert!(e1 < 1e-5, "error {e1}");
    assert!(e1 / e2 > 6.0, "convergence ratio {} (errors {e1}, {e2})", e1 / e2);
}

/// The estimator holds with the plant: at rest without an attack the motion residual stays 0.
/// The predecessor stops dead (external leader: w_c 3 → 0 m/s); the follower brakes, stops and
/// is held with the brakes applied (a < 0), and every residual component stays at round-off.
#[test]
fn motion_residual_stays_zero_at_rest_without_attack() {
    use caev_core::{Inputs, Model, Params};
    let mut p = Params::default();
    p.leader.profile = Profile::External;
    let mut m = Model::new(p).unwrap();
    // From 3 m/s the braking request stays inside the BMS window (a harder stop saturates the
    // regenerative current, and the residual then shows that real mismatch).
    m.set_inputs(Inputs { w_c: 3.0, ..Default::default() }).unwrap();
    m.initialize();
    let mut held_braking = 0;
    for k in 0..3000 {
        let w_c = if k < 100 { 3.0 } else { 0.0 };
        m.step(0.01, Inputs { w_c, ..Default::default() }).unwrap();
        let o = m.outputs().unwrap();
        assert!(o.w >= 0.0, "w = {} at {}", o.w, o.time);
        assert!(
            o.r_v.abs() < 1e-9 && o.r_v_w.abs() < 1e-9 && o.r_v_d.abs() < 1e-9,
            "r at {}: {} {} {}",
            o.time,
            o.r_v,
            o.r_v_w,
            o.r_v_d
        );
        if o.w == 0.0 && o.a < 0.0 {
            held_braking += 1;
        }
    }
    assert!(m.metrics().stops >= 1);
    assert!(held_braking > 100, "held with a braking command for {held_braking} steps");
}

fn noisy(seed: u64, k: f64) -> Scenario {
    let mut sc =
        Scenario { name: "noisy".into(), stop_time: 120.0, output_interval: 0.1, ..Default::default() };
    sc.noise = NoiseParams::typical(k, seed);
    sc
}

#[test]
fn noise_is_off_by_default_and_seeded() {
    let plain = trace(&Scenario { stop_time: 120.0, output_interval: 0.1, ..Scenario::nominal() }).0;
    assert!(plain.iter().all(|o| o.r_v.abs() < 1e-9), "no noise: the nominal residual is 0 to round-off");
    let a = trace(&noisy(7, 1.0)).0;
    let b = trace(&noisy(7, 1.0)).0;
    let c = trace(&noisy(8, 1.0)).0;
    let bits = |v: &[caev_core::Outputs]| v.iter().map(|o| o.r_v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b), "one seed, one run");
    assert_ne!(bits(&a), bits(&c), "another seed, another run");
    // The plant itself is untouched by the detection layer's noise.
    for (x, y) in a.iter().zip(&plain) {
        assert_eq!(x.d.to_bits(), y.d.to_bits());
    }
    // A constant bias shows up in the residual at once (before the estimator absorbs it).
    let mut sc = Scenario { stop_time: 1.0, output_interval: 0.1, ..Scenario::nominal() };
    sc.noise.accel.bias = 0.2;
    let rows = trace(&sc).0;
    assert_eq!(rows[0].r_v, 0.2);
}

#[test]
fn noisy_residual_is_a_zero_mean_distribution_with_the_sensor_scale() {
    let rows = trace(&noisy(3, 1.0)).0;
    let r: Vec<f64> = rows.iter().skip(10).map(|o| o.r_v).collect();
    let n = r.len() as f64;
    let mean = r.iter().sum::<f64>() / n;
    let sd = (r.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt();
    let sigma_a = caev_core::noise::TYPICAL_SIGMA[caev_core::noise::ACCEL];
    // r_v = a + n_a − â: at least the accelerometer's σ, and of its order.
    assert!(sd > 0.5 * sigma_a && sd < 20.0 * sigma_a, "sd {sd}");
    assert!(mean.abs() < 0.5 * sd, "mean {mean} sd {sd}");
    let _ = Attack::default();
}
