//! The further attack surfaces (SPEC §17): every new input neutral ⇒ the model of before,
//! bitwise; each attack moves what the closed forms say; the jammed, delayed and replayed link;
//! what each residual sees (and which attacks no residual can see); the oracle's cancellation;
//! the model state with the link's fields.

mod common;
use caev_core::attack::{Profile, Replay};
use caev_core::leader::LeaderProfile;
use caev_core::link::Fallback;
use caev_core::model::codec::{self, Reader, Writer};
use caev_core::scenario::Scenario;
use caev_core::{Attack, DefenderMode, Inputs, Model, ModelError, Outputs, SIGNALS};
use common::{constant_leader, trace};

/// Every output of every row, as bits.
fn bits(rows: &[Outputs]) -> Vec<u64> {
    rows.iter().flat_map(|o| SIGNALS.iter().map(move |s| (s.get)(o).to_bits())).collect()
}

/// Where two runs differ first (row time and signal), if they do.
fn first_difference(a: &[Outputs], b: &[Outputs]) -> Option<(f64, &'static str)> {
    a.iter().zip(b).find_map(|(x, y)| {
        SIGNALS.iter().find(|s| (s.get)(x).to_bits() != (s.get)(y).to_bits()).map(|s| (x.time, s.name))
    })
}

fn step(magnitude: f64, onset: f64, end: Option<f64>) -> Vec<Profile> {
    vec![Profile::Step { magnitude, onset, end }]
}

/// Case 1 on the first 120 s of US06 (it stops and starts again), baseline defender.
fn case1() -> Scenario {
    Scenario { stop_time: 120.0, ..Scenario::case1(DefenderMode::Baseline) }
}

#[test]
fn neutral_inputs_and_any_link_settings_are_bitwise_the_model_without_them() {
    let (reference, _) = trace(&case1());
    // The link's parameters do nothing while no new input attacks; zero-magnitude profiles on
    // every new channel, a loss of zero, a delay of zero and a replay of the current time are
    // the neutral inputs.
    let mut sc = case1();
    sc.link.packet_period = 0.037;
    sc.link.fallback = Fallback::Acc;
    sc.link.seed = 12345;
    sc.link.max_delay = 30.0;
    let zero = step(0.0, 3.0, Some(90.0));
    sc.attack.delta_w = zero.clone();
    sc.attack.delta_v = zero.clone();
    sc.attack.delta_kp = zero.clone();
    sc.attack.delta_kd = zero.clone();
    sc.attack.delta_h = zero.clone();
    sc.attack.loss = zero.clone();
    sc.attack.delay = zero;
    sc.attack.replay = vec![Replay { record: 40.0, at: 40.0, duration: 30.0 }];
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(rows.len(), reference.len());
    assert_eq!(first_difference(&rows, &reference), None, "neutral attack inputs changed the run");
    // Without Δa the coordinated attacker has nothing to integrate.
    let mut sc = Scenario { stop_time: 120.0, ..Scenario::nominal() };
    let (nominal, _) = trace(&sc);
    sc.link.coordinated = true;
    sc.attack.delta_i = step(-3.0, 10.0, None);
    let (coordinated, _) = trace(&sc);
    sc.link.coordinated = false;
    let (independent, _) = trace(&sc);
    assert!(bits(&coordinated) == bits(&independent));
    assert!(bits(&nominal) != bits(&independent), "the ΔI attack acts");
}

