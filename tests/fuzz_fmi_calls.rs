//! Random FMI call sequences against both real FMUs, through their C ABI (a bounded proptest
//! run; failures are kept in `tests/fuzz_corpus/regressions/fuzz_fmi_calls.txt` and replayed
//! first). Any of the 30 functions that take an instance, in any order, with random value
//! references (valid or not), random values (NaN, infinities, extremes), random times, step
//! sizes and FMU states. The only acceptable outcomes are status codes, and alongside the FMU a
//! model of the standard's state machine (`fmi2::state`) must agree with every one of them:
//! a call its row does not allow returns fmi2Error "illegal call sequence", fmi2Error always
//! leads to the Error state (where only diagnostics, FMU state, Reset and Free remain), and
//! nothing ever returns Pending or Fatal. At the end, fmi2Reset gives an instance that runs.

// The standard's constants keep their C names (`fmi2OK`, …), also in patterns.
#![allow(non_upper_case_globals)]

mod fmu_support;

use std::ptr;
use std::sync::LazyLock;

use fmi2::state::{Function, State};
use fmi2::sys::*;
use fmu_support::{RawFmu, RawInstance};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use vehsim::fmi::ValueType;

/// The functions with an instance argument and a status result.
static FUNCTIONS: LazyLock<Vec<Function>> = LazyLock::new(fmu_support::instance_functions);

/// One call: which function, and the raw material for its arguments.
#[derive(Clone, Debug)]
struct Call {
    function: usize,
    /// Picks value references: an index into the FMU's references of the type, or past them
    /// (an unlisted reference). The length is the number of references passed.
    references: Vec<u32>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    /// Picks among the stored FMU states and serialized states, and among strings.
    pick: usize,
    /// Use the FMU's own time and step (a legal step) rather than `reals`.
    on_time: bool,
    /// Flip a byte of serialized state before deserializing it.
    corrupt: bool,
    /// Ignore `function` and make the life cycle's next call for the current state (setup,
    /// enter, exit, a step on time, a reset after an error), so that sequences get deep.
    guided: bool,
}

fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(0.01),
        2 => any::<f64>(),
    ]
}

fn integer() -> impl Strategy<Value = i32> {
    prop_oneof![4 => -2..6i32, 1 => Just(i32::MIN), 1 => Just(i32::MAX), 1 => any::<i32>()]
}

/// Indices into [`FUNCTIONS`], the life cycle's calls more often than the rest, so that
/// sequences get past initialization and step.
fn function() -> impl Strategy<Value = usize> {
    let mut weighted = Vec::new();
    for (index, function) in FUNCTIONS.iter().enumerate() {
        let weight = match function {
            Function::DoStep => 10,
            Function::SetupExperiment
            | Function::EnterInitializationMode
            | Function::ExitInitializationMode => 4,
            Function::Reset
            | Function::SetReal
            | Function::GetReal
            | Function::GetFMUstate
            | Function::SetFMUstate => 2,
            _ => 1,
        };
        weighted.extend(std::iter::repeat_n(index, weight));
    }
    prop::sample::select(weighted)
}

fn call() -> impl Strategy<Value = Call> {
    (
        function(),
        prop::collection::vec(0..64u32, 0..4),
        prop::collection::vec(real(), 4),
        prop::collection::vec(integer(), 4),
        any::<usize>(),
        prop::bool::weighted(0.8),
        prop::bool::weighted(0.3),
        prop::bool::weighted(0.6),
    )
        .prop_map(
            |(function, references, reals, integers, pick, on_time, corrupt, guided)| Call {
                function,
                references,
                reals,
                integers,
                pick,
                on_time,
                corrupt,
                guided,
            },
        )
}

/// Strings a Set may pass (the vehicle file among them).
const STRINGS: [&std::ffi::CStr; 4] = [
    c"",
    c"no/such/vehicle.toml",
    c"%s%n%x",
    c"\xc3\x28 not utf-8",
];

/// The instance, the model of its state, and the FMU states it has handed out.
struct Session<'a> {
    instance: RawInstance<'a>,
    state: State,
    saved: Vec<(fmi2FMUstate, State)>,
    serialized: Vec<(Vec<u8>, State)>,
    step: f64,
}

