//! The FMI 3.0 life-cycle, Co-Simulation and FMU-state functions, exported under their exact
//! names; the typed getters and setters are in [`super::values`], the functions of features
//! this FMU does not declare in [`super::unsupported`].
//!
//! As in FMI 2.0, every body runs under `catch_unwind`, every pointer is checked before use and
//! every call on an instance goes through the allowed-state masks ([`super::mask`]).
//!
//! Safety contract of every function: the FMI 3.0 standard's. Handles are those this FMU
//! returned; arrays have the lengths passed with them.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::mask;
use super::types::*;
use crate::common::abi::{self, c_text, put, unguarded};
use crate::common::instance::{Failure, Instance, Res};
use crate::common::logging::{self, Category, Logger, Sink};
use crate::common::phase::Phase;
use crate::common::status::{Status, Version};
use crate::xml;
use std::ffi::c_char;

const VERSION: &[u8] = b"3.0\0";
pub(crate) const V: Version = Version::Fmi3;

pub(crate) fn guarded(
    c: fmi3Instance,
    func: &'static str,
    allowed: u32,
    body: impl FnOnce(&mut Instance) -> Res,
) -> fmi3Status {
    abi::guarded(c, V, func, allowed, body)
}

// ---------------------------------------------------------------------------------------------
// Version, logging.

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    // Cannot panic; wrapped anyway so that every exported body is.
    unguarded(VERSION.as_ptr(), || VERSION.as_ptr()) as *const c_char
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    guarded(instance, "fmi3SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
        // SAFETY: the host passes nCategories strings.
        unsafe { abi::set_debug_logging(inst, loggingOn != fmi3False, nCategories, categories) }
    })
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction.

