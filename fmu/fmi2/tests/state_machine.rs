//! Every function in every reachable state: refused with fmi2Error and "<function>: illegal call
//! sequence" exactly where the FMI 2.0 co-simulation state table (section 4.2.4) says, checked
//! against a copy of that table written out here independently of `fmi2::state`.

mod common;

use std::ptr;

use common::*;
use fmi2::export;
use fmi2::state::{Function, State};
use fmi2::sys::*;

type M = TestModel;

/// The states a slave can be driven into (StepInProgress and StepCanceled need asynchronous
/// stepping, which the layer does not offer).
const REACHABLE: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
    State::Fatal,
];

/// The standard's table, one row per function with an instance argument and a status result:
/// the reachable states in which the call is allowed.
fn allowed_by_the_standard(function: Function) -> &'static [State] {
    use State::*;
    const ANY: &[State] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ];
    const GET: &[State] = &[
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ];
    const SET: &[State] = &[Instantiated, InitializationMode, StepComplete];
    const STATUS: &[State] = &[StepComplete, StepFailed, Terminated];
    match function {
        Function::SetDebugLogging | Function::Reset => ANY,
        Function::SetupExperiment | Function::EnterInitializationMode => &[Instantiated],
        Function::ExitInitializationMode => &[InitializationMode],
        Function::Terminate => &[StepComplete, StepFailed],
        Function::GetReal | Function::GetInteger | Function::GetBoolean | Function::GetString => {
            GET
        }
        Function::SetReal | Function::SetInteger | Function::SetBoolean | Function::SetString => {
            SET
        }
        Function::GetFMUstate
        | Function::SetFMUstate
        | Function::FreeFMUstate
        | Function::SerializedFMUstateSize
        | Function::SerializeFMUstate
        | Function::DeSerializeFMUstate => ANY,
        Function::GetDirectionalDerivative => GET,
        Function::SetRealInputDerivatives => SET,
        Function::GetRealOutputDerivatives => &[StepComplete, StepFailed, Terminated, Error],
        Function::DoStep => &[StepComplete],
        Function::CancelStep => &[],
        Function::GetStatus
        | Function::GetRealStatus
        | Function::GetIntegerStatus
        | Function::GetBooleanStatus
        | Function::GetStringStatus => STATUS,
        Function::GetTypesPlatform
        | Function::GetVersion
        | Function::Instantiate
        | Function::FreeInstance => unreachable!("no instance argument or no status"),
    }
}

/// The functions that take an instance and return a status.
fn checked_functions() -> impl Iterator<Item = Function> {
    Function::ALL.into_iter().filter(|f| {
        !matches!(
            f,
            Function::GetTypesPlatform
                | Function::GetVersion
                | Function::Instantiate
                | Function::FreeInstance
        )
    })
}

/// A fresh instance driven into `state` by legal calls only.
fn instance_in(state: State) -> Fmu {
    let fmu = instantiate();
    let step_with_fail_mode = |mode: i32, expected: fmi2Status| {
        assert_eq!(fmu.set_integer(&[FAIL_MODE], &[mode]), fmi2OK);
        assert_eq!(fmu.do_step(0.0, 0.01), expected);
    };
    if state != State::Instantiated {
        assert_eq!(fmu.setup(0.0, None), fmi2OK);
        assert_eq!(fmu.enter_init(), fmi2OK);
    }
    if !matches!(state, State::Instantiated | State::InitializationMode) {
        assert_eq!(fmu.exit_init(), fmi2OK);
    }
    match state {
        State::StepFailed => step_with_fail_mode(FAIL_DISCARD, fmi2Discard),
        State::Terminated => assert_eq!(fmu.terminate(), fmi2OK),
        State::Error => step_with_fail_mode(FAIL_ERROR, fmi2Error),
        State::Fatal => step_with_fail_mode(FAIL_FATAL, fmi2Fatal),
        _ => {}
    }
    assert_eq!(fmu.state(), Some(state));
    fmu.clear_log();
    fmu
}

