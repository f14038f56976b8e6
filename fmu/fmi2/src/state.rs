//! The FMI 2.0 co-simulation state machine (standard, section 4.2.4) as one table: for every API
//! function, the set of states in which it may be called. Every exported function checks its
//! row once, and a call outside it fails with "`<function>: illegal call sequence`".

use serde::{Deserialize, Serialize};

/// A state of a co-simulation slave.
///
/// `StepInProgress` of the standard is left out: this layer never returns fmi2Pending (doStep is
/// synchronous), so the slave is never in it. `StepCanceled` is only reachable from it and is
/// kept so the table reads like the standard's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// Before fmi2Instantiate and after fmi2FreeInstance: no instance exists.
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    /// The last doStep returned fmi2Discard.
    StepFailed,
    StepCanceled,
    Terminated,
    /// A function returned fmi2Error: only diagnostics, a roll back with fmi2SetFMUstate,
    /// fmi2Reset or fmi2FreeInstance remain.
    Error,
    /// A function returned fmi2Fatal: only fmi2FreeInstance remains.
    Fatal,
}

impl State {
    pub const ALL: [State; 9] = [
        State::StartAndEnd,
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// A set of [`State`]s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub const NONE: States = States(0);

    pub const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        States(bits)
    }

    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit() != 0
    }

    /// The states of the set, in the order of [`State::ALL`].
    pub fn iter(self) -> impl Iterator<Item = State> {
        State::ALL
            .into_iter()
            .filter(move |state| self.contains(*state))
    }
}

impl std::fmt::Display for States {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut first = true;
        for state in self.iter() {
            if !first {
                f.write_str(", ")?;
            }
            write!(f, "{state:?}")?;
            first = false;
        }
        if first {
            f.write_str("no state")?;
        }
        Ok(())
    }
}

/// Every function of the FMI 2.0 co-simulation API.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    Instantiate,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

use State::{
    Error, Fatal, InitializationMode, Instantiated, StartAndEnd, StepCanceled, StepComplete,
    StepFailed, Terminated,
};

