//! Closed-loop physics: nominal e ≡ 0, steady states under constant attacks, the power loop's
//! algebraic equation, the residuals, the paper's Case 1, and exact snapshot/restore.

mod common;
use approx::assert_relative_eq;
use caev_core::bms::PowerLoop;
use caev_core::scenario::Scenario;
use caev_core::{DefenderMode, Inputs, Model};
use common::{constant_leader, trace};
use rstest::rstest;

/// SPEC §2: with τ = h and the ideal power loop, ë + k_d ė + k_p e = 0, so nominal e ≡ 0 —
/// also for internal steps that do not divide the 1-s leader grid (steps split at kinks).
#[rstest]
fn nominal_us06_has_zero_spacing_error(#[values(0.01, 0.005, 0.03, 0.16)] internal_step: f64) {
    let mut sc = Scenario::nominal();
    sc.solver.internal_step = internal_step;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(rows.len(), 60_001);
    let max_e = rows.iter().map(|o| o.e.abs()).fold(0.0, f64::max);
    assert!(max_e < 1e-6, "max |e| = {max_e}");
    // The leader really moves: the follower tracks speeds up to US06's 35.9 m/s.
    let max_w = rows.iter().map(|o| o.w).fold(0.0, f64::max);
    assert!((max_w - 35.897).abs() < 0.05, "max speed {max_w}");
}

/// Constant leader, constant attack, no defender: e → −(Δa − (V/κ)ΔI)/k_p in both power-loop
/// modes (at rest a = 0 ⇒ P = 0 ⇒ I = 0 and P_req = V·ΔI in either mode).
#[rstest]
fn constant_attack_steady_state(
    #[values(PowerLoop::Ideal, PowerLoop::Literal)] mode: PowerLoop,
    #[values((2.0, 0.0), (0.0, -5.0), (3.0, 4.0), (-1.5, -2.0))] attack: (f64, f64),
) {
    let (da, di) = attack;
    let mut sc = constant_leader(20.0, da, di, 200.0);
    sc.bms.mode = mode;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let last = rows.last().unwrap();
    let expected = -(da - last.voltage / sc.bms.kappa * di) / sc.cacc.kp;
    assert_relative_eq!(last.e, expected, epsilon = 1e-6, max_relative = 1e-6);
    assert!(last.current.abs() < 1e-6, "steady current {}", last.current);
}

