//! A Rust importer for any FMI 2.0 Co-Simulation FMU, over the `fmi` crate (libloading
//! underneath).
//!
//! [`Fmu::open`] unpacks the archive, reads the model description, checks the FMI version,
//! the Co-Simulation interface, the platform binary, and that **every** FMI 2.0 function a
//! co-simulation master may call is exported — before the first call into the library (the
//! `fmi` crate resolves symbols lazily and would panic on a missing one). [`Fmu::instantiate`]
//! returns a [`Slave`], whose drop calls `fmi2FreeInstance` on every path. Every error names the
//! FMU, and where it applies the function, the variable and the status.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;
use fmi::CS;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The FMI 2.0 functions a co-simulation FMU must export (the common ones and the CS ones).
pub const REQUIRED_SYMBOLS: [&str; 34] = [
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

/// Why an FMU could not be used.
#[derive(Debug, Error)]
pub enum ImportError {
    #[error("{fmu}: cannot read: {source}")]
    Io { fmu: String, source: std::io::Error },
    #[error("{fmu}: not a valid FMU archive (zip): {message}")]
    Archive { fmu: String, message: String },
    #[error("{fmu}: modelDescription.xml: {message}")]
    ModelDescription { fmu: String, message: String },
    #[error("{fmu}: FMI version {found} is not supported (this importer reads FMI 2.0)")]
    Version { fmu: String, found: String },
    #[error("{fmu}: the FMU has no Co-Simulation interface")]
    NoCoSimulation { fmu: String },
    #[error("{fmu}: no binary for this platform ({expected}); the archive has: {found}")]
    Platform { fmu: String, expected: String, found: String },
    #[error("{fmu}: {library}: cannot load the shared library: {message}")]
    Load { fmu: String, library: String, message: String },
    #[error("{fmu}: the binary does not export `{symbol}` (an FMI 2.0 CS FMU must export all 34 functions)")]
    MissingSymbol { fmu: String, symbol: String },
    #[error("{fmu}: fmi2Instantiate returned NULL for instance `{instance}`")]
    Instantiate { fmu: String, instance: String },
    #[error("{fmu}: unknown variable `{name}`")]
    UnknownVariable { fmu: String, name: String },
    #[error("{fmu}: variable `{name}` is a {kind} variable; cannot set or get it as Real/Integer")]
    VariableType { fmu: String, name: String, kind: String },
    #[error("{fmu}: {function} returned {status}{context}")]
    Call { fmu: String, function: &'static str, status: String, context: String },
}

/// The type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// One scalar variable of the model description.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub kind: VarType,
    pub causality: Causality,
    pub start: Option<f64>,
}

/// An unpacked, checked FMU.
pub struct Fmu {
    /// The archive's path, used in every message.
    pub name: String,
    import: Fmi2Import,
    pub model_identifier: String,
    pub guid: String,
    pub variables: Vec<Variable>,
    /// The platform binary loaded, as its path in the archive (`binaries/linux64/SecureCaev.so`).
    pub binary: String,
    by_name: HashMap<String, usize>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("name", &self.name)
            .field("model_identifier", &self.model_identifier)
            .finish()
    }
}

fn platform_folder() -> &'static str {
    crate::platform::Platform::host().map_or("unknown", crate::platform::Platform::folder)
}

