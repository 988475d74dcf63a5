//! The FMU through its C ABI: state machine, variables, time, failures, FMU states, reset,
//! logging, threads and memory.

mod common;

use caev_core::{Inputs, Model, Params};
use common::*;
use secure_caev::fmi2::exports::*;
use secure_caev::fmi2::*;
use secure_caev::variables::{Access, TABLE};
use std::ffi::{c_char, CString};

fn core_outputs(m: &mut Model) -> Vec<f64> {
    let o = m.outputs().expect("core outputs");
    TABLE
        .outputs()
        .map(|v| match v.access {
            Access::Output { get, .. } => get(&o),
            _ => unreachable!(),
        })
        .collect()
}

fn case1(f: &Fmu) {
    assert_eq!(f.set_real("attack.delta_a", 10.0), OK);
    assert_eq!(f.set_real("attack.delta_i", -2.0), OK);
}

#[test]
fn case1_outputs_equal_the_core_bit_for_bit() {
    let f = Fmu::new("case1");
    f.setup(0.0);
    f.enter();
    case1(&f);
    assert_eq!(f.exit(), OK);
    let mut m = Model::new(Params::default()).unwrap();
    m.set_inputs(Inputs::attack(10.0, -2.0)).unwrap();
    assert_bits_eq(&f.outputs(), &core_outputs(&mut m), "t = 0");
    let h = 0.01;
    for n in 0..3000u32 {
        let t = n as f64 * h;
        case1(&f);
        assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
        m.set_inputs(Inputs::attack(10.0, -2.0)).unwrap();
        m.advance_to((n + 1) as f64 * h).unwrap();
        if n % 100 == 99 {
            assert_bits_eq(&f.outputs(), &core_outputs(&mut m), &format!("t = {}", t + h));
        }
    }
    // Attack-free start would keep e = 0; under attack the gap must have closed in.
    let (_, d) = f.get_real("d");
    assert!(d < 5.0, "d = {d}");
}

#[test]
fn out_of_sequence_calls_are_errors_and_terminate() {
    let f = Fmu::with_logging("seq", false);
    assert_eq!(f.step(0.0, 0.01), ERROR);
    assert!(f.last_message().contains("illegal call sequence"), "{}", f.last_message());
    assert!(f.last_message().contains("fmi2DoStep"));
    // Now Terminated: Get is allowed, init is not.
    assert_eq!(f.get_real("d").0, OK);
    assert_eq!(f.enter(), ERROR);
    assert_eq!(f.reset(), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 0.01), OK);
    // Get before initialization is out of sequence too.
    let g = Fmu::new("seq2");
    assert_eq!(g.get_real("d").0, ERROR);
    assert!(g.last_message().contains("illegal call sequence"));
    // Terminate twice.
    let h = Fmu::new("seq3");
    h.init(0.0);
    assert_eq!(unsafe { fmi2Terminate(h.c) }, OK);
    assert_eq!(unsafe { fmi2Terminate(h.c) }, ERROR);
    assert_eq!(h.get_real("d").0, OK);
}

