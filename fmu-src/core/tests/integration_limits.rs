//! Never a wrong answer reported as success (SPEC §9): stiff combinations of in-range
//! parameters are refused naming the parameters and the bound, a non-finite value is an error
//! naming the variable and the time, forged states are refused, and every call's work is
//! bounded. Each reproduction here ran to a wrong answer, NaN or a hang before these checks.

use caev_core::battery::{Cell, CellParams, CellRun, CurrentProfile};
use caev_core::leader::LeaderProfile;
use caev_core::model::codec::{self, Reader, Writer};
use caev_core::model::stiffness::{check_vehicle, power_gains};
use caev_core::scenario::{Scenario, ScenarioError};
use caev_core::{DefenderMode, Inputs, Model, ModelError, Params, SIGNALS};

fn refused(edit: impl Fn(&mut Params)) -> String {
    let mut p = Params::default();
    edit(&mut p);
    match Model::new(p) {
        Err(ModelError::Stiff(e)) => e.to_string(),
        Err(other) => panic!("expected a stiffness refusal, got {other}"),
        Ok(_) => panic!("expected a stiffness refusal, the model was built"),
    }
}

fn builds(edit: impl Fn(&mut Params)) -> Model {
    let mut p = Params::default();
    edit(&mut p);
    Model::new(p).unwrap_or_else(|e| panic!("{e}"))
}

/// Every output of `m` over `secs` seconds (0.1-s calls) with `inputs`, all finite.
fn run_finite(m: &mut Model, secs: f64, inputs: Inputs) -> Vec<caev_core::Outputs> {
    let n = (secs / 0.1).round() as usize;
    (0..n)
        .map(|_| {
            m.step(0.1, inputs).unwrap_or_else(|e| panic!("{e}"));
            let o = m.outputs().unwrap_or_else(|e| panic!("{e}"));
            assert!(SIGNALS.iter().all(|s| (s.get)(&o).is_finite()), "{o:?}");
            o
        })
        .collect()
}

#[test]
fn a_stiff_powertrain_lag_is_refused_with_the_bound_that_works() {
    // The reproductions: τ = 0.004 hung, 0.0036 / 0.0035 reported a −3070 m collision.
    for tau in [0.004, 0.0036, 0.0035] {
        let msg = refused(|p| p.vehicle.tau = tau);
        for part in [
            format!("vehicle.tau = {tau} s"),
            "solver.internal_step = 0.01 s".into(),
            "vehicle/CACC closed loop too stiff for RK4".into(),
            "use vehicle.tau ≥ 0.005745 s".into(),
        ] {
            assert!(msg.contains(&part), "{msg} lacks {part}");
        }
    }
    // The scenario file of the issue is refused at load, naming the file.
    let text = "name=\"t\"\nstop_time=60\n[vehicle]\ntau=0.004\n";
    let e = Scenario::from_str_named(text, "t.toml").unwrap_err();
    assert!(matches!(e, ScenarioError::Invalid { .. }), "{e}");
    assert!(e.to_string().starts_with("t.toml: vehicle.tau = 0.004 s"), "{e}");
    // The suggested bounds work: the lag shown, or the step shown, and the run stays finite.
    let mut m = builds(|p| p.vehicle.tau = 0.005745);
    run_finite(&mut m, 20.0, Inputs::default());
    builds(|p| {
        p.vehicle.tau = 0.004;
        p.solver.internal_step = 0.006963;
    });
}

#[test]
fn the_lag_bound_is_tight_and_follows_the_gains() {
    let p = Params::default();
    let gains = power_gains(&p);
    let at = |tau: f64, h: f64| check_vehicle(&p.cacc, tau, &gains, h);
    assert!(at(0.005745, 0.01).is_ok());
    assert!(at(0.005745 * 0.999, 0.01).is_err(), "a bound 0.1 % lower fails");
    assert!(at(0.004, 0.006963).is_ok() && at(0.004, 0.006963 * 1.001).is_err());
    // The check is a function of the gains (as they may change during a run): a tenfold k_d
    // makes the default lag stiff at a long step.
    let mut c = p.cacc;
    c.kd *= 10.0;
    assert!(check_vehicle(&p.cacc, 0.6, &gains, 0.5).is_ok());
    let e = check_vehicle(&c, 0.6, &gains, 0.5).unwrap_err().to_string();
    assert!(e.contains("cacc.kd = 10 1/s") && e.contains("use vehicle.tau ≥"), "{e}");
    // The default setting has a margin of 100 on the internal step.
    assert!(at(0.6, 1.0).is_ok());
}

