//! Both real FMUs through their C ABI: every fmi2 function in every state a slave can be driven
//! into, against the FMI 2.0 co-simulation state machine (section 4.2.4). The expected table is
//! `fmi2::state::Function::allowed_in`, which `fmu/fmi2/tests/state_machine.rs` checks cell by
//! cell against an independent copy of the standard's table; here the binaries as shipped are
//! checked against it, with the result of every allowed call and the state it leads to.
//!
//! Also: NULL instances and NULL arguments, non-finite and out-of-range values of every
//! parameter and input, and zero, negative, non-finite and misaligned steps are refused with
//! fmi2Error and a logged message naming what was wrong, and fmi2Reset then gives an instance
//! that runs exactly like a fresh one.

// The standard's constants keep their C names (`fmi2OK`, …), also in patterns.
#![allow(non_upper_case_globals)]

mod fmu_support;

use std::ffi::CStr;
use std::ptr;

use fmi2::state::{Function, State};
use fmi2::sys::*;
use fmu_support::{FMU_NAMES, RawFmu, RawInstance, Snapshot};
use vehsim::fmi::{Causality, ScalarVariable, ValueType, Variability, VariableKind};

/// The states the real FMUs can be driven into. StepFailed needs a doStep that returns
/// fmi2Discard and Fatal one that returns fmi2Fatal; neither model ever does (the export
/// layer's own tests reach both with a test model), and StepInProgress/StepCanceled need
/// asynchronous stepping, which the layer does not offer.
const REACHABLE: [State; 5] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
    State::Error,
];

fn step_size(fmu: &RawFmu) -> f64 {
    fmu.description()
        .default_experiment
        .as_ref()
        .and_then(|e| e.step_size)
        .unwrap_or(0.01)
}

/// A fresh instance driven into `state` by the calls an importer makes.
fn instance_in(fmu: &RawFmu, state: State) -> RawInstance<'_> {
    let instance = fmu.instantiate();
    if state != State::Instantiated {
        assert_eq!(instance.setup(0.0), fmi2OK);
        assert_eq!(instance.enter_init(), fmi2OK);
    }
    if !matches!(state, State::Instantiated | State::InitializationMode) {
        assert_eq!(instance.exit_init(), fmi2OK, "{:?}", instance.entries());
    }
    match state {
        State::Terminated => assert_eq!(instance.terminate(), fmi2OK),
        // What puts a real run in Error: a value the FMU refuses.
        State::Error => assert_eq!(
            instance.set_real(&[first_real_input(fmu).value_reference], &[f64::NAN]),
            fmi2Error
        ),
        _ => {}
    }
    instance.clear_log();
    instance
}

fn first_real_input(fmu: &RawFmu) -> &ScalarVariable {
    fmu.find(|v| v.causality == Causality::Input && v.kind.value_type() == ValueType::Real)
        .unwrap_or_else(|| panic!("{} has no Real input", fmu.name))
}

/// May `variable` be set in `state` (FMI 2.0 section 4.2.4, the notes on fmi2SetXXX)?
fn settable_in(variable: &ScalarVariable, state: State) -> bool {
    let parameter_or_input = matches!(variable.causality, Causality::Parameter | Causality::Input)
        && variable.variability != Variability::Constant;
    match state {
        State::Instantiated | State::InitializationMode => parameter_or_input,
        State::StepComplete => {
            variable.causality == Causality::Input
                || (variable.causality == Causality::Parameter
                    && variable.variability == Variability::Tunable)
        }
        _ => false,
    }
}

/// A legal value for `variable`: its start value, else a value inside its bounds.
fn legal_real(variable: &ScalarVariable) -> f64 {
    match variable.kind {
        VariableKind::Real {
            start, min, max, ..
        } => start.or(min).or(max).unwrap_or(0.0),
        _ => unreachable!(),
    }
}