#[test]
fn parameter_errors_name_the_variable_and_its_range() {
    let f = Fmu::new("p");
    assert_eq!(f.set_real("cacc.h", -1.0), ERROR);
    let m = f.last_message();
    assert!(m.contains("`cacc.h`") && m.contains("(0, +inf)"), "{m}");

    let f = Fmu::new("p2");
    assert_eq!(f.set_int("defender.mode", 3), OK);
    assert_eq!(f.set_int("defender.mode", -1), ERROR);
    let m = f.last_message();
    assert!(m.contains("`defender.mode`") && m.contains("{0..5}") && m.contains("3=ppo"), "{m}");
    let f = Fmu::new("p2b");
    assert_eq!(f.set_int("defender.mode", 5), OK, "mode 5 is the paper-faithful PPO");
    assert_eq!(f.set_int("defender.mode", 6), ERROR);

    // Mode 4: u_RL comes from the input defender.u_rl, sampled every T_s, saturated.
    let f = Fmu::new("external-defender");
    assert_eq!(f.set_int("defender.mode", 4), OK);
    f.init(0.0);
    assert_eq!(f.set_real("defender.u_rl", -3.0), OK);
    for n in 0..20 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK, "{:?}", f.messages());
    }
    assert_eq!(f.get_real("u_rl"), (OK, -3.0));
    assert_eq!(f.set_real("defender.u_rl", 25.0), OK);
    for n in 20..40 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK, "{:?}", f.messages());
    }
    assert_eq!(f.get_real("u_rl"), (OK, 10.0), "saturated at a_max");

    let f = Fmu::new("p3");
    assert_eq!(f.set_int("battery.shells", 65), ERROR);
    assert!(f.last_message().contains("{3..64}"), "{}", f.last_message());

    // Wrong type for the value reference.
    let f = Fmu::new("p4");
    assert_eq!(f.set_real("battery.shells", 10.0), ERROR);
    assert!(f.last_message().contains("Integer"), "{}", f.last_message());

    // Cross-field constraint (checked by the core when the model is built).
    let f = Fmu::new("p5");
    f.setup(0.0);
    f.enter();
    assert_eq!(f.set_real("battery.v_min", 4.5), OK);
    assert_eq!(f.exit(), ERROR);
    assert!(f.last_message().contains("battery.v_max"), "{}", f.last_message());

    // Outputs cannot be set.
    let f = Fmu::new("p6");
    assert_eq!(f.set_real("d", 1.0), ERROR);
    assert!(f.last_message().contains("output"), "{}", f.last_message());

    // A valid integer parameter takes effect.
    let f = Fmu::new("p7");
    assert_eq!(f.set_int("battery.shells", 12), OK);
    f.init(0.0);
    assert_eq!(f.get_int("battery.shells"), (OK, 12));
}

#[test]
fn fixed_parameters_are_frozen_after_initialization_tunable_ones_are_not() {
    let f = Fmu::new("fixed");
    f.init(0.0);
    assert_eq!(f.set_real("cacc.kp", 0.5), ERROR);
    let m = f.last_message();
    assert!(m.contains("`cacc.kp`") && m.contains("fixed"), "{m}");

    // Oracle defender against Δa = 10: u_RL = −10 at the default bound, −4 after tuning a_min.
    let f = Fmu::new("tunable");
    assert_eq!(f.set_int("defender.mode", 2), OK);
    f.setup(0.0);
    f.enter();
    case1(&f);
    f.exit();
    for n in 0..100 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(f.get_real("u_rl"), (OK, -10.0));
    assert_eq!(f.set_real("defender.a_min", -4.0), OK, "{:?}", f.messages());
    for n in 100..200 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK, "{:?}", f.messages());
    }
    assert_eq!(f.get_real("u_rl"), (OK, -4.0));
    assert_eq!(f.get_real("defender.a_min"), (OK, -4.0));
}

