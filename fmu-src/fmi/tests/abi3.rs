//! The FMI 3.0 ABI: instantiation and its refusals, the state machine, typed variables,
//! `fmi3DoStep`'s out-arguments and the end of a simulation, the optional features the FMU
//! does not declare, logging, handles of the other ABI, and the link's attack inputs acting.

mod common;

use common::fmi3::{log_callback, vr, Fmu3};
use common::*;
use secure_caev::fmi3::exports::*;
use secure_caev::fmi3::unsupported::*;
use secure_caev::fmi3::values::*;
use secure_caev::fmi3::*;
use std::ffi::{c_char, c_void, CString};

fn case1(f: &Fmu3) {
    assert_eq!(f.set_real("attack.delta_a", 10.0), OK);
    assert_eq!(f.set_real("attack.delta_i", -2.0), OK);
}

/// `fmi3InstantiateCoSimulation` with every argument given.
#[allow(clippy::too_many_arguments)]
fn instantiate_with(
    name: *const c_char,
    token: *const c_char,
    event_mode: bool,
    early_return: bool,
    required: &[u32],
    log: &Log,
    intermediate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    unsafe {
        fmi3InstantiateCoSimulation(
            name,
            token,
            std::ptr::null(),
            fmi3False,
            fmi3True,
            event_mode as u8,
            early_return as u8,
            required.as_ptr(),
            required.len(),
            log as *const Log as *mut c_void,
            log_callback(),
            intermediate,
        )
    }
}

fn last(log: &Log) -> String {
    log.entries.lock().unwrap().last().map(|e| e.message.clone()).unwrap_or_default()
}

#[test]
fn instantiate_checks_token_name_event_mode_and_intermediate_variables() {
    let log = Log::default();
    let name = CString::new("x").unwrap();
    let blank = CString::new("  ").unwrap();
    let good = CString::new(secure_caev::guid()).unwrap();
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let refused = [
        (name.as_ptr(), bad.as_ptr(), false, &[][..], "wrong instantiationToken"),
        (name.as_ptr(), std::ptr::null(), false, &[], "wrong instantiationToken"),
        (std::ptr::null(), good.as_ptr(), false, &[], "instanceName must be a non-empty string"),
        (blank.as_ptr(), good.as_ptr(), false, &[], "instanceName must be a non-empty string"),
        (name.as_ptr(), good.as_ptr(), true, &[], "hasEventMode = false"),
        (name.as_ptr(), good.as_ptr(), false, &[1000u32][..], "providesIntermediateUpdate = false"),
    ];
    for (n, t, event_mode, required, why) in refused {
        let c = instantiate_with(n, t, event_mode, false, required, &log, None);
        assert!(c.is_null(), "{why}");
        assert!(last(&log).contains(why), "{why}: {}", last(&log));
        assert_eq!(log.entries.lock().unwrap().last().unwrap().status, ERROR);
    }
    // Model Exchange and Scheduled Execution are not offered.
    let c = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            good.as_ptr(),
            std::ptr::null(),
            0,
            1,
            &log as *const Log as *mut c_void,
            log_callback(),
        )
    };
    assert!(c.is_null() && last(&log).contains("Co-Simulation only"), "{}", last(&log));
    let c = unsafe {
        fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            good.as_ptr(),
            std::ptr::null(),
            0,
            1,
            &log as *const Log as *mut c_void,
            log_callback(),
            None,
            None,
            None,
        )
    };
    assert!(c.is_null() && last(&log).contains("no <ScheduledExecution>"), "{}", last(&log));
    // Without a logger, a refusal is still a NULL (and nothing is called).
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            bad.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(c.is_null());
}

static INTERMEDIATE_CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

unsafe extern "C" fn intermediate_update(
    _env: *mut c_void,
    _t: f64,
    _set_requested: u8,
    _get_allowed: u8,
    _step_finished: u8,
    _can_return_early: u8,
    _early_return_requested: *mut u8,
    _early_return_time: *mut f64,
) {
    INTERMEDIATE_CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
}