/// A constant Δw at steady cruise: u = k_p e + k_d (ė + Δw) = 0 at rest of the error, so
/// e → −k_d·Δw/k_p; the motion residual settles to the net disturbance k_d·Δw (DC gain 1), the
/// link residual is Δw exactly, the controller residual 0.
#[test]
fn a_speed_attack_shifts_the_steady_gap_by_kd_dw_over_kp() {
    for dw in [1.0, -2.5] {
        let mut sc = constant_leader(20.0, 0.0, 0.0, 120.0);
        sc.attack.delta_w = step(dw, 5.0, None);
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none(), "{:?}", r.error);
        let last = rows.last().unwrap();
        let (kp, kd) = (sc.cacc.kp, sc.cacc.kd);
        assert!((last.e - (-kd * dw / kp)).abs() < 1e-9, "Δw = {dw}: e = {}", last.e);
        assert!((last.r_v - kd * dw).abs() < 1e-9, "r_v = {}", last.r_v);
        assert!((last.w_c_rx - (20.0 + dw)).abs() < 1e-12 && (last.r_link_w - dw).abs() < 1e-12);
        assert_eq!((last.r_link_a, last.r_u, last.r_b), (0.0, 0.0, 0.0));
    }
}

/// The coordinated attacker sends w_c + ∫Δa and a_c + Δa, a consistent pair: after a Δa window
/// of length T its speed offset stays Δa·T, so e → −k_d·Δa·T/k_p; the received data are then
/// exactly the true ones shifted by Δa·T.
#[test]
fn the_coordinated_attacker_integrates_its_acceleration_attack() {
    let mut sc = constant_leader(20.0, 0.0, 0.0, 150.0);
    sc.link.coordinated = true;
    sc.attack.delta_a = step(0.25, 10.0, Some(14.0));
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let offset = 0.25 * 4.0;
    let last = rows.last().unwrap();
    assert!((last.w_c_rx - last.w_c - offset).abs() < 1e-12, "{}", last.w_c_rx - last.w_c);
    assert!((last.e - (-sc.cacc.kd * offset / sc.cacc.kp)).abs() < 1e-9, "e = {}", last.e);
    // Inside the window the offset grows linearly: Δa·(t − 10).
    let mid = rows.iter().find(|o| o.time >= 12.0).unwrap();
    assert!((mid.w_c_rx - mid.w_c - 0.25 * (mid.time - 10.0)).abs() < 1e-12);
    assert!((mid.a_c_rx - 0.25).abs() < 1e-15);
    // The independent attacker's Δa leaves no offset behind.
    sc.link.coordinated = false;
    let (rows, _) = trace(&sc);
    assert!(rows.last().unwrap().e.abs() < 1e-9);
}

/// The tampered controller's law u = k_p'(d − h'w − d_r) + k_d'(…) + a_c + Δa: under a constant
/// Δa at cruise its error e' = d − h'w − d_r settles to −Δa/k_p'; a tampered headway moves the
/// equilibrium gap to d_r + h'·w (the reported e, with the nominal h, to +δ_h·h·w). The
/// controller residual is the tampering's share of the request: (k_p' − k_p)·e there.
#[test]
fn tampered_gains_and_headway_move_the_equilibrium_as_the_cacc_law_says() {
    let (v, kp, h) = (20.0, 0.7, 0.6);
    let mut sc = constant_leader(v, 1.0, 0.0, 150.0);
    sc.attack.delta_kp = step(1.0, 0.0, None);
    let (rows, _) = trace(&sc);
    let last = rows.last().unwrap();
    let e = -1.0 / (2.0 * kp);
    assert!((last.e - e).abs() < 1e-9, "e = {}", last.e);
    assert!((last.r_u - kp * e).abs() < 1e-9, "r_u = {}", last.r_u);
    // The motion estimator's nominal law explains −k_p·e of the request, the rest is the attack.
    assert!((last.r_v - (1.0 + kp * e)).abs() < 1e-9, "r_v = {}", last.r_v);

    let mut sc = constant_leader(v, 0.0, 0.0, 150.0);
    sc.attack.delta_h = step(0.5, 0.0, None);
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    let last = rows.last().unwrap();
    assert!((last.d - (sc.cacc.dr + 1.5 * h * v)).abs() < 1e-9, "d = {}", last.d);
    assert!((last.e - 0.5 * h * v).abs() < 1e-9, "e = {}", last.e);
    assert!((last.r_u - (-kp * 0.5 * h * v)).abs() < 1e-9, "r_u = {}", last.r_u);
}