#[test]
fn stiff_parameters_and_non_finite_values_are_errors_never_ok() {
    // Stiff in-range parameters (a hang, a −3070 m collision, NaN with fmi2OK before) are
    // refused when the model is built, naming the parameters and the bound.
    for (name, v, what) in [
        ("vehicle.tau", 0.004, "use vehicle.tau ≥ 0.005745 s"),
        ("residual.lambda", 300.0, "use residual.lambda ≤ 278.5 1/s"),
        ("battery.anode.diffusivity", 1e300, "use battery.anode.diffusivity ≤ 6.551e-13 m2/s"),
    ] {
        let f = Fmu::new("stiff");
        f.setup(0.0);
        f.enter();
        assert_eq!(f.set_real(name, v), OK, "in range");
        assert_eq!(f.exit(), ERROR, "{name} = {v}");
        let m = f.last_message();
        assert!(m.contains("too stiff") && m.contains(what), "{m}");
        assert_eq!(f.step(0.0, 0.01), ERROR, "terminated");
    }
    // ΔI = 1e155 gave r_b = inf and v_hat = -inf with fmi2OK; now the step is an error naming
    // the value, and no output is read as inf.
    let f = Fmu::new("di");
    f.init(0.0);
    assert_eq!(f.set_real("attack.delta_i", 1e155), OK);
    assert_eq!(f.step(0.0, 0.01), ERROR);
    let m = f.last_message();
    assert!(m.contains("V_hat became non-finite") && m.contains("t = 0 s"), "{m}");
    let (st, r_b) = f.get_real("r_b");
    assert!(st == ERROR || r_b.is_finite(), "{st} {r_b}");
    // leader.initial_speed = 1e308 gave NaN r_v: an error at the first step, or when the
    // initial outputs are read.
    let f = Fmu::new("w0");
    f.setup(0.0);
    f.enter();
    assert_eq!(f.set_real("leader.initial_speed", 1e308), OK);
    let exit = f.exit();
    let status = if exit == OK { f.step(0.0, 0.01) } else { exit };
    assert_eq!(status, ERROR, "{:?}", f.messages());
    assert!(f.last_message().contains("non-finite"), "{}", f.last_message());
}

#[test]
fn non_finite_inputs_are_errors_naming_the_input() {
    for (name, v) in
        [("attack.delta_a", f64::NAN), ("attack.delta_i", f64::INFINITY), ("leader.w_c", f64::NEG_INFINITY)]
    {
        let f = Fmu::new("nan");
        f.init(0.0);
        assert_eq!(f.set_real(name, v), ERROR);
        let m = f.last_message();
        assert!(m.contains(&format!("`{name}`")) && m.contains("not finite"), "{m}");
        assert_eq!(f.step(0.0, 0.01), ERROR, "an error moves the instance to Terminated");
    }
}

#[test]
fn bad_steps_are_rejected() {
    let cases = [
        (0.0, 0.0, "communicationStepSize"),
        (0.0, -0.01, "communicationStepSize"),
        (0.0, f64::NAN, "communicationStepSize"),
        (0.0, f64::INFINITY, "communicationStepSize"),
        (f64::NAN, 0.01, "currentCommunicationPoint"),
        (f64::INFINITY, 0.01, "currentCommunicationPoint"),
        (0.5, 0.01, "does not match"),
        (0.0, 1e12, "internal steps"),
    ];
    for (t, h, what) in cases {
        let f = Fmu::new("bad");
        f.init(0.0);
        assert_eq!(f.step(t, h), ERROR, "t = {t}, h = {h}");
        assert!(f.last_message().contains(what), "{}", f.last_message());
    }
}

#[test]
fn time_is_kept_without_drift_and_tolerates_accumulated_host_time() {
    // Host accumulating t += h (Compliance Checker, Ecos style).
    let f = Fmu::new("acc");
    f.init(0.0);
    let h = 0.01;
    let mut t = 0.0;
    for _ in 0..10_000 {
        assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
        t += h;
    }
    assert_ne!(t, 100.0, "the host's accumulated time has drifted (the point of the test)");
    let (_, ts) = f.last_successful_time();
    assert_eq!(ts, 10_000.0 * h, "FMU time is t0 + n·h exactly");
    let (_, mt) = f.get_real("d");
    assert!(mt.is_finite());

    // Variable step sizes and a non-zero start.
    let f = Fmu::new("var");
    f.init(3.0);
    let mut t = 3.0;
    for h in [0.01, 0.02, 0.005, 0.1, 0.013] {
        assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
        t += h;
    }
    let (_, ts) = f.last_successful_time();
    assert!((ts - t).abs() < 1e-12, "{ts} vs {t}");

    // Stop time.
    let f = Fmu::new("stop");
    unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.05) };
    f.enter();
    f.exit();
    for n in 0..5 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(f.step(0.05, 0.01), ERROR);
    assert!(f.last_message().contains("stopTime"));
}

