//! The 34 FMI 2.0 common and Co-Simulation functions, exported under their exact names.
//!
//! Every body runs under `catch_unwind` (a panic becomes a logged `fmi2Fatal`, never an abort
//! across the C boundary), every pointer is checked before use, and every call on an instance
//! goes through [`Instance::call`], which enforces the allowed-state masks of the standard.
//!
//! Safety contract of every function: the FMI 2.0 standard's. Handles are those this FMU
//! returned; arrays have the lengths passed with them.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi2::*;
use crate::instance::{Failure, Instance, Res};
use crate::logging::{self, Category, Logger};
use crate::phase::{mask, Phase};
use crate::snapshot::{self, FmuState};
use crate::variables::Type;
use crate::xml;
use std::any::Any;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

const TYPES_PLATFORM: &[u8] = b"default\0";
const VERSION: &[u8] = b"2.0\0";

/// Run `body` on the instance behind `c` with the state check, under `catch_unwind`.
fn guarded(
    c: fmi2Component,
    func: &'static str,
    allowed: u32,
    body: impl FnOnce(&mut Instance) -> Res,
) -> fmi2Status {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the FMI contract: c is null or a live handle of this FMU.
        match unsafe { Instance::from_handle(c) } {
            Some(inst) => inst.call(func, allowed, body),
            None => Status::Error,
        }
    }));
    match r {
        Ok(s) => s as fmi2Status,
        Err(payload) => {
            on_panic(c, func, payload);
            Status::Fatal as fmi2Status
        }
    }
}

fn panic_text(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// After a panic: mark the instance fatal and tell the host why.
fn on_panic(c: fmi2Component, func: &str, payload: Box<dyn Any + Send>) {
    let _ = catch_unwind(AssertUnwindSafe(move || {
        let msg = panic_text(&*payload);
        // SAFETY: as in `guarded`; the borrow taken there ended with the unwind.
        if let Some(inst) = unsafe { Instance::from_handle(c) } {
            inst.phase = Phase::Fatal;
            inst.logger.log(
                Status::Fatal,
                Category::Fatal,
                &format!("{func}: internal error, panic caught at the FMI boundary: {msg}"),
            );
        }
        drop(payload);
    }));
}

/// `&[T]` from a C array, checking the pointer when the length is not zero.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(p, n, what)?;
    // SAFETY: non-null, aligned, and the host promised n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(p as *const T, n, what)?;
    // SAFETY: as in `slice`; the host gives us this buffer for writing.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn check_array<T>(p: *const T, n: usize, what: &str) -> Res<()> {
    if p.is_null() {
        return Err(Failure::error(format!("argument `{what}` is NULL but its length is {n}")));
    }
    if !p.is_aligned() {
        return Err(Failure::error(format!("argument `{what}` is misaligned")));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(Failure::error(format!("argument `{what}` has an impossible length {n}")));
    }
    Ok(())
}

fn non_null<T>(p: *mut T, what: &str) -> Res<()> {
    if p.is_null() {
        Err(Failure::error(format!("argument `{what}` is NULL")))
    } else if !p.is_aligned() {
        Err(Failure::error(format!("argument `{what}` is misaligned")))
    } else {
        Ok(())
    }
}

unsafe fn c_text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-null fmi2String is NUL-terminated per the standard.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

fn unsupported(what: &str, why: &str) -> Res {
    Err(Failure::error(format!("{what} is not supported: {why}")))
}

// ---------------------------------------------------------------------------------------------
// Inquire platform and version, logging.

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    // Cannot panic; wrapped anyway so that every exported body is.
    catch_unwind(|| TYPES_PLATFORM.as_ptr()).unwrap_or(TYPES_PLATFORM.as_ptr()) as *const c_char
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    catch_unwind(|| VERSION.as_ptr()).unwrap_or(VERSION.as_ptr()) as *const c_char
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
        let on = loggingOn != fmi2False;
        if nCategories == 0 {
            inst.logger.set_all(on);
            return Ok(Status::Ok);
        }
        // SAFETY: the host passes nCategories strings.
        let names = unsafe { slice(categories, nCategories, "categories") }?;
        for (k, &p) in names.iter().enumerate() {
            // SAFETY: each entry is null or a C string.
            let Some(name) = (unsafe { c_text(p) }) else {
                return Err(Failure::error(format!("categories[{k}] is NULL")));
            };
            if !inst.logger.set(&name, on) {
                let known: Vec<&str> = logging::CATEGORIES.iter().map(|c| c.0).collect();
                return Err(Failure::error(format!(
                    "log category `{name}` is not declared (this FMU declares {})",
                    known.join(", ")
                )));
            }
        }
        Ok(Status::Ok)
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
    let r = catch_unwind(AssertUnwindSafe(|| {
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
                    cb.logger,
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
        let logger = Logger::new(cb.logger, cb.componentEnvironment, &name, on);
        match Instance::new(&name, logger, on) {
            Ok(inst) => {
                inst.event(&format!("fmi2Instantiate: instance `{name}` created"));
                Box::into_raw(Box::new(inst)) as fmi2Component
            }
            Err(f) => early(&f.message),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the FMI contract.
        if let Some(inst) = unsafe { Instance::from_handle(c) } {
            inst.event("fmi2FreeInstance");
            inst.unmark();
            // SAFETY: c came from Box::into_raw in fmi2Instantiate and is freed once (the
            // mark is gone, so a second free is refused).
            drop(unsafe { Box::from_raw(c as *mut Instance) });
        }
    }));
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
// Getting and setting variables.

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetReal", mask::GET, |inst| {
        // SAFETY: the host passes nvr elements in each array.
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        let out = unsafe { slice_mut(value, nvr, "value") }?;
        inst.get(vrs, Type::Real, &mut |k, x| out[k] = x)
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
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        let out = unsafe { slice_mut(value, nvr, "value") }?;
        inst.get(vrs, Type::Integer, &mut |k, x| out[k] = x as i32)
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
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2GetBoolean", mask::GET, |_| {
        // SAFETY: as in fmi2GetReal.
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice_mut(value, nvr, "value") }?;
        no_variables_of("Boolean", vrs)
    })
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
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        let vals = unsafe { slice(value, nvr, "value") }?;
        inst.set(vrs, Type::Real, &|k| vals[k])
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
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        let vals = unsafe { slice(value, nvr, "value") }?;
        inst.set(vrs, Type::Integer, &|k| vals[k] as f64)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2SetBoolean", mask::SET, |_| {
        // SAFETY: as in fmi2SetReal.
        let vrs = unsafe { slice(vr, nvr, "vr") }?;
        unsafe { slice(value, nvr, "value") }?;
        no_variables_of("Boolean", vrs)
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

