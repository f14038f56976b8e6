//! A logger for tests that drive FMUs through the C ABI: it keeps every message an instance
//! logs, so a test can check what was reported and how. Pass [`recording_logger`] as the
//! callbacks' logger and a `Mutex<Vec<Entry>>` that outlives the instance as its
//! `componentEnvironment`.

use std::ffi::{CStr, c_char};
use std::sync::Mutex;

use crate::sys::*;

/// A message an instance logged.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    /// The message; `(format F)` if the format was not `"%s"` (the only one this layer uses),
    /// since the argument after it is then meaningless.
    pub message: String,
}

/// Rust cannot define a C-variadic function on stable, so the logger is declared with the
/// arguments this layer passes (the format `"%s"` and one string) and cast to the variadic type.
/// On x86_64 System V and AArch64 Linux a variadic call with these pointer arguments uses the
/// same registers as this definition (x86_64 also sets `al`, which a non-variadic callee
/// ignores), so the call is ABI-compatible there. The C-variadic path itself is covered by the
/// tests that log through a real C-variadic function.
unsafe extern "C" fn record(
    environment: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            "(null)".to_owned()
        } else {
            // SAFETY: a non-NULL argument is a NUL-terminated string (the caller's contract).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let format = text(format);
    let message = if format == "%s" {
        text(message)
    } else {
        format!("(format {format})")
    };
    if environment.is_null() {
        return;
    }
    // SAFETY: the environment is the `Mutex<Vec<Entry>>` the test passed with this logger.
    let log = unsafe { &*environment.cast::<Mutex<Vec<Entry>>>() };
    if let Ok(mut log) = log.lock() {
        log.push(Entry {
            instance: text(instance_name),
            status,
            category: text(category),
            message,
        });
    }
}

/// The recording logger, typed as the standard's callback.
pub fn recording_logger() -> fmi2CallbackLogger {
    type Fixed = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const c_char,
    );
    // SAFETY: see `record`.
    Some(unsafe {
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
        >(record)
    })
}