#[test]
fn a_model_failure_is_a_discard_with_the_reason_and_the_last_successful_time() {
    // The unlimited power loop (bms.current_limit = 0): the old behaviour, errors included.
    let f = Fmu::with_logging("fail", false);
    assert_eq!(f.set_bool("bms.current_limit", false), OK);
    f.init(0.0);
    for n in 0..10 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
    }
    // A request far beyond what one cell can deliver: no root of the power equation.
    assert_eq!(f.set_real("attack.delta_a", 1e5), OK);
    assert_eq!(f.step(0.1, 0.01), DISCARD);
    let m = f.last_message();
    assert!(m.contains("no real solution of the power-loop"), "{m}");
    let (s, t) = f.last_successful_time();
    assert_eq!(s, OK);
    assert!((0.1..0.11).contains(&t), "last successful time {t}");
    let mut term = 0;
    assert_eq!(unsafe { fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut term) }, OK);
    assert_eq!(term, fmi2True);
    // The step cannot be retried; Terminate works.
    assert_eq!(f.step(0.1, 0.01), ERROR);
    let f = Fmu::new("fail2");
    assert_eq!(f.set_bool("bms.current_limit", false), OK);
    f.init(0.0);
    f.set_real("attack.delta_a", 1e5);
    assert_eq!(f.step(0.0, 0.01), DISCARD);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);

    // A failure inside a long step: regenerative braking pushes V past a lowered v_max.
    let f = Fmu::new("window");
    assert_eq!(f.set_bool("bms.current_limit", false), OK);
    assert_eq!(f.set_real("battery.v_max", 4.05), OK);
    f.setup(0.0);
    f.enter();
    case1(&f);
    f.exit();
    let mut t = 0.0;
    let status = loop {
        let s = f.step(t, 1.0);
        if s != OK || t > 600.0 {
            break s;
        }
        t += 1.0;
    };
    assert_eq!(status, DISCARD, "{:?}", f.messages());
    assert!(f.last_message().contains("left the window"), "{}", f.last_message());
    let (_, ts) = f.last_successful_time();
    assert!(ts > t && ts < t + 1.0, "failure inside the step: {ts} in ({t}, {})", t + 1.0);
    // The outputs at the last successful time are readable.
    let (s, v) = f.get_real("voltage");
    assert_eq!(s, OK, "{:?}", f.messages());
    assert!(v <= 4.05 && v > 3.9, "V = {v}");
}

#[test]
fn unsupported_functions_log_why_and_return_error() {
    let f = Fmu::new("unsup");
    f.init(0.0);
    type Call<'a> = (&'static str, Box<dyn Fn() -> i32 + 'a>);
    let calls: [Call; 4] = [
        (
            "fmi2GetDirectionalDerivative",
            Box::new(|| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    std::ptr::null_mut(),
                )
            }),
        ),
        (
            "fmi2SetRealInputDerivatives",
            Box::new(|| unsafe {
                fmi2SetRealInputDerivatives(f.c, std::ptr::null(), 0, std::ptr::null(), std::ptr::null())
            }),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            Box::new(|| unsafe {
                fmi2GetRealOutputDerivatives(f.c, std::ptr::null(), 0, std::ptr::null(), std::ptr::null_mut())
            }),
        ),
        ("fmi2CancelStep", Box::new(|| unsafe { fmi2CancelStep(f.c) })),
    ];
    for (name, call) in calls {
        f.reset();
        f.init(0.0);
        assert_eq!(call(), ERROR, "{name}");
        let m = f.last_message();
        assert!(m.contains(name) && m.contains("not supported"), "{m}");
    }
    // Status queries that have no answer are discards, the one that has is answered.
    f.reset();
    f.init(0.0);
    let mut st = 0;
    assert_eq!(unsafe { fmi2GetStatus(f.c, fmi2DoStepStatus, &mut st) }, DISCARD);
    let mut i = 0;
    assert_eq!(unsafe { fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i) }, DISCARD);
    let mut s: fmi2String = std::ptr::null();
    assert_eq!(unsafe { fmi2GetStringStatus(f.c, fmi2PendingStatus, &mut s) }, DISCARD);
    assert_eq!(f.last_successful_time(), (OK, 0.0));
    assert_eq!(f.step(0.0, 0.01), OK, "discards leave the instance usable");
}

