//! A minimal FMI host for the tests: calls the exported `fmi2…` functions ([`Fmu`]) or the
//! `fmi3…` functions ([`fmi3::Fmu3`]) through their C ABI, records what the FMU logs. [`Host`]
//! is what both offer, for the tests that run through either version.

#![allow(dead_code)]

pub mod fmi3;

use secure_caev::fmi2::exports::*;
use secure_caev::fmi2::*;
use secure_caev::variables::TABLE;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// One logged message: status, category, text.
#[derive(Debug, Clone)]
pub struct Entry {
    pub status: i32,
    pub category: String,
    pub message: String,
}

#[derive(Default)]
pub struct Log {
    pub entries: Mutex<Vec<Entry>>,
}

/// The host logger. The FMU passes each message as the format with `%` doubled and no
/// variadic arguments, so a five-argument callback (as FMPy's Python loggers) sees it all.
unsafe extern "C" fn test_logger(
    env: *mut c_void,
    _name: *const c_char,
    status: i32,
    category: *const c_char,
    fmt: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let fmt = unsafe { CStr::from_ptr(fmt) }.to_string_lossy().into_owned();
    let unescaped = fmt.replace("%%", "");
    assert!(!unescaped.contains('%'), "an unescaped % in {fmt:?} would read varargs");
    let message = fmt.replace("%%", "%");
    let category = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    log.entries.lock().unwrap().push(Entry { status, category, message });
}

pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Fixed = unsafe extern "C" fn(*mut c_void, *const c_char, i32, *const c_char, *const c_char);
    // SAFETY: the FMU calls the logger with no variadic arguments, so the five fixed ones
    // are all there is (the C calling conventions pass them identically).
    let logger = unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(test_logger as Fixed)
    };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

pub const OK: i32 = 0;
pub const WARNING: i32 = 1;
pub const DISCARD: i32 = 2;
pub const ERROR: i32 = 3;
pub const FATAL: i32 = 4;

pub fn vr(name: &str) -> u32 {
    TABLE.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

/// Every output's value reference, in table order.
pub fn output_vrs() -> Vec<u32> {
    TABLE.outputs().map(|v| v.vr).collect()
}

pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _cb: Box<fmi2CallbackFunctions>,
}

unsafe impl Send for Fmu {}

impl Fmu {
    pub fn new(name: &str) -> Fmu {
        Fmu::with_logging(name, false)
    }

    pub fn with_logging(name: &str, logging_on: bool) -> Fmu {
        let log = Box::new(Log::default());
        let cb = Box::new(callbacks(&log));
        let n = CString::new(name).unwrap();
        let g = CString::new(secure_caev::guid()).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                n.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                logging_on as i32,
            )
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", log.entries.lock().unwrap());
        Fmu { c, log, _cb: cb }
    }

    pub fn setup(&self, t0: f64) -> i32 {
        unsafe { fmi2SetupExperiment(self.c, 0, 0.0, t0, 0, 0.0) }
    }
    pub fn enter(&self) -> i32 {
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> i32 {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    /// Setup at t0, enter and exit initialization mode.
    pub fn init(&self, t0: f64) {
        assert_eq!(self.setup(t0), OK);
        assert_eq!(self.enter(), OK);
        assert_eq!(self.exit(), OK, "{:?}", self.messages());
    }
    pub fn set_real(&self, name: &str, v: f64) -> i32 {
        let r = vr(name);
        unsafe { fmi2SetReal(self.c, &r, 1, &v) }
    }
    pub fn set_int(&self, name: &str, v: i32) -> i32 {
        let r = vr(name);
        unsafe { fmi2SetInteger(self.c, &r, 1, &v) }
    }
    pub fn set_bool(&self, name: &str, v: bool) -> i32 {
        let r = vr(name);
        let b = v as fmi2Boolean;
        unsafe { fmi2SetBoolean(self.c, &r, 1, &b) }
    }
    pub fn get_bool(&self, name: &str) -> (i32, bool) {
        let r = vr(name);
        let mut v = -1;
        let s = unsafe { fmi2GetBoolean(self.c, &r, 1, &mut v) };
        (s, v != 0)
    }
    pub fn get_real(&self, name: &str) -> (i32, f64) {
        let r = vr(name);
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &r, 1, &mut v) };
        (s, v)
    }
    pub fn get_int(&self, name: &str) -> (i32, i32) {
        let r = vr(name);
        let mut v = -1;
        let s = unsafe { fmi2GetInteger(self.c, &r, 1, &mut v) };
        (s, v)
    }
    pub fn get_reals(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "{:?}", self.messages());
        out
    }
    pub fn outputs(&self) -> Vec<f64> {
        self.get_reals(&output_vrs())
    }
    pub fn step(&self, t: f64, h: f64) -> i32 {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn last_successful_time(&self) -> (i32, f64) {
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut v) };
        (s, v)
    }
    pub fn messages(&self) -> Vec<String> {
        self.log.entries.lock().unwrap().iter().map(|e| e.message.clone()).collect()
    }
    pub fn entries(&self) -> Vec<Entry> {
        self.log.entries.lock().unwrap().clone()
    }
    pub fn clear_log(&self) {
        self.log.entries.lock().unwrap().clear();
    }
    pub fn last_message(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, OK);
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> i32 {
        unsafe { fmi2SetFMUstate(self.c, s) }
    }
    pub fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { fmi2FreeFMUstate(self.c, &mut s) }, OK);
        assert!(s.is_null());
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) }, OK);
        let mut buf = vec![0u8; n];
        assert_eq!(unsafe { fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr() as *mut c_char, n) }, OK);
        buf
    }
    /// Deserialize into a new state; the status and the state (null on failure).
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s) };
        (st, s)
    }
    pub fn reset(&self) -> i32 {
        unsafe { fmi2Reset(self.c) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Assert bitwise equality of two output vectors, naming the first difference.
pub fn assert_bits_eq(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            x.to_bits() == y.to_bits(),
            "{what}: output {} differs: {x} vs {y}",
            TABLE.outputs().nth(k).map(|v| v.name).unwrap_or("?")
        );
    }
}

