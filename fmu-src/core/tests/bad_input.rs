//! Bad input gets a clear error naming the field and its range (and file and line), and a run
//! stopped by a model condition keeps everything computed before it.

use caev_core::battery::{CellParams, MAX_SHELLS};
use caev_core::scenario::{run, Scenario, ScenarioError};
use caev_core::{DefenderMode, Inputs, Model, ModelError, Params};
use rstest::rstest;

fn param_error(p: Params) -> String {
    Model::new(p).unwrap_err().to_string()
}

#[rstest]
#[case::headway(|p: &mut Params| p.cacc.h = 0.0, "cacc.h")]
#[case::negative_headway(|p: &mut Params| p.cacc.h = -0.6, "cacc.h")]
#[case::lag(|p: &mut Params| p.vehicle.tau = 0.0, "vehicle.tau")]
#[case::nan_gain(|p: &mut Params| p.cacc.kp = f64::NAN, "cacc.kp")]
#[case::inf_kappa(|p: &mut Params| p.bms.kappa = f64::INFINITY, "bms.kappa")]
#[case::shells(|p: &mut Params| p.battery.shells = 2, "battery.shells")]
#[case::too_many_shells(|p: &mut Params| p.battery.shells = MAX_SHELLS + 1, "battery.shells")]
#[case::radius(|p: &mut Params| p.battery.anode.radius = -2e-6, "battery.anode.radius")]
#[case::diffusivity(|p: &mut Params| p.battery.cathode.diffusivity = -1e-14, "battery.cathode.diffusivity")]
#[case::c_init(|p: &mut Params| p.battery.anode.c_init = 40000.0, "battery.anode.c_init")]
#[case::window(|p: &mut Params| p.battery.v_max = 2.0, "battery.v_max")]
#[case::sample_time(|p: &mut Params| p.defender.sample_time = 0.0, "defender.sample_time")]
#[case::bounds(|p: &mut Params| p.defender.a_min = 1.0, "defender.a_min")]
#[case::step(|p: &mut Params| p.solver.internal_step = 0.0, "solver.internal_step")]
fn out_of_range_parameters_are_named(#[case] edit: fn(&mut Params), #[case] name: &str) {
    let mut p = Params::default();
    edit(&mut p);
    let msg = param_error(p);
    assert!(msg.contains(&format!("`{name}`")), "{msg}");
    assert!(msg.contains("allowed range"), "{msg}");
}

#[test]
fn range_is_printed() {
    let mut p = Params::default();
    p.battery.shells = 1;
    let msg = param_error(p);
    assert!(msg.contains("[3, 64]"), "{msg}");
    let _ = CellParams::default();
}