fn legal_integer(variable: &ScalarVariable) -> i32 {
    match variable.kind {
        VariableKind::Integer { start, min, .. } => start.or(min).unwrap_or(0),
        _ => unreachable!(),
    }
}

/// The variable of `value_type` that a Set in `state` may write, if the FMU has one; a Get
/// reads the first of the type.
fn target(fmu: &RawFmu, value_type: ValueType, state: State, set: bool) -> Option<&ScalarVariable> {
    fmu.find(|v| v.kind.value_type() == value_type && (!set || settable_in(v, state)))
}

/// An FMU state saved by another instance of the same FMU, after a few steps.
struct Saved<'a> {
    owner: RawInstance<'a>,
    state: fmi2FMUstate,
    bytes: Vec<u8>,
    time: f64,
}

impl Drop for Saved<'_> {
    fn drop(&mut self) {
        self.owner.free_state(self.state);
    }
}

fn saved(fmu: &RawFmu) -> Saved<'_> {
    let owner = instance_in(fmu, State::StepComplete);
    let h = step_size(fmu);
    for n in 0..3 {
        assert_eq!(owner.do_step(f64::from(n) * h, h), fmi2OK);
    }
    let state = owner.get_state();
    let bytes = owner.serialize(state);
    Saved {
        time: owner.real(0),
        owner,
        state,
        bytes,
    }
}

/// What an allowed call returns with the arguments `call` passes, by the standard and the
/// model description (which declares no derivatives and no asynchronous steps).
fn expected_status(function: Function) -> fmi2Status {
    match function {
        // Declared unsupported in the model description: a call is refused.
        Function::GetDirectionalDerivative
        | Function::SetRealInputDerivatives
        | Function::GetRealOutputDerivatives => fmi2Error,
        // "If a status is required which cannot be retrieved by the slave it returns
        // fmi2Discard": FMI 2.0 defines no Integer status kind, and fmi2PendingStatus only
        // while a step is pending (never here).
        Function::GetIntegerStatus | Function::GetStringStatus => fmi2Discard,
        _ => fmi2OK,
    }
}

/// The state after an allowed call that returned `status` (section 4.2.4).
fn state_after(function: Function, before: State, status: fmi2Status) -> State {
    if status == fmi2Error {
        return State::Error;
    }
    match function {
        Function::EnterInitializationMode => State::InitializationMode,
        Function::ExitInitializationMode | Function::DoStep => State::StepComplete,
        Function::Terminate => State::Terminated,
        Function::Reset => State::Instantiated,
        // The saved state was taken between steps.
        Function::SetFMUstate => State::StepComplete,
        _ => before,
    }
}