/// No early return, no intermediate update, no event handling: with `earlyReturnAllowed` and an
/// intermediate-update callback given, every step still ends at t + h with the out-arguments
/// false, and the callback is never called; the results equal those of a plain instance.
#[test]
fn do_step_never_returns_early_nor_calls_back_nor_asks_for_events() {
    let log = Log::default();
    let name = CString::new("early").unwrap();
    let token = CString::new(secure_caev::guid()).unwrap();
    let c =
        instantiate_with(name.as_ptr(), token.as_ptr(), false, true, &[], &log, Some(intermediate_update));
    assert!(!c.is_null(), "{}", last(&log));
    let f = Fmu3 { c, log: Box::new(Log::default()), last: Default::default() };
    let plain = Fmu3::new("plain");
    for g in [&f, &plain] {
        assert_eq!(g.enter(0.0, None), OK);
        case1(g);
        assert_eq!(g.exit(), OK);
    }
    let h = 0.05;
    for n in 0..400 {
        let t = n as f64 * h;
        for g in [&f, &plain] {
            assert_eq!(g.do_step(t, h), OK, "{:?}", log.entries.lock().unwrap());
            let out = g.last.get();
            assert_eq!(
                (out.event_handling_needed, out.early_return, out.terminate_simulation),
                (false, false, false)
            );
            assert_eq!(out.last_successful_time, (n + 1) as f64 * h);
        }
    }
    assert_bits_eq(&f.outputs(), &plain.outputs(), "earlyReturnAllowed + intermediateUpdate vs plain");
    assert_eq!(INTERMEDIATE_CALLS.load(std::sync::atomic::Ordering::SeqCst), 0);
}

