//! Logging through the host's `fmi2CallbackLogger`, filtered by the declared log categories.
//!
//! At instantiation `logEvents` and `logAll` follow `loggingOn`; the status categories
//! (`logStatusWarning` … `logStatusFatal`) and the model's warning `logBmsLimit` start enabled
//! so a host always learns why a call failed or when the BMS limited the current. `fmi2SetDebugLogging(on, 0, NULL)` switches every category; with names it switches
//! just those. A message is sent when its category, or `logAll`, is enabled.

use crate::fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, Status};
use std::ffi::CString;

/// The declared categories, in `<LogCategories>` order.
pub const CATEGORIES: [(&str, &str); 7] = [
    ("logEvents", "Life-cycle events: instantiation, initialization, reset, FMU states"),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusDiscard", "Calls that return fmi2Discard (a step the model could not take)"),
    ("logStatusError", "Calls that return fmi2Error"),
    ("logStatusFatal", "Calls that return fmi2Fatal"),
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

/// The host's logger plus this instance's category switches.
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; 7],
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        let mut l = Logger { callback, env, instance_name: to_cstring(instance_name), enabled: [false; 7] };
        l.reset(logging_on);
        l
    }

    /// The switches as at instantiation.
    pub fn reset(&mut self, logging_on: bool) {
        self.enabled = [logging_on, true, true, true, true, logging_on, true];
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
        self.callback.is_some() && (self.enabled[c as usize] || self.enabled[Category::All as usize])
    }

    /// Send `message` (escaped so that it is never read as a format) if `category` is enabled.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        // SAFETY: callback and env are the host's, kept from fmi2Instantiate.
        unsafe { send(self.callback, self.env, &self.instance_name, status, category, message) };
    }
}

/// Call the host's logger with the message as the format string, every `%` doubled and no
/// variadic arguments: hosts that format (`vsnprintf`) print the text as is, and hosts that
/// ignore the varargs (a plain five-argument callback, as FMPy's Python loggers) still see it.
///
/// # Safety
/// `callback` and `env` must be what the host passed to `fmi2Instantiate`.
pub unsafe fn send(
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: &CString,
    status: Status,
    category: Category,
    message: &str,
) {
    let Some(f) = callback else { return };
    let msg = to_cstring(&message.replace('%', "%%"));
    let cat = to_cstring(category.name());
    // SAFETY: the host promised a valid logger in fmi2Instantiate; every string is a valid
    // NUL-terminated buffer that outlives the call, and the format consumes no arguments.
    unsafe {
        f(env, instance_name.as_ptr(), status as i32, cat.as_ptr(), msg.as_ptr());
    }
}

/// A C string from text that may contain NUL bytes (they are replaced).
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).unwrap_or_default()
}