#[test]
fn a_stiff_estimator_pole_is_refused() {
    // λ = 280 gave a collision without an attack, λ ≥ 300 ±1e305 and NaN with status OK.
    for lambda in [280.0, 300.0] {
        let msg = refused(|p| p.residual.lambda = lambda);
        assert!(msg.contains(&format!("residual.lambda = {lambda} 1/s")), "{msg}");
        assert!(
            msg.contains("motion estimator too stiff") && msg.contains("residual.lambda ≤ 278.5"),
            "{msg}"
        );
    }
    // λ = 0 selects 1/τ: checked alone (the vehicle's saturated mode −1/τ refuses such a lag
    // first in a model), the message says so.
    let mut p = Params::default();
    p.vehicle.tau = 0.0035;
    let msg = caev_core::model::stiffness::check_estimator(&p).unwrap_err().to_string();
    assert!(
        msg.contains("residual.lambda = 0 selects λ = 1/vehicle.tau") && msg.contains("vehicle.tau = 0.0035"),
        "{msg}"
    );
    // Just inside the bound the attack-free residual stays at round-off for 60 s.
    let mut m = builds(|p| {
        p.residual.lambda = 278.5;
        p.defender.mode = DefenderMode::Baseline;
    });
    let out = run_finite(&mut m, 60.0, Inputs::default());
    let worst = out.iter().map(|o| o.r_v.abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |r_v| = {worst}");
    assert!(m.metrics().min_margin >= -1e-9, "{:?}", m.metrics());
    // The scenario file, by name.
    let text = "name=\"l\"\nstop_time=60\n[residual]\nlambda=280\n[defender]\nmode=\"baseline\"\n";
    let e = Scenario::from_str_named(text, "l.toml").unwrap_err().to_string();
    assert!(e.starts_with("l.toml: residual.lambda = 280 1/s"), "{e}");
}

#[test]
fn a_stiff_observer_gain_is_refused() {
    let msg = refused(|p| p.residual.observer_gain = 1e6);
    assert!(msg.contains("residual.observer_gain = 1000000 1/(V.s)"), "{msg}");
    assert!(msg.contains("residual.observer_gain ≤ 1.113 1/(V.s)") && msg.contains("g = 89.8 V"), "{msg}");
    let mut m = builds(|p| p.residual.observer_gain = 1.113);
    let out = run_finite(&mut m, 10.0, Inputs::attack(0.0, -2.0));
    assert!(out.iter().all(|o| o.r_b.abs() < 1.0), "r_b stays a residual");
}

#[test]
fn a_diffusion_too_fast_for_any_step_names_the_diffusivity_and_its_bound() {
    // It was reported as "`solver.internal_step` = 0.01 is outside (0, 0]".
    let msg = refused(|p| p.battery.anode.diffusivity = 1e300);
    assert!(msg.starts_with("battery.anode.diffusivity = 1e300 m2/s"), "{msg}");
    assert!(msg.contains("shorter than any allowed internal step (≥ 1e-6 s)"), "{msg}");
    assert!(
        msg.contains("use battery.anode.diffusivity ≤ 6.551e-13 m2/s") && !msg.contains("(0, 0]"),
        "{msg}"
    );
    // A diffusion that a shorter step resolves offers that step too.
    let msg = refused(|p| p.battery.cathode.diffusivity = 1e-12);
    assert!(
        msg.contains("battery.cathode.diffusivity ≤ 6.551e-13")
            && msg.contains("solver.internal_step ≤ 0.006551")
    );
    // The standalone cell run refuses it the same way instead of taking steps of 0 s.
    let cell = Cell::new(CellParams {
        anode: caev_core::battery::ElectrodeParams { diffusivity: 1e300, ..CellParams::default().anode },
        ..CellParams::default()
    })
    .unwrap();
    let prof = CurrentProfile::constant(1.0);
    let e = CellRun::new(cell).run(&prof, 10.0, 0.1, 1, true, |_| {}).unwrap_err().to_string();
    assert!(e.contains("battery.anode.diffusivity = 1e300"), "{e}");
}

#[test]
fn non_finite_values_are_errors_naming_the_variable_and_the_time() {
    // ΔI ≥ 1e155 gave r_b = inf and v_hat = −inf with status OK.
    let mut m = Model::new(Params::default()).unwrap();
    let e = m.step(0.01, Inputs::attack(0.0, 1e155)).unwrap_err();
    assert!(matches!(e, ModelError::NonFinite { time, .. } if time == 0.0), "{e}");
    assert!(e.to_string().contains("V_hat"), "{e}");
    assert!(m.outputs().is_err(), "no output with those inputs either");
    // The model is usable again with finite inputs (nothing non-finite was stored).
    m.step(0.01, Inputs::attack(0.0, -2.0)).unwrap();
    assert!(m.outputs().unwrap().r_b.is_finite());
    // leader.initial_speed = 1e308 and a noise bias of 1e308 gave NaN r_v.
    for edit in [
        (|p: &mut Params| p.leader.initial_speed = 1e308) as fn(&mut Params),
        |p| p.noise.gap.bias = 1e308,
        |p| p.noise.pred_speed.bias = -1e308,
    ] {
        let mut p = Params::default();
        edit(&mut p);
        let mut m = Model::new(p).unwrap();
        let r =
            (0..10).try_for_each(|_| m.step(0.1, Inputs::default()).and_then(|_| m.outputs().map(|_| ())));
        let e = r.unwrap_err();
        assert!(e.time().is_some() && e.to_string().contains("non-finite"), "{e}");
    }
}

#[test]
fn the_work_of_a_call_and_the_time_grid_are_bounded() {
    // Internal step and agent sample have a lower bound …
    for edit in [(|p: &mut Params| p.solver.internal_step = 1e-300) as fn(&mut Params), |p| {
        p.defender.sample_time = 1e-300
    }] {
        let mut p = Params::default();
        edit(&mut p);
        let e = Model::new(p).unwrap_err().to_string();
        assert!(e.contains("[1e-6, "), "{e}");
    }
    // … and one call does at most 1e7 of them.
    let mut m = builds(|p| p.solver.internal_step = 1e-6);
    let e = m.step(100.0, Inputs::default()).unwrap_err();
    assert!(matches!(e, ModelError::TooMuchWork { .. }) && e.to_string().contains("internal steps"), "{e}");
    assert_eq!(m.time(), 0.0, "nothing was done");
    // A start so far from 0 that a step is below the grid's tolerance integrated nothing and
    // reported the new time; it is refused.
    let mut m = Model::with_start(Params::default(), 1e15, None).unwrap();
    let e = m.step(0.01, Inputs::default()).unwrap_err();
    assert!(matches!(e, ModelError::TimeResolution { .. }), "{e}");
    // Scenario files: the output interval and the number of rows.
    for (text, what) in [
        ("stop_time = 60\noutput_interval = 1e-300\n", "`output_interval` = 1e-300"),
        ("stop_time = 1e6\noutput_interval = 0.01\n", "[0.1, 1000000]"),
        ("stop_time = 1e300\noutput_interval = 1e294\n", "internal steps"),
        ("[solver]\ninternal_step = 1e-300\n", "`solver.internal_step` = 1e-300"),
    ] {
        let e = Scenario::from_str_named(text, "s.toml").unwrap_err().to_string();
        assert!(e.starts_with("s.toml: ") && e.contains(what), "{e}");
    }
    // The standalone cell run refuses a step of 1e-300 s.
    let run = CellRun::new(Cell::new(CellParams::default()).unwrap());
    let e = run.clone().run(&CurrentProfile::constant(1.0), 10.0, 1e-300, 1, true, |_| {}).unwrap_err();
    assert!(e.to_string().contains("internal step of the cell run"), "{e}");
    let e = run.clone().run(&CurrentProfile::constant(1.0), 1e12, 0.1, 1, true, |_| {}).unwrap_err();
    assert!(matches!(e, ModelError::TimeResolution { .. }), "{e}");
}

/// The state of `m` as codec bytes, with `patch` applied to the decoded continuous state.
fn patched(m: &Model, patch: impl Fn(&mut Vec<u8>)) -> Result<caev_core::State, String> {
    let mut b = Vec::new();
    codec::encode(&m.snapshot(), &mut Writer(&mut b));
    patch(&mut b);
    let s = codec::decode(&mut Reader::new(&b)).map_err(|e| e.0)?;
    codec::check_consistent(&s, m.params(), m.start_time()).map_err(|e| e.0)?;
    Ok(s)
}

/// Byte offset of `x[k]` in an encoded state (the time comes first).
fn x_at(k: usize) -> std::ops::Range<usize> {
    8 + 8 * k..16 + 8 * k
}

#[test]
fn forged_states_with_non_finite_or_impossible_values_are_refused() {
    let mut m = Model::new(Params::default()).unwrap();
    m.step(3.0, Inputs::attack(10.0, -2.0)).unwrap();
    assert!(patched(&m, |_| {}).is_ok());
    let set = |k: usize, v: f64| move |b: &mut Vec<u8>| b[x_at(k)].copy_from_slice(&v.to_le_bytes());
    // NaN in the gap, in a shell and in the charge (the state of the forged blob).
    for k in [0, 30, 6] {
        let e = patched(&m, set(k, f64::NAN)).unwrap_err();
        assert!(e.contains(&format!("continuous state[{k}] = NaN is not finite")), "{e}");
    }
    // A plant shell beyond c_max, an observer shell below 0 (first shells of the plant anode and
    // of the observer anode: the layout puts 7 fast states and 4 padding first).
    let m_sh = Params::default().battery.shells;
    let e = patched(&m, set(11, 40_000.0)).unwrap_err();
    assert!(e.contains("plant anode shell 0 concentration 40000"), "{e}");
    let obs = 11 + 2 * (m_sh + 4);
    let e = patched(&m, set(obs, -1.0)).unwrap_err();
    assert!(e.contains("observer anode shell 0 concentration -1"), "{e}");
}

#[test]
fn a_car_at_rest_with_the_actuator_pushing_never_stalls_a_step() {
    // At w = 0 with a tiny a > 0 and hard braking commanded, the located stop was at the start
    // of the step: no progress, the same state again, forever. Now the step is taken with the
    // brakes holding (ẇ = max(a, 0)) and the call returns.
    let mut p = Params::default();
    p.leader.profile = LeaderProfile::External;
    let mut m = Model::new(p).unwrap();
    let brake = Inputs { a_c: -50.0, ..Inputs::default() };
    m.set_inputs(brake).unwrap();
    m.initialize();
    let s = patched(&m, |b| {
        b[x_at(1)].copy_from_slice(&0.0f64.to_le_bytes());
        b[x_at(2)].copy_from_slice(&1e-20f64.to_le_bytes());
    })
    .unwrap();
    m.restore(&s.with_stale_aux());
    for _ in 0..100 {
        m.step(0.01, brake).unwrap();
        assert!(m.last_call_iterations() <= 3, "{}", m.last_call_iterations());
        assert!(m.vehicle().w >= 0.0, "the brakes hold: {:?}", m.vehicle());
    }
    assert!((m.time() - 1.0).abs() < 1e-12, "{}", m.time());
}

#[test]
fn scenario_inputs_that_nothing_drives_are_refused() {
    for (text, what) in [
        (
            "[leader]\nprofile = \"external\"\n",
            "`leader.profile` = \"external\" reads leader.w_c and leader.a_c",
        ),
        ("[defender]\nmode = \"external\"\n", "`defender.mode` = \"external\" reads defender.u_rl"),
    ] {
        let e = Scenario::from_str_named(text, "x.toml").unwrap_err().to_string();
        assert!(e.starts_with("x.toml: ") && e.contains(what) && e.contains("drives only the attack"), "{e}");
    }
    // The same through a run (`caev simulate --defender external` edits a loaded scenario).
    let mut sc = Scenario::nominal();
    sc.defender.mode = DefenderMode::External;
    let e = caev_core::scenario::run(&sc, None, |_| {}).unwrap_err();
    assert!(matches!(e, ModelError::Undriven { parameter: "defender.mode", .. }), "{e}");
}

#[test]
fn scenario_errors_carry_their_cause_once() {
    use std::error::Error;
    let e = Scenario::from_str_named("[cacc]\nh = -1.0\n", "bad.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.toml: parameter `cacc.h` = -1 is outside its allowed range (0, +inf) (finite)"
    );
    assert!(e.source().is_none(), "the message is the whole story");
    let e = Scenario::load(std::path::Path::new("/nonexistent/x.toml")).unwrap_err();
    let cause = e.source().expect("the I/O error is the source").to_string();
    assert_eq!(e.to_string(), "/nonexistent/x.toml: cannot read");
    assert!(!e.to_string().contains(&cause), "{e} repeats {cause}");
}

#[test]
fn zero_gains_and_standstill_distance_are_valid_models() {
    // SPEC §2: k_p, k_d, d_r ≥ 0. k_p = 0 leaves the gap unregulated (a pole at s = 0), k_d = 0
    // with τ = h a neutral oscillation, d_r = 0 makes the unsafe region the collision; all
    // integrate, and the attack-free platoon stays at e = 0.
    for edit in
        [(|p: &mut Params| p.cacc.kp = 0.0) as fn(&mut Params), |p| p.cacc.kd = 0.0, |p| p.cacc.dr = 0.0]
    {
        let mut m = builds(edit);
        let out = run_finite(&mut m, 30.0, Inputs::default());
        assert!(out.iter().all(|o| o.e.abs() < 1e-6), "{:?}", out.last());
    }
}

#[test]
fn the_default_setting_has_margins_everywhere() {
    use caev_core::model::stiffness::{observer_sensitivity, rk4_max_step, vehicle_modes};
    use nalgebra::Complex;
    let p = Params::default();
    let cell = Cell::new(p.battery).unwrap();
    let vehicle = vehicle_modes(&p.cacc, p.vehicle.tau, 1.0)
        .unwrap()
        .iter()
        .map(|m| rk4_max_step(*m))
        .fold(f64::INFINITY, f64::min);
    assert!((vehicle - 1.044).abs() < 5e-4, "{vehicle}");
    let estimator = rk4_max_step(Complex::new(-1.0 / p.vehicle.tau, 0.0));
    assert!((estimator - 1.671).abs() < 5e-4, "{estimator}");
    assert!((cell.max_stable_step() - 0.168).abs() < 5e-4, "{}", cell.max_stable_step());
    let g = observer_sensitivity(&cell);
    assert!((g - 89.8).abs() < 0.05, "{g}");
    let x = p.solver.internal_step * p.residual.observer_gain * g;
    assert!((x - 0.0449).abs() < 5e-5, "{x}");
    // The lag above which the default gains make the follower unstable in itself (Routh):
    // (1 + h k_d)(k_d + h k_p)/k_p = 3.246 s; beyond it the modes grow, slowly, and integrate.
    let c = p.cacc;
    let tau_unstable = (1.0 + c.h * c.kd) * (c.kd + c.h * c.kp) / c.kp;
    assert!((tau_unstable - 3.246).abs() < 5e-4, "{tau_unstable}");
    let grows = |tau: f64| vehicle_modes(&c, tau, 1.0).unwrap().iter().any(|m| m.re > 0.0);
    assert!(!grows(tau_unstable * 0.99) && grows(tau_unstable * 1.01));
    let mut m = builds(|p| p.vehicle.tau = 5.0);
    run_finite(&mut m, 10.0, Inputs::attack(1.0, 0.0));
}

#[test]
fn the_spec_shows_the_message_the_model_gives() {
    let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/SPEC.md")).unwrap();
    let start = spec.find("    vehicle.tau = 0.004 s (with").expect("the example in SPEC §9.1");
    let block: Vec<&str> =
        spec[start..].lines().take_while(|l| l.starts_with("    ")).map(str::trim).collect();
    assert_eq!(block.join(" "), refused(|p| p.vehicle.tau = 0.004));
}