#[test]
fn the_state_machine_refuses_out_of_sequence_calls() {
    let f = Fmu3::new("seq");
    assert_eq!(f.do_step(0.0, 0.01), ERROR);
    assert!(f
        .last_message()
        .contains("illegal call sequence: fmi3DoStep is not allowed in state Instantiated"));
    // The error moved the instance to Terminated: Get works, EnterInitializationMode does not.
    assert_eq!(f.get_real("cacc.h"), (OK, 0.6));
    assert_eq!(f.enter(0.0, None), ERROR);
    assert_eq!(f.reset(), OK);
    // Getting start values is allowed in Instantiated; the calculated outputs have none yet.
    assert_eq!(f.get_real("cacc.h"), (OK, 0.6));
    assert_eq!(f.get_int64("defender.mode"), (OK, 0));
    assert_eq!(f.get_bool("bms.current_limit"), (OK, true));
    assert_eq!(f.get_real("time"), (OK, 0.0));
    assert_eq!(f.get_real("d").0, ERROR);
    assert!(f.last_message().contains("no value before fmi3EnterInitializationMode"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    assert_eq!(f.exit(), ERROR, "ExitInitializationMode before Enter");
    assert_eq!(f.reset(), OK);
    // Enter at t0 = 2 with a stop time: the first step starts at 2, steps past the stop fail.
    assert_eq!(f.enter(2.0, Some(2.05)), OK);
    assert_eq!(f.get_real("time"), (OK, 2.0));
    assert_eq!(f.exit(), OK);
    assert_eq!(f.do_step(0.0, 0.01), ERROR);
    assert!(f.last_message().contains("does not match the FMU's time 2 s"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    assert_eq!(f.enter(2.0, Some(2.05)), OK);
    assert_eq!(f.exit(), OK);
    for n in 0..5 {
        assert_eq!(f.do_step(2.0 + n as f64 * 0.01, 0.01), OK, "{:?}", f.messages());
    }
    assert!((f.get_real("time").1 - 2.05).abs() < 1e-12);
    assert_eq!(f.do_step(2.05, 0.01), ERROR);
    assert!(f.last_message().contains("stopTime"), "{}", f.last_message());
    // Terminate twice: the second is out of sequence.
    let g = Fmu3::new("term");
    g.init(0.0);
    assert_eq!(g.terminate(), OK);
    assert_eq!(g.terminate(), ERROR);
    assert_eq!(g.get_real("d").0, OK, "Get is allowed in Terminated");
}

#[test]
fn typed_variables_go_through_their_own_functions() {
    let f = Fmu3::new("typed");
    // Float64, Int32, Int64 (enumerations), Boolean, each refused through another type.
    assert_eq!(f.set_int64("defender.mode", 2), OK);
    assert_eq!(f.set_int32("battery.shells", 12), OK);
    assert_eq!(f.set_bool("vehicle.brake_hold", false), OK);
    assert_eq!(f.set_int32("defender.mode", 2), ERROR);
    let m = f.last_message();
    assert!(
        m.contains("`defender.mode`") && m.contains("of type Enumeration") && m.contains("fmi3SetInt32"),
        "{m}"
    );
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_real("battery.shells", 12.0), ERROR);
    assert!(f.last_message().contains("of type Int32"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    // Ranges: an enumeration's codes, an integer's bounds.
    assert_eq!(f.set_int64("defender.mode", 6), ERROR);
    let m = f.last_message();
    assert!(m.contains("{0..5}") && m.contains("5=ppo_paper"), "{m}");
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_int64("defender.mode", i64::MAX), ERROR);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_int32("battery.shells", 65), ERROR);
    assert!(f.last_message().contains("{3..64}"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    // A Boolean byte other than 0 or 1 reads as true (C's bool); what comes back is 0 or 1.
    let r = vr("vehicle.brake_hold");
    let b = 0x80u8;
    assert_eq!(unsafe { fmi3SetBoolean(f.c, &r, 1, &b, 1) }, OK);
    assert_eq!(f.get_bool("vehicle.brake_hold"), (OK, true));
    // nValues must equal nValueReferences (every variable is a scalar).
    let vrs = [vr("cacc.h"), vr("cacc.kp")];
    let mut out = [0.0; 3];
    assert_eq!(unsafe { fmi3GetFloat64(f.c, vrs.as_ptr(), 2, out.as_mut_ptr(), 3) }, ERROR);
    assert!(f.last_message().contains("nValues = 3"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    assert_eq!(unsafe { fmi3GetFloat64(f.c, vrs.as_ptr(), 2, out.as_mut_ptr(), 2) }, OK);
    assert_eq!(out[..2], [0.6, 0.7]);
    // Types the FMU has none of: OK for no value references, an error naming the first.
    let mut i8s = [0i8; 1];
    assert_eq!(unsafe { fmi3GetInt8(f.c, std::ptr::null(), 0, i8s.as_mut_ptr(), 0) }, OK);
    assert_eq!(unsafe { fmi3GetInt8(f.c, vrs.as_ptr(), 1, i8s.as_mut_ptr(), 1) }, ERROR);
    assert!(f.last_message().contains("no Int8 variables"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    let mut sizes = [0usize; 1];
    let mut bins = [std::ptr::null::<u8>(); 1];
    assert_eq!(
        unsafe { fmi3GetBinary(f.c, vrs.as_ptr(), 1, sizes.as_mut_ptr(), bins.as_mut_ptr(), 1) },
        ERROR
    );
    assert!(f.last_message().contains("no Binary variables"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    // Null arrays with a length are errors naming the argument.
    assert_eq!(unsafe { fmi3GetFloat64(f.c, std::ptr::null(), 2, out.as_mut_ptr(), 2) }, ERROR);
    assert!(f.last_message().contains("`valueReferences` is NULL"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    // The independent variable and the outputs cannot be set.
    assert_eq!(f.set_real("time", 1.0), ERROR);
    assert!(f.last_message().contains("independent variable and cannot be set"), "{}", f.last_message());
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_real("d", 1.0), ERROR);
    assert!(f.last_message().contains("output variable"), "{}", f.last_message());
    // A valid setting takes effect: Case 1 with the oracle defender saturates u_RL at a_min.
    let g = Fmu3::new("oracle");
    assert_eq!(g.set_int64("defender.mode", 2), OK);
    assert_eq!(g.enter(0.0, None), OK);
    case1(&g);
    assert_eq!(g.exit(), OK);
    for n in 0..100 {
        assert_eq!(g.do_step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(g.get_real("u_rl"), (OK, -10.0));
    // Tunable in Step Mode, fixed not.
    assert_eq!(g.set_real("defender.a_min", -4.0), OK);
    assert_eq!(g.set_real("cacc.kp", 0.5), ERROR);
    assert!(g.last_message().contains("fixed"), "{}", g.last_message());
}

/// A step the model cannot finish ends the simulation: fmi3Warning, terminateSimulation,
/// lastSuccessfulTime inside the step; outputs there are readable; no further step; Terminate.
#[test]
fn a_model_failure_ends_the_simulation_with_the_last_successful_time() {
    let f = Fmu3::new("fail");
    assert_eq!(f.set_bool("bms.current_limit", false), OK);
    assert_eq!(f.set_real("battery.v_max", 4.05), OK);
    assert_eq!(f.enter(0.0, None), OK);
    case1(&f);
    assert_eq!(f.exit(), OK);
    let mut t = 0.0;
    let status = loop {
        let s = f.do_step(t, 1.0);
        if s != OK || t > 600.0 {
            break s;
        }
        t += 1.0;
    };
    assert_eq!(status, WARNING, "{:?}", f.messages());
    let out = f.last.get();
    assert!(out.terminate_simulation && !out.early_return && !out.event_handling_needed);
    assert!(out.last_successful_time > t && out.last_successful_time < t + 1.0, "{out:?} in step at {t}");
    let e = f.entries().last().cloned().unwrap();
    assert_eq!((e.status, e.category.as_str()), (WARNING, "logStatusWarning"));
    assert!(
        e.message.contains("left the window") && e.message.contains("terminateSimulation"),
        "{}",
        e.message
    );
    let (s, v) = f.get_real("voltage");
    assert_eq!(s, OK);
    assert!(v <= 4.05 && v > 3.9, "V = {v}");
    assert_eq!(f.get_real("time"), (OK, out.last_successful_time));
    assert_eq!(f.do_step(out.last_successful_time, 0.01), ERROR);
    assert!(f.last_message().contains("terminateSimulation"), "{}", f.last_message());
    // Bad arguments are errors, not a step.
    let g = Fmu3::new("args");
    g.init(0.0);
    let mut b = 0u8;
    let mut tl = 0.0;
    let s = unsafe { fmi3DoStep(g.c, 0.0, 0.01, 1, std::ptr::null_mut(), &mut b, &mut b, &mut tl) };
    assert_eq!(s, ERROR);
    assert!(g.last_message().contains("`eventHandlingNeeded` is NULL"), "{}", g.last_message());
    for (t, h, what) in [(0.0, 0.0, "communicationStepSize"), (f64::NAN, 0.01, "currentCommunicationPoint")] {
        let g = Fmu3::new("bad");
        g.init(0.0);
        assert_eq!(g.do_step(t, h), ERROR);
        assert!(g.last_message().contains(what), "{}", g.last_message());
    }
}

#[test]
fn the_functions_of_undeclared_features_log_why_and_return_error() {
    let f = Fmu3::new("unsup");
    f.init(0.0);
    type Call<'a> = (&'static str, &'static str, Box<dyn Fn() -> i32 + 'a>);
    let calls: [Call; 8] = [
        ("fmi3EnterEventMode", "hasEventMode = false", Box::new(|| unsafe { fmi3EnterEventMode(f.c) })),
        ("fmi3EnterStepMode", "hasEventMode = false", Box::new(|| unsafe { fmi3EnterStepMode(f.c) })),
        (
            "fmi3GetDirectionalDerivative",
            "providesDirectionalDerivatives = false",
            Box::new(|| unsafe {
                let n = std::ptr::null();
                fmi3GetDirectionalDerivative(f.c, n, 0, n, 0, std::ptr::null(), 0, std::ptr::null_mut(), 0)
            }),
        ),
        (
            "fmi3GetAdjointDerivative",
            "providesAdjointDerivatives = false",
            Box::new(|| unsafe {
                let n = std::ptr::null();
                fmi3GetAdjointDerivative(f.c, n, 0, n, 0, std::ptr::null(), 0, std::ptr::null_mut(), 0)
            }),
        ),
        (
            "fmi3GetOutputDerivatives",
            "maxOutputDerivativeOrder = 0",
            Box::new(|| unsafe {
                fmi3GetOutputDerivatives(f.c, std::ptr::null(), 0, std::ptr::null(), std::ptr::null_mut(), 0)
            }),
        ),
        ("fmi3SetTime", "Co-Simulation only", Box::new(|| unsafe { fmi3SetTime(f.c, 1.0) })),
        (
            "fmi3EnterConfigurationMode",
            "no structural parameters",
            Box::new(|| unsafe { fmi3EnterConfigurationMode(f.c) }),
        ),
        (
            "fmi3GetIntervalDecimal",
            "no clocks",
            Box::new(|| unsafe {
                fmi3GetIntervalDecimal(f.c, std::ptr::null(), 0, std::ptr::null_mut(), std::ptr::null_mut())
            }),
        ),
    ];
    for (name, why, call) in calls {
        assert_eq!(f.reset(), OK);
        f.init(0.0);
        assert_eq!(call(), ERROR, "{name}");
        let m = f.last_message();
        assert!(m.contains(name) && m.contains("not supported") && m.contains(why), "{m}");
    }
    // Every exported function is in the list the binary is checked against, once.
    assert_eq!(REFUSED.len() + 2 /* the other instantiates */ + 15 + 28, EXPORTED.len());
}

#[test]
fn logging_follows_logging_on_as_fmi3_requires() {
    // loggingOn = false: the callback is never called, not even for an error.
    let quiet = Fmu3::with_logging("quiet", false);
    assert_eq!(quiet.do_step(0.0, 0.01), ERROR);
    assert!(quiet.entries().is_empty(), "{:?}", quiet.entries());
    // SetDebugLogging turns categories on.
    let cat = CString::new("logStatusError").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { fmi3SetDebugLogging(quiet.c, fmi3True, 1, cats.as_ptr()) }, OK);
    assert_eq!(quiet.do_step(0.0, 0.01), ERROR);
    let e = quiet.entries();
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!((e[0].status, e[0].category.as_str()), (ERROR, "logStatusError"));
    // loggingOn = true: every category, the trace included; an undeclared category is refused.
    let loud = Fmu3::with_logging("loud", true);
    loud.init(0.0);
    assert!(loud.messages().iter().any(|m| m.contains("fmi3ExitInitializationMode: Step Mode")));
    assert!(loud.entries().iter().any(|e| e.category == "logAll"));
    let bogus = CString::new("logNothing").unwrap();
    let cats = [bogus.as_ptr()];
    assert_eq!(unsafe { fmi3SetDebugLogging(loud.c, fmi3True, 1, cats.as_ptr()) }, ERROR);
    assert!(loud.last_message().contains("logNothing"));
    // Messages are plain text: `%` stays, `#` (the value-reference escape) is doubled.
    let odd = Fmu3::with_logging("%s #39#", true);
    odd.init(0.0);
    assert!(odd.messages().iter().any(|m| m.contains("`%s ##39##`")), "{:?}", odd.messages());
}

/// A handle of the other ABI is refused and left as it is.
#[test]
fn handles_of_the_other_abi_are_refused_and_left_alone() {
    let f2 = Fmu::new("fmi2");
    f2.init(0.0);
    let (mut e, mut term, mut early, mut t) = (0u8, 0u8, 0u8, 0.0);
    let s = unsafe { fmi3DoStep(f2.c, 0.0, 0.01, 1, &mut e, &mut term, &mut early, &mut t) };
    assert_eq!(s, ERROR);
    unsafe { fmi3FreeInstance(f2.c) };
    assert_eq!(f2.step(0.0, 0.01), OK, "the FMI 2.0 instance is untouched and still steps");
    let f3 = Fmu3::new("fmi3");
    f3.init(0.0);
    assert_eq!(unsafe { secure_caev::fmi2::exports::fmi2DoStep(f3.c, 0.0, 0.01, 1) }, ERROR);
    assert_eq!(f3.do_step(0.0, 0.01), OK);
    // An FMU state taken through one ABI does not restore into the other.
    let s2 = Host::get_state(&f2);
    assert_eq!(f3.set_state(s2), ERROR);
    assert!(f3.last_message().contains("taken from an FMI 2.0 instance"), "{}", f3.last_message());
    let blob = Host::serialize(&f2, s2);
    let g = Fmu3::new("g");
    let (st, p) = Host::deserialize(&g, &blob);
    assert!(st == ERROR && p.is_null());
    assert!(g.last_message().contains("saved by an FMI 2.0 instance"), "{}", g.last_message());
    Host::free_state(&f2, s2);
}

#[test]
fn get_version_is_a_static_3_0() {
    let v = unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "3.0");
    assert_eq!(fmi3GetVersion(), fmi3GetVersion());
}

/// fmusim passes the state to `fmi3FreeFMUState` instead of its address: the state is freed
/// (logged as a life-cycle event), the instance goes on.
#[test]
fn free_fmu_state_given_the_state_itself_frees_it() {
    let f = Fmu3::with_logging("free", true);
    f.init(0.0);
    let s = Host::get_state(&f);
    assert_eq!(unsafe { fmi3FreeFMUState(f.c, s as *mut fmi3FMUState) }, OK);
    assert!(f.last_message().contains("not the address of the variable"), "{}", f.last_message());
    assert_eq!(f.do_step(0.0, 0.01), OK);
}

/// 20 s of US06 at 0.01 s with the speed attack Δw = 2 m/s from the start and every packet
/// jammed (`attack.loss` = 1) from 10 s on, the inputs set through the version's Float64/Real
/// setter; the outputs after every step.
fn link_attacked<H: Host>() -> Vec<Vec<f64>> {
    let f = start::<H>("link", &[], &[("attack.delta_w", 2.0)]);
    let mut rows = Vec::new();
    for k in 0..2000 {
        let t = k as f64 * 0.01;
        if k == 1000 {
            assert_eq!(f.set("attack.loss", 1.0), OK, "{:?}", f.messages());
        }
        assert_eq!(f.step(t, 0.01), OK, "{} at t = {t}: {:?}", H::NAME, f.messages());
        rows.push(f.outputs());
    }
    rows
}

/// The attack inputs of the link reach the model through FMI 3.0: Δw shifts the received
/// speed by exactly Δw, a jammed link holds the last packet received while the leader moves on,
/// an out-of-range jamming probability is refused naming the input and its range, and the run
/// is bit for bit the FMI 2.0 one.
#[test]
fn the_link_attack_inputs_act_through_fmi3() {
    let rows = link_attacked::<Fmu3>();
    let col = |name: &str| secure_caev::variables::TABLE.outputs().position(|v| v.name == name).unwrap();
    let (w_c, w_c_rx, lost) = (col("w_c"), col("w_c_rx"), col("link_lost"));
    for (k, r) in rows[..1000].iter().enumerate() {
        assert!((r[w_c_rx] - r[w_c] - 2.0).abs() < 1e-12, "row {k}: w_c_rx {} w_c {}", r[w_c_rx], r[w_c]);
        assert_eq!(r[lost], 0.0, "row {k}");
    }
    // From the first slot after 10 s on, nothing arrives: the received speed stays put while
    // the leader's changes.
    let jammed = &rows[1010..];
    let held = jammed[0][w_c_rx];
    for (k, r) in jammed.iter().enumerate() {
        assert_eq!((r[lost], r[w_c_rx]), (1.0, held), "row {}", 1010 + k);
    }
    let moved = jammed.iter().map(|r| (r[w_c] - jammed[0][w_c]).abs()).fold(0.0, f64::max);
    assert!(moved > 0.5, "the leader moves by {moved} m/s while the link is jammed");
    let two = link_attacked::<Fmu>();
    for (k, (a, b)) in two.iter().zip(&rows).enumerate() {
        assert_bits_eq(a, b, &format!("row {k}: FMI 2.0 vs FMI 3.0"));
    }
    let f = Fmu3::new("range");
    f.init(0.0);
    assert_eq!(f.set_real("attack.loss", 1.5), ERROR);
    let m = f.last_message();
    assert!(m.contains("`attack.loss`") && m.contains("outside its allowed range [0, 1]"), "{m}");
}
