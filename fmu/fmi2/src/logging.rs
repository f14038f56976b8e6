//! Log categories (declared in the model description's `LogCategories`) and the importer's
//! logger as the instance holds it.

use std::ffi::{CStr, CString};

use crate::model::{Log, LogLevel};
use crate::sys::{
    fmi2ComponentEnvironment, fmi2Discard, fmi2Error, fmi2Fatal, fmi2OK, fmi2Status, fmi2String,
    fmi2Warning,
};

/// A log category. Error and Fatal messages are always sent; the others only when enabled with
/// fmi2Instantiate's `loggingOn` or fmi2SetDebugLogging.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Info,
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
}

impl Category {
    pub const ALL: [Category; 5] = [
        Category::Info,
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
    ];

    /// The name in `LogCategories` and in fmi2SetDebugLogging.
    pub const fn name(self) -> &'static CStr {
        match self {
            Category::Info => c"logInfo",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
        }
    }

    pub const fn description(self) -> &'static str {
        match self {
            Category::Info => "Informational messages of the model and the FMI layer",
            Category::StatusWarning => "Messages of calls that return fmi2Warning",
            Category::StatusDiscard => "Messages of calls that return fmi2Discard",
            Category::StatusError => "Messages of calls that return fmi2Error (always sent)",
            Category::StatusFatal => "Messages of calls that return fmi2Fatal (always sent)",
        }
    }

    /// The category of a message sent with `status`.
    pub const fn of_status(status: fmi2Status) -> Category {
        match status {
            fmi2OK => Category::Info,
            fmi2Warning => Category::StatusWarning,
            fmi2Discard => Category::StatusDiscard,
            fmi2Fatal => Category::StatusFatal,
            _ => Category::StatusError,
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The category named `name`; `None` for names not declared.
    pub fn from_name(name: &CStr) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// fmi2SetDebugLogging's name for every category at once.
pub const LOG_ALL: &CStr = c"logAll";
pub const LOG_ALL_DESCRIPTION: &str = "All of the above";

/// The logger callback without the `Option` of [`crate::sys::fmi2CallbackLogger`].
pub(crate) type LoggerFn = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

/// The importer's logger callback, copied at fmi2Instantiate, with the categories enabled.
pub(crate) struct Logger {
    callback: LoggerFn,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: u8,
}

impl Logger {
    pub(crate) fn new(
        callback: LoggerFn,
        environment: fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Logger {
        let mut logger = Logger {
            callback,
            environment,
            instance_name,
            enabled: 0,
        };
        logger.enable_all(logging_on);
        logger
    }

    pub(crate) fn enable_all(&mut self, on: bool) {
        for category in Category::ALL {
            self.enable(category, on);
        }
    }

    pub(crate) fn enable(&mut self, category: Category, on: bool) {
        if on {
            self.enabled |= category.bit();
        } else {
            self.enabled &= !category.bit();
        }
    }

    pub(crate) fn is_enabled(&self, category: Category) -> bool {
        self.enabled & category.bit() != 0
    }

    /// Sends `message` with `status` in the status's category, if that category is enabled;
    /// Error and Fatal always.
    pub(crate) fn log(&self, status: fmi2Status, message: &str) {
        let category = Category::of_status(status);
        let always = matches!(status, fmi2Error | fmi2Fatal);
        if always || self.is_enabled(category) {
            send(
                self.callback,
                self.environment,
                &self.instance_name,
                status,
                category.name(),
                message,
            );
        }
    }
}

/// Calls a C-variadic FMI logger with `"%s"` and `message`, so that a `%` in the text is
/// never interpreted as a format. An interior NUL (which C cannot carry) is dropped.
pub(crate) fn send(
    callback: LoggerFn,
    environment: fmi2ComponentEnvironment,
    instance_name: &CStr,
    status: fmi2Status,
    category: &CStr,
    message: &str,
) {
    let text = CString::new(message.replace('\0', "")).unwrap_or_default();
    // SAFETY: the importer gave a logger of the standard's signature; every pointer passed is a
    // valid NUL-terminated string that outlives the call.
    unsafe {
        callback(
            environment,
            instance_name.as_ptr(),
            status,
            category.as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        );
    }
}

/// What the model's [`Log`] calls go to.
impl Log for Logger {
    fn log(&self, level: LogLevel, message: &str) {
        let status = match level {
            LogLevel::Info => fmi2OK,
            LogLevel::Warning => fmi2Warning,
        };
        Logger::log(self, status, message);
    }
}