/// ΔV in the ideal loop: the BMS drives the sensed power (V + ΔV)(I + ΔI) to P_req, so
/// I = P_req/(V + ΔV) − ΔI and the delivered power is P = P_req·V/(V + ΔV) − V·ΔI; the battery
/// residual jumps by ΔV at the onset (V̂ is continuous).
#[test]
fn a_voltage_sensor_attack_scales_the_delivered_power_by_v_over_v_plus_dv() {
    for (dv, di) in [(-0.3, 0.0), (0.25, 1.5)] {
        let mut sc = Scenario { stop_time: 60.0, ..Scenario::nominal() };
        sc.attack.delta_v = step(dv, 20.0, None);
        sc.attack.delta_i = step(di, 20.0, None);
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none(), "{:?}", r.error);
        let mut checked = 0;
        for o in rows.iter().filter(|o| o.bms_limit == 0.0) {
            let current = o.p_req / (o.voltage + o.delta_v) - o.delta_i;
            assert!((o.current - current).abs() <= 1e-9 * (1.0 + current.abs()), "t = {}", o.time);
            let power = o.p_req * o.voltage / (o.voltage + o.delta_v) - o.voltage * o.delta_i;
            assert!((o.power - power).abs() <= 1e-8 * (1.0 + power.abs()), "t = {}", o.time);
            checked += (o.delta_v != 0.0) as usize;
        }
        assert!(checked > 3000, "{checked} rows under attack");
        let before = rows.iter().rfind(|o| o.time < 20.0).unwrap();
        // The first row after the step where the attack was applied.
        let onset = rows.iter().find(|o| o.time > 20.0 + 1e-9).unwrap();
        assert!(before.r_b.abs() < 1e-12);
        assert!((onset.r_b - dv).abs() < 2e-3 + 0.01 * di.abs(), "r_b = {} at the onset", onset.r_b);
    }
}

fn us06_window(loss: f64, from: f64, to: f64) -> Scenario {
    let mut sc = Scenario { stop_time: 200.0, ..Scenario::nominal() };
    sc.attack.loss = step(loss, from, Some(to));
    sc
}

/// A jammed window [100, 110) s: the receiver holds what it had at 100 s, then receives again;
/// with the ACC fallback the request is k_p e + k_d ė (the radar's closing speed, no a_c).
#[test]
fn a_jammed_window_holds_the_last_data_or_falls_back_to_acc() {
    let (rows, r) = trace(&us06_window(1.0, 100.0, 110.0));
    assert!(r.error.is_none(), "{:?}", r.error);
    let at = |t: f64| rows.iter().find(|o| o.time >= t - 1e-9).unwrap();
    let start = at(100.0);
    assert_eq!(start.link_lost, 0.0, "the slot at 100 s is taken at the next step");
    let held = (start.w_c, start.a_c);
    for o in rows.iter().filter(|o| o.time > 100.0 + 1e-9 && o.time < 110.0 - 1e-9) {
        assert_eq!((o.link_lost, o.w_c_rx, o.a_c_rx), (1.0, held.0, held.1), "t = {}", o.time);
    }
    let after = at(110.05);
    assert_eq!((after.link_lost, after.w_c_rx), (0.0, after.w_c));
    let (nominal, _) = trace(&Scenario { stop_time: 200.0, ..Scenario::nominal() });
    let moved = rows.iter().zip(&nominal).map(|(a, b)| (a.d - b.d).abs()).fold(0.0, f64::max);
    assert!(moved > 0.1, "holding stale data moves the follower ({moved} m)");

    let mut sc = us06_window(1.0, 100.0, 110.0);
    sc.link.fallback = Fallback::Acc;
    let (rows, _) = trace(&sc);
    let (kp, kd) = (sc.cacc.kp, sc.cacc.kd);
    let inside: Vec<_> = rows.iter().filter(|o| o.time > 100.0 + 1e-9 && o.time < 110.0 - 1e-9).collect();
    assert_eq!(inside.len(), 999);
    for o in inside {
        let acc = kp * o.e + kd * o.e_dot;
        assert!((o.u_req - acc).abs() < 1e-12, "t = {}: {} vs ACC {acc}", o.time, o.u_req);
    }
}