/// What the tests that run through either FMI version need of a host.
pub trait Host: Sized {
    const NAME: &'static str;
    fn new(name: &str) -> Self;
    /// Set a parameter or input by name, through the setter of its type (Real, Integer,
    /// Boolean: 0/1, Enumeration: its code).
    fn set(&self, name: &str, v: f64) -> i32;
    fn get_real(&self, name: &str) -> (i32, f64);
    fn init(&self, t0: f64);
    fn step(&self, t: f64, h: f64) -> i32;
    fn outputs(&self) -> Vec<f64>;
    fn last_successful_time(&self) -> f64;
    fn messages(&self) -> Vec<String>;
    fn last_message(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }
    fn get_state(&self) -> *mut c_void;
    fn set_state(&self, s: *mut c_void) -> i32;
    fn free_state(&self, s: *mut c_void);
    fn serialize(&self, s: *mut c_void) -> Vec<u8>;
    fn deserialize(&self, bytes: &[u8]) -> (i32, *mut c_void);
    fn reset(&self) -> i32;
    fn terminate(&self) -> i32;
    /// Start at t = 0 with `inputs` set in initialization mode.
    fn init_with(&self, inputs: &[(&str, f64)]);
    /// Enter initialization mode at t = 0 (FMI 2.0: setup, then enter).
    fn enter_init(&self) -> i32;
    fn exit_init(&self) -> i32;
}

/// Setup at t0 with the parameters and start inputs `set`, then enter and exit
/// initialization mode.
pub fn start<H: Host>(name: &str, params: &[(&str, f64)], inputs: &[(&str, f64)]) -> H {
    let f = H::new(name);
    for (n, v) in params {
        assert_eq!(f.set(n, *v), OK, "{n} = {v}: {:?}", f.messages());
    }
    f.init_with(inputs);
    f
}

impl Host for Fmu {
    const NAME: &'static str = "FMI 2.0";
    fn new(name: &str) -> Self {
        Fmu::new(name)
    }
    fn set(&self, name: &str, v: f64) -> i32 {
        use secure_caev::variables::Type;
        match TABLE.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).ty {
            Type::Real => self.set_real(name, v),
            Type::Integer | Type::Enumeration => self.set_int(name, v as i32),
            Type::Boolean => self.set_bool(name, v != 0.0),
        }
    }
    fn get_real(&self, name: &str) -> (i32, f64) {
        Fmu::get_real(self, name)
    }
    fn init(&self, t0: f64) {
        Fmu::init(self, t0)
    }
    fn step(&self, t: f64, h: f64) -> i32 {
        Fmu::step(self, t, h)
    }
    fn outputs(&self) -> Vec<f64> {
        Fmu::outputs(self)
    }
    fn last_successful_time(&self) -> f64 {
        Fmu::last_successful_time(self).1
    }
    fn messages(&self) -> Vec<String> {
        Fmu::messages(self)
    }
    fn get_state(&self) -> *mut c_void {
        Fmu::get_state(self)
    }
    fn set_state(&self, s: *mut c_void) -> i32 {
        Fmu::set_state(self, s)
    }
    fn free_state(&self, s: *mut c_void) {
        Fmu::free_state(self, s)
    }
    fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        Fmu::serialize(self, s)
    }
    fn deserialize(&self, bytes: &[u8]) -> (i32, *mut c_void) {
        Fmu::deserialize(self, bytes)
    }
    fn reset(&self) -> i32 {
        Fmu::reset(self)
    }
    fn terminate(&self) -> i32 {
        unsafe { fmi2Terminate(self.c) }
    }
    fn enter_init(&self) -> i32 {
        match self.setup(0.0) {
            OK => self.enter(),
            s => s,
        }
    }
    fn exit_init(&self) -> i32 {
        self.exit()
    }
    fn init_with(&self, inputs: &[(&str, f64)]) {
        assert_eq!(self.setup(0.0), OK);
        assert_eq!(self.enter(), OK);
        for (n, v) in inputs {
            assert_eq!(self.set_real(n, *v), OK);
        }
        assert_eq!(self.exit(), OK, "{:?}", self.messages());
    }
}