impl Session<'_> {
    fn references(&self, value_type: ValueType, picks: &[u32]) -> Vec<u32> {
        let listed = self.instance.fmu.references(value_type);
        picks
            .iter()
            .map(|&p| listed.get(p as usize).copied().unwrap_or(p * 1000 + 7))
            .collect()
    }

    /// The FMU's time if a Get is legal now, else 0.
    fn time(&self) -> f64 {
        if Function::GetReal.allowed_in(self.state) {
            let mut t = [0.0];
            self.instance.get_real(&[0], &mut t);
            t[0]
        } else {
            0.0
        }
    }

    /// Make the call; returns its status and, for a successful SetFMUstate or
    /// DeSerializeFMUstate, the machine state the FMU state holds.
    fn make(&mut self, call: &Call) -> (fmi2Status, Option<State>) {
        let function = self.function(call);
        let c = self.instance.c;
        let api = self.instance.api();
        let n = call.references.len();
        let mut reals = call.reals.clone();
        reals.resize(n.max(1), 0.0);
        let mut integers = call.integers.clone();
        integers.resize(n.max(1), 0);
        let (time, step) = if call.on_time {
            (self.time(), self.step)
        } else {
            (call.reals[0], bounded_step(call.reals[1]))
        };
        if let Some(k) = self.solver_step_index(function, &call.references) {
            reals[k] = bounded_solver_step(reals[k]);
        }
        let mut restored_state = None;
        let status = unsafe {
            match function {
                Function::SetDebugLogging => {
                    let categories = [c"logStatusError".as_ptr(), c"noSuchCategory".as_ptr()];
                    (api.set_debug_logging)(c, call.pick as i32 & 1, n.min(2), categories.as_ptr())
                }
                Function::SetupExperiment => (api.setup_experiment)(
                    c,
                    i32::from(call.corrupt),
                    call.reals[2],
                    if call.on_time { 0.0 } else { call.reals[0] },
                    i32::from(!call.on_time),
                    call.reals[1],
                ),
                Function::EnterInitializationMode => (api.enter_initialization_mode)(c),
                Function::ExitInitializationMode => (api.exit_initialization_mode)(c),
                Function::Terminate => (api.terminate)(c),
                Function::Reset => (api.reset)(c),
                Function::GetReal => {
                    let vrs = self.references(ValueType::Real, &call.references);
                    (api.get_real)(c, vrs.as_ptr(), n, reals.as_mut_ptr())
                }
                Function::GetInteger => {
                    let vrs = self.references(ValueType::Integer, &call.references);
                    (api.get_integer)(c, vrs.as_ptr(), n, integers.as_mut_ptr())
                }
                Function::GetBoolean => {
                    let vrs = self.references(ValueType::Boolean, &call.references);
                    (api.get_boolean)(c, vrs.as_ptr(), n, integers.as_mut_ptr())
                }
                Function::GetString => {
                    let vrs = self.references(ValueType::String, &call.references);
                    let mut strings: Vec<fmi2String> = vec![ptr::null(); n.max(1)];
                    (api.get_string)(c, vrs.as_ptr(), n, strings.as_mut_ptr())
                }
                Function::SetReal => {
                    let vrs = self.references(ValueType::Real, &call.references);
                    (api.set_real)(c, vrs.as_ptr(), n, reals.as_ptr())
                }
                Function::SetInteger => {
                    let vrs = self.references(ValueType::Integer, &call.references);
                    (api.set_integer)(c, vrs.as_ptr(), n, integers.as_ptr())
                }
                Function::SetBoolean => {
                    let vrs = self.references(ValueType::Boolean, &call.references);
                    (api.set_boolean)(c, vrs.as_ptr(), n, integers.as_ptr())
                }
                Function::SetString => {
                    let vrs = self.references(ValueType::String, &call.references);
                    let strings: Vec<fmi2String> = (0..n.max(1))
                        .map(|k| STRINGS[(call.pick + k) % STRINGS.len()].as_ptr())
                        .collect();
                    (api.set_string)(c, vrs.as_ptr(), n, strings.as_ptr())
                }
                Function::GetFMUstate => {
                    // Into a new state, or over one handed out before.
                    let (mut target, reused) = match self.saved.len() {
                        0 => (ptr::null_mut(), None),
                        len if call.corrupt => {
                            (self.saved[call.pick % len].0, Some(call.pick % len))
                        }
                        _ => (ptr::null_mut(), None),
                    };
                    let status = (api.get_fmu_state)(c, &mut target);
                    if status == fmi2OK {
                        match reused {
                            Some(index) => self.saved[index] = (target, self.state),
                            None => self.saved.push((target, self.state)),
                        }
                    }
                    status
                }
                Function::SetFMUstate => {
                    let (state, held) = self.pick_saved(call.pick);
                    restored_state = held;
                    (api.set_fmu_state)(c, state)
                }
                Function::FreeFMUstate => {
                    if self.saved.is_empty() {
                        let mut none: fmi2FMUstate = ptr::null_mut();
                        (api.free_fmu_state)(c, &mut none)
                    } else {
                        let index = call.pick % self.saved.len();
                        let mut state = self.saved[index].0;
                        let status = (api.free_fmu_state)(c, &mut state);
                        if status == fmi2OK {
                            assert!(state.is_null(), "fmi2FreeFMUstate left the pointer set");
                            self.saved.swap_remove(index);
                        }
                        status
                    }
                }
                Function::SerializedFMUstateSize => {
                    let (state, _) = self.pick_saved(call.pick);
                    let mut size = 0;
                    (api.serialized_fmu_state_size)(c, state, &mut size)
                }
                Function::SerializeFMUstate => {
                    let (state, held) = self.pick_saved(call.pick);
                    let mut size = 0;
                    if !state.is_null() {
                        (api.serialized_fmu_state_size)(c, state, &mut size);
                    }
                    // Sometimes a buffer too small for it.
                    let mut bytes = vec![0u8; if call.corrupt { size / 2 } else { size }];
                    let status =
                        (api.serialize_fmu_state)(c, state, bytes.as_mut_ptr().cast(), bytes.len());
                    if status == fmi2OK
                        && let Some(held) = held
                    {
                        self.serialized.push((bytes, held));
                    }
                    status
                }
                Function::DeSerializeFMUstate => {
                    let (mut bytes, held) = match self.serialized.len() {
                        0 => (call.integers.iter().map(|&i| i as u8).collect(), None),
                        len => {
                            let (bytes, held) = &self.serialized[call.pick % len];
                            (bytes.clone(), Some(*held))
                        }
                    };
                    let corrupted = call.corrupt && !bytes.is_empty();
                    if corrupted {
                        let at = call.pick % bytes.len();
                        bytes[at] ^= 0xa5;
                    }
                    let mut state: fmi2FMUstate = ptr::null_mut();
                    let status = (api.de_serialize_fmu_state)(
                        c,
                        bytes.as_ptr().cast(),
                        bytes.len(),
                        &mut state,
                    );
                    if status == fmi2OK {
                        // A flip may still decode (e.g. in a number); its machine state is
                        // then unknown, so it is freed rather than used.
                        match held {
                            Some(held) if !corrupted => self.saved.push((state, held)),
                            _ => {
                                let mut state = state;
                                assert_eq!((api.free_fmu_state)(c, &mut state), fmi2OK);
                            }
                        }
                    }
                    status
                }
                Function::GetDirectionalDerivative => {
                    let vrs = self.references(ValueType::Real, &call.references);
                    let mut out = vec![0.0; n.max(1)];
                    (api.get_directional_derivative)(
                        c,
                        vrs.as_ptr(),
                        n,
                        vrs.as_ptr(),
                        n,
                        reals.as_ptr(),
                        out.as_mut_ptr(),
                    )
                }
                Function::SetRealInputDerivatives => {
                    let vrs = self.references(ValueType::Real, &call.references);
                    (api.set_real_input_derivatives)(
                        c,
                        vrs.as_ptr(),
                        n,
                        integers.as_ptr(),
                        reals.as_ptr(),
                    )
                }
                Function::GetRealOutputDerivatives => {
                    let vrs = self.references(ValueType::Real, &call.references);
                    (api.get_real_output_derivatives)(
                        c,
                        vrs.as_ptr(),
                        n,
                        integers.as_ptr(),
                        reals.as_mut_ptr(),
                    )
                }
                Function::DoStep => (api.do_step)(c, time, step, call.pick as i32 & 1),
                Function::CancelStep => (api.cancel_step)(c),
                Function::GetStatus => {
                    let mut value = 0;
                    (api.get_status)(c, call.pick as u32 % 5, &mut value)
                }
                Function::GetRealStatus => {
                    let mut value = 0.0;
                    (api.get_real_status)(c, call.pick as u32 % 5, &mut value)
                }
                Function::GetIntegerStatus => {
                    let mut value = 0;
                    (api.get_integer_status)(c, call.pick as u32 % 5, &mut value)
                }
                Function::GetBooleanStatus => {
                    let mut value = 0;
                    (api.get_boolean_status)(c, call.pick as u32 % 5, &mut value)
                }
                Function::GetStringStatus => {
                    let mut value: fmi2String = ptr::null();
                    (api.get_string_status)(c, call.pick as u32 % 5, &mut value)
                }
                _ => unreachable!(),
            }
        };
        if function == Function::DeSerializeFMUstate {
            restored_state = None;
        }
        (status, restored_state)
    }

    /// Where `references` sets the powertrain's `solver.step`, if it does.
    fn solver_step_index(&self, function: Function, references: &[u32]) -> Option<usize> {
        if function != Function::SetReal {
            return None;
        }
        let solver_step = self.instance.fmu.description().variable("solver.step")?;
        let vrs = self.references(ValueType::Real, references);
        vrs.iter().position(|&vr| vr == solver_step.value_reference)
    }

    /// The function `call` makes in the current state.
    fn function(&self, call: &Call) -> Function {
        if !call.guided {
            return FUNCTIONS[call.function];
        }
        match self.state {
            State::Instantiated if call.pick % 2 == 0 => Function::SetupExperiment,
            State::Instantiated => Function::EnterInitializationMode,
            State::InitializationMode => Function::ExitInitializationMode,
            State::StepComplete => Function::DoStep,
            _ => Function::Reset,
        }
    }

    /// A stored FMU state (and the machine state it holds), or NULL when there is none.
    fn pick_saved(&self, pick: usize) -> (fmi2FMUstate, Option<State>) {
        match self.saved.len() {
            0 => (ptr::null_mut(), None),
            len => {
                let (state, held) = self.saved[pick % len];
                (state, Some(held))
            }
        }
    }
}

