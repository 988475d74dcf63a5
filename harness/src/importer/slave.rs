//! An instance of an FMU for co-simulation ([`Fmu::instantiate`]): setting and getting
//! variables, initialisation, steps; its drop calls `fmi2FreeInstance` on every path. Every
//! error names the FMU, the function, the variable where one applies, the status and the FMU's
//! last log message.

use super::archive::Fmu;
use super::callbacks::{alloc_memory, free_memory, log_message, Log, LoggerFixed, LoggerVariadic};
use super::description::VarType;
use super::fmi2::{self, fmi2CallbackFunctions, fmi2Component, fmi2ComponentEnvironment, fmi2Status};
use super::ImportError;
use std::cell::RefCell;
use std::ffi::CString;

impl Fmu {
    /// Instantiate for co-simulation. The returned slave frees the instance when dropped.
    pub fn instantiate(&self, instance: &str, logging_on: bool) -> Result<Slave<'_>, ImportError> {
        let fail = || ImportError::Instantiate { fmu: self.name.clone(), instance: instance.to_string() };
        let c_name = CString::new(instance).map_err(|_| fail())?;
        let guid = CString::new(self.guid.as_str()).map_err(|_| fail())?;
        let resources = CString::new(self.resource_uri()).map_err(|_| fail())?;
        let log = Box::new(Log { echo: logging_on, last: RefCell::new(None) });
        let callbacks = Box::new(fmi2CallbackFunctions {
            // SAFETY: a five-argument C function called as the variadic logger: the fixed
            // arguments are passed the same way, and the message is shown as written (our own
            // FMU doubles `%` and passes no varargs; others' format arguments are not expanded).
            logger: Some(unsafe {
                std::mem::transmute::<LoggerFixed, LoggerVariadic>(log_message as LoggerFixed)
            }),
            allocateMemory: Some(alloc_memory),
            freeMemory: Some(free_memory),
            stepFinished: None,
            componentEnvironment: &*log as *const Log as fmi2ComponentEnvironment,
        });
        // SAFETY: every pointer is valid for the call; the callbacks and their environment are
        // boxed and kept by the slave for the instance's lifetime (FMI 2.0 §2.1.5).
        let component = unsafe {
            (self.api.instantiate)(
                c_name.as_ptr(),
                fmi2::fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                fmi2::fmi2False,
                fmi2::fmi2Bool(logging_on),
            )
        };
        if component.is_null() {
            return Err(fail());
        }
        Ok(Slave { fmu: self, component, _callbacks: callbacks, log, time: f64::NAN })
    }
}

/// An instantiated co-simulation slave. Dropping it calls `fmi2FreeInstance`.
pub struct Slave<'a> {
    fmu: &'a Fmu,
    component: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
    log: Box<Log>,
    /// Current communication point once initialised.
    pub time: f64,
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: the component came from this FMU's fmi2Instantiate and is freed once.
        unsafe { (self.fmu.api.free_instance)(self.component) }
    }
}