#[test]
fn instantiate_checks_guid_type_and_pointers() {
    let log = Log::default();
    let cb = callbacks(&log);
    let name = CString::new("x").unwrap();
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let good = CString::new(secure_caev::guid()).unwrap();
    let c = unsafe {
        fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, bad.as_ptr(), std::ptr::null(), &cb, 0, 0)
    };
    assert!(c.is_null());
    // The host's logger learns which GUID came and which one this binary has.
    let m = log.entries.lock().unwrap().last().unwrap().message.clone();
    assert!(m.contains("wrong GUID") && m.contains("{00000000-0000-0000-0000-000000000000}"), "{m}");
    assert!(m.contains(&format!("this FMU's GUID is {}", secure_caev::guid())), "{m}");
    let c = unsafe {
        fmi2Instantiate(name.as_ptr(), fmi2ModelExchange, good.as_ptr(), std::ptr::null(), &cb, 0, 0)
    };
    assert!(c.is_null());
    assert!(log.entries.lock().unwrap().last().unwrap().message.contains("Co-Simulation"));
    let c = unsafe {
        fmi2Instantiate(std::ptr::null(), fmi2CoSimulation, good.as_ptr(), std::ptr::null(), &cb, 0, 0)
    };
    assert!(c.is_null());
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            good.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    // A null logger is allowed.
    let quiet = fmi2CallbackFunctions { logger: None, ..cb };
    let c = unsafe {
        fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, good.as_ptr(), std::ptr::null(), &quiet, 0, 1)
    };
    assert!(!c.is_null());
    assert_eq!(unsafe { fmi2DoStep(c, 0.0, 0.01, 0) }, ERROR);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn null_and_foreign_pointers_are_errors_not_crashes() {
    let f = Fmu::new("ptr");
    f.init(0.0);
    let vrs = [vr("d"), vr("w")];
    let mut out = [0.0; 2];
    assert_eq!(unsafe { fmi2GetReal(f.c, std::ptr::null(), 2, out.as_mut_ptr()) }, ERROR);
    assert!(f.last_message().contains("`vr` is NULL"));
    f.reset();
    f.init(0.0);
    assert_eq!(unsafe { fmi2GetReal(f.c, vrs.as_ptr(), 2, std::ptr::null_mut()) }, ERROR);
    f.reset();
    f.init(0.0);
    assert_eq!(unsafe { fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()) }, OK);
    assert_eq!(unsafe { fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()) }, OK);
    let bad_vr = 999_999u32;
    assert_eq!(unsafe { fmi2GetReal(f.c, &bad_vr, 1, out.as_mut_ptr()) }, ERROR);
    assert!(f.last_message().contains("999999"));
    // Null and foreign handles.
    assert_eq!(unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 0.01, 0) }, ERROR);
    let mut junk = [0u64; 64];
    assert_eq!(unsafe { fmi2DoStep(junk.as_mut_ptr() as fmi2Component, 0.0, 0.01, 0) }, ERROR);
    f.reset();
    f.init(0.0);
    assert_eq!(f.set_state(junk.as_mut_ptr() as fmi2FMUstate), ERROR);
    f.reset();
    assert_eq!(f.set_state(std::ptr::null_mut()), ERROR);
    f.reset();
    let mut n = 0usize;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(f.c, std::ptr::null_mut(), &mut n) }, ERROR);
    f.reset();
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, std::ptr::null_mut()) }, ERROR);
    f.reset();
    let mut null_state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut null_state) }, OK);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, std::ptr::null_mut()) }, OK);
    // Strings: none exist.
    let mut b = 0;
    assert_eq!(unsafe { fmi2GetBoolean(f.c, &bad_vr, 1, &mut b) }, ERROR);
    assert!(f.last_message().contains("illegal call sequence"), "Get in Instantiated");
    // The error moved the instance to Terminated, where Get is allowed.
    assert_eq!(unsafe { fmi2GetString(f.c, std::ptr::null(), 0, std::ptr::null_mut()) }, OK);
    let mut text: fmi2String = std::ptr::null();
    assert_eq!(unsafe { fmi2GetString(f.c, &bad_vr, 1, &mut text) }, ERROR);
    assert!(f.last_message().contains("no String variables"), "{}", f.last_message());
    assert_eq!(unsafe { fmi2GetBoolean(f.c, &bad_vr, 1, &mut b) }, ERROR);
    assert!(f.last_message().contains("999999 is not a variable"), "{}", f.last_message());
}

