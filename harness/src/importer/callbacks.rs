//! The callbacks an instance is given (FMI 2.0 §2.1.5): a logger that keeps the last message
//! (added to errors) and optionally echoes to stderr, and calloc/free for the FMU's memory.

use super::fmi2::{self, fmi2ComponentEnvironment, fmi2Status, fmi2String};
use std::cell::RefCell;
use std::ffi::{c_char, CStr};

pub(super) type LoggerFixed =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
pub(super) type LoggerVariadic =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

/// One instance's log: the last message (added to errors) and whether to echo to stderr.
pub(super) struct Log {
    pub echo: bool,
    pub last: RefCell<Option<String>>,
}

fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

pub(super) unsafe extern "C" fn log_message(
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

pub(super) unsafe extern "C" fn alloc_memory(n: usize, size: usize) -> *mut std::ffi::c_void {
    // SAFETY: calloc has exactly the contract FMI asks of allocateMemory.
    unsafe { libc_calloc(n, size) }
}

pub(super) unsafe extern "C" fn free_memory(p: *mut std::ffi::c_void) {
    // SAFETY: p came from alloc_memory (calloc) or is NULL.
    unsafe { libc_free(p) }
}

extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut std::ffi::c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut std::ffi::c_void);
}