impl Fmu {
    /// Unpack and check an FMU. Nothing in the binary is called here.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file =
            std::fs::File::open(path).map_err(|source| ImportError::Io { fmu: name.clone(), source })?;
        let mut zip = zip::ZipArchive::new(file)
            .map_err(|e| ImportError::Archive { fmu: name.clone(), message: e.to_string() })?;
        // Read the model description ourselves first: version and interface before extraction.
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| ImportError::Archive {
                fmu: name.clone(),
                message: format!("modelDescription.xml: {e}"),
            })?
            .read_to_string(&mut xml)
            .map_err(|e| ImportError::Archive {
                fmu: name.clone(),
                message: format!("modelDescription.xml: {e}"),
            })?;
        let version = xml
            .split("fmiVersion=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .unwrap_or("(none)")
            .to_string();
        if version != "2.0" {
            return Err(ImportError::Version { fmu: name, found: version });
        }
        let binaries: Vec<String> = (0..zip.len())
            .filter_map(|k| zip.by_index(k).ok().map(|f| f.name().to_string()))
            .filter(|n| n.starts_with("binaries/") && !n.ends_with('/'))
            .collect();
        let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| match e {
            fmi::Error::Schema(s) => {
                ImportError::ModelDescription { fmu: name.clone(), message: s.to_string() }
            }
            other => ImportError::Archive { fmu: name.clone(), message: other.to_string() },
        })?;
        let md = import.model_description();
        let cs =
            md.co_simulation.as_ref().ok_or_else(|| ImportError::NoCoSimulation { fmu: name.clone() })?;
        let model_identifier = cs.model_identifier.clone();
        let lib_rel = PathBuf::from("binaries")
            .join(platform_folder())
            .join(format!("{model_identifier}{}", std::env::consts::DLL_SUFFIX));
        let lib_path = import.archive_path().join(&lib_rel);
        if !lib_path.is_file() {
            return Err(ImportError::Platform {
                fmu: name,
                expected: lib_rel.display().to_string(),
                found: if binaries.is_empty() { "no binaries at all".into() } else { binaries.join(", ") },
            });
        }
        check_symbols(&name, &lib_path)?;
        let mut variables = Vec::new();
        let mut by_name = HashMap::new();
        for sv in md.get_model_variables() {
            let (kind, start) = match &sv.elem {
                ScalarVariableElement::Real(r) => (VarType::Real, r.start),
                ScalarVariableElement::Integer(i) => (VarType::Integer, i.start.map(|s| s as f64)),
                ScalarVariableElement::Boolean(b) => {
                    (VarType::Boolean, b.start.map(|s| if s { 1.0 } else { 0.0 }))
                }
                ScalarVariableElement::String => (VarType::String, None),
                ScalarVariableElement::Enumeration => (VarType::Enumeration, None),
            };
            by_name.insert(sv.name.clone(), variables.len());
            variables.push(Variable {
                name: sv.name.clone(),
                value_reference: sv.value_reference,
                kind,
                causality: sv.causality.clone(),
                start,
            });
        }
        let binary = lib_rel.to_string_lossy().replace('\\', "/");
        Ok(Fmu { name, guid: md.guid.clone(), import, model_identifier, variables, binary, by_name })
    }

    /// A variable by name.
    pub fn variable(&self, name: &str) -> Result<&Variable, ImportError> {
        self.by_name
            .get(name)
            .map(|&k| &self.variables[k])
            .ok_or_else(|| ImportError::UnknownVariable { fmu: self.name.clone(), name: name.to_string() })
    }

    /// Names of all variables with the given causality.
    pub fn names_with(&self, causality: Causality) -> Vec<&str> {
        self.variables.iter().filter(|v| v.causality == causality).map(|v| v.name.as_str()).collect()
    }

    /// Instantiate for co-simulation. The returned slave frees the instance when dropped.
    pub fn instantiate(&self, instance: &str, logging_on: bool) -> Result<Slave<'_>, ImportError> {
        let inst = self.import.instantiate_cs(instance, false, logging_on).map_err(|_| {
            ImportError::Instantiate { fmu: self.name.clone(), instance: instance.to_string() }
        })?;
        Ok(Slave { fmu: self, inst, time: f64::NAN })
    }
}

/// Open the shared library and resolve every required symbol; nothing is called.
fn check_symbols(fmu: &str, lib_path: &Path) -> Result<(), ImportError> {
    // SAFETY: loading runs the library's initialisers; an FMU binary is trusted to that extent
    // by every importer. No function of it is called here.
    let lib = unsafe { libloading::Library::new(lib_path) }.map_err(|e| ImportError::Load {
        fmu: fmu.to_string(),
        library: lib_path.display().to_string(),
        message: e.to_string(),
    })?;
    for sym in REQUIRED_SYMBOLS {
        // SAFETY: only the address is looked up; the symbol is never called through this handle.
        let found = unsafe { lib.get::<*const ()>(sym.as_bytes()) }.is_ok();
        if !found {
            return Err(ImportError::MissingSymbol { fmu: fmu.to_string(), symbol: sym.to_string() });
        }
    }
    Ok(())
}

