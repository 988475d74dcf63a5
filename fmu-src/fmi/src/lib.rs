//! # secure_caev — the `SecureCaev` FMU, FMI 2.0 and FMI 3.0 Co-Simulation
//!
//! All FMI glue around the model core [`caev_core`] (which knows nothing of FMI), in one
//! binary that exports both ABIs, so the FMI 2.0 archive (`SecureCaev.fmu`) and the FMI 3.0
//! archive (`SecureCaev-fmi3.fmu`) ship the same machine code:
//!
//! - [`common`]: what both versions share — the one variable table, an instance, its state
//!   machine and clock, FMU states, logging, the C-boundary guard, the XML document and the
//!   identity, the documentation;
//! - [`fmi2`]: the FMI 2.0 C types, the 34 `fmi2…` functions, their masks and XML dialect;
//! - [`fmi3`]: the FMI 3.0 C types, the 75 `fmi3…` functions, their masks and XML dialect.
//!
//! Instances share nothing mutable: the only process-wide data are the immutable variable
//! table, the identity and the core's embedded drive cycles.

pub mod common;
pub mod fmi2;
pub mod fmi3;

pub use common::status::Version;
pub use common::{clock, docs, instance, logging, phase, snapshot, status, units, variables, xml};
pub use xml::{guid, MODEL_IDENTIFIER};

/// The `modelDescription.xml` of `version`.
pub fn model_description(version: Version) -> String {
    match version {
        Version::Fmi2 => fmi2::xml::model_description(),
        Version::Fmi3 => fmi3::xml::model_description(),
    }
}

/// Fault injection for the panic-containment test (compiled into unit tests only).
#[cfg(test)]
pub(crate) mod test_hooks {
    use std::cell::RefCell;

    thread_local! {
        static PANIC_IN: RefCell<Option<&'static str>> = const { RefCell::new(None) };
    }

    /// Make the next call of `func` on this thread panic inside its body.
    pub fn arm(func: &'static str) {
        PANIC_IN.with(|p| *p.borrow_mut() = Some(func));
    }

    pub fn maybe_panic(func: &str) {
        let hit = PANIC_IN.with(|p| {
            let mut p = p.borrow_mut();
            if p.as_deref() == Some(func) {
                *p = None;
                true
            } else {
                false
            }
        });
        if hit {
            panic!("forced panic in {func} (test hook)");
        }
    }
}

#[cfg(test)]
mod panic_tests {
    //! A panic inside an FMI call must come back as `fmi2Fatal`, not abort the host.
    use crate::fmi2::exports::*;
    use crate::fmi2::*;
    use std::ffi::CString;

    #[test]
    fn a_panic_inside_a_call_is_caught_and_reported_as_fatal() {
        let name = CString::new("panic").unwrap();
        let guid = CString::new(crate::guid()).unwrap();
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        unsafe {
            let c =
                fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            assert!(!c.is_null());
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(c);
            fmi2ExitInitializationMode(c);
            assert_eq!(fmi2DoStep(c, 0.0, 0.01, 0), Status::Ok as i32);
            crate::test_hooks::arm("fmi2DoStep");
            assert_eq!(fmi2DoStep(c, 0.01, 0.01, 0), Status::Fatal as i32);
            // The instance is fatal now: every call but FreeInstance is refused.
            let inst = crate::instance::Instance::from_handle(c).unwrap();
            assert_eq!(inst.phase, crate::phase::Phase::Fatal);
            assert_eq!(fmi2DoStep(c, 0.01, 0.01, 0), Status::Error as i32);
            assert_eq!(fmi2Reset(c), Status::Error as i32);
            fmi2FreeInstance(c);
            // A panic in another function, another instance.
            let c =
                fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            crate::test_hooks::arm("fmi2SetReal");
            let vr = 100u32;
            let v = 1.0;
            assert_eq!(fmi2SetReal(c, &vr, 1, &v), Status::Fatal as i32);
            fmi2FreeInstance(c);
        }
    }
}

#[cfg(test)]
mod panic_tests_fmi3 {
    //! The same through FMI 3.0: a panic inside a call comes back as `fmi3Fatal`.
    use crate::common::status::Status;
    use crate::fmi3::exports::*;
    use crate::fmi3::values::*;
    use std::ffi::CString;

    #[test]
    fn a_panic_inside_an_fmi3_call_is_caught_and_reported_as_fatal() {
        let name = CString::new("panic3").unwrap();
        let token = CString::new(crate::guid()).unwrap();
        let null = std::ptr::null_mut();
        unsafe {
            let c = fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                null,
                None,
                None,
            );
            assert!(!c.is_null());
            assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok as i32);
            assert_eq!(fmi3ExitInitializationMode(c), Status::Ok as i32);
            let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
            assert_eq!(
                fmi3DoStep(c, 0.0, 0.01, 0, &mut e, &mut term, &mut early, &mut last),
                Status::Ok as i32
            );
            crate::test_hooks::arm("fmi3DoStep");
            let s = fmi3DoStep(c, 0.01, 0.01, 0, &mut e, &mut term, &mut early, &mut last);
            assert_eq!(s, Status::Fatal as i32);
            let inst = crate::instance::Instance::from_handle(c).unwrap();
            assert_eq!(inst.phase, crate::phase::Phase::Fatal);
            assert_eq!(fmi3Reset(c), Status::Error as i32);
            crate::test_hooks::arm("fmi3GetFloat64");
            let vr = 1000u32;
            let mut v = 0.0;
            assert_eq!(fmi3GetFloat64(c, &vr, 1, &mut v, 1), Status::Fatal as i32);
            fmi3FreeInstance(c);
        }
    }
}