/// Material for the FMU-state functions, taken from another instance of the same model.
struct Saved {
    owner: Fmu,
    state: fmi2FMUstate,
    bytes: Vec<u8>,
}

impl Drop for Saved {
    fn drop(&mut self) {
        assert_eq!(self.owner.free_state(&mut self.state), fmi2OK);
    }
}

fn saved() -> Saved {
    let owner = instance_in(State::StepComplete);
    let state = owner.get_state();
    let bytes = owner.serialize(state);
    Saved {
        owner,
        state,
        bytes,
    }
}

/// Calls `function` on `fmu` with arguments that are valid in some state.
fn call(fmu: &Fmu, function: Function, saved: &Saved) -> fmi2Status {
    let c = fmu.c;
    let real_vr = [U];
    let integer_vr = [FAIL_MODE];
    let boolean_vr = [HOLD];
    let string_vr = [LABEL];
    let mut real = [1.0];
    let mut integer = [0];
    let mut boolean = [0];
    let mut string: [fmi2String; 1] = [c"text".as_ptr()];
    let order = [1];
    let mut new_state: fmi2FMUstate = ptr::null_mut();
    let mut size = 0;
    let mut status_value = 0;
    let mut buffer = vec![0 as fmi2Byte; saved.bytes.len()];
    let categories = [c"logInfo".as_ptr()];
    unsafe {
        match function {
            Function::SetDebugLogging => {
                export::set_debug_logging::<M>(c, fmi2True, 1, categories.as_ptr())
            }
            Function::SetupExperiment => export::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0),
            Function::EnterInitializationMode => export::enter_initialization_mode::<M>(c),
            Function::ExitInitializationMode => export::exit_initialization_mode::<M>(c),
            Function::Terminate => export::terminate::<M>(c),
            Function::Reset => export::reset::<M>(c),
            Function::GetReal => export::get_real::<M>(c, real_vr.as_ptr(), 1, real.as_mut_ptr()),
            Function::GetInteger => {
                export::get_integer::<M>(c, integer_vr.as_ptr(), 1, integer.as_mut_ptr())
            }
            Function::GetBoolean => {
                export::get_boolean::<M>(c, boolean_vr.as_ptr(), 1, boolean.as_mut_ptr())
            }
            Function::GetString => {
                export::get_string::<M>(c, string_vr.as_ptr(), 1, string.as_mut_ptr())
            }
            Function::SetReal => export::set_real::<M>(c, real_vr.as_ptr(), 1, real.as_ptr()),
            Function::SetInteger => {
                export::set_integer::<M>(c, integer_vr.as_ptr(), 1, integer.as_ptr())
            }
            Function::SetBoolean => {
                export::set_boolean::<M>(c, boolean_vr.as_ptr(), 1, boolean.as_ptr())
            }
            Function::SetString => {
                export::set_string::<M>(c, string_vr.as_ptr(), 1, string.as_ptr())
            }
            Function::GetFMUstate => {
                let status = export::get_fmu_state::<M>(c, &mut new_state);
                export::free_fmu_state::<M>(saved.owner.c, &mut new_state);
                status
            }
            Function::SetFMUstate => export::set_fmu_state::<M>(c, saved.state),
            Function::FreeFMUstate => export::free_fmu_state::<M>(c, &mut new_state),
            Function::SerializedFMUstateSize => {
                export::serialized_fmu_state_size::<M>(c, saved.state, &mut size)
            }
            Function::SerializeFMUstate => {
                export::serialize_fmu_state::<M>(c, saved.state, buffer.as_mut_ptr(), buffer.len())
            }
            Function::DeSerializeFMUstate => {
                let status = export::de_serialize_fmu_state::<M>(
                    c,
                    saved.bytes.as_ptr().cast(),
                    saved.bytes.len(),
                    &mut new_state,
                );
                export::free_fmu_state::<M>(saved.owner.c, &mut new_state);
                status
            }
            Function::GetDirectionalDerivative => export::get_directional_derivative::<M>(
                c,
                real_vr.as_ptr(),
                1,
                real_vr.as_ptr(),
                1,
                real.as_ptr(),
                real.as_mut_ptr(),
            ),
            Function::SetRealInputDerivatives => export::set_real_input_derivatives::<M>(
                c,
                real_vr.as_ptr(),
                1,
                order.as_ptr(),
                real.as_ptr(),
            ),
            Function::GetRealOutputDerivatives => export::get_real_output_derivatives::<M>(
                c,
                real_vr.as_ptr(),
                1,
                order.as_ptr(),
                real.as_mut_ptr(),
            ),
            Function::DoStep => export::do_step::<M>(c, 0.0, 0.01, fmi2True),
            Function::CancelStep => export::cancel_step::<M>(c),
            Function::GetStatus => export::get_status::<M>(c, fmi2DoStepStatus, &mut status_value),
            Function::GetRealStatus => {
                export::get_real_status::<M>(c, fmi2LastSuccessfulTime, real.as_mut_ptr())
            }
            Function::GetIntegerStatus => {
                export::get_integer_status::<M>(c, fmi2DoStepStatus, integer.as_mut_ptr())
            }
            Function::GetBooleanStatus => {
                export::get_boolean_status::<M>(c, fmi2Terminated, boolean.as_mut_ptr())
            }
            Function::GetStringStatus => {
                export::get_string_status::<M>(c, fmi2PendingStatus, string.as_mut_ptr())
            }
            _ => unreachable!(),
        }
    }
}

