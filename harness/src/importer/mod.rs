//! A Rust importer for any FMI 2.0 Co-Simulation FMU, over `libloading` (the function types in
//! [`fmi2`]) and `quick-xml` (the model description): it builds with Rust alone.
//!
//! [`Fmu::open`] unpacks the archive, reads the model description, checks the FMI version,
//! the Co-Simulation interface, the platform binary, and that **every** FMI 2.0 function a
//! co-simulation master may call is exported — before the first call into the library.
//! [`Fmu::instantiate`] returns a [`Slave`], whose drop calls `fmi2FreeInstance` on every path.
//! Every error names the FMU, and where it applies the function, the variable, the status and
//! the FMU's last log message.

pub mod fmi2;

use self::fmi2::{
    fmi2CallbackFunctions, fmi2Component, fmi2ComponentEnvironment, fmi2Status, fmi2String, Api,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{c_char, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use thiserror::Error;

pub use self::fmi2::REQUIRED_SYMBOLS;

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
    #[error("{fmu}: `{name}` = {value}: this mode has no FMU code (it cannot be set through the FMU)")]
    NoCode { fmu: String, name: String, value: &'static str },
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

/// The causality of a scalar variable (FMI 2.0 `causality`; `local` when absent).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

impl Causality {
    fn parse(s: &str) -> Option<Causality> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

/// An unpacked, checked FMU.
pub struct Fmu {
    /// The archive's path, used in every message.
    pub name: String,
    api: Api,
    /// Keeps the functions of `api` valid; dropped before `dir` (field order).
    _lib: libloading::Library,
    /// The unpacked archive (removed on drop).
    dir: TempDir,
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

/// A folder under the system temp dir, removed with everything in it on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(fmu: &str) -> Result<TempDir, ImportError> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("caev-fmu-{}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|source| ImportError::Io { fmu: fmu.to_string(), source })?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn platform_folder() -> &'static str {
    crate::package::platform::Platform::host().map_or("unknown", crate::package::platform::Platform::folder)
}

/// What the importer needs from `modelDescription.xml`.
struct Description {
    version: String,
    guid: String,
    cs_identifier: Option<String>,
    variables: Vec<Variable>,
}

fn attributes(e: &quick_xml::events::BytesStart<'_>) -> Result<HashMap<String, String>, String> {
    let mut out = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| err.to_string())?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a.unescape_value().map_err(|err| format!("attribute `{key}`: {err}"))?;
        out.insert(key, value.into_owned());
    }
    Ok(out)
}

/// Read the model description (FMI 2.0 schema: `fmiModelDescription`, `CoSimulation`,
/// `ModelVariables/ScalarVariable` with one type element each).
fn parse_description(xml: &str) -> Result<Description, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut d =
        Description { version: String::new(), guid: String::new(), cs_identifier: None, variables: vec![] };
    let mut root_seen = false;
    // The scalar variable whose type element is awaited.
    let mut open: Option<Variable> = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|e| format!("XML error at byte {pos}: {e}"))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) if e.local_name().as_ref() == b"ScalarVariable" => {
                if let Some(v) = open.take() {
                    return Err(format!("variable `{}` has no type element (Real, Integer, …)", v.name));
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = e.local_name().as_ref().to_vec();
        let at = attributes(e)?;
        match tag.as_slice() {
            b"fmiModelDescription" => {
                root_seen = true;
                d.version = at.get("fmiVersion").cloned().unwrap_or_else(|| "(none)".into());
                d.guid = at.get("guid").cloned().unwrap_or_default();
            }
            b"CoSimulation" => {
                let id = at.get("modelIdentifier").ok_or("CoSimulation has no modelIdentifier")?;
                d.cs_identifier = Some(id.clone());
            }
            b"ScalarVariable" => {
                let name = at.get("name").ok_or("a ScalarVariable has no name")?.clone();
                let vr =
                    at.get("valueReference").and_then(|s| s.trim().parse::<u32>().ok()).ok_or_else(|| {
                        format!("variable `{name}`: valueReference missing or not an unsigned integer")
                    })?;
                let causality = match at.get("causality") {
                    None => Causality::Local,
                    Some(c) => Causality::parse(c)
                        .ok_or_else(|| format!("variable `{name}`: unknown causality `{c}`"))?,
                };
                let v = Variable { name, value_reference: vr, kind: VarType::Real, causality, start: None };
                if empty {
                    return Err(format!("variable `{}` has no type element (Real, Integer, …)", v.name));
                }
                open = Some(v);
            }
            b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration" => {
                if let Some(mut v) = open.take() {
                    v.kind = match tag.as_slice() {
                        b"Real" => VarType::Real,
                        b"Integer" => VarType::Integer,
                        b"Boolean" => VarType::Boolean,
                        b"String" => VarType::String,
                        _ => VarType::Enumeration,
                    };
                    v.start =
                        match (v.kind, at.get("start")) {
                            (_, None) | (VarType::String, _) => None,
                            (VarType::Boolean, Some(s)) => match s.trim() {
                                "true" | "1" => Some(1.0),
                                "false" | "0" => Some(0.0),
                                other => {
                                    return Err(format!(
                                        "variable `{}`: start `{other}` is not a boolean",
                                        v.name
                                    ))
                                }
                            },
                            (_, Some(s)) => Some(s.trim().parse::<f64>().map_err(|_| {
                                format!("variable `{}`: start `{s}` is not a number", v.name)
                            })?),
                        };
                    d.variables.push(v);
                }
            }
            _ => {}
        }
    }
    if !root_seen {
        return Err("no fmiModelDescription element".into());
    }
    Ok(d)
}