/// Known hang, reported, kept out of the sequences until the plant bounds its substeps: the
/// powertrain integrates a step in `h / solver.step` substeps, so a positive step of 1e300 s,
/// or a `solver.step` of 1e-300 s, makes one doStep run practically forever. Steps the layer
/// refuses before the model runs (zero, negative, non-finite) are passed as they are.
fn bounded_step(step: f64) -> f64 {
    if step.is_finite() && step > 10.0 {
        10.0
    } else {
        step
    }
}

/// See [`bounded_step`]: a `solver.step` in (0, 1e-6) becomes 1e-6.
fn bounded_solver_step(value: f64) -> f64 {
    if value > 0.0 && value < 1e-6 {
        1e-6
    } else {
        value
    }
}

/// The model's state after an allowed call that returned `status`.
fn next_state(
    function: Function,
    before: State,
    status: fmi2Status,
    restored: Option<State>,
) -> State {
    match status {
        fmi2Error => State::Error,
        fmi2Discard if function == Function::DoStep => State::StepFailed,
        fmi2Discard => before,
        _ => match function {
            Function::EnterInitializationMode => State::InitializationMode,
            Function::ExitInitializationMode | Function::DoStep => State::StepComplete,
            Function::Terminate => State::Terminated,
            Function::Reset => State::Instantiated,
            Function::SetFMUstate => restored.expect("a NULL FMU state was accepted"),
            _ => before,
        },
    }
}