// The rows shared by several functions.
const EVERY_STATE_BUT_FATAL: States = States::of(&[
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const ANY_INSTANCE: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const GET_VALUES: States = States::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const SET_VALUES: States = States::of(&[Instantiated, InitializationMode, StepComplete]);
const GET_STATUS: States = States::of(&[StepComplete, StepFailed, Terminated]);

impl Function {
    pub const ALL: [Function; 34] = [
        Function::GetTypesPlatform,
        Function::GetVersion,
        Function::SetDebugLogging,
        Function::Instantiate,
        Function::FreeInstance,
        Function::SetupExperiment,
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::Terminate,
        Function::Reset,
        Function::GetReal,
        Function::GetInteger,
        Function::GetBoolean,
        Function::GetString,
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
        Function::GetFMUstate,
        Function::SetFMUstate,
        Function::FreeFMUstate,
        Function::SerializedFMUstateSize,
        Function::SerializeFMUstate,
        Function::DeSerializeFMUstate,
        Function::GetDirectionalDerivative,
        Function::SetRealInputDerivatives,
        Function::GetRealOutputDerivatives,
        Function::DoStep,
        Function::CancelStep,
        Function::GetStatus,
        Function::GetRealStatus,
        Function::GetIntegerStatus,
        Function::GetBooleanStatus,
        Function::GetStringStatus,
    ];

    /// The table: the C name of the function and the states in which it may be called.
    /// Which variables a Set may write in each state is decided per variable (see
    /// `Instance::check_settable`); this row only admits the call.
    pub const fn rule(self) -> (&'static str, States) {
        match self {
            // No instance argument: callable whenever the library is loaded.
            Function::GetTypesPlatform => ("fmi2GetTypesPlatform", EVERY_STATE_BUT_FATAL),
            Function::GetVersion => ("fmi2GetVersion", EVERY_STATE_BUT_FATAL),
            Function::Instantiate => ("fmi2Instantiate", States::of(&[StartAndEnd])),
            Function::SetDebugLogging => ("fmi2SetDebugLogging", ANY_INSTANCE),
            // The standard forbids every call after fmi2Fatal. FreeInstance is still accepted
            // there: a panic never leaves this layer's memory corrupt, so releasing it is safe,
            // and refusing would only leak the instance.
            Function::FreeInstance => (
                "fmi2FreeInstance",
                States::of(&[
                    Instantiated,
                    InitializationMode,
                    StepComplete,
                    StepFailed,
                    StepCanceled,
                    Terminated,
                    Error,
                    Fatal,
                ]),
            ),
            Function::SetupExperiment => ("fmi2SetupExperiment", States::of(&[Instantiated])),
            Function::EnterInitializationMode => {
                ("fmi2EnterInitializationMode", States::of(&[Instantiated]))
            }
            Function::ExitInitializationMode => (
                "fmi2ExitInitializationMode",
                States::of(&[InitializationMode]),
            ),
            Function::Terminate => ("fmi2Terminate", States::of(&[StepComplete, StepFailed])),
            Function::Reset => ("fmi2Reset", ANY_INSTANCE),
            Function::GetReal => ("fmi2GetReal", GET_VALUES),
            Function::GetInteger => ("fmi2GetInteger", GET_VALUES),
            Function::GetBoolean => ("fmi2GetBoolean", GET_VALUES),
            Function::GetString => ("fmi2GetString", GET_VALUES),
            Function::SetReal => ("fmi2SetReal", SET_VALUES),
            Function::SetInteger => ("fmi2SetInteger", SET_VALUES),
            Function::SetBoolean => ("fmi2SetBoolean", SET_VALUES),
            Function::SetString => ("fmi2SetString", SET_VALUES),
            Function::GetFMUstate => ("fmi2GetFMUstate", ANY_INSTANCE),
            Function::SetFMUstate => ("fmi2SetFMUstate", ANY_INSTANCE),
            Function::FreeFMUstate => ("fmi2FreeFMUstate", ANY_INSTANCE),
            Function::SerializedFMUstateSize => ("fmi2SerializedFMUstateSize", ANY_INSTANCE),
            Function::SerializeFMUstate => ("fmi2SerializeFMUstate", ANY_INSTANCE),
            Function::DeSerializeFMUstate => ("fmi2DeSerializeFMUstate", ANY_INSTANCE),
            Function::GetDirectionalDerivative => ("fmi2GetDirectionalDerivative", GET_VALUES),
            Function::SetRealInputDerivatives => ("fmi2SetRealInputDerivatives", SET_VALUES),
            Function::GetRealOutputDerivatives => (
                "fmi2GetRealOutputDerivatives",
                States::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
            ),
            Function::DoStep => ("fmi2DoStep", States::of(&[StepComplete])),
            // Only in StepInProgress, which this layer never enters.
            Function::CancelStep => ("fmi2CancelStep", States::NONE),
            Function::GetStatus => ("fmi2GetStatus", GET_STATUS),
            Function::GetRealStatus => ("fmi2GetRealStatus", GET_STATUS),
            Function::GetIntegerStatus => ("fmi2GetIntegerStatus", GET_STATUS),
            Function::GetBooleanStatus => ("fmi2GetBooleanStatus", GET_STATUS),
            Function::GetStringStatus => ("fmi2GetStringStatus", GET_STATUS),
        }
    }

    /// The C name, e.g. `"fmi2DoStep"`.
    pub const fn name(self) -> &'static str {
        self.rule().0
    }

    pub const fn allowed_in(self, state: State) -> bool {
        ALLOWED[self as usize].contains(state)
    }
}

/// The states of [`Function::rule`] for every function, computed at compile time (the check
/// runs on every call), indexed by `Function as usize`.
const ALLOWED: [States; Function::ALL.len()] = {
    let mut allowed = [States::NONE; Function::ALL.len()];
    let mut i = 0;
    while i < allowed.len() {
        allowed[Function::ALL[i] as usize] = Function::ALL[i].rule().1;
        i += 1;
    }
    allowed
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_lists_every_function_once_in_declaration_order() {
        for (i, function) in Function::ALL.iter().enumerate() {
            assert_eq!(*function as usize, i, "{function:?}");
        }
        for (i, state) in State::ALL.iter().enumerate() {
            assert_eq!(*state as usize, i, "{state:?}");
        }
    }

    #[test]
    fn names_are_the_c_names() {
        for function in Function::ALL {
            assert_eq!(function.name(), format!("fmi2{function:?}"));
        }
    }

    #[test]
    fn nothing_but_free_instance_after_fatal() {
        let after_fatal: Vec<Function> = Function::ALL
            .into_iter()
            .filter(|f| f.allowed_in(State::Fatal))
            .collect();
        assert_eq!(after_fatal, [Function::FreeInstance]);
    }

    #[test]
    fn display_lists_states() {
        assert_eq!(
            States::of(&[State::StepComplete, State::Instantiated]).to_string(),
            "Instantiated, StepComplete"
        );
        assert_eq!(States::NONE.to_string(), "no state");
    }
}