#[test]
fn malformed_scenarios_name_file_and_line() {
    let e = Scenario::from_str_named("name = \"x\"\n[leader]\nprofile = \"wltp\"\n", "s.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("s.toml: line 3") && msg.contains("wltp"), "{msg}");
    let e = Scenario::from_str_named("[cacc]\nh = 0.6\nkq = 1\n", "s.toml").unwrap_err();
    assert!(e.to_string().contains("line 3") && e.to_string().contains("kq"), "{e}");
    let e = Scenario::from_str_named("[cacc]\nh = -1.0\n", "bad.toml").unwrap_err();
    assert!(matches!(e, ScenarioError::Invalid { .. }) && e.to_string().contains("cacc.h"), "{e}");
    let e = Scenario::from_str_named(
        "{\"stop_time\": 10,\n \"attack\": {\"delta_a\": [{\"kind\": \"stepp\"}]}}",
        "s.json",
    )
    .unwrap_err();
    assert!(e.to_string().contains("line 2") && e.to_string().contains("stepp"), "{e}");
    let e = Scenario::from_str_named(
        "[[attack.delta_a]]\nkind = \"pulse\"\namplitude = 1\nperiod = 2\nwidth = 3\n",
        "p.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("attack.delta_a[0].width"), "{e}");
    let e = Scenario::from_str_named(
        "[[attack.delta_i]]\nkind = \"step\"\nmagnitude = 1\nonset = 5\nend = 2\n",
        "p.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("attack.delta_i[0].end"), "{e}");
    assert!(Scenario::load(std::path::Path::new("/nonexistent/x.toml"))
        .unwrap_err()
        .to_string()
        .contains("/nonexistent/x.toml"));
}

#[test]
fn scenario_file_round_trip() {
    let text = r#"
name = "ramp"
stop_time = 30.0
[leader]
profile = "hwfet"
time_offset = 100.0
[defender]
mode = "baseline"
[[attack.delta_a]]
kind = "ramp"
slope = 0.5
onset = 5.0
limit = 8.0
[[attack.delta_i]]
kind = "sine"
amplitude = 3.0
frequency = 0.1
"#;
    let sc = Scenario::from_str_named(text, "ramp.toml").unwrap();
    assert_eq!(sc.defender.mode, DefenderMode::Baseline);
    assert_eq!(sc.attack.value(10.0).0, 2.5);
    assert_eq!(sc.attack.value(100.0).0, 8.0);
    let r = run(&sc, None, |_| {}).unwrap();
    assert!(r.error.is_none());
    let json = serde_json::to_string(&sc).unwrap();
    assert_eq!(Scenario::from_str_named(&json, "x.json").unwrap(), sc);
}

#[test]
fn non_finite_inputs_are_rejected_and_state_kept() {
    let mut m = Model::new(Params::default()).unwrap();
    m.step(0.5, Inputs::default()).unwrap();
    let before = m.snapshot();
    let e = m.step(0.01, Inputs::attack(f64::NAN, 0.0)).unwrap_err();
    assert!(matches!(e, ModelError::NonFiniteInput { name: "delta_a", .. }), "{e}");
    let e = m.step(0.01, Inputs::attack(0.0, f64::INFINITY)).unwrap_err();
    assert!(e.to_string().contains("delta_i"), "{e}");
    assert!(matches!(m.step(f64::NAN, Inputs::default()), Err(ModelError::BadStep { .. })));
    assert!(matches!(m.step(-0.1, Inputs::default()), Err(ModelError::BadStep { .. })));
    assert_eq!(m.snapshot(), before);
}

/// A request beyond the cell's deliverable power, with the BMS current limit off (the
/// unlimited loop): typed error with the time and the request.
#[test]
fn impossible_power_request_stops_with_typed_error() {
    let mut sc = Scenario::nominal();
    sc.bms.current_limit = false;
    sc.stop_time = 100.0;
    sc.attack = caev_core::Attack::steps(3000.0, 0.0, 40.0);
    let mut last_t = 0.0;
    let r = run(&sc, None, |o| {
        assert!(o.voltage.is_finite() && o.current.is_finite());
        last_t = o.time;
    })
    .unwrap();
    let e = r.error.expect("must fail");
    let ModelError::NoPowerSolution { time, p_req, p_max, .. } = e else { panic!("{e}") };
    assert!((40.0..40.02).contains(&time), "t = {time}");
    assert!(p_req > p_max && p_max > 0.0);
    // Everything before the onset was produced.
    assert!((last_t - 40.0).abs() < 1e-9, "last output at {last_t}");
    assert!(e.to_string().contains("P_req"));
}

/// Heavy regenerative charging pushes V above 4.2 V: a typed voltage-window error carrying the
/// time, or, with the `warn` policy, a count of violations and a completed run (with the BMS
/// current limit off; with it on, V never leaves the window: `plant_limits.rs`).
#[test]
fn voltage_window() {
    let mut sc = Scenario::nominal();
    sc.bms.current_limit = false;
    sc.stop_time = 30.0;
    sc.attack = caev_core::Attack::steps(0.0, 200.0, 10.0);
    let r = run(&sc, None, |_| {}).unwrap();
    match r.error {
        Some(ModelError::VoltageWindow { time, voltage, .. }) => {
            assert!(time >= 10.0 && voltage > 4.2);
        }
        other => panic!("{other:?}"),
    }
    sc.solver.voltage_window = caev_core::model::WindowPolicy::Warn;
    let mut m = Model::new(sc.params()).unwrap();
    for k in 0..3000 {
        let t = k as f64 * 0.01;
        m.step(0.01, Inputs::attack(0.0, sc.attack.value(t).1)).unwrap();
    }
    assert!(m.window_violations() > 0);
}

#[test]
fn unknown_cycle_name() {
    assert!(caev_core::leader::LeaderProfile::from_name("wltp").is_none());
    assert_eq!(
        caev_core::leader::LeaderProfile::from_name("US06"),
        Some(caev_core::leader::LeaderProfile::Us06)
    );
}