fn run_sequence(fmu: &RawFmu, calls: &[Call]) -> Result<(), TestCaseError> {
    let step = fmu
        .description()
        .default_experiment
        .as_ref()
        .and_then(|e| e.step_size)
        .unwrap_or(0.01);
    let mut session = Session {
        instance: fmu.instantiate(),
        state: State::Instantiated,
        saved: Vec::new(),
        serialized: Vec::new(),
        step,
    };
    for (k, call) in calls.iter().enumerate() {
        let function = session.function(call);
        let before = session.state;
        session.instance.clear_log();
        let (status, restored) = session.make(call);
        let context = || {
            format!(
                "{}: call {k}, {} in {before:?}: status {status}, log {:?}",
                fmu.name,
                function.name(),
                session.instance.entries()
            )
        };
        prop_assert!(
            matches!(status, fmi2OK | fmi2Warning | fmi2Discard | fmi2Error),
            "{}",
            context()
        );
        if !function.allowed_in(before) {
            prop_assert_eq!(status, fmi2Error, "{}", context());
            prop_assert!(
                session
                    .instance
                    .last_message()
                    .contains("illegal call sequence"),
                "{}",
                context()
            );
            session.state = State::Error;
        } else {
            if status == fmi2Error {
                // Every refusal says why.
                prop_assert!(!session.instance.last_message().is_empty(), "{}", context());
            }
            session.state = next_state(function, before, status, restored);
        }
    }
    // Whatever happened: the FMU states can be freed, and Reset gives a working instance.
    let instance = &session.instance;
    for (state, _) in session.saved.drain(..) {
        instance.free_state(state);
    }
    prop_assert_eq!(instance.reset(), fmi2OK, "{:?}", instance.entries());
    prop_assert_eq!(instance.setup(0.0), fmi2OK);
    prop_assert_eq!(instance.enter_init(), fmi2OK);
    prop_assert_eq!(instance.exit_init(), fmi2OK, "{:?}", instance.entries());
    prop_assert_eq!(
        instance.do_step(0.0, step),
        fmi2OK,
        "{:?}",
        instance.entries()
    );
    Ok(())
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/fuzz_corpus/regressions/fuzz_fmi_calls.txt",
        ))),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn random_call_sequences_on_the_powertrain(calls in prop::collection::vec(call(), 1..64)) {
        thread_local!(static FMU: RawFmu = RawFmu::open("powertrain"));
        FMU.with(|fmu| run_sequence(fmu, &calls))?;
    }

    #[test]
    fn random_call_sequences_on_the_driver(calls in prop::collection::vec(call(), 1..64)) {
        thread_local!(static FMU: RawFmu = RawFmu::open("driver"));
        FMU.with(|fmu| run_sequence(fmu, &calls))?;
    }
}