impl Fmu {
    /// Unpack and check an FMU. Nothing in the binary is called here.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file =
            std::fs::File::open(path).map_err(|source| ImportError::Io { fmu: name.clone(), source })?;
        let archive = |message: String| ImportError::Archive { fmu: name.clone(), message };
        let mut zip = zip::ZipArchive::new(file).map_err(|e| archive(e.to_string()))?;
        // The model description first: version and interface before extraction.
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| archive(format!("modelDescription.xml: {e}")))?
            .read_to_string(&mut xml)
            .map_err(|e| archive(format!("modelDescription.xml: {e}")))?;
        let md = parse_description(&xml)
            .map_err(|message| ImportError::ModelDescription { fmu: name.clone(), message })?;
        if md.version != "2.0" {
            return Err(ImportError::Version { fmu: name, found: md.version });
        }
        let model_identifier =
            md.cs_identifier.ok_or_else(|| ImportError::NoCoSimulation { fmu: name.clone() })?;
        let binaries: Vec<String> = zip
            .file_names()
            .filter(|n| n.starts_with("binaries/") && !n.ends_with('/'))
            .map(str::to_string)
            .collect();
        let lib_rel =
            format!("binaries/{}/{model_identifier}{}", platform_folder(), std::env::consts::DLL_SUFFIX);
        if !binaries.contains(&lib_rel) {
            return Err(ImportError::Platform {
                fmu: name,
                expected: lib_rel,
                found: if binaries.is_empty() { "no binaries at all".into() } else { binaries.join(", ") },
            });
        }
        let dir = TempDir::new(&name)?;
        zip.extract(&dir.0).map_err(|e| archive(format!("cannot unpack: {e}")))?;
        let lib_path = dir.0.join(&lib_rel);
        // SAFETY: loading runs the library's initialisers; an FMU binary is trusted to that
        // extent by every importer. No function of it is called here.
        let lib = unsafe { libloading::Library::new(&lib_path) }.map_err(|e| ImportError::Load {
            fmu: name.clone(),
            library: lib_rel.clone(),
            message: e.to_string(),
        })?;
        // SAFETY: the library is an FMI 2.0 binary by its model description; a symbol of an
        // FMI name is taken to have the FMI type (as every importer does).
        let api = unsafe { Api::resolve(&lib) }
            .map_err(|symbol| ImportError::MissingSymbol { fmu: name.clone(), symbol: symbol.to_string() })?;
        let binary = lib_rel.replace('\\', "/");
        let by_name = md.variables.iter().enumerate().map(|(k, v)| (v.name.clone(), k)).collect();
        Ok(Fmu {
            name,
            api,
            _lib: lib,
            dir,
            model_identifier,
            guid: md.guid,
            variables: md.variables,
            binary,
            by_name,
        })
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

    /// `file://` URI of the unpacked `resources` folder (fmi2Instantiate's resource location).
    fn resource_uri(&self) -> String {
        let p = self.dir.0.join("resources");
        let mut uri = String::from("file://");
        for b in p.to_string_lossy().bytes() {
            if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
                uri.push(b as char);
            } else {
                uri.push_str(&format!("%{b:02X}"));
            }
        }
        uri
    }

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

type LoggerFixed =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
type LoggerVariadic =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

/// One instance's log: the last message (added to errors) and whether to echo to stderr.
struct Log {
    echo: bool,
    last: RefCell<Option<String>>,
}

fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

unsafe extern "C" fn log_message(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: env is the `Log` this importer passed to fmi2Instantiate, alive with the slave.
        let log = unsafe { &*(env as *const Log) };
        let text = c_text(message).replace("%%", "%");
        if log.echo {
            eprintln!("[{}] {} {}: {text}", c_text(instance), fmi2::status_name(status), c_text(category));
        }
        if status != 0 {
            *log.last.borrow_mut() = Some(text);
        }
    });
}

unsafe extern "C" fn alloc_memory(n: usize, size: usize) -> *mut std::ffi::c_void {
    // SAFETY: calloc has exactly the contract FMI asks of allocateMemory.
    unsafe { libc_calloc(n, size) }
}

unsafe extern "C" fn free_memory(p: *mut std::ffi::c_void) {
    // SAFETY: p came from alloc_memory (calloc) or is NULL.
    unsafe { libc_free(p) }
}

extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut std::ffi::c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut std::ffi::c_void);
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

    /// Set an enumeration-like Integer parameter to a core mode's code.
    pub fn set_enum<T: caev_core::enumeration::Enumeration>(
        &mut self,
        name: &str,
        value: T,
    ) -> Result<(), ImportError> {
        match value.code() {
            Some(code) => self.set(name, f64::from(code)),
            None => Err(ImportError::NoCode {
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