/// Tell the host why instantiation failed (the standard requires the reason to be logged)
/// and return NULL.
///
/// # Safety
/// `logMessage` and `env` are the host's.
unsafe fn refuse(
    logMessage: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    func: &str,
    msg: &str,
) -> fmi3Instance {
    let name = logging::to_cstring("");
    // SAFETY: the host's own callback, for this call.
    unsafe {
        logging::send(
            Sink::Fmi3(logMessage),
            env,
            &name,
            Status::Error,
            Category::Error,
            &format!("{func}: {msg}"),
        )
    };
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    unguarded(std::ptr::null_mut(), || {
        // SAFETY (every `refuse`): the host's callback and environment.
        let refuse = |msg: &str| unsafe { refuse(logMessage, instanceEnvironment, F, msg) };
        // SAFETY: C strings or null.
        let name = unsafe { c_text(instanceName) };
        let Some(name) = name.filter(|n| !n.trim().is_empty()) else {
            return refuse("instanceName must be a non-empty string");
        };
        // SAFETY: a C string or null.
        let token = unsafe { c_text(instantiationToken) };
        if token.as_deref() != Some(xml::guid()) {
            return refuse(&format!(
                "wrong instantiationToken {:?}: this FMU's token is {} (the modelDescription.xml does \
                 not belong to this binary)",
                token.unwrap_or_default(),
                xml::guid()
            ));
        }
        if eventModeUsed != fmi3False {
            return refuse(
                "eventModeUsed = true, but this FMU has no event mode (hasEventMode = false): the agent \
                 samples are handled inside fmi3DoStep",
            );
        }
        if nRequiredIntermediateVariables != 0 {
            return refuse(&format!(
                "{nRequiredIntermediateVariables} requiredIntermediateVariables, but this FMU provides no \
                 intermediate update (providesIntermediateUpdate = false)"
            ));
        }
        let on = loggingOn != fmi3False;
        let logger = Logger::new(Sink::Fmi3(logMessage), instanceEnvironment, &name, on);
        match Instance::new(V, &name, logger, on) {
            Ok(inst) => {
                inst.event(&format!("{F}: instance `{name}` created"));
                Box::into_raw(Box::new(inst)) as fmi3Instance
            }
            Err(f) => refuse(&f.message),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: the FMI contract: instance is null or a live handle.
    unguarded((), || unsafe { abi::free_instance(instance, V, "fmi3FreeInstance") })
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset.

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    guarded(instance, "fmi3EnterInitializationMode", mask::ENTER_INIT, |inst| {
        let stop = (stopTimeDefined != fmi3False).then_some(stopTime);
        inst.setup_experiment(startTime, stop)?;
        inst.phase = Phase::InitializationMode;
        inst.event("fmi3EnterInitializationMode");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    guarded(instance, "fmi3ExitInitializationMode", mask::EXIT_INIT, |inst| {
        inst.exit_initialization_mode()?;
        inst.event("fmi3ExitInitializationMode: Step Mode");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    guarded(instance, "fmi3Terminate", mask::TERMINATE, |inst| {
        inst.phase = Phase::Terminated;
        inst.event("fmi3Terminate");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    guarded(instance, "fmi3Reset", mask::RESET, |inst| {
        inst.reset()?;
        inst.event("fmi3Reset: back to the just-instantiated state");
        Ok(Status::Ok)
    })
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation: stepping.

/// `fmi3DoStep`. A step the model cannot finish (FMI 2.0's `fmi2Discard`) ends the
/// simulation: `fmi3Warning` with `terminateSimulation = fmi3True` and `lastSuccessfulTime`
/// where the model stopped (`fmi3Discard` would promise the state before the call, and leave
/// the out-arguments undefined). `eventHandlingNeeded` and `earlyReturn` are always false.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    guarded(instance, "fmi3DoStep", mask::DO_STEP, |inst| {
        for (p, what) in [
            (eventHandlingNeeded, "eventHandlingNeeded"),
            (terminateSimulation, "terminateSimulation"),
            (earlyReturn, "earlyReturn"),
        ] {
            abi::non_null(p, what)?;
        }
        abi::non_null(lastSuccessfulTime, "lastSuccessfulTime")?;
        let r = inst.do_step(currentCommunicationPoint, communicationStepSize);
        let ended = inst.phase == Phase::StepFailed;
        // SAFETY: the four pointers are checked above.
        unsafe {
            put(eventHandlingNeeded, fmi3False, "eventHandlingNeeded")?;
            put(earlyReturn, fmi3False, "earlyReturn")?;
            put(terminateSimulation, if ended { fmi3True } else { fmi3False }, "terminateSimulation")?;
            put(lastSuccessfulTime, inst.last_successful_time, "lastSuccessfulTime")?;
        }
        match r {
            Err(f) if f.status == Status::Discard => Err(Failure::warning(format!(
                "{}; the simulation ends (terminateSimulation = true)",
                f.message
            ))),
            r => r,
        }
    })
}

// ---------------------------------------------------------------------------------------------
// FMU states.

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY (all six): the pointers are checked inside.
    guarded(instance, "fmi3GetFMUState", mask::FMU_STATE, |inst| unsafe {
        abi::get_state(inst, FMUState, "fmi3GetFMUState")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    guarded(instance, "fmi3SetFMUState", mask::FMU_STATE, |inst| {
        abi::set_state(inst, FMUState, "fmi3SetFMUState")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
    guarded(instance, "fmi3FreeFMUState", mask::FMU_STATE, |inst| unsafe { abi::free_state(inst, FMUState) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    guarded(instance, "fmi3SerializedFMUStateSize", mask::FMU_STATE, |_| unsafe {
        abi::state_size(FMUState, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    guarded(instance, "fmi3SerializeFMUState", mask::FMU_STATE, |_| unsafe {
        abi::serialize_state(FMUState, serializedState, size, "fmi3SerializedFMUStateSize")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    guarded(instance, "fmi3DeserializeFMUState", mask::FMU_STATE, |inst| unsafe {
        abi::deserialize_state(inst, serializedState, size, FMUState, "fmi3DeserializeFMUState")
    })
}