/// Calls `function` on `instance` (in `state`) with arguments that are valid in some state.
fn call(instance: &RawInstance, function: Function, state: State, saved: &Saved) -> fmi2Status {
    let fmu = instance.fmu;
    let api = instance.api();
    let c = instance.c;
    let h = step_size(fmu);
    let set = matches!(
        function,
        Function::SetReal | Function::SetInteger | Function::SetBoolean | Function::SetString
    );
    let vr_of = |value_type| {
        target(fmu, value_type, state, set)
            .map(|v| vec![v.value_reference])
            .unwrap_or_default()
    };
    let real_vr = vr_of(ValueType::Real);
    let integer_vr = vr_of(ValueType::Integer);
    let boolean_vr = vr_of(ValueType::Boolean);
    let string_vr = vr_of(ValueType::String);
    let real_value: Vec<f64> = target(fmu, ValueType::Real, state, set)
        .map(|v| vec![legal_real(v)])
        .unwrap_or_default();
    let integer_value: Vec<i32> = target(fmu, ValueType::Integer, state, set)
        .map(|v| vec![legal_integer(v)])
        .unwrap_or_default();
    let mut reals = vec![0.0; real_vr.len()];
    let mut integers = vec![0; integer_vr.len()];
    let mut booleans = vec![fmi2True; boolean_vr.len()];
    let empty = c"";
    let mut strings: Vec<fmi2String> = vec![empty.as_ptr(); string_vr.len()];
    let output = fmu.find(|v| v.causality == Causality::Output).unwrap();
    let input = first_real_input(fmu);
    let order = [1];
    let mut scratch = [0.0];
    let mut new_state: fmi2FMUstate = ptr::null_mut();
    let mut size = 0;
    let mut status_value = 0;
    let mut buffer = vec![0 as fmi2Byte; saved.bytes.len()];
    let categories = [c"logStatusError".as_ptr()];
    unsafe {
        match function {
            Function::SetDebugLogging => {
                (api.set_debug_logging)(c, fmi2True, 1, categories.as_ptr())
            }
            Function::SetupExperiment => {
                (api.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)
            }
            Function::EnterInitializationMode => (api.enter_initialization_mode)(c),
            Function::ExitInitializationMode => (api.exit_initialization_mode)(c),
            Function::Terminate => (api.terminate)(c),
            Function::Reset => (api.reset)(c),
            Function::GetReal => {
                (api.get_real)(c, real_vr.as_ptr(), real_vr.len(), reals.as_mut_ptr())
            }
            Function::GetInteger => (api.get_integer)(
                c,
                integer_vr.as_ptr(),
                integer_vr.len(),
                integers.as_mut_ptr(),
            ),
            Function::GetBoolean => (api.get_boolean)(
                c,
                boolean_vr.as_ptr(),
                boolean_vr.len(),
                booleans.as_mut_ptr(),
            ),
            Function::GetString => {
                (api.get_string)(c, string_vr.as_ptr(), string_vr.len(), strings.as_mut_ptr())
            }
            Function::SetReal => {
                (api.set_real)(c, real_vr.as_ptr(), real_vr.len(), real_value.as_ptr())
            }
            Function::SetInteger => (api.set_integer)(
                c,
                integer_vr.as_ptr(),
                integer_vr.len(),
                integer_value.as_ptr(),
            ),
            Function::SetBoolean => {
                (api.set_boolean)(c, boolean_vr.as_ptr(), boolean_vr.len(), booleans.as_ptr())
            }
            Function::SetString => {
                (api.set_string)(c, string_vr.as_ptr(), string_vr.len(), strings.as_ptr())
            }
            Function::GetFMUstate => {
                let status = (api.get_fmu_state)(c, &mut new_state);
                if !new_state.is_null() {
                    saved.owner.free_state(new_state);
                }
                status
            }
            Function::SetFMUstate => (api.set_fmu_state)(c, saved.state),
            Function::FreeFMUstate => (api.free_fmu_state)(c, &mut new_state),
            Function::SerializedFMUstateSize => {
                (api.serialized_fmu_state_size)(c, saved.state, &mut size)
            }
            Function::SerializeFMUstate => {
                (api.serialize_fmu_state)(c, saved.state, buffer.as_mut_ptr(), buffer.len())
            }
            Function::DeSerializeFMUstate => {
                let status = (api.de_serialize_fmu_state)(
                    c,
                    saved.bytes.as_ptr().cast(),
                    saved.bytes.len(),
                    &mut new_state,
                );
                if !new_state.is_null() {
                    saved.owner.free_state(new_state);
                }
                status
            }
            Function::GetDirectionalDerivative => (api.get_directional_derivative)(
                c,
                &output.value_reference,
                1,
                &input.value_reference,
                1,
                [1.0].as_ptr(),
                scratch.as_mut_ptr(),
            ),
            Function::SetRealInputDerivatives => (api.set_real_input_derivatives)(
                c,
                &input.value_reference,
                1,
                order.as_ptr(),
                [0.0].as_ptr(),
            ),
            Function::GetRealOutputDerivatives => (api.get_real_output_derivatives)(
                c,
                &output.value_reference,
                1,
                order.as_ptr(),
                scratch.as_mut_ptr(),
            ),
            Function::DoStep => (api.do_step)(c, 0.0, h, fmi2True),
            Function::CancelStep => (api.cancel_step)(c),
            Function::GetStatus => (api.get_status)(c, fmi2DoStepStatus, &mut status_value),
            Function::GetRealStatus => {
                (api.get_real_status)(c, fmi2LastSuccessfulTime, scratch.as_mut_ptr())
            }
            Function::GetIntegerStatus => {
                let mut value = 0;
                (api.get_integer_status)(c, fmi2DoStepStatus, &mut value)
            }
            Function::GetBooleanStatus => {
                let mut value = 0;
                (api.get_boolean_status)(c, fmi2Terminated, &mut value)
            }
            Function::GetStringStatus => {
                let mut value: fmi2String = ptr::null();
                (api.get_string_status)(c, fmi2PendingStatus, &mut value)
            }
            Function::GetTypesPlatform
            | Function::GetVersion
            | Function::Instantiate
            | Function::FreeInstance => unreachable!("no instance argument or no status"),
        }
    }
}