/// An instantiated co-simulation slave. Dropping it calls `fmi2FreeInstance`.
pub struct Slave<'a> {
    fmu: &'a Fmu,
    inst: Instance<CS>,
    /// Current communication point once initialised.
    pub time: f64,
}

fn status_of(e: &Fmi2Error) -> String {
    match e {
        Fmi2Error::Discard => "fmi2Discard".into(),
        Fmi2Error::Error => "fmi2Error".into(),
        Fmi2Error::Fatal => "fmi2Fatal".into(),
        other => other.to_string(),
    }
}

impl Slave<'_> {
    fn call(
        &self,
        function: &'static str,
        r: Result<Fmi2Res, Fmi2Error>,
        context: String,
    ) -> Result<(), ImportError> {
        match r {
            Ok(Fmi2Res::OK) | Ok(Fmi2Res::Warning) => Ok(()),
            Ok(Fmi2Res::Pending) => Err(ImportError::Call {
                fmu: self.fmu.name.clone(),
                function,
                status: "fmi2Pending".into(),
                context,
            }),
            Err(e) => Err(ImportError::Call {
                fmu: self.fmu.name.clone(),
                function,
                status: status_of(&e),
                context,
            }),
        }
    }

    /// Set a parameter or input by name (Real, Integer or Boolean, given as f64).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ImportError> {
        let v = self.fmu.variable(name)?.clone();
        let ctx = format!(" setting `{name}` = {value}");
        match v.kind {
            VarType::Real => {
                let r = self.inst.set_real(&[v.value_reference], &[value]);
                self.call("fmi2SetReal", r, ctx)
            }
            VarType::Integer | VarType::Enumeration => {
                let r = self.inst.set_integer(&[v.value_reference], &[value as i32]);
                self.call("fmi2SetInteger", r, ctx)
            }
            VarType::Boolean => {
                let r = self.inst.set_boolean(&[v.value_reference], &[(value != 0.0) as i32]);
                self.call("fmi2SetBoolean", r, ctx)
            }
            VarType::String => Err(ImportError::VariableType {
                fmu: self.fmu.name.clone(),
                name: name.to_string(),
                kind: "String".into(),
            }),
        }
    }

    /// Set Real variables by value reference.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        let r = self.inst.set_real(vrs, values);
        self.call("fmi2SetReal", r, String::new())
    }

    /// Get Real variables by value reference.
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), ImportError> {
        let r = self.inst.get_real(vrs, out);
        self.call("fmi2GetReal", r, String::new())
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
        let r = self.inst.setup_experiment(None, start, stop);
        self.call("fmi2SetupExperiment", r, String::new())?;
        let r = self.inst.enter_initialization_mode();
        self.call("fmi2EnterInitializationMode", r, String::new())?;
        before_exit(self)?;
        let r = self.inst.exit_initialization_mode();
        self.call("fmi2ExitInitializationMode", r, String::new())?;
        self.time = start;
        Ok(())
    }

    /// One communication step from the current time.
    pub fn do_step(&mut self, h: f64) -> Result<(), ImportError> {
        let r = self.inst.do_step(self.time, h, true);
        self.call("fmi2DoStep", r, format!(" at t = {} with h = {h}", self.time))?;
        Ok(())
    }

    /// One communication step from `t` (a master that keeps t = t₀ + n·h itself).
    pub fn do_step_at(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        self.time = t;
        self.do_step(h)?;
        self.time = t + h;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), ImportError> {
        let r = self.inst.terminate();
        self.call("fmi2Terminate", r, String::new())
    }

    pub fn reset(&mut self) -> Result<(), ImportError> {
        let r = self.inst.reset();
        self.call("fmi2Reset", r, String::new())
    }

    pub fn fmu(&self) -> &Fmu {
        self.fmu
    }
}
