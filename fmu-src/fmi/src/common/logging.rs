//! Logging through the host's callback, filtered by the declared log categories.
//!
//! The categories and their switches are the same in both versions; what differs is the
//! callback and the defaults at instantiation:
//! - FMI 2.0 (`fmi2CallbackLogger`, a printf-style format with the instance name): `logEvents`
//!   and `logAll` follow `loggingOn`; the status categories (`logStatusWarning` …
//!   `logStatusFatal`) and the model's warning `logBmsLimit` start enabled, so a host always
//!   learns why a call failed or when the BMS limited the current.
//! - FMI 3.0 (`fmi3LogMessageCallback`, plain text): the standard forbids any call of the
//!   callback with `loggingOn = fmi3False`, so every category follows `loggingOn`.
//!
//! `SetDebugLogging(on, 0, NULL)` switches every category; with names it switches just those.
//! A message is sent when its category, or `logAll`, is enabled.

use super::status::{Status, Version};
use crate::fmi2::types::{fmi2CallbackLogger, fmi2ComponentEnvironment};
use crate::fmi3::types::fmi3LogMessageCallback;
use std::ffi::{c_void, CString};

/// The declared categories, in `<LogCategories>` order.
pub const CATEGORIES: [(&str, &str); 7] = [
    ("logEvents", "Life-cycle events: instantiation, initialization, reset, FMU states"),
    ("logStatusWarning", "Calls that return a Warning status"),
    ("logStatusDiscard", "Calls that return Discard (FMI 2.0: a step the model could not take)"),
    ("logStatusError", "Calls that return Error"),
    ("logStatusFatal", "Calls that return Fatal"),
    ("logAll", "Everything, including a trace of every call"),
    ("logBmsLimit", "Warnings when the BMS current window engages (the current saturates at its edge; the step still succeeds)"),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    All = 5,
    BmsLimit = 6,
}

impl Category {
    pub fn name(self) -> &'static str {
        CATEGORIES[self as usize].0
    }
    pub fn for_status(s: Status) -> Category {
        match s {
            Status::Ok | Status::Pending => Category::Events,
            Status::Warning => Category::Warning,
            Status::Discard => Category::Discard,
            Status::Error => Category::Error,
            Status::Fatal => Category::Fatal,
        }
    }
}

/// The host's callback, in the shape of the version it was passed through.
#[derive(Clone, Copy)]
pub enum Sink {
    Fmi2(fmi2CallbackLogger),
    Fmi3(fmi3LogMessageCallback),
}

impl Sink {
    fn version(self) -> Version {
        match self {
            Sink::Fmi2(_) => Version::Fmi2,
            Sink::Fmi3(_) => Version::Fmi3,
        }
    }
    fn is_some(self) -> bool {
        match self {
            Sink::Fmi2(f) => f.is_some(),
            Sink::Fmi3(f) => f.is_some(),
        }
    }
}

/// The host's logger plus this instance's category switches.
pub struct Logger {
    sink: Sink,
    env: *mut c_void,
    instance_name: CString,
    enabled: [bool; 7],
}

impl Logger {
    pub fn new(sink: Sink, env: *mut c_void, instance_name: &str, logging_on: bool) -> Logger {
        let mut l = Logger { sink, env, instance_name: to_cstring(instance_name), enabled: [false; 7] };
        l.reset(logging_on);
        l
    }

    /// A logger that sends nothing.
    pub fn silent(version: Version) -> Logger {
        let sink = match version {
            Version::Fmi2 => Sink::Fmi2(None),
            Version::Fmi3 => Sink::Fmi3(None),
        };
        Logger::new(sink, std::ptr::null_mut(), "", false)
    }

    /// The switches as at instantiation (see the module documentation).
    pub fn reset(&mut self, logging_on: bool) {
        self.enabled = match self.sink.version() {
            Version::Fmi2 => [logging_on, true, true, true, true, logging_on, true],
            Version::Fmi3 => [logging_on; 7],
        };
    }

    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; 7];
    }

    /// Switch one category by name; `false` if the name is not declared.
    pub fn set(&mut self, name: &str, on: bool) -> bool {
        match CATEGORIES.iter().position(|(n, _)| *n == name) {
            Some(k) => {
                self.enabled[k] = on;
                true
            }
            None => false,
        }
    }

    #[inline]
    pub fn enabled(&self, c: Category) -> bool {
        self.sink.is_some() && (self.enabled[c as usize] || self.enabled[Category::All as usize])
    }

    /// Send `message` if `category` is enabled.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        // SAFETY: the sink and env are the host's, kept from instantiation.
        unsafe { send(self.sink, self.env, &self.instance_name, status, category, message) };
    }
}

/// Call the host's logger.
///
/// FMI 2.0: the message goes as the format string, every `%` doubled and no variadic
/// arguments, so hosts that format (`vsnprintf`) print the text as is and hosts that ignore
/// the varargs (a plain five-argument callback, as FMPy's Python loggers) still see it.
/// FMI 3.0: the message is plain text in which `#` escapes a value reference (`#27#`), so a
/// literal `#` is doubled.
///
/// # Safety
/// `sink` and `env` must be what the host passed at instantiation.
pub unsafe fn send(
    sink: Sink,
    env: *mut c_void,
    instance_name: &CString,
    status: Status,
    category: Category,
    message: &str,
) {
    let cat = to_cstring(category.name());
    match sink {
        Sink::Fmi2(Some(f)) => {
            let msg = to_cstring(&message.replace('%', "%%"));
            // SAFETY: the host promised a valid logger; every string is a valid NUL-terminated
            // buffer that outlives the call, and the format consumes no arguments.
            unsafe {
                f(
                    env as fmi2ComponentEnvironment,
                    instance_name.as_ptr(),
                    status as i32,
                    cat.as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
        Sink::Fmi3(Some(f)) => {
            let msg = to_cstring(&message.replace('#', "##"));
            // SAFETY: as above; FMI 3.0 messages are not formats.
            unsafe { f(env, status as i32, cat.as_ptr(), msg.as_ptr()) };
        }
        Sink::Fmi2(None) | Sink::Fmi3(None) => {}
    }
}

/// A C string from text that may contain NUL bytes (they are replaced).
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).unwrap_or_default()
}