/// Ideal mode: the BMS makes the sensed power equal the request, so I = P_req/V − ΔI.
#[rstest]
fn ideal_mode_current(#[values((10.0, -2.0), (0.0, 7.0), (-4.0, 3.0))] attack: (f64, f64)) {
    let mut sc = Scenario::nominal();
    sc.attack = caev_core::Attack::steps(attack.0, attack.1, 0.0);
    sc.stop_time = 60.0;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    for o in &rows {
        let expected = o.p_req / o.voltage - o.delta_i;
        assert!(
            (o.current - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
            "t={} I={} vs {}",
            o.time,
            o.current,
            expected
        );
        assert_relative_eq!(o.power, o.voltage * o.current, max_relative = 1e-14);
    }
}

/// Literal mode: I = K_b (P_req − V(I)(I + ΔI)) holds to 1e-10 relative at every output.
#[rstest]
fn literal_mode_current_solves_paper_eq10(
    #[values((0.0, 0.0), (10.0, -2.0), (3.0, 5.0))] attack: (f64, f64),
) {
    let mut sc = Scenario::nominal();
    sc.bms.mode = PowerLoop::Literal;
    sc.attack = caev_core::Attack::steps(attack.0, attack.1, 0.0);
    sc.stop_time = 120.0;
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    for o in &rows {
        let rhs = sc.bms.kb * (o.p_req - o.voltage * (o.current + o.delta_i));
        let scale = o.current.abs().max(rhs.abs()).max(1e-3);
        assert!((o.current - rhs).abs() <= 1e-10 * scale, "t={} I={} rhs={}", o.time, o.current, rhs);
    }
}

/// SPEC §3: with the literal gains the attack-free follower collides on US06.
#[test]
fn literal_mode_nominal_us06_enters_unsafe_region() {
    let mut sc = Scenario::nominal();
    sc.bms.mode = PowerLoop::Literal;
    let (_, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(r.metrics.min_margin < -5.0, "min margin {}", r.metrics.min_margin);
}

/// Residuals are exactly zero without an attack in the ideal loop. In the literal loop the
/// battery residual stays zero, but the motion residual is not: u ≈ 0.29·u_cmd there, which the
/// nominal estimator model (u = u_req) does not describe.
#[rstest]
fn residuals_vanish_nominal(#[values(PowerLoop::Ideal, PowerLoop::Literal)] mode: PowerLoop) {
    let mut sc = Scenario::nominal();
    sc.bms.mode = mode;
    let (rows, _) = trace(&sc);
    let max_rv = rows.iter().map(|o| o.r_v.abs().max(o.r_v_w.abs()).max(o.r_v_d.abs())).fold(0.0, f64::max);
    for o in &rows {
        assert!(o.r_b.abs() < 1e-9, "t={} r_b {}", o.time, o.r_b);
    }
    match mode {
        PowerLoop::Ideal => assert!(max_rv < 1e-9, "max |r_v| = {max_rv}"),
        PowerLoop::Literal => assert!(max_rv > 0.1, "max |r_v| = {max_rv}"),
    }
}

/// Under a constant attack (no defender) the scalar residual a − â settles to the net
/// disturbance Δa − (V/κ)ΔI (DC gain 1 for λ = 1/τ), and r_b becomes non-zero once ΔI ≠ 0.
#[rstest]
fn motion_residual_settles_to_net_disturbance(
    #[values((10.0, -2.0), (0.0, -20.0), (4.0, 6.0))] attack: (f64, f64),
) {
    let (rows, r) = trace(&constant_leader(25.0, attack.0, attack.1, 60.0));
    assert!(r.error.is_none(), "{:?}", r.error);
    let last = rows.last().unwrap();
    let net = attack.0 - last.voltage / 10.0 * attack.1;
    assert_relative_eq!(last.r_v, net, max_relative = 1e-6, epsilon = 1e-8);
    if attack.1 != 0.0 {
        assert!(last.r_b.abs() > 1e-4, "r_b = {}", last.r_b);
    }
}

/// Paper Case 1, no defender: the current jumps at onset, the anode surface concentration falls
/// faster than nominal, and the ego enters d < d_r. The oracle keeps the gap closer to nominal.
#[test]
fn paper_case1_claims() {
    let (nom, _) = trace(&Scenario::nominal());
    let (att, r_att) = trace(&Scenario::case1(DefenderMode::Off));
    let (ora, r_ora) = trace(&Scenario::case1(DefenderMode::Oracle));
    let (base, r_base) = trace(&Scenario::case1(DefenderMode::Baseline));
    // Current demand jumps at onset: nominal I(0) = 0 at standstill, attacked ≈ κ·10.8/V.
    assert!(nom[0].current.abs() < 1e-9);
    assert!(att[0].current > 20.0, "I(0) under attack = {}", att[0].current);
    // Anode surface concentration drops faster than nominal during the first second (after
    // that the CACC brakes the overshooting ego and regenerates).
    for k in [10, 50, 100] {
        assert!(
            att[k].cs_anode < nom[k].cs_anode - 50.0,
            "t={} {} vs {}",
            att[k].time,
            att[k].cs_anode,
            nom[k].cs_anode
        );
    }
    // Unsafe without a defender (and a collision, from standstill at d = d_r).
    assert!(r_att.metrics.min_margin < 0.0 && r_att.metrics.unsafe_time > 10.0);
    // Defenders keep the gap closer to nominal than no defender.
    let dev = |rows: &[caev_core::Outputs]| {
        rows.iter().zip(&nom).map(|(a, n)| (a.d - n.d).abs()).fold(0.0, f64::max)
    };
    assert!(dev(&ora) < 0.2 * dev(&att), "oracle {} vs none {}", dev(&ora), dev(&att));
    assert!(dev(&base) < 0.2 * dev(&att), "baseline {} vs none {}", dev(&base), dev(&att));
    assert!(!r_ora.metrics.collision && !r_base.metrics.collision);
    assert!(r_ora.metrics.min_margin > r_att.metrics.min_margin);
    // u_RL saturates at a_min: the net disturbance 10.8 m/s² exceeds the bound (SPEC §8).
    assert!(ora.iter().skip(1).all(|o| (o.u_rl + 10.0).abs() < 1e-12));
    // The oracle's anode concentration stays close to nominal (the paper's Fig. cVI).
    let dc = |rows: &[caev_core::Outputs]| {
        rows.iter().zip(&nom).map(|(a, n)| (a.cs_anode - n.cs_anode).abs()).fold(0.0, f64::max)
    };
    assert!(dc(&ora) < 0.5 * dc(&att), "oracle Δc {} vs none {}", dc(&ora), dc(&att));
}

/// Within the action bound, the oracle and the baseline cancel the attack entirely
/// (net disturbance 5 + 0.8 < 10): the gap stays safe; residual driven back to ≈ 0.
#[rstest]
fn defenders_cancel_attacks_within_bounds(
    #[values(DefenderMode::Oracle, DefenderMode::Baseline)] mode: DefenderMode,
) {
    let mut sc = Scenario::case1(mode);
    sc.attack = caev_core::Attack::steps(5.0, -2.0, 0.0);
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none());
    assert!(r.metrics.max_abs_e < 1.0, "max |e| = {}", r.metrics.max_abs_e);
    let late = &rows[rows.len() / 2..];
    let max_rv = late.iter().map(|o| o.r_v.abs()).fold(0.0, f64::max);
    assert!(max_rv < 0.05, "late |r_v| = {max_rv}");
    assert!(late.iter().all(|o| o.u_rl.abs() <= 10.0));
}

/// Snapshot mid-run, run on, restore, run again: bit-identical outputs.
#[rstest]
fn snapshot_restore_is_exact(
    #[values(DefenderMode::Off, DefenderMode::Baseline, DefenderMode::Oracle)] mode: DefenderMode,
) {
    let sc = Scenario::case1(mode);
    let mut m = Model::new(sc.params()).unwrap();
    let inp = Inputs::attack(10.0, -2.0);
    for _ in 0..12_345 {
        m.step(0.01, inp).unwrap();
    }
    let snap = m.snapshot();
    let run = |m: &mut Model| -> Vec<u64> {
        let mut v = Vec::new();
        for k in 0..5000 {
            let inp = Inputs::attack(10.0 + (k % 7) as f64, -2.0);
            m.step(0.01, inp).unwrap();
            let o = m.outputs().unwrap();
            v.extend(caev_core::SIGNALS.iter().map(|s| (s.get)(&o).to_bits()));
        }
        v
    };
    let a = run(&mut m);
    m.restore(&snap);
    let b = run(&mut m);
    assert_eq!(a, b);
    // A clone of the whole model continues identically too.
    m.restore(&snap);
    let mut c = m.clone();
    assert_eq!(run(&mut c), b);
}

/// The caller's step does not change the answer: one 1-s step equals 100 steps of 0.01 s
/// (same internal grid), to round-off.
#[test]
fn communication_step_is_independent_of_internal_step() {
    let p = Scenario::case1(DefenderMode::Oracle).params();
    let inp = Inputs::attack(10.0, -2.0);
    let mut a = Model::new(p).unwrap();
    let mut b = Model::new(p).unwrap();
    for _ in 0..30 {
        a.step(1.0, inp).unwrap();
    }
    for k in 1..=3000 {
        b.set_inputs(inp).unwrap();
        b.advance_to(k as f64 * 0.01).unwrap();
    }
    let (oa, ob) = (a.outputs().unwrap(), b.outputs().unwrap());
    assert_eq!(oa.time, ob.time);
    assert_relative_eq!(oa.d, ob.d, max_relative = 1e-12);
    assert_relative_eq!(oa.cs_anode, ob.cs_anode, max_relative = 1e-12);
}

/// A caller step that is not a multiple of the internal step (0.015 s on 0.01 s: internal steps
/// of 0.01 and 0.005 s, the shorter ones through their own RK4 map) agrees with a run whose
/// internal step divides it (0.005 s), to RK4's truncation error.
#[test]
fn steps_shorter_than_the_internal_step_are_integrated_exactly_as_long() {
    let run = |internal: f64, comm: f64| {
        let mut p = Scenario::case1(DefenderMode::Oracle).params();
        p.solver.internal_step = internal;
        let mut m = Model::new(p).unwrap();
        for k in 1..=2000 {
            m.set_inputs(Inputs::attack(10.0, -2.0)).unwrap();
            m.advance_to(k as f64 * comm).unwrap();
        }
        m.outputs().unwrap()
    };
    let mixed = run(0.01, 0.015);
    let fine = run(0.005, 0.015);
    assert_eq!(mixed.time, fine.time);
    for (a, b) in [(mixed.d, fine.d), (mixed.cs_anode, fine.cs_anode), (mixed.charge, fine.charge)] {
        assert_relative_eq!(a, b, max_relative = 1e-9);
    }
    // The observer samples its output injection once per internal step (a digital observer),
    // so its voltage differs between the two grids at O(h), not at RK4's O(h⁴).
    assert_relative_eq!(mixed.v_hat, fine.v_hat, max_relative = 1e-6);
}

/// RK4 converges at fourth order in the internal step (vehicle + battery together), once
/// h·|λ|max of the particle diffusion is well inside the stability region.
#[test]
fn internal_step_convergence() {
    let gap_at = |h: f64| {
        let mut sc = Scenario::case1(DefenderMode::Off);
        sc.attack = caev_core::Attack {
            delta_a: vec![caev_core::attack::Profile::Sine {
                amplitude: 2.0,
                frequency: 0.13,
                phase: 0.0,
                bias: 0.0,
                onset: 0.0,
                end: None,
            }],
            ..Default::default()
        };
        sc.leader.profile = caev_core::leader::LeaderProfile::Constant;
        sc.leader.initial_speed = 20.0;
        sc.stop_time = 20.0;
        sc.output_interval = 0.02;
        sc.solver.internal_step = h;
        let (rows, _) = trace(&sc);
        let o = rows.last().unwrap();
        (o.d, o.cs_anode)
    };
    let (a, b, c) = (gap_at(0.02), gap_at(0.01), gap_at(0.005));
    for (x, y, z, what) in [(a.0, b.0, c.0, "gap"), (a.1, b.1, c.1, "anode surface concentration")] {
        let order = ((x - y) / (y - z)).abs().log2();
        assert!(order > 3.5, "{what}: observed order {order} ({x}, {y}, {z})");
    }
}

/// External leader mode: feeding the US06 leader's own (w_c, a_c) as inputs reproduces the
/// drive-cycle run (the platoon-chaining path).
#[test]
fn external_leader_matches_drive_cycle() {
    let p = Scenario::nominal().params();
    let mut q = p;
    q.leader.profile = caev_core::leader::LeaderProfile::External;
    let leader = caev_core::leader::Leader::new(p.leader, 0.0);
    let mut a = Model::new(p).unwrap();
    let mut b = Model::new(q).unwrap();
    for k in 0..60_000u64 {
        let t = k as f64 * 0.01;
        let (w_c, a_c) = leader.segment(t, (0.0, 0.0)).eval(t);
        a.step(0.01, Inputs::attack(0.0, 0.0)).unwrap();
        b.step(0.01, Inputs { w_c, a_c, ..Default::default() }).unwrap();
    }
    let (oa, ob) = (a.outputs().unwrap(), b.outputs().unwrap());
    assert_relative_eq!(oa.d, ob.d, max_relative = 1e-9, epsilon = 1e-9);
    assert!(ob.e.abs() < 1e-6);
}

/// External defender mode: the `u_rl` input is applied at the agent samples (zero-order hold),
/// so feeding the oracle's action from outside reproduces the oracle run.
#[test]
fn external_defender_reproduces_oracle() {
    let sc = Scenario::case1(DefenderMode::Oracle);
    let mut ext = sc.params();
    ext.defender.mode = DefenderMode::External;
    let mut a = Model::new(sc.params()).unwrap();
    let mut b = Model::new(ext).unwrap();
    for _ in 0..6000 {
        let v = b.outputs().unwrap().voltage;
        let u = (-(10.0 - v / 10.0 * -2.0)).clamp(-10.0, 10.0);
        a.step(0.1, Inputs::attack(10.0, -2.0)).unwrap();
        b.step(0.1, Inputs { u_rl: u, ..Inputs::attack(10.0, -2.0) }).unwrap();
    }
    let (oa, ob) = (a.outputs().unwrap(), b.outputs().unwrap());
    assert_eq!(oa.d.to_bits(), ob.d.to_bits());
    assert_eq!(oa.u_rl, -10.0);
    assert!(matches!(
        b.step(0.1, Inputs { u_rl: f64::NAN, ..Default::default() }),
        Err(caev_core::ModelError::NonFiniteInput { name: "u_rl", .. })
    ));
}

/// Without a current attack the battery observer reproduces the plant bitwise: r_b is exactly
/// zero (not merely small), also while a Δa attack and a defender act.
#[test]
fn battery_residual_is_exactly_zero_without_current_attack() {
    for mode in [DefenderMode::Off, DefenderMode::Baseline] {
        let mut sc = Scenario::case1(mode);
        sc.attack = caev_core::Attack::steps(6.0, 0.0, 0.0);
        let (rows, _) = trace(&sc);
        assert!(rows.iter().all(|o| o.r_b == 0.0), "{mode:?}");
    }
}

/// External leader: re-sending the same (w_c, a_c) at a later communication point re-anchors
/// the extrapolation there; the result equals a run whose master sends them every step.
#[test]
fn external_leader_reanchors_on_repeated_inputs() {
    let mut p = Scenario::nominal().params();
    p.leader.profile = caev_core::leader::LeaderProfile::External;
    let inp = Inputs { w_c: 10.0, a_c: 0.5, ..Default::default() };
    let mut a = Model::new(p).unwrap();
    let mut b = Model::new(p).unwrap();
    a.set_inputs(inp).unwrap();
    b.set_inputs(inp).unwrap();
    a.initialize();
    b.initialize();
    for _ in 0..100 {
        a.step(0.01, inp).unwrap();
    }
    b.step(1.0, inp).unwrap();
    // a: w_c restarts from 10 at every step (10 + a_c·0.01 at its end); b: one ramp over 1 s.
    let (oa, ob) = (a.outputs().unwrap(), b.outputs().unwrap());
    assert!((oa.w_c - 10.005).abs() < 1e-12, "w_c re-anchored: {}", oa.w_c);
    assert!((ob.w_c - 10.5).abs() < 1e-12, "w_c extrapolated: {}", ob.w_c);
}
