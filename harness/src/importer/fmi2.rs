//! The FMI 2.0 C API as an importer sees it: the 34 function types of `fmi2FunctionTypes.h`,
//! declared once, and [`Api`], the table of them resolved from an FMU's shared library with
//! `libloading`. The platform types (`fmi2Real`, `fmi2CallbackFunctions`, …) are the FMU
//! crate's ([`secure_caev::fmi2`]), so exporter and importer share one declaration.
//!
//! No bindgen, no C compiler: the importer builds with Rust alone.

#![allow(non_camel_case_types, non_snake_case)]

pub use secure_caev::fmi2::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2ComponentEnvironment,
    fmi2FMUstate, fmi2False, fmi2Integer, fmi2Real, fmi2Status, fmi2String, fmi2True, fmi2ValueReference,
};
use std::ffi::{c_char, c_int};

type Vr = *const fmi2ValueReference;
type C = fmi2Component;

pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(C, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    fmi2String,
    c_int,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(C);
pub type fmi2SetupExperimentTYPE =
    unsafe extern "C" fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
pub type fmi2EnterInitializationModeTYPE = unsafe extern "C" fn(C) -> fmi2Status;
pub type fmi2ExitInitializationModeTYPE = unsafe extern "C" fn(C) -> fmi2Status;
pub type fmi2TerminateTYPE = unsafe extern "C" fn(C) -> fmi2Status;
pub type fmi2ResetTYPE = unsafe extern "C" fn(C) -> fmi2Status;
pub type fmi2GetRealTYPE = unsafe extern "C" fn(C, Vr, usize, *mut fmi2Real) -> fmi2Status;
pub type fmi2GetIntegerTYPE = unsafe extern "C" fn(C, Vr, usize, *mut fmi2Integer) -> fmi2Status;
pub type fmi2GetBooleanTYPE = unsafe extern "C" fn(C, Vr, usize, *mut fmi2Boolean) -> fmi2Status;
pub type fmi2GetStringTYPE = unsafe extern "C" fn(C, Vr, usize, *mut fmi2String) -> fmi2Status;
pub type fmi2SetRealTYPE = unsafe extern "C" fn(C, Vr, usize, *const fmi2Real) -> fmi2Status;
pub type fmi2SetIntegerTYPE = unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer) -> fmi2Status;
pub type fmi2SetBooleanTYPE = unsafe extern "C" fn(C, Vr, usize, *const fmi2Boolean) -> fmi2Status;
pub type fmi2SetStringTYPE = unsafe extern "C" fn(C, Vr, usize, *const fmi2String) -> fmi2Status;
pub type fmi2GetFMUstateTYPE = unsafe extern "C" fn(C, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(C, fmi2FMUstate) -> fmi2Status;
pub type fmi2FreeFMUstateTYPE = unsafe extern "C" fn(C, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SerializedFMUstateSizeTYPE = unsafe extern "C" fn(C, fmi2FMUstate, *mut usize) -> fmi2Status;
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2GetDirectionalDerivativeTYPE =
    unsafe extern "C" fn(C, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> fmi2Status;
pub type fmi2SetRealInputDerivativesTYPE =
    unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
pub type fmi2GetRealOutputDerivativesTYPE =
    unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
pub type fmi2DoStepTYPE = unsafe extern "C" fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
pub type fmi2CancelStepTYPE = unsafe extern "C" fn(C) -> fmi2Status;
pub type fmi2GetStatusTYPE = unsafe extern "C" fn(C, c_int, *mut fmi2Status) -> fmi2Status;
pub type fmi2GetRealStatusTYPE = unsafe extern "C" fn(C, c_int, *mut fmi2Real) -> fmi2Status;
pub type fmi2GetIntegerStatusTYPE = unsafe extern "C" fn(C, c_int, *mut fmi2Integer) -> fmi2Status;
pub type fmi2GetBooleanStatusTYPE = unsafe extern "C" fn(C, c_int, *mut fmi2Boolean) -> fmi2Status;
pub type fmi2GetStringStatusTYPE = unsafe extern "C" fn(C, c_int, *mut fmi2String) -> fmi2Status;

/// Declares [`Api`] (one field per function) and [`REQUIRED_SYMBOLS`] from one list, so the
/// names checked and the names resolved cannot drift apart.
macro_rules! api {
    ($($field:ident: $ty:ident = $sym:literal,)*) => {
        /// The FMI 2.0 functions a co-simulation FMU must export (the common ones and the CS ones).
        pub const REQUIRED_SYMBOLS: [&str; [$($sym),*].len()] = [$($sym),*];

        /// Every FMI 2.0 Co-Simulation function of one loaded library. The pointers are valid
        /// while the [`libloading::Library`] they came from is loaded.
        #[derive(Clone, Copy)]
        pub struct Api {
            $(pub $field: $ty,)*
        }

        impl Api {
            /// Resolve every function; `Err(symbol)` names the first one missing.
            ///
            /// # Safety
            /// `lib` must be an FMI 2.0 binary: each symbol found is taken to have the FMI type.
            pub unsafe fn resolve(lib: &libloading::Library) -> Result<Api, &'static str> {
                Ok(Api {
                    $($field: unsafe {
                        *lib.get::<$ty>(concat!($sym, "\0").as_bytes()).map_err(|_| $sym)?
                    },)*
                })
            }
        }
    };
}

api! {
    get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    enter_initialization_mode: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
    exit_initialization_mode: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
    terminate: fmi2TerminateTYPE = "fmi2Terminate",
    reset: fmi2ResetTYPE = "fmi2Reset",
    get_real: fmi2GetRealTYPE = "fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = "fmi2GetString",
    set_real: fmi2SetRealTYPE = "fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = "fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}

/// An `fmi2Boolean` from a Rust bool.
pub fn fmi2Bool(b: bool) -> fmi2Boolean {
    if b {
        fmi2True
    } else {
        fmi2False
    }
}

/// The `fmi2Status` spelling of a raw status (an unknown value shown as its number).
pub fn status_name(s: fmi2Status) -> String {
    use secure_caev::fmi2::Status;
    let known = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal, Status::Pending];
    known
        .iter()
        .find(|k| **k as fmi2Status == s)
        .map_or_else(|| format!("fmi2Status {s}"), |k| k.name(secure_caev::Version::Fmi2))
}
