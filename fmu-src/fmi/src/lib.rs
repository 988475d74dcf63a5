//! # secure_caev — the `SecureCaev` FMI 2.0 Co-Simulation FMU
//!
//! All FMI glue around the model core [`caev_core`] (which knows nothing of FMI):
//!
//! - [`variables`]: the one variable table (names, value references, causality, start,
//!   units, ranges) from which everything else is generated;
//! - [`phase`], [`clock`]: the FMI state machine and the communication clock;
//! - [`instance`]: an instance: its calls, time bookkeeping and get/set dispatch;
//! - [`snapshot`]: FMU states and their checked serialized form;
//! - [`exports`]: the 34 `fmi2…` functions of the C ABI;
//! - [`xml`], [`docs`]: `modelDescription.xml`, the GUID and the documentation.
//!
//! Instances share nothing mutable: the only process-wide data are the immutable variable
//! table, the GUID and the core's embedded drive cycles.

pub mod clock;
pub mod docs;
pub mod exports;
pub mod fmi2;
pub mod instance;
pub mod logging;
pub mod phase;
pub mod snapshot;
pub mod variables;
pub mod xml;

pub use xml::{guid, model_description, MODEL_IDENTIFIER};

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
    use crate::exports::*;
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
