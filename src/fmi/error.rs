//! The two error types of the import side: [`ImportError`] (opening an FMU, parsing its
//! description, loading its binary, instantiating it) and [`FmiError`] (an fmi2 function of a
//! running instance did not return OK).

use std::fmt;

/// Why an FMU could not be opened, loaded or instantiated. Each variant names the file (archive,
/// description, binary) or instance concerned and says what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The archive cannot be read, or an entry is refused (path escape, link, size, duplicate).
    #[error("{archive}: {}{problem}", .entry.as_ref().map(|e| format!("entry `{e}` ")).unwrap_or_default())]
    Archive {
        archive: String,
        entry: Option<String>,
        problem: String,
    },
    /// modelDescription.xml is missing, malformed, or lacks what co-simulation needs.
    #[error("{file}: {problem}")]
    ModelDescription { file: String, problem: String },
    /// The shared library for this platform is missing, cannot be loaded, or is incomplete.
    #[error("{fmu}: {problem}")]
    Binary { fmu: String, problem: String },
    /// fmi2Instantiate returned no instance.
    #[error("fmi2Instantiate of `{instance}` failed: {message}")]
    Instantiate { instance: String, message: String },
    /// A variable name that the model description does not list.
    #[error("model `{model}` has no variable `{name}`{}", .closest.as_ref().map(|c| format!(" (did you mean `{c}`?)")).unwrap_or_default())]
    UnknownVariable {
        model: String,
        name: String,
        closest: Option<String>,
    },
    /// A variable exists but is not of the type it is used as.
    #[error("variable `{name}` of model `{model}` is {found:?}, not {expected:?}")]
    WrongVariableType {
        model: String,
        name: String,
        expected: crate::fmi::ValueType,
        found: crate::fmi::ValueType,
    },
}

/// The status an fmi2 function returns (`fmi2Status`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    /// The status for a raw `fmi2Status` value; `None` for a value the standard does not define.
    pub(crate) fn from_raw(raw: i32) -> Option<Status> {
        Some(match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
            Status::Pending => "Pending",
        })
    }
}

/// An fmi2 function of an instance returned Discard, Error, Fatal or Pending (or the call was
/// refused before reaching the FMU). `message` is the last message the FMU logged at Warning or
/// worse before returning, or our own explanation when the call was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{instance}: {function} returned {status}: {}", if .message.is_empty() { "(the FMU logged no message)" } else { .message })]
pub struct FmiError {
    pub instance: String,
    pub function: &'static str,
    pub status: Status,
    pub message: String,
}