/// Random losses: one seed, one loss pattern (bitwise the same run); another seed, another;
/// the share of lost packets is the probability.
#[test]
fn random_losses_are_deterministic_per_seed() {
    let run = |seed: u64| {
        let mut sc = us06_window(0.3, 50.0, 150.0);
        sc.link.seed = seed;
        let mut m = Model::new(sc.params()).unwrap();
        let mut lost = Vec::new();
        for k in 0..20_000 {
            let t = k as f64 * 0.01;
            m.set_inputs(sc.attack.inputs(t)).unwrap();
            m.advance_to((k + 1) as f64 * 0.01).unwrap();
            lost.push(m.outputs().unwrap().link_lost);
        }
        (m.snapshot(), lost, m.lost_packets())
    };
    let (a, lost_a, n_a) = run(7);
    let (b, lost_b, _) = run(7);
    let (_, lost_c, n_c) = run(8);
    assert!(a == b && lost_a == lost_b, "one seed, one run");
    assert_ne!(lost_a, lost_c, "another seed, other losses");
    // 1000 slots in [50, 150) s; standard error √(0.21/1000) ≈ 0.014.
    for n in [n_a, n_c] {
        let rate = n as f64 / 1000.0;
        assert!((rate - 0.3).abs() < 0.05, "loss rate {rate}");
    }
    assert!(lost_a[..5000].iter().chain(&lost_a[15_010..]).all(|x| *x == 0.0), "only inside the window");
}

/// A delayed link delivers the sender's data of t − δ (on the output grid: the nominal run's
/// w_c and a_c 35 rows earlier), and its steps split at the shifted kinks: RK4 keeps its order.
#[test]
fn a_delayed_link_delivers_the_data_of_t_minus_delay_at_fourth_order() {
    let mut sc = Scenario { stop_time: 100.0, ..Scenario::nominal() };
    sc.attack.delay = step(0.35, 0.0, None);
    let (rows, r) = trace(&sc);
    assert!(r.error.is_none(), "{:?}", r.error);
    for k in 35..rows.len() {
        let (o, src) = (&rows[k], &rows[k - 35]);
        assert!((o.w_c_rx - src.w_c).abs() < 1e-9, "t = {}", o.time);
        // At a kink of the sender's data the row shows the piece after it; the delayed row
        // (whose grid time lies a rounding away from the shifted kink) may show either.
        let kink = (src.time - src.time.round()).abs() < 1e-9;
        assert!(kink || (o.a_c_rx - src.a_c).abs() < 1e-12, "t = {}", o.time);
    }
    // Before the start the sender cruised at its initial speed (US06 starts at rest).
    assert_eq!((rows[10].w_c_rx, rows[10].a_c_rx), (0.0, 0.0));
    // Convergence on a stretch of HWFET without stops (the delay makes e ≠ 0).
    let gap = |h: f64| {
        let mut sc = Scenario { stop_time: 40.0, output_interval: 0.1, ..Scenario::nominal() };
        sc.leader.profile = LeaderProfile::Hwfet;
        sc.leader.time_offset = 30.0;
        sc.solver.internal_step = h;
        sc.attack.delay = step(0.35, 0.0, None);
        trace(&sc).0.last().unwrap().d
    };
    let (g1, g2, g3) = (gap(0.02), gap(0.01), gap(0.005));
    let ratio = (g1 - g2) / (g2 - g3);
    assert!(ratio > 12.0, "error ratio {ratio} on halving h (16 at fourth order)");
}