/// Proves `instance` is in `state` by calls that are legal only there (and leaves it changed).
fn assert_in_state(instance: &RawInstance, state: State, context: &str) {
    let h = step_size(instance.fmu);
    let log = || format!("{context}: {:?}", instance.entries());
    let mut time = [f64::NAN];
    let real_status = || {
        let mut last_successful_time = 0.0;
        unsafe {
            (instance.api().get_real_status)(
                instance.c,
                fmi2LastSuccessfulTime,
                &mut last_successful_time,
            )
        }
    };
    match state {
        State::Instantiated => {
            // fmi2SetupExperiment is legal only in Instantiated.
            assert_eq!(instance.setup(0.0), fmi2OK, "{}", log());
            assert_eq!(instance.enter_init(), fmi2OK, "{}", log());
        }
        State::InitializationMode => assert_eq!(instance.exit_init(), fmi2OK, "{}", log()),
        State::StepComplete => {
            assert_eq!(instance.get_real(&[0], &mut time), fmi2OK, "{}", log());
            assert_eq!(instance.do_step(time[0], h), fmi2OK, "{}", log());
        }
        State::Terminated => {
            // Status queries are legal in Terminated but not in Error, doStep in neither.
            assert_eq!(real_status(), fmi2OK, "{}", log());
            assert_eq!(instance.do_step(0.0, h), fmi2Error, "{}", log());
        }
        State::Error => {
            assert_eq!(instance.get_real(&[0], &mut time), fmi2OK, "{}", log());
            assert_eq!(real_status(), fmi2Error, "{}", log());
            // After an error the standard leaves fmi2Reset (or fmi2FreeInstance).
            assert_eq!(instance.reset(), fmi2OK, "{}", log());
            assert_in_state(instance, State::Instantiated, context);
        }
        other => unreachable!("{other:?}"),
    }
}

#[test]
fn every_function_in_every_state_follows_the_standard_on_both_fmus() {
    for name in FMU_NAMES {
        let fmu = RawFmu::open(name);
        let saved = saved(&fmu);
        assert!(saved.time > 0.0);
        let mut cells = 0;
        for function in fmu_support::instance_functions() {
            for state in REACHABLE {
                let context = format!("{name}: {} in {state:?}", function.name());
                let instance = instance_in(&fmu, state);
                let status = call(&instance, function, state, &saved);
                let illegal = format!("{}: illegal call sequence", function.name());
                let after = if function.allowed_in(state) {
                    let expected = expected_status(function);
                    assert_eq!(status, expected, "{context}: {:?}", instance.entries());
                    assert!(
                        !instance
                            .entries()
                            .iter()
                            .any(|e| e.message.contains(&illegal)),
                        "{context}: {:?}",
                        instance.entries()
                    );
                    if status == fmi2Error {
                        let message = instance.last_message();
                        assert!(message.starts_with(function.name()), "{context}: {message}");
                    }
                    state_after(function, state, status)
                } else {
                    assert_eq!(status, fmi2Error, "{context}");
                    let entries = instance.entries();
                    let last = entries
                        .last()
                        .unwrap_or_else(|| panic!("{context}: nothing logged"));
                    assert!(last.message.starts_with(&illegal), "{context}: {entries:?}");
                    assert_eq!(
                        (last.status, last.category.as_str()),
                        (fmi2Error, "logStatusError"),
                        "{context}"
                    );
                    State::Error
                };
                assert_in_state(&instance, after, &context);
                cells += 1;
            }
        }
        assert_eq!(cells, 30 * REACHABLE.len());
        // The functions without an instance.
        let text = |p: *const std::ffi::c_char| unsafe { CStr::from_ptr(p) }.to_str().unwrap();
        assert_eq!(text(unsafe { (fmu.api.get_version)() }), "2.0");
        assert_eq!(text(unsafe { (fmu.api.get_types_platform)() }), "default");
    }
}