#[test]
fn every_function_in_every_state_follows_the_standard_table() {
    let saved = saved();
    let mut cells = 0;
    for function in checked_functions() {
        let allowed = allowed_by_the_standard(function);
        for state in REACHABLE {
            let fmu = instance_in(state);
            let status = call(&fmu, function, &saved);
            let illegal = format!("{}: illegal call sequence", function.name());
            if allowed.contains(&state) {
                assert!(
                    !fmu.logged(&illegal),
                    "{} must be allowed in {state:?}: {:?}",
                    function.name(),
                    fmu.entries()
                );
            } else {
                assert_eq!(status, fmi2Error, "{} in {state:?}", function.name());
                assert!(
                    fmu.last_message().starts_with(&illegal),
                    "{} in {state:?}: {:?}",
                    function.name(),
                    fmu.entries()
                );
                let entry = fmu.entries().pop().unwrap();
                assert_eq!(entry.status, fmi2Error);
                assert_eq!(entry.category, "logStatusError");
                // An illegal call is an error: the instance is in Error now, Fatal stays Fatal.
                let after = if state == State::Fatal {
                    State::Fatal
                } else {
                    State::Error
                };
                assert_eq!(fmu.state(), Some(after), "{} in {state:?}", function.name());
            }
            // The layer's own table says the same as the standard's.
            assert_eq!(
                function.allowed_in(state),
                allowed.contains(&state),
                "{} in {state:?}",
                function.name()
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 30 * REACHABLE.len());
}

#[test]
fn the_illegal_call_message_names_the_state_and_the_allowed_ones() {
    let fmu = instance_in(State::Instantiated);
    assert_eq!(fmu.do_step(0.0, 0.01), fmi2Error);
    assert_eq!(
        fmu.last_message(),
        "fmi2DoStep: illegal call sequence in state Instantiated (allowed in: StepComplete)"
    );
}

#[test]
fn a_null_instance_is_refused_by_every_function() {
    let saved = saved();
    let null = Fmu::null();
    for function in checked_functions() {
        assert_eq!(
            call(&null, function, &saved),
            fmi2Error,
            "{}",
            function.name()
        );
    }
    // Freeing NULL is a no-op.
    unsafe { export::free_instance::<M>(ptr::null_mut()) };
}

#[test]
fn free_instance_works_in_every_reachable_state() {
    for state in REACHABLE {
        let fmu = instance_in(state);
        drop(fmu); // Drop calls fmi2FreeInstance.
    }
}
