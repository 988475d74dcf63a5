//! The 34 FMI 2.0 common and Co-Simulation functions, exported under their exact names.
//!
//! Every body runs under `catch_unwind` (a panic becomes a logged `fmi2Fatal`, never an abort
//! across the C boundary), every pointer is checked before use, and every call on an instance
//! goes through [`Instance::call`], which enforces the allowed-state masks of the standard.
//!
//! Safety contract of every function: the FMI 2.0 standard's. Handles are those this FMU
//! returned; arrays have the lengths passed with them.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::mask;
use super::types::*;
use crate::common::abi::{self, c_text, non_null, slice, slice_mut, unguarded, unsupported};
use crate::common::instance::{Failure, Instance, Res};
use crate::common::logging::{self, Category, Logger, Sink};
use crate::common::phase::Phase;
use crate::common::status::Version;
use crate::common::variables::Type;
use crate::xml;
use std::ffi::c_char;

const TYPES_PLATFORM: &[u8] = b"default\0";
const VERSION: &[u8] = b"2.0\0";
const V: Version = Version::Fmi2;

fn guarded(
    c: fmi2Component,
    func: &'static str,
    allowed: u32,
    body: impl FnOnce(&mut Instance) -> Res,
) -> fmi2Status {
    abi::guarded(c, V, func, allowed, body)
}

// ---------------------------------------------------------------------------------------------
// Inquire platform and version, logging.

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    // Cannot panic; wrapped anyway so that every exported body is.
    unguarded(TYPES_PLATFORM.as_ptr(), || TYPES_PLATFORM.as_ptr()) as *const c_char
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    unguarded(VERSION.as_ptr(), || VERSION.as_ptr()) as *const c_char
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
        // SAFETY: the host passes nCategories strings.
        unsafe { abi::set_debug_logging(inst, loggingOn != fmi2False, nCategories, categories) }
    })
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction.

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: i32,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    unguarded(std::ptr::null_mut(), || {
        if functions.is_null() || !functions.is_aligned() {
            return std::ptr::null_mut();
        }
        // SAFETY: checked non-null and aligned; the host owns the struct for this call.
        let cb = unsafe { *functions };
        // SAFETY: a C string or null.
        let name = unsafe { c_text(instanceName) };
        let early = |msg: &str| {
            let n = logging::to_cstring(name.as_deref().unwrap_or("?"));
            // SAFETY: the host's own callbacks, for this call.
            unsafe {
                logging::send(
                    Sink::Fmi2(cb.logger),
                    cb.componentEnvironment,
                    &n,
                    Status::Error,
                    Category::Error,
                    &format!("fmi2Instantiate: {msg}"),
                )
            };
            std::ptr::null_mut()
        };
        let Some(name) = name.clone() else {
            return early("instanceName is NULL");
        };
        if fmuType != fmi2CoSimulation {
            return early(&format!(
                "fmuType = {fmuType}: this FMU supports Co-Simulation (fmi2CoSimulation = 1) only"
            ));
        }
        // SAFETY: a C string or null.
        let guid = unsafe { c_text(fmuGUID) };
        if guid.as_deref() != Some(xml::guid()) {
            return early(&format!(
                "wrong GUID {:?}: this FMU's GUID is {} (the modelDescription.xml does not \
                 belong to this binary)",
                guid.unwrap_or_default(),
                xml::guid()
            ));
        }
        let on = loggingOn != fmi2False;
        let logger = Logger::new(Sink::Fmi2(cb.logger), cb.componentEnvironment, &name, on);
        match Instance::new(V, &name, logger, on) {
            Ok(inst) => {
                inst.event(&format!("fmi2Instantiate: instance `{name}` created"));
                Box::into_raw(Box::new(inst)) as fmi2Component
            }
            Err(f) => early(&f.message),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: the FMI contract: c is null or a live handle.
    unguarded((), || unsafe { abi::free_instance(c, V, "fmi2FreeInstance") })
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset.

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
        let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
        inst.setup_experiment(startTime, stop)?;
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2EnterInitializationMode", mask::ENTER_INIT, |inst| {
        inst.phase = Phase::InitializationMode;
        inst.event("fmi2EnterInitializationMode");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2ExitInitializationMode", mask::EXIT_INIT, |inst| {
        inst.exit_initialization_mode()?;
        inst.event("fmi2ExitInitializationMode");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2Terminate", mask::TERMINATE, |inst| {
        inst.phase = Phase::Terminated;
        inst.event("fmi2Terminate");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2Reset", mask::RESET, |inst| {
        inst.reset()?;
        inst.event("fmi2Reset: back to the just-instantiated state");
        Ok(Status::Ok)
    })
}

// ---------------------------------------------------------------------------------------------
// Getting and setting variables. Integer reads and writes Integer and Enumeration variables.

const REAL: &[Type] = &[Type::Real];
const INTEGER: &[Type] = &[Type::Integer, Type::Enumeration];
const BOOLEAN: &[Type] = &[Type::Boolean];

fn from_bool(b: fmi2Boolean) -> f64 {
    f64::from(u8::from(b != fmi2False))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetReal", mask::GET, |inst| {
        // SAFETY: the host passes nvr elements in each array.
        unsafe { abi::get_values(inst, vr, nvr, value, nvr, REAL, "fmi2GetReal", |x| x) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2GetInteger", mask::GET, |inst| {
        // SAFETY: as in fmi2GetReal.
        unsafe { abi::get_values(inst, vr, nvr, value, nvr, INTEGER, "fmi2GetInteger", |x| x as i32) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2GetBoolean", mask::GET, |inst| {
        // SAFETY: as in fmi2GetReal.
        unsafe {
            abi::get_values(inst, vr, nvr, value, nvr, BOOLEAN, "fmi2GetBoolean", |x| {
                if x != 0.0 {
                    fmi2True
                } else {
                    fmi2False
                }
            })
        }
    })
}