#[test]
fn null_instances_and_null_arguments_are_refused_without_a_crash() {
    for name in FMU_NAMES {
        let fmu = RawFmu::open(name);
        let api = &fmu.api;
        let null: fmi2Component = ptr::null_mut();
        let vr = [0u32];
        let mut value = [0.0];
        unsafe {
            assert_eq!((api.do_step)(null, 0.0, 0.01, fmi2True), fmi2Error);
            assert_eq!(
                (api.get_real)(null, vr.as_ptr(), 1, value.as_mut_ptr()),
                fmi2Error
            );
            assert_eq!((api.enter_initialization_mode)(null), fmi2Error);
            assert_eq!((api.reset)(null), fmi2Error);
            (api.free_instance)(null);
        }

        // NULL arrays with a non-zero length, and a NULL string, each on a fresh instance:
        // refused, logged, and fmi2Reset recovers.
        let string = fmu
            .find(|v| {
                v.kind.value_type() == ValueType::String && v.causality == Causality::Parameter
            })
            .unwrap();
        type Case = (&'static str, fn(&RawInstance, u32) -> fmi2Status);
        let cases: [Case; 6] = [
            ("fmi2GetReal", |i, _| unsafe {
                (i.api().get_real)(i.c, ptr::null(), 1, [0.0].as_mut_ptr())
            }),
            ("fmi2GetReal", |i, _| unsafe {
                (i.api().get_real)(i.c, [0u32].as_ptr(), 1, ptr::null_mut())
            }),
            ("fmi2SetReal", |i, _| unsafe {
                (i.api().set_real)(i.c, ptr::null(), 3, ptr::null())
            }),
            ("fmi2SetString", |i, vr| unsafe {
                (i.api().set_string)(i.c, &vr, 1, [ptr::null()].as_ptr())
            }),
            ("fmi2GetFMUstate", |i, _| unsafe {
                (i.api().get_fmu_state)(i.c, ptr::null_mut())
            }),
            ("fmi2DeSerializeFMUstate", |i, _| unsafe {
                let mut state = ptr::null_mut();
                (i.api().de_serialize_fmu_state)(i.c, ptr::null(), 16, &mut state)
            }),
        ];
        for (function, case) in cases {
            let instance = instance_in(&fmu, State::InitializationMode);
            assert_eq!(
                case(&instance, string.value_reference),
                fmi2Error,
                "{name}: {function}"
            );
            let message = instance.last_message();
            assert!(message.starts_with(function), "{name}: {message}");
            assert!(
                message.contains("NULL") || message.contains("null"),
                "{name}: {message}"
            );
            assert_in_state(&instance, State::Error, function);
        }
    }
}

/// The outputs after `steps` steps from `instance` in InitializationMode, with a driving input.
fn run_from_initialization(instance: &RawInstance, steps: u32) -> Snapshot {
    let fmu = instance.fmu;
    let h = step_size(fmu);
    assert_eq!(instance.exit_init(), fmi2OK, "{:?}", instance.entries());
    let input = first_real_input(fmu).value_reference;
    for n in 0..steps {
        let value = 20.0 * (f64::from(n) * 0.05).sin().abs();
        assert_eq!(instance.set_real(&[input], &[value]), fmi2OK);
        assert_eq!(
            instance.do_step(f64::from(n) * h, h),
            fmi2OK,
            "{:?}",
            instance.entries()
        );
    }
    instance.snapshot()
}

fn fresh_run(fmu: &RawFmu) -> Snapshot {
    let instance = instance_in(fmu, State::InitializationMode);
    run_from_initialization(&instance, 50)
}

/// After a refused call: the instance is in Error, Reset brings it back, and a run from there
/// is bit-identical to one on a fresh instance (nothing of the refused value survived).
fn assert_recovers(instance: &RawInstance, reference: &Snapshot, context: &str) {
    assert_eq!(instance.reset(), fmi2OK, "{context}");
    assert_eq!(instance.setup(0.0), fmi2OK, "{context}");
    assert_eq!(instance.enter_init(), fmi2OK, "{context}");
    assert_eq!(
        &run_from_initialization(instance, 50),
        reference,
        "{context}: poisoned"
    );
}

/// Values no Real parameter or input may take: non-finite ones and just outside its bounds.
fn bad_reals(variable: &ScalarVariable) -> Vec<f64> {
    let mut values = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN];
    if let VariableKind::Real { min, max, .. } = variable.kind {
        if let Some(min) = min {
            values.push(min - 1.0);
            values.push(min - 1e-6 * min.abs().max(1.0));
            values.push(-f64::MAX);
        }
        if let Some(max) = max {
            values.push(max + 1e-6 * max.abs().max(1.0));
            values.push(f64::MAX);
        }
    }
    values
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_and_reset_recovers() {
    for name in FMU_NAMES {
        let fmu = RawFmu::open(name);
        let reference = fresh_run(&fmu);
        let mut refusals = 0;
        for variable in fmu.settable() {
            let vr = variable.value_reference;
            let check =
                |instance: &RawInstance, status: fmi2Status, shown: &str, before: Snapshot| {
                    let context = format!("{name}: `{}` = {shown}", variable.name);
                    assert_eq!(status, fmi2Error, "{context} was accepted");
                    let message = instance.last_message();
                    assert!(
                        message.contains(&format!("`{}`", variable.name)),
                        "{context}: the message does not name the variable: {message}"
                    );
                    // A refused Set writes nothing.
                    assert_eq!(instance.snapshot(), before, "{context}: partly written");
                    assert_recovers(instance, &reference, &context);
                };
            match &variable.kind {
                VariableKind::Real { .. } => {
                    for value in bad_reals(variable) {
                        for state in [State::InitializationMode, State::StepComplete] {
                            if !settable_in(variable, state) {
                                continue;
                            }
                            let instance = instance_in(&fmu, state);
                            let before = instance.snapshot();
                            let status = instance.set_real(&[vr], &[value]);
                            check(&instance, status, &value.to_string(), before);
                            refusals += 1;
                        }
                    }
                }
                VariableKind::Integer { min, max, .. } => {
                    let mut values = vec![];
                    if let Some(min) = min {
                        values.extend([min - 1, i32::MIN]);
                    }
                    if let Some(max) = max {
                        values.extend([max + 1, i32::MAX]);
                    }
                    for value in values {
                        let instance = instance_in(&fmu, State::InitializationMode);
                        let before = instance.snapshot();
                        let status = instance.set_integer(&[vr], &[value]);
                        check(&instance, status, &value.to_string(), before);
                        refusals += 1;
                    }
                }
                VariableKind::Boolean { .. } => {
                    // fmi2Boolean is an int: anything but fmi2True and fmi2False.
                    for value in [2, -1, i32::MIN] {
                        let instance = instance_in(&fmu, State::InitializationMode);
                        let before = instance.snapshot();
                        let status = instance.set_boolean(&[vr], &[value]);
                        check(&instance, status, &value.to_string(), before);
                        refusals += 1;
                    }
                }
                VariableKind::String { .. } => {
                    // A vehicle file that does not exist: refused when it is read, at the end
                    // of initialization, naming the file.
                    let instance = instance_in(&fmu, State::InitializationMode);
                    assert_eq!(
                        instance.set_string(&[vr], &[c"no/such/vehicle.toml"]),
                        fmi2OK
                    );
                    assert_eq!(
                        instance.exit_init(),
                        fmi2Error,
                        "{name}: a missing vehicle file"
                    );
                    let message = instance.last_message();
                    assert!(
                        message.contains("no/such/vehicle.toml"),
                        "{name}: {message}"
                    );
                    assert_recovers(&instance, &reference, "missing vehicle file");
                    refusals += 1;
                }
                VariableKind::Enumeration { .. } => {}
            }
        }
        assert!(refusals > 50, "{name}: only {refusals} refusals checked");
    }
}

#[test]
fn zero_negative_non_finite_and_misaligned_steps_are_refused() {
    for name in FMU_NAMES {
        let fmu = RawFmu::open(name);
        let reference = fresh_run(&fmu);
        let h = step_size(&fmu);
        // (communication point, step size, what the message must contain), after one step.
        let cases = [
            (h, 0.0, "communicationStepSize 0"),
            (h, -h, "communicationStepSize -"),
            (h, f64::NAN, "communicationStepSize NaN"),
            (h, f64::INFINITY, "communicationStepSize inf"),
            (h, f64::MIN_POSITIVE / 2.0, ""),
            (h + h / 2.0, h, "is not the FMU's time"),
            (0.0, h, "is not the FMU's time"),
            (2.0 * h, h, "is not the FMU's time"),
            (f64::NAN, h, "is not the FMU's time"),
            (f64::NEG_INFINITY, h, "is not the FMU's time"),
        ];
        for (time, step, expected) in cases {
            let context = format!("{name}: doStep({time:e}, {step:e})");
            let instance = instance_in(&fmu, State::StepComplete);
            assert_eq!(instance.do_step(0.0, h), fmi2OK);
            let before = instance.snapshot();
            let status = instance.do_step(time, step);
            if expected.is_empty() {
                // A subnormal step is a step: taken, and the next normal step follows on.
                assert_eq!(status, fmi2OK, "{context}: {:?}", instance.entries());
                let now = instance.real(0);
                assert_eq!(
                    instance.do_step(now, h),
                    fmi2OK,
                    "{context}: {:?}",
                    instance.entries()
                );
                assert!((instance.real(0) - (now + h)).abs() < 1e-12, "{context}");
                continue;
            }
            assert_eq!(status, fmi2Error, "{context} was taken");
            let message = instance.last_message();
            assert!(message.starts_with("fmi2DoStep: "), "{context}: {message}");
            assert!(message.contains(expected), "{context}: {message}");
            assert_eq!(
                instance.snapshot(),
                before,
                "{context}: the refused step moved the FMU"
            );
            assert_recovers(&instance, &reference, &context);
        }
        // Past the stop time given at setup.
        let instance = fmu.instantiate();
        unsafe {
            assert_eq!(
                (fmu.api.setup_experiment)(instance.c, fmi2False, 0.0, 0.0, fmi2True, h),
                fmi2OK
            );
        }
        assert_eq!(instance.enter_init(), fmi2OK);
        assert_eq!(instance.exit_init(), fmi2OK);
        assert_eq!(instance.do_step(0.0, h), fmi2OK);
        assert_eq!(instance.do_step(h, h), fmi2Error);
        assert!(
            instance.last_message().contains("stopTime"),
            "{}",
            instance.last_message()
        );
    }
}