/// The external leader's delayed data come from the input history kept in the state: a platoon
/// master feeding US06 every 0.01 s gives the built-in leader's delayed run; a history too short
/// for the delay is an error naming it.
#[test]
fn the_external_leader_is_delayed_from_its_input_history() {
    let delay = 0.5;
    let mut builtin = Scenario { stop_time: 30.0, ..Scenario::nominal() };
    builtin.attack.delay = step(delay, 0.0, None);
    let (want, _) = trace(&builtin);
    let (source, _) = trace(&Scenario { stop_time: 30.0, ..Scenario::nominal() });
    let mut p = builtin.params();
    p.leader.profile = LeaderProfile::External;
    let mut m = Model::new(p).unwrap();
    let feed = |o: &Outputs| Inputs { w_c: o.w_c, a_c: o.a_c, delay, ..Default::default() };
    m.set_inputs(feed(&source[0])).unwrap();
    m.initialize();
    for k in 0..3000 {
        m.set_inputs(feed(&source[k])).unwrap();
        m.advance_to((k + 1) as f64 * 0.01).unwrap();
        let (got, want) = (m.outputs().unwrap(), &want[k + 1]);
        assert!((got.w_c_rx - want.w_c_rx).abs() < 1e-9, "t = {}", want.time);
        assert!((got.d - want.d).abs() < 1e-8, "t = {}: {} vs {}", want.time, got.d, want.d);
    }
    // 0.001-s communication steps keep 0.256 s of history: not enough for 0.5 s.
    let mut m = Model::new(p).unwrap();
    m.set_inputs(Inputs { w_c: 10.0, delay, ..Default::default() }).unwrap();
    m.initialize();
    let e = (0..1000)
        .find_map(|k| {
            m.step(0.001, Inputs { w_c: 10.0 + 0.001 * k as f64, a_c: 1.0, delay, ..Default::default() })
                .err()
        })
        .expect("the history runs out");
    assert!(matches!(e, ModelError::LinkHistory { capacity: 256, .. }), "{e}");
    assert!(e.to_string().contains("attack.delay"), "{e}");
}

#[test]
fn out_of_range_attack_inputs_are_errors_naming_the_input_and_range() {
    let mut m = Model::new(Scenario::nominal().params()).unwrap();
    let cases = [
        (Inputs { delta_v: 1.5, ..Default::default() }, "attack.delta_v", "[-1, 1]"),
        (Inputs { loss: -0.1, ..Default::default() }, "attack.loss", "[0, 1]"),
        (Inputs { delta_h: -1.0, ..Default::default() }, "attack.delta_h", "(-1, 10]"),
        (Inputs { delta_kp: 11.0, ..Default::default() }, "attack.delta_kp", "[-1, 10]"),
        (Inputs { delay: 2.5, ..Default::default() }, "attack.delay", "`link.max_delay`"),
    ];
    for (inputs, name, range) in cases {
        let e = m.set_inputs(inputs).unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")) && e.contains(range), "{e}");
    }
    assert!(matches!(
        m.set_inputs(Inputs { delta_w: f64::NAN, ..Default::default() }),
        Err(ModelError::NonFiniteInput { name: "delta_w", .. })
    ));
}

/// A tampered controller RK4 cannot integrate (SPEC §17.4): with a short powertrain lag
/// (τ = 0.2 s, nominal loop fast mode −(1 + h·k_d)/τ = −8 1/s) k_d and h at 11 times nominal move
/// it to ≈ −(1 + 11h·11k_d)/τ ≈ −368 1/s, h·μ ≈ 3.7 outside RK4's region: refused when set, the
/// message naming the inputs, and a bound on δ_kd that passes when applied. The defaults' lag
/// (0.6 s) passes every tampering in range.
#[test]
fn tampered_gains_rk4_cannot_integrate_are_refused_with_the_inputs_named() {
    let all = Inputs { delta_kp: 10.0, delta_kd: 10.0, delta_h: 10.0, ..Default::default() };
    let mut m = Model::new(Scenario::nominal().params()).unwrap();
    m.set_inputs(all).unwrap();

    let mut p = Scenario::nominal().params();
    p.vehicle.tau = 0.2;
    let mut m = Model::new(p).unwrap();
    let e = m.set_inputs(all).unwrap_err();
    let ModelError::Stiff(stiff) = &e else { panic!("{e}") };
    let text = e.to_string();
    for name in ["attack.delta_kp", "attack.delta_kd", "attack.delta_h", "vehicle.tau", "too stiff"] {
        assert!(text.contains(name), "{name} missing: {text}");
    }
    let kd = stiff.remedies.iter().find(|r| r.name == "attack.delta_kd").expect("a bound on δ_kd");
    assert!(!kd.at_least && kd.bound > -1.0 && kd.bound < 10.0, "{kd}");
    // The refused inputs were not taken; the bound passes.
    assert_eq!(m.inputs().delta_kd, 0.0);
    m.set_inputs(Inputs { delta_kd: kd.bound, ..all }).unwrap();
    m.advance_to(1.0).unwrap();
    assert!(m.outputs().unwrap().d.is_finite());
}