fn state_of<'a>(p: fmi2FMUstate, what: &str) -> Res<&'a mut FmuState> {
    // SAFETY: the FMI contract: p is null or a state handle of this FMU.
    unsafe { FmuState::from_handle(p) }.ok_or_else(|| {
        Failure::error(format!("`{what}` is not an FMU state of this FMU (NULL, freed or foreign)"))
    })
}

/// Store `snap` in `*slot`: reuse the state already there, or allocate a new one.
unsafe fn put_state(slot: *mut fmi2FMUstate, snap: snapshot::Snapshot) -> Res<()> {
    non_null(slot, "FMUstate")?;
    // SAFETY: checked non-null and aligned.
    let existing = unsafe { *slot };
    if existing.is_null() {
        // SAFETY: as above.
        unsafe { *slot = Box::into_raw(FmuState::boxed(snap)) as fmi2FMUstate };
    } else {
        state_of(existing, "*FMUstate")?.snapshot = snap;
    }
    Ok(())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2GetFMUstate", mask::FMU_STATE, |inst| {
        let snap = inst.snapshot();
        // SAFETY: checked inside.
        unsafe { put_state(FMUstate, snap) }?;
        inst.event("fmi2GetFMUstate");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2SetFMUstate", mask::FMU_STATE, |inst| {
        let snap = state_of(FMUstate, "FMUstate")?.snapshot;
        inst.restore(&snap)?;
        inst.event("fmi2SetFMUstate");
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2FreeFMUstate", mask::FMU_STATE, |_| {
        if FMUstate.is_null() {
            return Ok(Status::Ok);
        }
        non_null(FMUstate, "FMUstate")?;
        // SAFETY: checked non-null and aligned.
        let p = unsafe { *FMUstate };
        if p.is_null() {
            return Ok(Status::Ok);
        }
        let s = state_of(p, "*FMUstate")?;
        s.magic = 0;
        // SAFETY: p came from Box::into_raw in this module; the mark is gone, so a second
        // free of the same handle is refused.
        drop(unsafe { Box::from_raw(p as *mut FmuState) });
        // SAFETY: checked above.
        unsafe { *FMUstate = std::ptr::null_mut() };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |_| {
        state_of(FMUstate, "FMUstate")?;
        non_null(size, "size")?;
        // SAFETY: checked non-null and aligned.
        unsafe { *size = snapshot::serialized_len() };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |_| {
        let blob = snapshot::serialize(&state_of(FMUstate, "FMUstate")?.snapshot);
        if size < blob.len() {
            return Err(Failure::error(format!(
                "the buffer of {size} bytes is too small: the state needs {} \
                 (fmi2SerializedFMUstateSize)",
                blob.len()
            )));
        }
        // SAFETY: the host gives `size` >= blob.len() writable bytes.
        let out = unsafe { slice_mut(serializedState as *mut u8, blob.len(), "serializedState") }?;
        out.copy_from_slice(&blob);
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guarded(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |inst| {
        // SAFETY: the host passes `size` readable bytes.
        let bytes = unsafe { slice(serializedState as *const u8, size, "serializedState") }?;
        let snap = snapshot::deserialize(bytes)
            .map_err(|m| Failure::error(format!("rejected serialized FMU state: {m}")))?;
        // SAFETY: checked inside.
        unsafe { put_state(FMUstate, snap) }?;
        inst.event("fmi2DeSerializeFMUstate");
        Ok(Status::Ok)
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
    guarded(c, "fmi2CancelStep", mask::ANY_LIVE | mask::CANCEL_STEP, |_| {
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