impl Slave<'_> {
    fn call(
        &self,
        function: &'static str,
        status: fmi2Status,
        context: impl FnOnce() -> String,
    ) -> Result<(), ImportError> {
        let msg = self.log.last.borrow_mut().take();
        match status {
            0 | 1 => Ok(()),
            _ => {
                // Built only on failure: the context costs a format per call otherwise.
                let mut context = context();
                if let Some(m) = msg {
                    context.push_str(&format!(" (FMU: {m})"));
                }
                Err(ImportError::Call {
                    fmu: self.fmu.name.clone(),
                    function,
                    status: fmi2::status_name(status),
                    context,
                })
            }
        }
    }

    /// Set a parameter or input by name (Real, Integer or Boolean, given as f64).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ImportError> {
        let v = self.fmu.variable(name)?.clone();
        let ctx = || format!(" setting `{name}` = {value}");
        let vr = [v.value_reference];
        let api = &self.fmu.api;
        // SAFETY (all three): one value reference and one value, both valid for the call.
        match v.kind {
            VarType::Real => {
                let s = unsafe { (api.set_real)(self.component, vr.as_ptr(), 1, &value) };
                self.call("fmi2SetReal", s, ctx)
            }
            VarType::Integer | VarType::Enumeration => {
                let x = value as i32;
                let s = unsafe { (api.set_integer)(self.component, vr.as_ptr(), 1, &x) };
                self.call("fmi2SetInteger", s, ctx)
            }
            VarType::Boolean => {
                let x = fmi2::fmi2Bool(value != 0.0);
                let s = unsafe { (api.set_boolean)(self.component, vr.as_ptr(), 1, &x) };
                self.call("fmi2SetBoolean", s, ctx)
            }
            VarType::String => Err(ImportError::VariableType {
                fmu: self.fmu.name.clone(),
                name: name.to_string(),
                kind: "String".into(),
            }),
        }
    }

    /// Set an enumeration-like Integer parameter to a core mode's code ([`crate::modes::code`]).
    pub fn set_enum<T: caev_core::enumeration::Enumeration>(
        &mut self,
        name: &str,
        value: T,
    ) -> Result<(), ImportError> {
        match crate::modes::code(value) {
            Ok(code) => self.set(name, f64::from(code)),
            Err(_) => Err(ImportError::NoCode {
                fmu: self.fmu.name.clone(),
                name: name.to_string(),
                value: value.name(),
            }),
        }
    }

    fn check_len(&self, function: &'static str, vrs: usize, values: usize) -> Result<(), ImportError> {
        if vrs == values {
            return Ok(());
        }
        Err(ImportError::Call {
            fmu: self.fmu.name.clone(),
            function,
            status: "not called".into(),
            context: format!(": {vrs} value references but {values} values"),
        })
    }

    /// Set Real variables by value reference.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        self.check_len("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: both slices hold vrs.len() elements.
        let s = unsafe { (self.fmu.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.call("fmi2SetReal", s, String::new)
    }

    /// Get Real variables by value reference.
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ImportError> {
        self.check_len("fmi2GetReal", vrs.len(), out.len())?;
        // SAFETY: both slices hold vrs.len() elements.
        let s = unsafe { (self.fmu.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.call("fmi2GetReal", s, String::new)
    }

    /// Value references of Real variables by name.
    pub fn real_refs(&self, names: &[&str]) -> Result<Vec<u32>, ImportError> {
        names
            .iter()
            .map(|n| {
                let v = self.fmu.variable(n)?;
                if v.kind != VarType::Real {
                    return Err(ImportError::VariableType {
                        fmu: self.fmu.name.clone(),
                        name: n.to_string(),
                        kind: format!("{:?}", v.kind),
                    });
                }
                Ok(v.value_reference)
            })
            .collect()
    }

    /// setupExperiment, enter and (after `before_exit`, which may set inputs) exit initialization.
    pub fn initialize(
        &mut self,
        start: f64,
        stop: Option<f64>,
        before_exit: impl FnOnce(&mut Self) -> Result<(), ImportError>,
    ) -> Result<(), ImportError> {
        let api = self.fmu.api;
        let (defined, stop) = (fmi2::fmi2Bool(stop.is_some()), stop.unwrap_or(0.0));
        // SAFETY: a live component; scalar arguments only.
        let s = unsafe { (api.setup_experiment)(self.component, fmi2::fmi2False, 0.0, start, defined, stop) };
        self.call("fmi2SetupExperiment", s, String::new)?;
        // SAFETY: as above.
        let s = unsafe { (api.enter_initialization_mode)(self.component) };
        self.call("fmi2EnterInitializationMode", s, String::new)?;
        before_exit(self)?;
        // SAFETY: as above.
        let s = unsafe { (api.exit_initialization_mode)(self.component) };
        self.call("fmi2ExitInitializationMode", s, String::new)?;
        self.time = start;
        Ok(())
    }

    /// One communication step from the current time.
    pub fn do_step(&mut self, h: f64) -> Result<(), ImportError> {
        // SAFETY: a live component; scalar arguments only.
        let s = unsafe { (self.fmu.api.do_step)(self.component, self.time, h, fmi2::fmi2True) };
        self.call("fmi2DoStep", s, || format!(" at t = {} with h = {h}", self.time))
    }

    /// One communication step from `t` (a master that keeps t = t₀ + n·h itself).
    pub fn do_step_at(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        self.time = t;
        self.do_step(h)?;
        self.time = t + h;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), ImportError> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.api.terminate)(self.component) };
        self.call("fmi2Terminate", s, String::new)
    }

    pub fn reset(&mut self) -> Result<(), ImportError> {
        // SAFETY: a live component.
        let s = unsafe { (self.fmu.api.reset)(self.component) };
        self.call("fmi2Reset", s, String::new)
    }

    pub fn fmu(&self) -> &Fmu {
        self.fmu
    }
}