/// What each residual sees of each attack at steady cruise behind a constant-speed leader
/// (SPEC §17.6). Undetectable by construction — every output the attack-free run's — are the
/// tampered gains k_p, k_d on an error-free trajectory (e = ė = 0: the gains multiply zero), and
/// a jammed or delayed link of a constant leader (the held or delayed data are the true ones).
/// A ΔV at cruise leaves the motion alone (the request is 0) but not r_b.
#[test]
fn each_residual_sees_what_its_construction_says() {
    type Set = fn(&mut Attack);
    let cases: [(&str, Set, [bool; 5]); 9] = [
        // attack, profile, seen by [r_v, r_b, r_link, r_u, the motion (d)]
        ("delta_a", |a| a.delta_a = step(1.0, 10.0, None), [true, false, true, false, true]),
        ("delta_w", |a| a.delta_w = step(1.0, 10.0, None), [true, false, true, false, true]),
        ("delta_i", |a| a.delta_i = step(-2.0, 10.0, None), [true, true, false, false, true]),
        ("delta_v", |a| a.delta_v = step(0.2, 10.0, None), [false, true, false, false, false]),
        ("delta_h", |a| a.delta_h = step(0.3, 10.0, None), [true, false, false, true, true]),
        ("delta_kp", |a| a.delta_kp = step(0.5, 10.0, None), [false, false, false, false, false]),
        ("delta_kd", |a| a.delta_kd = step(-0.5, 10.0, None), [false, false, false, false, false]),
        ("loss", |a| a.loss = step(1.0, 10.0, Some(50.0)), [false, false, false, false, false]),
        ("delay", |a| a.delay = step(1.5, 10.0, None), [false, false, false, false, false]),
    ];
    let base = constant_leader(20.0, 0.0, 0.0, 60.0);
    let (nominal, _) = trace(&base);
    for (name, set, seen) in cases {
        let mut sc = base.clone();
        set(&mut sc.attack);
        let (rows, r) = trace(&sc);
        assert!(r.error.is_none(), "{name}: {:?}", r.error);
        let peak = |f: fn(&Outputs) -> f64| rows.iter().map(|o| f(o).abs()).fold(0.0, f64::max);
        let moved = rows.iter().zip(&nominal).map(|(a, b)| (a.d - b.d).abs()).fold(0.0, f64::max);
        let got = [
            peak(|o| o.r_v),
            peak(|o| o.r_b),
            peak(|o| o.r_link_w).max(peak(|o| o.r_link_a)),
            peak(|o| o.r_u),
            moved,
        ];
        for (k, what) in ["r_v", "r_b", "r_link", "r_u", "gap"].iter().enumerate() {
            if seen[k] {
                assert!(got[k] > 1e-3, "{name}: {what} = {} should see it", got[k]);
            } else {
                assert!(got[k] < 1e-12, "{name}: {what} = {} should not", got[k]);
            }
        }
        if !seen.contains(&true) {
            // Undetectable by construction: the run is the attack-free one (up to the round-off
            // of the tampered gains times an error that is 0 to round-off).
            let same = rows
                .iter()
                .zip(&nominal)
                .all(|(a, b)| (a.d - b.d).abs() < 1e-12 && (a.e - b.e).abs() < 1e-12);
            assert!(same, "{name}: not the attack-free run");
        }
    }
}