#[test]
fn restoring_a_state_and_stepping_again_is_bit_identical() {
    let f = Fmu::new("state");
    assert_eq!(f.set_int("defender.mode", 1), OK);
    f.setup(0.0);
    f.enter();
    case1(&f);
    f.exit();
    let h = 0.01;
    for n in 0..1000 {
        f.step(n as f64 * h, h);
    }
    let s = f.get_state();
    let blob = f.serialize(s);
    let mut first = Vec::new();
    for n in 1000..2000 {
        assert_eq!(f.step(n as f64 * h, h), OK);
        first.push(f.outputs());
    }
    // Back in time, again.
    assert_eq!(f.set_state(s), OK);
    for (k, n) in (1000..2000).enumerate() {
        assert_eq!(f.step(n as f64 * h, h), OK, "{:?}", f.messages());
        assert_bits_eq(&f.outputs(), &first[k], "after fmi2SetFMUstate");
    }
    // Through the serialized form, into another instance with other parameters.
    let g = Fmu::new("other");
    assert_eq!(g.set_real("cacc.kp", 0.3), OK);
    let (st, s2) = g.deserialize(&blob);
    assert_eq!(st, OK, "{:?}", g.messages());
    assert_eq!(g.set_state(s2), OK, "{:?}", g.messages());
    assert_eq!(g.get_real("cacc.kp"), (OK, 0.7), "the state carries the parameters");
    for (k, n) in (1000..2000).enumerate() {
        assert_eq!(g.step(n as f64 * h, h), OK, "{:?}", g.messages());
        assert_bits_eq(&g.outputs(), &first[k], "after fmi2DeSerializeFMUstate");
    }
    // Re-serializing the deserialized state gives the same bytes.
    assert_eq!(g.serialize(s2), blob);
    // GetFMUstate into an existing state overwrites it.
    let mut s3 = s;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s3) }, OK);
    assert_eq!(s3, s);
    assert_ne!(f.serialize(s), blob);
    f.free_state(s);
    g.free_state(s2);
}

#[test]
fn deserialize_rejects_tampered_blobs_with_a_reason() {
    let f = Fmu::new("blob");
    f.init(0.0);
    let s = f.get_state();
    let blob = f.serialize(s);
    f.free_state(s);
    let mut cases: Vec<(Vec<u8>, &str)> = vec![
        (Vec::new(), "shorter than"),
        (blob[..10].to_vec(), "shorter than"),
        (blob[..blob.len() - 1].to_vec(), "length field"),
        ([blob.clone(), vec![0]].concat(), "length field"),
    ];
    let mut b = blob.clone();
    b[0] = b'X';
    cases.push((b, "format tag"));
    let mut b = blob.clone();
    b[8] = 9;
    cases.push((b, "version 9"));
    // States of the previous formats (4: without the link's fields; 5: either without the
    // link's fields or without the FMI version) are refused, not misread.
    for (old, why) in [(4, "version 4 is not supported"), (5, "version 5 is not supported")] {
        let mut b = blob.clone();
        b[8] = old;
        cases.push((b, why));
    }
    let mut b = blob.clone();
    let last = b.len() - 1;
    b[last] ^= 1;
    cases.push((b, "checksum"));
    for (bytes, why) in cases {
        let g = Fmu::new("blob2");
        let (st, p) = g.deserialize(&bytes);
        assert_eq!(st, ERROR);
        assert!(p.is_null());
        let m = g.last_message();
        assert!(m.contains("rejected serialized FMU state") && m.contains(why), "{why}: {m}");
    }
}

