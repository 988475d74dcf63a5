//! The FMI 3.0 test host: the exported `fmi3…` functions through their C ABI, with a logger
//! that records what the FMU sends.

use super::{Entry, Host, Log, OK};
use secure_caev::fmi3::exports::*;
use secure_caev::fmi3::values::*;
use secure_caev::fmi3::*;
use secure_caev::variables::{Type, TABLE};
use std::ffi::{c_char, c_void, CStr, CString};

/// The host's `fmi3LogMessageCallback`: plain text (no format), `##` for a literal `#`.
unsafe extern "C" fn logger3(env: *mut c_void, status: i32, category: *const c_char, message: *const c_char) {
    let log = unsafe { &*(env as *const Log) };
    let message = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    let category = unsafe { CStr::from_ptr(category) }.to_string_lossy().into_owned();
    log.entries.lock().unwrap().push(Entry { status, category, message });
}

pub fn log_callback() -> fmi3LogMessageCallback {
    Some(logger3)
}

pub fn vr(name: &str) -> u32 {
    super::vr(name)
}

/// What the last `fmi3DoStep` returned through its out-arguments.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepOut {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

pub struct Fmu3 {
    pub c: fmi3Instance,
    pub log: Box<Log>,
    pub last: std::cell::Cell<StepOut>,
}

unsafe impl Send for Fmu3 {}

/// `fmi3InstantiateCoSimulation` with the FMU's token, no event mode, the recording logger.
pub fn instantiate(name: &str, logging_on: bool, log: &Log) -> fmi3Instance {
    let n = CString::new(name).unwrap();
    let token = CString::new(secure_caev::guid()).unwrap();
    unsafe {
        fmi3InstantiateCoSimulation(
            n.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            fmi3False,
            logging_on as u8,
            fmi3False,
            fmi3False,
            std::ptr::null(),
            0,
            log as *const Log as *mut c_void,
            log_callback(),
            None,
        )
    }
}

impl Fmu3 {
    /// Logging on with the trace (`logAll`) and life-cycle events off, as an FMI 2.0 instance
    /// starts with `loggingOn = false`: every status and BMS-limit message is recorded.
    pub fn new(name: &str) -> Fmu3 {
        let f = Fmu3::with_logging(name, true);
        let cats: Vec<CString> = ["logAll", "logEvents"].iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
        assert_eq!(unsafe { fmi3SetDebugLogging(f.c, fmi3False, ptrs.len(), ptrs.as_ptr()) }, OK);
        f
    }

    pub fn with_logging(name: &str, logging_on: bool) -> Fmu3 {
        let log = Box::new(Log::default());
        let c = instantiate(name, logging_on, &log);
        assert!(!c.is_null(), "instantiate failed: {:?}", log.entries.lock().unwrap());
        Fmu3 { c, log, last: Default::default() }
    }