/// The tampered gains are latent: harmless on an error-free trajectory, they change the
/// response to the next disturbance — and then r_u sees them.
#[test]
fn tampered_gains_show_once_the_error_is_excited() {
    let mut sc = constant_leader(20.0, 0.0, 0.0, 60.0);
    sc.attack.delta_kp = step(-0.5, 0.0, None);
    sc.attack.delta_a = step(1.0, 30.0, None);
    let (rows, _) = trace(&sc);
    assert!(rows.iter().filter(|o| o.time < 30.0).all(|o| o.r_u.abs() < 1e-12));
    let last = rows.last().unwrap();
    assert!((last.e - (-1.0 / 0.35)).abs() < 1e-6, "e = {}", last.e);
    assert!((last.r_u - (-0.35 * last.e)).abs() < 1e-6, "r_u = {}", last.r_u);
}

/// The oracle knows every attack: Δw, the tampered headway and ΔV (with ΔI) at cruise it
/// cancels at each sample, so the gap stays within a small fraction of the undefended shift.
#[test]
fn the_oracle_cancels_the_new_attacks() {
    type Set = fn(&mut Attack);
    let cases: [(&str, Set); 4] = [
        ("delta_w", |a| a.delta_w = step(2.0, 10.0, None)),
        ("delta_h", |a| a.delta_h = step(0.5, 10.0, None)),
        ("delta_v+delta_i", |a| {
            a.delta_v = step(-0.4, 10.0, None);
            a.delta_i = step(-3.0, 10.0, None);
        }),
        ("coordinated", |a| a.delta_a = step(0.5, 10.0, Some(12.0))),
    ];
    for (name, set) in cases {
        let mut sc = constant_leader(20.0, 0.0, 0.0, 80.0);
        sc.link.coordinated = true;
        set(&mut sc.attack);
        let max_e = |mode: DefenderMode| {
            let mut sc = sc.clone();
            sc.defender.mode = mode;
            let (rows, r) = trace(&sc);
            assert!(r.error.is_none(), "{name}: {:?}", r.error);
            rows.iter().map(|o| o.e.abs()).fold(0.0, f64::max)
        };
        let (off, oracle) = (max_e(DefenderMode::Off), max_e(DefenderMode::Oracle));
        assert!(off > 0.5, "{name}: the attack moves the undefended follower ({off} m)");
        assert!(oracle < 0.02 * off, "{name}: oracle {oracle} m vs off {off} m");
    }
}

/// The model state with the link's fields (a lost packet held, the coordinated offset, the
/// external leader's history) round-trips through the codec, and the restored model continues
/// bitwise.
#[test]
fn the_state_with_the_link_round_trips_and_continues_bitwise() {
    let mut p = Scenario::nominal().params();
    p.leader.profile = LeaderProfile::External;
    p.link.coordinated = true;
    let inputs = |k: u32| Inputs {
        w_c: 10.0 + 0.01 * k as f64,
        a_c: 1.0,
        delta_a: 0.3,
        loss: 0.5,
        delay: 0.2,
        delta_kd: 0.1,
        ..Default::default()
    };
    let mut m = Model::new(p).unwrap();
    m.set_inputs(inputs(0)).unwrap();
    m.initialize();
    for k in 0..500 {
        m.step(0.01, inputs(k)).unwrap();
    }
    let s = m.snapshot();
    let mut blob = Vec::new();
    codec::encode(&s, &mut Writer(&mut blob));
    assert_eq!(blob.len(), codec::ENCODED_LEN);
    let back = codec::decode(&mut Reader::new(&blob)).unwrap();
    assert!(back == s);
    codec::check_consistent(&back, &p, 0.0).unwrap();
    let mut restored = Model::new(p).unwrap();
    restored.restore(&back);
    for k in 500..700 {
        m.step(0.01, inputs(k)).unwrap();
        restored.step(0.01, inputs(k)).unwrap();
    }
    assert!(m.snapshot() == restored.snapshot());
    assert!(m.lost_packets() > 0);
}