#[test]
fn reset_returns_to_the_just_instantiated_state() {
    let fresh = Fmu::new("fresh");
    fresh.init(0.0);
    let want = fresh.outputs();

    let f = Fmu::new("reset");
    assert_eq!(f.set_real("cacc.h", 1.2), OK);
    f.setup(5.0);
    f.enter();
    case1(&f);
    f.exit();
    for n in 0..50 {
        f.step(5.0 + n as f64 * 0.01, 0.01);
    }
    assert_eq!(f.reset(), OK);
    assert_eq!(f.get_real("d").0, ERROR, "Instantiated again: no Get before init");
    f.reset();
    f.init(0.0);
    assert_eq!(f.get_real("cacc.h"), (OK, 0.6));
    assert_eq!(f.get_real("attack.delta_a"), (OK, 0.0));
    assert_bits_eq(&f.outputs(), &want, "after reset");
}

#[test]
fn logging_honours_logging_on_and_set_debug_logging() {
    let f = Fmu::with_logging("quiet", false);
    f.init(0.0);
    assert!(f.entries().iter().all(|e| e.category != "logEvents"), "{:?}", f.messages());
    let cat = CString::new("logEvents").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()) }, OK);
    f.get_state();
    assert!(f.entries().iter().any(|e| e.category == "logEvents" && e.message.contains("fmi2GetFMUstate")));

    // Everything off: not even errors.
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 0, 0, std::ptr::null()) }, OK);
    f.clear_log();
    assert_eq!(f.set_real("cacc.h", 1.0), ERROR);
    assert!(f.entries().is_empty());

    // Default: errors are logged even with loggingOn = false.
    let g = Fmu::with_logging("errors", false);
    assert_eq!(g.step(0.0, 0.01), ERROR);
    let e = g.entries();
    assert_eq!(e.last().unwrap().category, "logStatusError");
    assert_eq!(e.last().unwrap().status, ERROR);

    // loggingOn = true logs events; logAll traces every call.
    let h = Fmu::with_logging("loud", true);
    h.init(0.0);
    assert!(h.entries().iter().any(|e| e.message.contains("fmi2ExitInitializationMode")));
    // An undeclared category is an error naming it.
    let bogus = CString::new("logNothing").unwrap();
    let cats = [bogus.as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(h.c, 1, 1, cats.as_ptr()) }, ERROR);
    assert!(h.last_message().contains("logNothing"));

    // Messages with % are escaped, never read as a format (the test logger checks).
    let k = Fmu::with_logging("%s%n%x", true);
    k.init(0.0);
    assert!(k.messages().iter().any(|m| m.contains("`%s%n%x`")), "{:?}", k.messages());
}