    pub fn enter(&self, t0: f64, stop: Option<f64>) -> i32 {
        unsafe {
            fmi3EnterInitializationMode(self.c, fmi3False, 0.0, t0, stop.is_some() as u8, stop.unwrap_or(0.0))
        }
    }
    pub fn exit(&self) -> i32 {
        unsafe { fmi3ExitInitializationMode(self.c) }
    }
    pub fn set_real(&self, name: &str, v: f64) -> i32 {
        let r = vr(name);
        unsafe { fmi3SetFloat64(self.c, &r, 1, &v, 1) }
    }
    pub fn set_int32(&self, name: &str, v: i32) -> i32 {
        let r = vr(name);
        unsafe { fmi3SetInt32(self.c, &r, 1, &v, 1) }
    }
    pub fn set_int64(&self, name: &str, v: i64) -> i32 {
        let r = vr(name);
        unsafe { fmi3SetInt64(self.c, &r, 1, &v, 1) }
    }
    pub fn set_bool(&self, name: &str, v: bool) -> i32 {
        let r = vr(name);
        let b = v as u8;
        unsafe { fmi3SetBoolean(self.c, &r, 1, &b, 1) }
    }
    pub fn get_int64(&self, name: &str) -> (i32, i64) {
        let r = vr(name);
        let mut v = -1;
        let s = unsafe { fmi3GetInt64(self.c, &r, 1, &mut v, 1) };
        (s, v)
    }
    pub fn get_int32(&self, name: &str) -> (i32, i32) {
        let r = vr(name);
        let mut v = -1;
        let s = unsafe { fmi3GetInt32(self.c, &r, 1, &mut v, 1) };
        (s, v)
    }
    pub fn get_bool(&self, name: &str) -> (i32, bool) {
        let r = vr(name);
        let mut v = 7u8;
        let s = unsafe { fmi3GetBoolean(self.c, &r, 1, &mut v, 1) };
        assert!(v <= 1 || s != OK, "a C bool must be 0 or 1, got {v}");
        (s, v != 0)
    }
    pub fn get_reals(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        assert_eq!(s, OK, "{:?}", self.messages());
        out
    }
    /// `fmi3DoStep`; the out-arguments go to `last`.
    pub fn do_step(&self, t: f64, h: f64) -> i32 {
        let (mut e, mut term, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let s = unsafe { fmi3DoStep(self.c, t, h, fmi3True, &mut e, &mut term, &mut early, &mut last) };
        self.last.set(StepOut {
            event_handling_needed: e != 0,
            terminate_simulation: term != 0,
            early_return: early != 0,
            last_successful_time: last,
        });
        s
    }
    pub fn entries(&self) -> Vec<Entry> {
        self.log.entries.lock().unwrap().clone()
    }
    pub fn clear_log(&self) {
        self.log.entries.lock().unwrap().clear();
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

impl Host for Fmu3 {
    const NAME: &'static str = "FMI 3.0";
    fn new(name: &str) -> Self {
        Fmu3::new(name)
    }
    fn set(&self, name: &str, v: f64) -> i32 {
        match TABLE.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).ty {
            Type::Real => self.set_real(name, v),
            Type::Integer => self.set_int32(name, v as i32),
            Type::Enumeration => self.set_int64(name, v as i64),
            Type::Boolean => self.set_bool(name, v != 0.0),
        }
    }
    fn get_real(&self, name: &str) -> (i32, f64) {
        let r = vr(name);
        let mut v = f64::NAN;
        let s = unsafe { fmi3GetFloat64(self.c, &r, 1, &mut v, 1) };
        (s, v)
    }
    fn init(&self, t0: f64) {
        assert_eq!(self.enter(t0, None), OK, "{:?}", self.messages());
        assert_eq!(self.exit(), OK, "{:?}", self.messages());
    }
    fn step(&self, t: f64, h: f64) -> i32 {
        self.do_step(t, h)
    }
    fn outputs(&self) -> Vec<f64> {
        self.get_reals(&super::output_vrs())
    }
    fn last_successful_time(&self) -> f64 {
        self.last.get().last_successful_time
    }
    fn messages(&self) -> Vec<String> {
        self.entries().into_iter().map(|e| e.message).collect()
    }
    fn get_state(&self) -> *mut c_void {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(self.c, &mut s) }, OK);
        s
    }
    fn set_state(&self, s: *mut c_void) -> i32 {
        unsafe { fmi3SetFMUState(self.c, s) }
    }
    fn free_state(&self, mut s: *mut c_void) {
        assert_eq!(unsafe { fmi3FreeFMUState(self.c, &mut s) }, OK);
        assert!(s.is_null());
    }
    fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { fmi3SerializedFMUStateSize(self.c, s, &mut n) }, OK);
        let mut buf = vec![0u8; n];
        assert_eq!(unsafe { fmi3SerializeFMUState(self.c, s, buf.as_mut_ptr(), n) }, OK);
        buf
    }
    fn deserialize(&self, bytes: &[u8]) -> (i32, *mut c_void) {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        let st = unsafe { fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        (st, s)
    }
    fn reset(&self) -> i32 {
        unsafe { fmi3Reset(self.c) }
    }
    fn terminate(&self) -> i32 {
        unsafe { fmi3Terminate(self.c) }
    }
    fn enter_init(&self) -> i32 {
        self.enter(0.0, None)
    }
    fn exit_init(&self) -> i32 {
        self.exit()
    }
    fn init_with(&self, inputs: &[(&str, f64)]) {
        assert_eq!(self.enter(0.0, None), OK);
        for (n, v) in inputs {
            assert_eq!(self.set_real(n, *v), OK);
        }
        assert_eq!(self.exit(), OK, "{:?}", self.messages());
    }
}