fn no_variables_of(ty: &str, vrs: &[fmi2ValueReference]) -> Res {
    match vrs.first() {
        None => Ok(Status::Ok),
        Some(vr) => Err(Failure::error(format!(
            "value reference {vr} is not a {ty} variable (this FMU has no {ty} variables)"
        ))),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2GetString", mask::GET, |_| {
        // SAFETY: as in fmi2GetReal.
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice_mut(value, nvr, "value") }?;
        no_variables_of("String", vrs)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2SetReal", mask::SET, |inst| {
        // SAFETY: the host passes nvr elements in each array.
        unsafe { abi::set_values(inst, vr, nvr, value, nvr, REAL, "fmi2SetReal", |x| x) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2SetInteger", mask::SET, |inst| {
        // SAFETY: as in fmi2SetReal.
        unsafe { abi::set_values(inst, vr, nvr, value, nvr, INTEGER, "fmi2SetInteger", f64::from) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2SetBoolean", mask::SET, |inst| {
        // SAFETY: as in fmi2SetReal.
        unsafe { abi::set_values(inst, vr, nvr, value, nvr, BOOLEAN, "fmi2SetBoolean", from_bool) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2SetString", mask::SET, |_| {
        // SAFETY: as in fmi2SetReal.
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice(value, nvr, "value") }?;
        no_variables_of("String", vrs)
    })
}

// ---------------------------------------------------------------------------------------------
// FMU states.

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY (all six): the pointers are checked inside.
    guarded(c, "fmi2GetFMUstate", mask::FMU_STATE, |inst| unsafe {
        abi::get_state(inst, FMUstate, "fmi2GetFMUstate")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2SetFMUstate", mask::FMU_STATE, |inst| abi::set_state(inst, FMUstate, "fmi2SetFMUstate"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2FreeFMUstate", mask::FMU_STATE, |inst| unsafe { abi::free_state(inst, FMUstate) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |_| unsafe { abi::state_size(FMUstate, size) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |_| unsafe {
        abi::serialize_state(FMUstate, serializedState as *mut u8, size, "fmi2SerializedFMUstateSize")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guarded(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |inst| unsafe {
        abi::deserialize_state(inst, serializedState as *const u8, size, FMUstate, "fmi2DeSerializeFMUstate")
    })
}

// ---------------------------------------------------------------------------------------------
// Not supported: logged and answered with fmi2Error.

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetDirectionalDerivative", mask::DIRECTIONAL_DERIVATIVE, |_| {
        unsupported(
            "fmi2GetDirectionalDerivative",
            "the FMU declares providesDirectionalDerivative=\"false\"",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2SetRealInputDerivatives", mask::SET_INPUT_DERIVATIVES, |_| {
        unsupported(
            "fmi2SetRealInputDerivatives",
            "the FMU declares canInterpolateInputs=\"false\"; inputs are held over a step",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetRealOutputDerivatives", mask::GET_OUTPUT_DERIVATIVES, |_| {
        unsupported("fmi2GetRealOutputDerivatives", "the FMU declares maxOutputDerivativeOrder=\"0\"")
    })
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation: stepping and status.

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2DoStep", mask::DO_STEP, |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // Answered in every live state: the reason is the same whatever the state.
    guarded(c, "fmi2CancelStep", crate::common::phase::ANY_LIVE | mask::CANCEL_STEP, |_| {
        unsupported(
            "fmi2CancelStep",
            "fmi2DoStep is synchronous (canRunAsynchronuously=\"false\") and never returns \
             fmi2Pending, so there is no step to cancel",
        )
    })
}

const NO_ASYNC: &str = "fmi2DoStep is synchronous and never returns fmi2Pending";

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: i32, value: *mut fmi2Status) -> fmi2Status {
    guarded(c, "fmi2GetStatus", mask::GET_STATUS, |_| {
        non_null(value, "value")?;
        Err(Failure::discard(format!("status kind {s} is not available: {NO_ASYNC}")))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: i32, value: *mut fmi2Real) -> fmi2Status {
    guarded(c, "fmi2GetRealStatus", mask::GET_STATUS, |inst| {
        non_null(value, "value")?;
        if s != fmi2LastSuccessfulTime {
            return Err(Failure::discard(format!(
                "status kind {s} is not available as a Real (only fmi2LastSuccessfulTime = 2)"
            )));
        }
        // SAFETY: checked non-null and aligned.
        unsafe { *value = inst.last_successful_time };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: i32,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2GetIntegerStatus", mask::GET_STATUS, |_| {
        non_null(value, "value")?;
        Err(Failure::discard(format!(
            "status kind {s} is not available as an Integer (FMI 2.0 defines none)"
        )))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: i32,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2GetBooleanStatus", mask::GET_STATUS, |inst| {
        non_null(value, "value")?;
        if s != fmi2Terminated {
            return Err(Failure::discard(format!(
                "status kind {s} is not available as a Boolean (only fmi2Terminated = 3)"
            )));
        }
        // A failed step cannot be continued: the slave asks the master to stop.
        let v = if inst.phase == Phase::StepFailed { fmi2True } else { fmi2False };
        // SAFETY: checked non-null and aligned.
        unsafe { *value = v };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: i32, value: *mut fmi2String) -> fmi2Status {
    guarded(c, "fmi2GetStringStatus", mask::GET_STATUS, |_| {
        non_null(value, "value")?;
        Err(Failure::discard(format!("status kind {s} is not available: {NO_ASYNC}")))
    })
}

/// The exported function names, for tests and `nm` checks.
pub const EXPORTED: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
