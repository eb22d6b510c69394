//! Logging through the environment's `fmi2CallbackLogger`, always as `logger(..., "%s", msg)`,
//! so a `%` in a message can never be interpreted by the environment's printf.

use crate::types::*;
use model_description::LogCategory;
use std::ffi::CString;

/// The categories every FMU of this project declares, in this order.
pub const LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory { name: "logStatusError", description: "Errors: rejected calls and arguments, failed steps (always reported)" },
    LogCategory { name: "logStatusWarning", description: "Warnings (always reported)" },
    LogCategory { name: "logEvents", description: "State-machine transitions and road events" },
    LogCategory { name: "logCalls", description: "Every FMI function call with its arguments" },
];
pub const CAT_ERROR: usize = 0;
pub const CAT_WARNING: usize = 1;
pub const CAT_EVENTS: usize = 2;
pub const CAT_CALLS: usize = 3;

/// The FMI 3.0 `fmi3LogMessageCallback` (not variadic: the message is passed formatted).
pub type Fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(environment: *mut std::os::raw::c_void, status: fmi2Status, category: fmi2String, message: fmi2String)>;

/// Where messages go: the FMI 2.0 callbacks of `fmi2Instantiate`, or the FMI 3.0 callback
/// and environment of `fmi3Instantiate*`. The runtime's messages are written once, with the
/// FMI 2.0 function names; an FMI 3.0 sink passes each through `translate` (the FMI 3.0 runtime's
/// name table), so an FMI 3.0 importer reads `fmi3GetFloat64: ...`, never an FMI 2.0 name.
#[derive(Clone, Copy)]
pub enum Sink {
    Fmi2(fmi2CallbackFunctions),
    Fmi3 { environment: *mut std::os::raw::c_void, callback: Fmi3LogMessageCallback, translate: fn(&str) -> String },
}

/// The environment's logger, a copy of the callbacks and the per-category switches.
pub struct Logger {
    pub sink: Sink,
    pub instance_name: CString,
    pub logging_on: bool,
    pub enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: CString, logging_on: bool) -> Self {
        Logger { sink: Sink::Fmi2(callbacks), instance_name, logging_on, enabled: [logging_on; LOG_CATEGORIES.len()] }
    }

    /// A logger for an FMI 3.0 instance (see [`Sink::Fmi3`]).
    pub fn new_fmi3(environment: *mut std::os::raw::c_void, callback: Fmi3LogMessageCallback, translate: fn(&str) -> String, instance_name: CString, logging_on: bool) -> Self {
        Logger { sink: Sink::Fmi3 { environment, callback, translate }, instance_name, logging_on, enabled: [logging_on; LOG_CATEGORIES.len()] }
    }

    /// Whether this logger belongs to an FMI 3.0 instance.
    pub fn is_fmi3(&self) -> bool {
        matches!(self.sink, Sink::Fmi3 { .. })
    }

    /// Whether a message of `status` in `category` reaches the environment.
    ///
    /// * FMI 2.0: errors, warnings and fatal errors always (2.1.3: for `fmi2Warning`,
    ///   `fmi2Error` and `fmi2Fatal` "Function logger was called in the FMU ... and it is
    ///   expected that this function has shown the prepared information message to the user";
    ///   `loggingOn = fmi2False` disables *debug* logging, and which categories it covers is the
    ///   FMU's choice, 2.1.5); the other categories only when debug logging is on for them.
    /// * FMI 3.0: only categories that are on (2.3.1: "If loggingOn = fmi3False, then any
    ///   logging is disabled and the logMessage callback function must not be called by the
    ///   FMU"; "logMessage must only be called for log categories that were enabled by calls to
    ///   fmi3SetDebugLogging or via loggingOn = fmi3True"), errors included.
    pub fn passes(&self, status: fmi2Status, category: usize) -> bool {
        let on = self.logging_on && self.enabled[category];
        match self.sink {
            Sink::Fmi2(_) => on || matches!(status, fmi2Error | fmi2Fatal | fmi2Warning),
            Sink::Fmi3 { .. } => on,
        }
    }

    /// Pass `message` to the environment if [`Logger::passes`] says so.
    pub fn log(&self, status: fmi2Status, category: usize, message: &str) {
        if !self.passes(status, category) {
            return;
        }
        match self.sink {
            Sink::Fmi2(callbacks) => emit(&callbacks, &self.instance_name, status, LOG_CATEGORIES[category].name, message),
            Sink::Fmi3 { environment, callback, translate } => emit_fmi3(environment, callback, status, LOG_CATEGORIES[category].name, &translate(message)),
        }
    }

    pub fn error(&self, message: &str) {
        self.log(fmi2Error, CAT_ERROR, message);
    }

    pub fn wants(&self, category: usize) -> bool {
        self.logging_on && self.enabled[category]
    }
}

/// Call the logger, if any, with `"%s"` and the message. Interior NULs are replaced.
pub fn emit(callbacks: &fmi2CallbackFunctions, instance_name: &CString, status: fmi2Status, category: &str, message: &str) {
    let Some(logger) = callbacks.logger else { return };
    let msg = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    let cat = CString::new(category).unwrap_or_default();
    // SAFETY: `logger` is the environment's fmi2CallbackLogger; all strings are valid,
    // NUL-terminated and outlive the call; the format string consumes exactly one `char*`.
    unsafe {
        logger(
            callbacks.componentEnvironment,
            instance_name.as_ptr(),
            status,
            cat.as_ptr(),
            c"%s".as_ptr(),
            msg.as_ptr(),
        );
    }
}

/// Call an FMI 3.0 logger, if any. Interior NULs are replaced.
pub fn emit_fmi3(environment: *mut std::os::raw::c_void, callback: Fmi3LogMessageCallback, status: fmi2Status, category: &str, message: &str) {
    let Some(logger) = callback else { return };
    let msg = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    let cat = CString::new(category).unwrap_or_default();
    // SAFETY: `logger` is the environment's fmi3LogMessageCallback; the strings are valid,
    // NUL-terminated and outlive the call.
    unsafe { logger(environment, status, cat.as_ptr(), msg.as_ptr()) }
}