#[test]
fn instances_share_nothing_and_step_from_different_threads() {
    fn run(delta_a: f64, mode: i32) -> Vec<f64> {
        let f = Fmu::new("thread");
        assert_eq!(f.set_int("defender.mode", mode), OK);
        f.setup(0.0);
        f.enter();
        f.set_real("attack.delta_a", delta_a);
        f.exit();
        for n in 0..2000 {
            assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
        }
        f.outputs()
    }
    let cases = [(0.0, 0), (10.0, 0), (5.0, 1), (10.0, 2)];
    let serial: Vec<Vec<f64>> = cases.iter().map(|(a, m)| run(*a, *m)).collect();
    let threads: Vec<_> = cases.iter().map(|&(a, m)| std::thread::spawn(move || run(a, m))).collect();
    for (t, want) in threads.into_iter().zip(&serial) {
        assert_bits_eq(&t.join().unwrap(), want, "threaded run");
    }
    assert_ne!(serial[0], serial[1]);
    // Interleaved instances in one thread.
    let a = Fmu::new("a");
    let b = Fmu::new("b");
    a.init(0.0);
    b.setup(0.0);
    b.enter();
    b.set_real("attack.delta_a", 10.0);
    b.exit();
    for n in 0..2000 {
        a.step(n as f64 * 0.01, 0.01);
        b.step(n as f64 * 0.01, 0.01);
    }
    assert_bits_eq(&a.outputs(), &serial[0], "interleaved a");
    assert_bits_eq(&b.outputs(), &serial[1], "interleaved b");
}

fn rss_bytes() -> usize {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = s.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn no_memory_growth_over_many_instantiate_free_cycles() {
    let log = Log::default();
    let cb = callbacks(&log);
    let name = CString::new("mem").unwrap();
    let guid = CString::new(secure_caev::guid()).unwrap();
    let cycle = || unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        fmi2DoStep(c, 0.0, 0.01, 0);
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        fmi2GetFMUstate(c, &mut s);
        fmi2FreeFMUstate(c, &mut s);
        fmi2FreeInstance(c);
    };
    for _ in 0..1000 {
        cycle();
    }
    let before = rss_bytes();
    for _ in 0..10_000 {
        cycle();
    }
    let after = rss_bytes();
    // One leaked instance is > 10 kB, so 10⁴ leaks would be > 100 MB.
    assert!(after < before + 2 * 1024 * 1024, "RSS grew from {before} to {after} bytes");
}

#[test]
fn get_types_platform_and_version() {
    let p = unsafe { std::ffi::CStr::from_ptr(fmi2GetTypesPlatform()) };
    let v = unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) };
    assert_eq!(p.to_str().unwrap(), "default");
    assert_eq!(v.to_str().unwrap(), "2.0");
    // Both are static strings (the host may keep the pointers): the same pointer every call.
    assert_eq!(fmi2GetVersion(), fmi2GetVersion());
    assert_eq!(fmi2GetTypesPlatform(), fmi2GetTypesPlatform());
}

#[test]
fn setup_experiment_and_set_debug_logging_check_their_arguments() {
    for (start, stop_defined, stop, what) in [
        (f64::NAN, 0, 0.0, "startTime"),
        (f64::INFINITY, 0, 0.0, "startTime"),
        (1.0, 1, 0.5, "stopTime"),
        (0.0, 1, f64::NAN, "stopTime"),
    ] {
        let f = Fmu::new("setup");
        assert_eq!(unsafe { fmi2SetupExperiment(f.c, 0, 0.0, start, stop_defined, stop) }, ERROR);
        assert!(f.last_message().contains(what), "{}", f.last_message());
    }
    let f = Fmu::new("cats");
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 1, 2, std::ptr::null()) }, ERROR);
    assert!(f.last_message().contains("`categories` is NULL"), "{}", f.last_message());
    let f = Fmu::new("cats2");
    let cats = [std::ptr::null::<c_char>()];
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()) }, ERROR);
    assert!(f.last_message().contains("categories[0] is NULL"), "{}", f.last_message());
}

#[test]
fn serialize_checks_the_buffer_size_and_the_state_handle() {
    let f = Fmu::new("ser");
    f.init(0.0);
    let s = f.get_state();
    let mut n = 0usize;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut n) }, OK);
    assert_eq!(n, secure_caev::snapshot::serialized_len());
    let mut small = vec![0 as c_char; n - 1];
    assert_eq!(unsafe { fmi2SerializeFMUstate(f.c, s, small.as_mut_ptr(), small.len()) }, ERROR);
    assert!(f.last_message().contains("too small"), "{}", f.last_message());
    // FMU-state functions work in Terminated: free the state there.
    f.free_state(s);
}
