//! The FMI 3.0 functions of features this FMU does not declare, exported with their exact
//! signatures (importers such as fmusim resolve every function of the standard and refuse a
//! binary that lacks one): each logs why and returns `fmi3Error` (the Model Exchange and
//! Scheduled Execution instantiate functions return NULL with the reason).

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::exports::guarded;
use super::mask;
use super::types::*;
use crate::common::abi::{unguarded, unsupported};
use crate::common::logging::{self, Category, Sink};
use crate::common::status::Status;

const NO_EVENT_MODE: &str = "the FMU has no event mode (hasEventMode = false)";
const NO_CLOCKS: &str = "the FMU has no clocks";
const CS_ONLY: &str = "the FMU supports Co-Simulation only (no <ModelExchange> element)";

/// Functions on an instance: `name(instance, args…) => why`.
macro_rules! refused {
    ($( $name:ident ( $($arg:ident : $t:ty),* ) => $why:expr; )+) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name(instance: fmi3Instance, $($arg: $t),*) -> fmi3Status {
                guarded(instance, stringify!($name), mask::UNSUPPORTED, |_| unsupported(stringify!($name), $why))
            }
        )+
        /// Their names, for the export list.
        pub const REFUSED: &[&str] = &[$( stringify!($name) ),+];
    };
}

refused! {
    fmi3EnterEventMode() => NO_EVENT_MODE;
    fmi3EnterStepMode() => NO_EVENT_MODE;
    fmi3EvaluateDiscreteStates() => NO_EVENT_MODE;
    fmi3UpdateDiscreteStates(
        _discreteStatesNeedUpdate: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean,
        _nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
        _valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        _nextEventTimeDefined: *mut fmi3Boolean,
        _nextEventTime: *mut fmi3Float64
    ) => NO_EVENT_MODE;
    fmi3GetNumberOfVariableDependencies(_valueReference: fmi3ValueReference, _nDependencies: *mut usize)
        => "the FMU declares providesPerElementDependencies = false; <ModelStructure> lists the dependencies";
    fmi3GetVariableDependencies(
        _dependent: fmi3ValueReference,
        _elementIndicesOfDependent: *mut usize,
        _independents: *mut fmi3ValueReference,
        _elementIndicesOfIndependents: *mut usize,
        _dependencyKinds: *mut fmi3DependencyKind,
        _nDependencies: usize
    ) => "the FMU declares providesPerElementDependencies = false; <ModelStructure> lists the dependencies";
    fmi3GetDirectionalDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize
    ) => "the FMU declares providesDirectionalDerivatives = false";
    fmi3GetAdjointDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize
    ) => "the FMU declares providesAdjointDerivatives = false";
    fmi3GetOutputDerivatives(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _orders: *const fmi3Int32,
        _values: *mut fmi3Float64,
        _nValues: usize
    ) => "the FMU declares maxOutputDerivativeOrder = 0";
    fmi3EnterConfigurationMode() => "the FMU has no structural parameters";
    fmi3ExitConfigurationMode() => "the FMU has no structural parameters";
    fmi3GetIntervalDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _intervals: *mut fmi3Float64,
        _qualifiers: *mut fmi3IntervalQualifier
    ) => NO_CLOCKS;
    fmi3GetIntervalFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64,
        _qualifiers: *mut fmi3IntervalQualifier
    ) => NO_CLOCKS;
    fmi3GetShiftDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _shifts: *mut fmi3Float64
    ) => NO_CLOCKS;
    fmi3GetShiftFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64
    ) => NO_CLOCKS;
    fmi3SetIntervalDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _intervals: *const fmi3Float64
    ) => NO_CLOCKS;
    fmi3SetIntervalFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64
    ) => NO_CLOCKS;
    fmi3SetShiftDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _shifts: *const fmi3Float64
    ) => NO_CLOCKS;
    fmi3SetShiftFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64
    ) => NO_CLOCKS;
    fmi3ActivateModelPartition(_clockReference: fmi3ValueReference, _activationTime: fmi3Float64)
        => "the FMU supports Co-Simulation only (no Scheduled Execution)";
    fmi3EnterContinuousTimeMode() => CS_ONLY;
    fmi3CompletedIntegratorStep(
        _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        _enterEventMode: *mut fmi3Boolean,
        _terminateSimulation: *mut fmi3Boolean
    ) => CS_ONLY;
    fmi3SetTime(_time: fmi3Float64) => CS_ONLY;
    fmi3SetContinuousStates(_continuousStates: *const fmi3Float64, _nContinuousStates: usize) => CS_ONLY;
    fmi3GetContinuousStateDerivatives(_derivatives: *mut fmi3Float64, _nContinuousStates: usize) => CS_ONLY;
    fmi3GetEventIndicators(_eventIndicators: *mut fmi3Float64, _nEventIndicators: usize) => CS_ONLY;
    fmi3GetContinuousStates(_continuousStates: *mut fmi3Float64, _nContinuousStates: usize) => CS_ONLY;
    fmi3GetNominalsOfContinuousStates(_nominals: *mut fmi3Float64, _nContinuousStates: usize) => CS_ONLY;
    fmi3GetNumberOfEventIndicators(_nEventIndicators: *mut usize) => CS_ONLY;
    fmi3GetNumberOfContinuousStates(_nContinuousStates: *mut usize) => CS_ONLY;
}

/// Log why an instantiate function of another interface type returns NULL.
///
/// # Safety
/// `logMessage` and `env` are the host's.
unsafe fn no_instance(
    logMessage: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    func: &str,
    why: &str,
) -> fmi3Instance {
    unguarded(std::ptr::null_mut(), || {
        let msg = format!("{func}: {why}; use fmi3InstantiateCoSimulation");
        // SAFETY: the host's own callback, for this call.
        unsafe {
            logging::send(
                Sink::Fmi3(logMessage),
                env,
                &logging::to_cstring(""),
                Status::Error,
                Category::Error,
                &msg,
            )
        };
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: the host's callback and environment.
    unsafe { no_instance(logMessage, instanceEnvironment, "fmi3InstantiateModelExchange", CS_ONLY) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    // SAFETY: the host's callback and environment.
    unsafe {
        no_instance(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateScheduledExecution",
            "the FMU supports Co-Simulation only (no <ScheduledExecution> element)",
        )
    }
}
