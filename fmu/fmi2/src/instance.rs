//! One FMU instance: the model, the variable store, the state of the state machine, the time,
//! the logger. Every fmi2 function's logic is a method here, working on Rust slices and values;
//! `export.rs` turns C pointers into those and reports the outcome.

use std::any::Any;
use std::ffi::CString;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::description::{causality_name, variability_name};
use crate::logging::{Category, LOG_ALL, Logger};
use crate::model::{Failure, Model, Store};
use crate::state::{State, States};
use crate::sys::{
    fmi2Boolean, fmi2Discard, fmi2DoStepStatus, fmi2Error, fmi2Fatal, fmi2LastSuccessfulTime,
    fmi2OK, fmi2Status, fmi2StatusKind, fmi2Terminated,
};
use crate::variables::{Causality, Kind, Variability, Variable};

/// Why a call did not simply succeed: the status it returns and the message logged with it
/// (prefixed with the function's name when reported).
#[derive(Debug)]
pub(crate) struct Problem {
    pub(crate) status: fmi2Status,
    pub(crate) message: String,
}

impl Problem {
    pub(crate) fn discard(message: impl Into<String>) -> Problem {
        Problem {
            status: fmi2Discard,
            message: message.into(),
        }
    }
    pub(crate) fn error(message: impl Into<String>) -> Problem {
        Problem {
            status: fmi2Error,
            message: message.into(),
        }
    }
    pub(crate) fn fatal(message: impl Into<String>) -> Problem {
        Problem {
            status: fmi2Fatal,
            message: message.into(),
        }
    }
}

/// Communication points as `start + steps * step` with an integer count: time never
/// accumulates rounding errors, whatever the number of steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Clock {
    pub(crate) start: f64,
    pub(crate) step: f64,
    pub(crate) steps: u64,
}

impl Clock {
    fn at(start: f64) -> Clock {
        Clock {
            start,
            step: 0.0,
            steps: 0,
        }
    }

    pub(crate) fn time(&self) -> f64 {
        self.start + self.steps as f64 * self.step
    }
}

/// An FMU state (fmi2GetFMUstate): plain data, so a clone is a snapshot and serde serializes
/// it.
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct Snapshot<M> {
    model: M,
    store: Store,
    state: State,
    clock: Clock,
    stop_time: Option<f64>,
    needs_initialize: bool,
    last_step_status: fmi2Status,
}

/// Header of a serialized FMU state: magic (8 bytes), format version (u16), hash of the GUID
/// (8), length of the data that follow (u64), checksum of those data (8: the first bytes of
/// their SHA-256), all little-endian. The data are the postcard encoding of the snapshot.
const SNAPSHOT_MAGIC: [u8; 8] = *b"fmi2rsFS";
const SNAPSHOT_FORMAT: u16 = 2;
const SNAPSHOT_HEADER_LEN: usize = 8 + 2 + 8 + 8 + 8;
/// Where the data of a serialized state begin (its checksum is the 8 bytes before).
pub const STATE_HEADER_LEN: usize = SNAPSHOT_HEADER_LEN;
const SNAPSHOT_LENGTH_AT: usize = 18;
const SNAPSHOT_CHECKSUM_AT: usize = 26;

/// The checksum of a serialized state's data: the first 8 bytes of their SHA-256. Any change
/// of the bytes is refused with it, also one that still decodes.
pub fn state_checksum(data: &[u8]) -> [u8; 8] {
    let digest = Sha256::digest(data);
    let mut checksum = [0; 8];
    checksum.copy_from_slice(&digest[..8]);
    checksum
}

pub(crate) struct Instance<M> {
    pub(crate) logger: Logger,
    pub(crate) state: State,
    model: M,
    store: Store,
    clock: Clock,
    stop_time: Option<f64>,
    /// A parameter or input was set (or initialization mode entered) since `Model::initialize`
    /// last ran.
    needs_initialize: bool,
    last_step_status: fmi2Status,
    resource_dir: Option<PathBuf>,
    guid_hash: [u8; 8],
    /// What the last fmi2GetString returned; the pointers stay valid until the next call.
    strings: Vec<CString>,
    /// One entry per variable, by value reference: what a Set checks.
    access: Box<[Access]>,
    /// The kind of each variable, by value reference: what a Get checks (kept apart from
    /// `access` so that the table a Get scans is a few cache lines).
    kinds: Box<[Kind]>,
    /// Value references of the Real outputs and locals, as runs of consecutive references: what
    /// the model computes, checked to be finite after initialization and after every step.
    computed_reals: Box<[Range<usize>]>,
    /// `deferred[vr]`: the variable is one of [`Model::deferred_outputs`].
    deferred: Box<[bool]>,
    /// The deferred outputs are those of an earlier time: the last step left them to
    /// [`Model::write_deferred_outputs`].
    outputs_pending: bool,
}

/// Whether every value is finite, without a branch a value (the check runs after every step):
/// `v * 0` is 0 for a finite `v` and NaN otherwise, summed in four lanes the compiler keeps in
/// vector registers.
fn all_finite(values: &[f64]) -> bool {
    let mut lanes = [0.0_f64; 4];
    let chunks = values.chunks_exact(4);
    let mut sum: f64 = chunks.remainder().iter().map(|v| v * 0.0).sum();
    for chunk in chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane += v * 0.0;
        }
    }
    sum += lanes.iter().sum::<f64>();
    sum == 0.0
}

/// Consecutive runs of `references` (in order): `[3, 4, 5, 9]` gives `3..6` and `9..10`.
fn runs(references: impl Iterator<Item = usize>) -> Box<[Range<usize>]> {
    let mut runs: Vec<Range<usize>> = Vec::new();
    for reference in references {
        match runs.last_mut() {
            Some(run) if run.end == reference => run.end += 1,
            _ => runs.push(reference..reference + 1),
        }
    }
    runs.into_boxed_slice()
}

impl<M: Model> Instance<M> {
    pub(crate) fn new(
        logger: Logger,
        resource_dir: Option<PathBuf>,
        guid: &str,
    ) -> Result<Instance<M>, Problem> {
        let model = run_model("instantiate", || M::instantiate(resource_dir.as_deref()))?
            .map_err(|message| Problem::error(format!("the model cannot be created: {message}")))?;
        let info = M::info();
        let mut instance = Instance {
            logger,
            state: State::Instantiated,
            model,
            store: Store::from_start_values(info),
            clock: Clock::at(info.default_experiment.start_time),
            stop_time: None,
            needs_initialize: true,
            last_step_status: fmi2OK,
            resource_dir,
            guid_hash: guid_hash(guid),
            strings: Vec::new(),
            access: info.variables.iter().map(Access::of).collect(),
            kinds: info.variables.iter().map(|v| v.kind).collect(),
            computed_reals: runs(
                info.variables
                    .iter()
                    .filter(|v| {
                        v.kind == Kind::Real
                            && matches!(v.causality, Causality::Output | Causality::Local)
                    })
                    .map(|v| v.value_reference as usize),
            ),
            deferred: {
                let mut deferred = vec![false; info.variables.len()].into_boxed_slice();
                for &vr in M::deferred_outputs() {
                    if let Some(slot) = deferred.get_mut(vr as usize) {
                        *slot = true;
                    }
                }
                deferred
            },
            outputs_pending: false,
        };
        instance.store.real[0] = instance.clock.time();
        Ok(instance)
    }

    /// Logs `problem` (Error and Fatal always, others if their category is on) and moves the
    /// instance to Error or Fatal for those statuses: the one place of status escalation.
    pub(crate) fn report(&mut self, function_name: &str, problem: Problem) -> fmi2Status {
        self.logger.log(
            problem.status,
            &format!("{function_name}: {}", problem.message),
        );
        match problem.status {
            fmi2Error if self.state != State::Fatal => self.state = State::Error,
            fmi2Fatal => self.state = State::Fatal,
            _ => {}
        }
        problem.status
    }

    // --- logging -----------------------------------------------------------------------------

    pub(crate) fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: &[&std::ffi::CStr],
    ) -> Result<(), Problem> {
        if categories.is_empty() {
            self.logger.enable_all(logging_on);
            return Ok(());
        }
        let mut chosen = Vec::with_capacity(categories.len());
        for name in categories {
            if *name == LOG_ALL {
                chosen.extend(Category::ALL);
            } else if let Some(category) = Category::from_name(name) {
                chosen.push(category);
            } else {
                let known: Vec<String> = Category::ALL
                    .iter()
                    .map(|c| c.name().to_string_lossy().into_owned())
                    .chain([LOG_ALL.to_string_lossy().into_owned()])
                    .collect();
                return Err(Problem::error(format!(
                    "unknown log category {name:?}; the categories are {}",
                    known.join(", ")
                )));
            }
        }
        for category in chosen {
            self.logger.enable(category, logging_on);
        }
        Ok(())
    }

    // --- life cycle --------------------------------------------------------------------------

    pub(crate) fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), Problem> {
        if !start_time.is_finite() {
            return Err(Problem::error(format!(
                "startTime {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return Err(Problem::error(format!(
                "stopTime {stop} must be finite and not before startTime {start_time}"
            )));
        }
        self.clock = Clock::at(start_time);
        self.stop_time = stop_time;
        self.store.real[0] = start_time;
        self.needs_initialize = true;
        Ok(())
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Result<(), Problem> {
        self.state = State::InitializationMode;
        self.needs_initialize = true;
        Ok(())
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Result<(), Problem> {
        if self.needs_initialize {
            self.initialize()?;
        }
        self.state = State::StepComplete;
        self.last_step_status = fmi2OK;
        Ok(())
    }

    pub(crate) fn terminate(&mut self) -> Result<(), Problem> {
        self.state = State::Terminated;
        Ok(())
    }

    /// Back to Instantiated with a fresh model and the start values, as after fmi2Instantiate.
    pub(crate) fn reset(&mut self) -> Result<(), Problem> {
        let resource_dir = self.resource_dir.as_deref();
        self.model = run_model("instantiate", || M::instantiate(resource_dir))?
            .map_err(|message| Problem::error(format!("the model cannot be created: {message}")))?;
        let info = M::info();
        self.store = Store::from_start_values(info);
        self.clock = Clock::at(info.default_experiment.start_time);
        self.store.real[0] = self.clock.time();
        self.stop_time = None;
        self.needs_initialize = true;
        self.last_step_status = fmi2OK;
        self.outputs_pending = false;
        self.strings.clear();
        self.state = State::Instantiated;
        Ok(())
    }

    /// Runs `Model::initialize` at the start time; the model's outputs are then valid.
    fn initialize(&mut self) -> Result<(), Problem> {
        let start_time = self.clock.start;
        self.store.real[0] = start_time;
        let (model, store, logger) = (&mut self.model, &mut self.store, &self.logger);
        let result = run_model("initialize", || model.initialize(store, start_time, logger))?;
        self.store.real[0] = start_time;
        result.map_err(|message| Problem::error(format!("initialization failed: {message}")))?;
        // Initialization writes every output.
        self.outputs_pending = false;
        if let Some(what) = self.non_finite_output() {
            return Err(Problem::error(format!(
                "initialization failed: the model computed {what}"
            )));
        }
        self.needs_initialize = false;
        Ok(())
    }

    // --- get ---------------------------------------------------------------------------------

    /// Outputs read in initialization mode are the model's: initialize first if anything
    /// changed since it last ran.
    fn refresh_before_get(&mut self) -> Result<(), Problem> {
        if self.state == State::InitializationMode && self.needs_initialize {
            self.initialize()?;
        }
        Ok(())
    }

    /// Before a Get of `vrs`: the deferred outputs written if one of them is asked for.
    #[inline(always)]
    fn refresh_outputs(&mut self, vrs: &[u32]) -> Result<(), Problem> {
        if self.outputs_pending
            && vrs
                .iter()
                .any(|vr| self.deferred.get(*vr as usize).copied().unwrap_or(false))
        {
            self.write_deferred_outputs()?;
        }
        Ok(())
    }

    /// Writes the deferred outputs of the last step ([`Model::write_deferred_outputs`]) and
    /// checks what the model computes, as after a step.
    #[cold]
    pub(crate) fn write_deferred_outputs(&mut self) -> Result<(), Problem> {
        if !self.outputs_pending {
            return Ok(());
        }
        self.outputs_pending = false;
        let (model, store) = (&mut self.model, &mut self.store);
        run_model("write_deferred_outputs", || {
            model.write_deferred_outputs(store)
        })?;
        if let Some(what) = self.non_finite_output() {
            self.last_step_status = fmi2Error;
            return Err(Problem::error(format!(
                "the step to {} computed {what}: the inputs or parameters are beyond what the \
                 model can handle",
                self.clock.time()
            )));
        }
        Ok(())
    }

    /// Why `vrs` cannot all be read as `kind`: the first one that is not a variable of that
    /// kind. Only called once the fast check of a Get has failed.
    #[cold]
    #[inline(never)]
    fn unreadable(&self, vrs: &[u32], kind: Kind) -> Problem {
        vrs.iter()
            .find_map(|vr| variable::<M>(*vr, kind).err())
            .unwrap_or_else(|| Problem::error(format!("value references {vrs:?} refused")))
    }

    /// Copies `from[vr]` for each of `vrs` into `values`, converted by `convert`, after checking
    /// that every `vr` is a variable of `kind`. One bounds check and one kind comparison per
    /// value; the refusal is worked out only when one failed (the values are then undefined,
    /// as the standard allows for a Get that returns fmi2Error).
    #[inline(always)]
    fn copy_out<T: Copy, U>(
        &self,
        kind: Kind,
        from: &[T],
        vrs: &[u32],
        values: &mut [U],
        convert: impl Fn(T) -> U,
    ) -> Result<(), Problem> {
        let kinds = &self.kinds[..];
        // The store has one slot per variable (`Store::fits`); this makes it visible to the
        // compiler, so that `slot < count` covers both indexings below.
        let Some(from) = from.get(..kinds.len()) else {
            return Err(Problem::fatal("the variable store does not fit the table"));
        };
        let mut refused = false;
        for (vr, value) in vrs.iter().zip(values) {
            let slot = *vr as usize;
            if slot < kinds.len() {
                refused |= kinds[slot] != kind;
                *value = convert(from[slot]);
            } else {
                refused = true;
            }
        }
        if refused {
            return Err(self.unreadable(vrs, kind));
        }
        Ok(())
    }

    #[inline(always)]
    pub(crate) fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Problem> {
        self.refresh_before_get()?;
        self.refresh_outputs(vrs)?;
        self.copy_out(Kind::Real, &self.store.real, vrs, values, |v| v)
    }

    #[inline(always)]
    pub(crate) fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Problem> {
        self.refresh_before_get()?;
        self.refresh_outputs(vrs)?;
        self.copy_out(Kind::Integer, &self.store.integer, vrs, values, |v| v)
    }

    #[inline(always)]
    pub(crate) fn get_boolean(
        &mut self,
        vrs: &[u32],
        values: &mut [fmi2Boolean],
    ) -> Result<(), Problem> {
        self.refresh_before_get()?;
        self.refresh_outputs(vrs)?;
        self.copy_out(
            Kind::Boolean,
            &self.store.boolean,
            vrs,
            values,
            fmi2Boolean::from,
        )
    }

    /// The strings of `vrs`, kept in the instance until the next fmi2GetString.
    pub(crate) fn get_string(&mut self, vrs: &[u32]) -> Result<&[CString], Problem> {
        self.refresh_before_get()?;
        self.refresh_outputs(vrs)?;
        self.strings.clear();
        for vr in vrs {
            let slot = self.readable(*vr, Kind::String)?;
            // A C string cannot hold NUL; the model's text is cut at none, the NULs are dropped.
            let text = self.store.string[slot].replace('\0', "");
            self.strings.push(CString::new(text).unwrap_or_default());
        }
        Ok(&self.strings)
    }

    /// The store slot of `vr` if it is a variable of `kind`.
    fn readable(&self, vr: u32, kind: Kind) -> Result<usize, Problem> {
        match self.kinds.get(vr as usize) {
            Some(found) if *found == kind => Ok(vr as usize),
            _ => Err(self.unreadable(&[vr], kind)),
        }
    }

    // --- set ---------------------------------------------------------------------------------
    // Each Set checks the whole batch first and writes only if every element is accepted.

    /// Whether every element of a Set passes [`Self::accepts`]; `number` gives the value as
    /// f64 for the range check (Real and Integer; 0 for the other kinds). The checks of one
    /// element are combined without branches, the loop only accumulates.
    #[inline(always)]
    fn accepts_all<T: Copy>(
        &self,
        kind: Kind,
        vrs: &[u32],
        values: &[T],
        number: impl Fn(T) -> f64,
    ) -> bool {
        let bit = Access::bit(kind, self.state);
        let access = &self.access[..];
        let mut accepted = true;
        for (vr, value) in vrs.iter().zip(values) {
            accepted &= match access.get(*vr as usize) {
                Some(access) => access.accepts(bit, number(*value)),
                None => false,
            };
        }
        accepted
    }

    /// Writes an accepted batch: each value into its slot with `write`, the slot marked as
    /// assigned.
    #[inline(always)]
    fn store_all<T: Copy, U>(
        &mut self,
        slots_of: impl FnOnce(&mut Store) -> (&mut Vec<U>, &mut Vec<bool>),
        vrs: &[u32],
        values: &[T],
        write: impl Fn(&mut U, T),
    ) {
        let count = self.access.len();
        if matches!(self.state, State::Instantiated | State::InitializationMode) {
            self.needs_initialize = true;
        }
        let (slots, assigned) = slots_of(&mut self.store);
        // Both have one slot per variable (`Store::fits`), which the accepted value
        // references are below.
        let (Some(slots), Some(assigned)) = (slots.get_mut(..count), assigned.get_mut(..count))
        else {
            return;
        };
        for (vr, value) in vrs.iter().zip(values) {
            let slot = *vr as usize;
            if slot < count {
                write(&mut slots[slot], *value);
                assigned[slot] = true;
            }
        }
    }

    #[inline(always)]
    pub(crate) fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Problem> {
        if !self.accepts_all(Kind::Real, vrs, values, |v| v) {
            return Err(self.first_refusal(vrs, values, Kind::Real, |v| v));
        }
        self.store_all(
            |store| (&mut store.real, &mut store.assigned),
            vrs,
            values,
            |slot, v| *slot = v,
        );
        Ok(())
    }

    #[inline(always)]
    pub(crate) fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Problem> {
        if !self.accepts_all(Kind::Integer, vrs, values, f64::from) {
            return Err(self.first_refusal(vrs, values, Kind::Integer, f64::from));
        }
        self.store_all(
            |store| (&mut store.integer, &mut store.assigned),
            vrs,
            values,
            |slot, v| *slot = v,
        );
        Ok(())
    }

    /// Only fmi2True (1) and fmi2False (0) are accepted: any other value usually means an
    /// uninitialised or mistyped buffer, so it is refused rather than read as true.
    #[inline(always)]
    pub(crate) fn set_boolean(
        &mut self,
        vrs: &[u32],
        values: &[fmi2Boolean],
    ) -> Result<(), Problem> {
        // 0 and 1 pass the range check of `Access::accepts` (Booleans have [0, 1]), anything
        // else fails it and is explained below.
        let number = |v: fmi2Boolean| f64::from(v);
        if !self.accepts_all(Kind::Boolean, vrs, values, number) {
            for (vr, value) in vrs.iter().zip(values) {
                if !self.accepts(*vr, Kind::Boolean, 0.0) {
                    return Err(self.refusal(*vr, Kind::Boolean, 0.0, value));
                }
                if !matches!(*value, 0 | 1) {
                    let variable = variable::<M>(*vr, Kind::Boolean)?;
                    return Err(refused(
                        variable,
                        value,
                        "not fmi2True (1) or fmi2False (0)",
                    ));
                }
            }
            return Err(Problem::error("the values were refused"));
        }
        self.store_all(
            |store| (&mut store.boolean, &mut store.assigned),
            vrs,
            values,
            |slot, v| *slot = v == 1,
        );
        Ok(())
    }

    /// The refusal of the first element [`Self::accepts`] refuses, explained.
    #[cold]
    #[inline(never)]
    fn first_refusal<T: Copy>(
        &self,
        vrs: &[u32],
        values: &[T],
        kind: Kind,
        number: impl Fn(T) -> f64,
    ) -> Problem {
        for (vr, value) in vrs.iter().zip(values) {
            if !self.accepts(*vr, kind, number(*value)) {
                let shown = compact(number(*value));
                return self.refusal(*vr, kind, number(*value), &shown);
            }
        }
        Problem::error("the values were refused")
    }

    /// `values` are already checked for NULL and decoded (export.rs); copied into the store.
    pub(crate) fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), Problem> {
        for vr in vrs {
            self.settable(*vr, Kind::String)?;
        }
        // Into the existing strings: no allocation unless a value is longer than the last.
        self.store_all(
            |store| (&mut store.string, &mut store.assigned),
            vrs,
            values,
            |slot, value| {
                slot.clear();
                slot.push_str(value);
            },
        );
        Ok(())
    }

    /// The variable `vr`, if it is of `kind` and [`settable_states`] has the current state;
    /// otherwise the refusal, saying why.
    pub(crate) fn settable(&self, vr: u32, kind: Kind) -> Result<&'static Variable, Problem> {
        let variable = variable::<M>(vr, kind)?;
        if settable_states(variable).contains(self.state) {
            return Ok(variable);
        }
        let reason = match (variable.causality, variable.variability) {
            (Causality::Independent, _) => {
                "is the independent variable: time advances only by fmi2DoStep"
            }
            (Causality::Output | Causality::Local | Causality::CalculatedParameter, _) => {
                "is computed by the model and cannot be set"
            }
            (_, Variability::Constant) => "is a constant",
            (Causality::Parameter, Variability::Fixed) => {
                "is a fixed parameter: it can be set only before fmi2ExitInitializationMode"
            }
            _ => "cannot be set in this state",
        };
        Err(Problem::error(format!(
            "`{}` (value reference {vr}, {} {}) {reason} (the instance is in {:?})",
            variable.name,
            variability_name(variable.variability),
            causality_name(variable.causality),
            self.state
        )))
    }

    /// The fast check of every element of a Set: `vr` is a variable of `kind`, settable now,
    /// and `value` (Real or Integer as f64; anything in range for the other kinds) within its
    /// bounds.
    fn accepts(&self, vr: u32, kind: Kind, value: f64) -> bool {
        self.access
            .get(vr as usize)
            .is_some_and(|access| access.accepts(Access::bit(kind, self.state), value))
    }

    /// Why [`Self::accepts`] refused: the detailed checks, in the order a reader expects.
    #[cold]
    fn refusal(&self, vr: u32, kind: Kind, value: f64, shown: &dyn std::fmt::Display) -> Problem {
        let variable = match self.settable(vr, kind) {
            Ok(variable) => variable,
            Err(problem) => return problem,
        };
        if !value.is_finite() {
            return refused(variable, shown, "not a finite number");
        }
        match check_range(variable, value, shown) {
            Err(problem) => problem,
            Ok(()) => refused(variable, shown, "not accepted"),
        }
    }

    // --- step --------------------------------------------------------------------------------

    pub(crate) fn do_step(
        &mut self,
        communication_point: f64,
        step_size: f64,
    ) -> Result<(), Problem> {
        if !(step_size.is_finite() && step_size > 0.0) {
            return Err(Problem::error(format!(
                "communicationStepSize {step_size} must be finite and > 0"
            )));
        }
        let now = self.clock.time();
        // Masters that accumulate time drift by rounding errors; allow for those, not for a
        // skipped or repeated step.
        let tolerance = 1e-9 * now.abs().max(1.0) + 1e-6 * step_size;
        // Written so that a NaN communication point is refused too.
        let on_time = (communication_point - now).abs() <= tolerance;
        if !on_time {
            return Err(Problem::error(format!(
                "currentCommunicationPoint {communication_point} is not the FMU's time {now}: \
                 each step must start where the previous one ended"
            )));
        }
        if step_size != self.clock.step {
            // A new step size: count steps from here.
            self.clock = Clock {
                start: now,
                step: step_size,
                steps: 0,
            };
        }
        let end = Clock {
            steps: self.clock.steps + 1,
            ..self.clock
        }
        .time();
        if let Some(stop) = self.stop_time
            && end > stop + tolerance
        {
            return Err(Problem::error(format!(
                "the step from {now} to {end} goes past the stopTime {stop} of fmi2SetupExperiment"
            )));
        }
        let (model, store, logger) = (&mut self.model, &mut self.store, &self.logger);
        let outcome = run_model("do_step", || model.do_step(store, now, step_size, logger));
        let outcome = match outcome {
            Ok(outcome) => outcome,
            Err(problem) => {
                self.last_step_status = fmi2Error;
                self.store.real[0] = now;
                return Err(problem);
            }
        };
        match outcome {
            Ok(()) => {
                if let Some(what) = self.non_finite_output() {
                    self.last_step_status = fmi2Error;
                    self.store.real[0] = now;
                    return Err(Problem::error(format!(
                        "the step from {now} to {end} computed {what}: the inputs or parameters \
                         are beyond what the model can handle"
                    )));
                }
                self.clock.steps += 1;
                self.store.real[0] = end;
                self.last_step_status = fmi2OK;
                self.outputs_pending = !M::deferred_outputs().is_empty();
                Ok(())
            }
            Err(failure) => {
                self.store.real[0] = now;
                match failure {
                    Failure::Discard(message) => {
                        self.state = State::StepFailed;
                        self.last_step_status = fmi2Discard;
                        Err(Problem::discard(format!(
                            "the step from {now} was not taken: {message}"
                        )))
                    }
                    Failure::Error(message) => {
                        self.last_step_status = fmi2Error;
                        Err(Problem::error(message))
                    }
                    Failure::Fatal(message) => {
                        self.last_step_status = fmi2Fatal;
                        Err(Problem::fatal(message))
                    }
                }
            }
        }
    }

    /// The first computed Real that is not finite, named with its value (`None`: all finite).
    /// One comparison per output on the normal path.
    fn non_finite_output(&self) -> Option<String> {
        let real = &self.store.real;
        let all_finite = self
            .computed_reals
            .iter()
            .all(|run| real.get(run.clone()).is_some_and(all_finite));
        if all_finite {
            return None;
        }
        self.computed_reals
            .iter()
            .flat_map(Clone::clone)
            .find_map(|vr| {
                let value = real.get(vr).copied().unwrap_or(f64::NAN);
                (!value.is_finite()).then(|| {
                    format!(
                        "`{}` (value reference {vr}) = {value}",
                        M::info().variables[vr].name
                    )
                })
            })
    }

    // --- status ------------------------------------------------------------------------------

    /// fmi2DoStepStatus: the status of the last fmi2DoStep.
    pub(crate) fn status(&self, kind: fmi2StatusKind) -> Result<fmi2Status, Problem> {
        match kind {
            fmi2DoStepStatus => Ok(self.last_step_status),
            _ => Err(unavailable(kind, "fmi2GetStatus", "fmi2DoStepStatus")),
        }
    }

    /// fmi2LastSuccessfulTime: the end of the last completed step (after a discarded step,
    /// its start).
    pub(crate) fn real_status(&self, kind: fmi2StatusKind) -> Result<f64, Problem> {
        match kind {
            fmi2LastSuccessfulTime => Ok(self.clock.time()),
            _ => Err(unavailable(
                kind,
                "fmi2GetRealStatus",
                "fmi2LastSuccessfulTime",
            )),
        }
    }

    /// fmi2Terminated: true once the slave cannot go on without a roll back (a discarded step:
    /// fmi2DoStep is not allowed in StepFailed) or after fmi2Terminate.
    pub(crate) fn boolean_status(&self, kind: fmi2StatusKind) -> Result<bool, Problem> {
        match kind {
            fmi2Terminated => Ok(matches!(self.state, State::StepFailed | State::Terminated)),
            _ => Err(unavailable(kind, "fmi2GetBooleanStatus", "fmi2Terminated")),
        }
    }

    // --- FMU state ---------------------------------------------------------------------------

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            store: self.store.clone(),
            state: self.state,
            clock: self.clock,
            stop_time: self.stop_time,
            needs_initialize: self.needs_initialize,
            last_step_status: self.last_step_status,
        }
    }

    pub(crate) fn restore(&mut self, snapshot: &Snapshot<M>) {
        self.model = snapshot.model.clone();
        self.store.clone_from(&snapshot.store);
        // A snapshot is taken with every output written.
        self.outputs_pending = false;
        self.state = snapshot.state;
        self.clock = snapshot.clock;
        self.stop_time = snapshot.stop_time;
        self.needs_initialize = snapshot.needs_initialize;
        self.last_step_status = snapshot.last_step_status;
    }

    pub(crate) fn serialize(&self, snapshot: &Snapshot<M>) -> Result<Vec<u8>, Problem> {
        let mut bytes = Vec::with_capacity(SNAPSHOT_HEADER_LEN + 1024);
        bytes.extend_from_slice(&SNAPSHOT_MAGIC);
        bytes.extend_from_slice(&SNAPSHOT_FORMAT.to_le_bytes());
        bytes.extend_from_slice(&self.guid_hash);
        bytes.resize(SNAPSHOT_HEADER_LEN, 0);
        postcard::to_io(snapshot, &mut bytes).map_err(|error| {
            Problem::error(format!("the FMU state cannot be serialized: {error}"))
        })?;
        let length = (bytes.len() - SNAPSHOT_HEADER_LEN) as u64;
        let checksum = state_checksum(&bytes[SNAPSHOT_HEADER_LEN..]);
        bytes[SNAPSHOT_LENGTH_AT..SNAPSHOT_CHECKSUM_AT].copy_from_slice(&length.to_le_bytes());
        bytes[SNAPSHOT_CHECKSUM_AT..SNAPSHOT_HEADER_LEN].copy_from_slice(&checksum);
        Ok(bytes)
    }

    /// Refuses bytes that are not an intact state of this model and table (magic, format,
    /// GUID, length, checksum), and a state that initialization would refuse: a parameter or
    /// input outside what fmi2Set* accepts, a clock that is not finite, or
    /// what the model's own check ([`Model::check_restored`]) finds.
    pub(crate) fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, Problem> {
        let refuse = |why: &str| Problem::error(format!("not an FMU state of this model: {why}"));
        if bytes.len() < 10 || bytes[..8] != SNAPSHOT_MAGIC {
            return Err(refuse("it lacks the header of a serialized state"));
        }
        let format = u16::from_le_bytes([bytes[8], bytes[9]]);
        if format != SNAPSHOT_FORMAT {
            return Err(refuse(&format!(
                "format version {format}, this FMU reads {SNAPSHOT_FORMAT}"
            )));
        }
        if bytes.len() < SNAPSHOT_HEADER_LEN {
            return Err(refuse("it lacks the header of a serialized state"));
        }
        if bytes[10..SNAPSHOT_LENGTH_AT] != self.guid_hash {
            return Err(refuse("it was saved by an FMU with another GUID"));
        }
        let mut length = [0; 8];
        length.copy_from_slice(&bytes[SNAPSHOT_LENGTH_AT..SNAPSHOT_CHECKSUM_AT]);
        let length = u64::from_le_bytes(length);
        let data = &bytes[SNAPSHOT_HEADER_LEN..];
        if length != data.len() as u64 {
            return Err(refuse(&format!(
                "its header gives {length} bytes of data, {} follow (truncated or padded)",
                data.len()
            )));
        }
        if bytes[SNAPSHOT_CHECKSUM_AT..SNAPSHOT_HEADER_LEN] != state_checksum(data) {
            return Err(refuse("its checksum does not match its data (corrupted)"));
        }
        let snapshot: Snapshot<M> = match postcard::take_from_bytes(data) {
            Ok((snapshot, [])) => snapshot,
            Ok(_) => return Err(refuse("bytes are left over after its data")),
            Err(error) => return Err(refuse(&format!("its data do not decode ({error})"))),
        };
        if !snapshot.store.fits(M::info()) || snapshot.state == State::StartAndEnd {
            return Err(refuse("its variables do not match the table"));
        }
        self.check_restored(&snapshot)
            .map_err(|why| Problem::error(format!("the FMU state is refused: {why}")))?;
        Ok(snapshot)
    }

    /// What initialization would refuse in a decoded state; see [`Self::deserialize`].
    fn check_restored(&self, snapshot: &Snapshot<M>) -> Result<(), String> {
        let clock = &snapshot.clock;
        let clock_ok = clock.start.is_finite()
            && clock.step.is_finite()
            && clock.step >= 0.0
            && clock.time().is_finite()
            && snapshot.stop_time.is_none_or(f64::is_finite);
        if !clock_ok {
            return Err("its time or stop time is not finite".to_owned());
        }
        let store = &snapshot.store;
        for (slot, (variable, access)) in
            M::info().variables.iter().zip(&self.access[..]).enumerate()
        {
            let value = match variable.kind {
                Kind::Real => store.real[slot],
                Kind::Integer => f64::from(store.integer[slot]),
                Kind::Boolean | Kind::String => continue,
            };
            // The bounds are finite: NaN and the infinities fail them too.
            if access.settable != 0 && !(access.min <= value && value <= access.max) {
                return Err(format!(
                    "`{}` = {value} is outside [{}, {}], which fmi2Set* would refuse",
                    variable.name, access.min, access.max
                ));
            }
        }
        run_model("check a restored state", || {
            snapshot.model.check_restored(store)
        })
        .map_err(|problem| problem.message)?
    }
}

/// Where the standard lets a variable be set (FMI 2.0, section 4.2.4): fixed parameters
/// before the end of initialization, tunable parameters and inputs also between steps; never
/// `time`, outputs, locals, calculated parameters or constants.
pub(crate) const fn settable_states(variable: &Variable) -> States {
    use State::{InitializationMode, Instantiated, StepComplete};
    const INITIALIZING: States = States::of(&[Instantiated, InitializationMode]);
    const ALSO_BETWEEN_STEPS: States =
        States::of(&[Instantiated, InitializationMode, StepComplete]);
    match (variable.causality, variable.variability) {
        (_, Variability::Constant) => States::NONE,
        (Causality::Parameter, Variability::Fixed) => INITIALIZING,
        (Causality::Parameter | Causality::Input, _) => ALSO_BETWEEN_STEPS,
        _ => States::NONE,
    }
}

/// What every Set checks of a variable, packed small and indexed by value reference (the
/// table's `Variable` is looked up again only to explain a refusal).
#[derive(Clone, Copy, Debug)]
struct Access {
    /// Finite bounds: within them a value is also finite, so one pair of comparisons checks
    /// both (NaN fails either). Booleans have [0, 1]: fmi2True and fmi2False.
    min: f64,
    max: f64,
    /// Bit [`Access::bit`]`(kind, state)` is set for the variable's own kind and each state in
    /// which it may be set: kind and state are one test.
    settable: u64,
}

impl Access {
    fn of(variable: &Variable) -> Access {
        let (min, max) = match variable.kind {
            Kind::Boolean => (0.0, 1.0),
            _ => (
                variable.min.unwrap_or(f64::MIN).max(f64::MIN),
                variable.max.unwrap_or(f64::MAX).min(f64::MAX),
            ),
        };
        let settable = settable_states(variable)
            .iter()
            .fold(0, |bits, state| bits | Access::bit(variable.kind, state));
        Access { min, max, settable }
    }

    /// The bit of a (kind, state) pair in [`Access::settable`] (4 kinds by 16 state bits).
    #[inline(always)]
    fn bit(kind: Kind, state: State) -> u64 {
        1 << (kind as u32 * 16 + state as u32)
    }

    /// `value` (Real or Integer as f64, a Boolean as 0 or 1, 0 for a String) may be set into
    /// this variable by a Set of the kind and in the state of `bit`. Non-short-circuit `&`: no
    /// branches to mispredict.
    #[inline(always)]
    fn accepts(&self, bit: u64, value: f64) -> bool {
        (self.settable & bit != 0) & (self.min <= value) & (value <= self.max)
    }
}

fn guid_hash(guid: &str) -> [u8; 8] {
    let digest = Sha256::digest(guid.as_bytes());
    let mut hash = [0; 8];
    hash.copy_from_slice(&digest[..8]);
    hash
}

/// The variable with value reference `vr`, if it exists and is of `kind`.
fn variable<M: Model>(vr: u32, kind: Kind) -> Result<&'static Variable, Problem> {
    let variables = M::info().variables;
    let Some(variable) = variables.get(vr as usize) else {
        return Err(Problem::error(format!(
            "unknown value reference {vr} (this FMU has 0..={})",
            variables.len().saturating_sub(1)
        )));
    };
    if variable.kind != kind {
        return Err(Problem::error(format!(
            "value reference {vr} is `{}`, {} variable, not {}",
            variable.name,
            with_article(variable.kind),
            with_article(kind)
        )));
    }
    Ok(variable)
}

fn with_article(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "a Real",
        Kind::Integer => "an Integer",
        Kind::Boolean => "a Boolean",
        Kind::String => "a String",
    }
}

fn refused(variable: &Variable, value: &dyn std::fmt::Display, why: &str) -> Problem {
    Problem::error(format!(
        "`{}` (value reference {}) = {value} refused: {why}",
        variable.name, variable.value_reference
    ))
}

fn check_range(
    variable: &Variable,
    value: f64,
    shown: &dyn std::fmt::Display,
) -> Result<(), Problem> {
    let min = variable.min.unwrap_or(f64::NEG_INFINITY);
    let max = variable.max.unwrap_or(f64::INFINITY);
    if min <= value && value <= max {
        Ok(())
    } else {
        Err(refused(
            variable,
            shown,
            &format!("outside [{}, {}]", compact(min), compact(max)),
        ))
    }
}

/// A number as a message shows it: plain where that is short (`0`, `0.35`, `100000`), with an
/// exponent for very large or small magnitudes (`1e308`, `1e-300`, not 300 digits).
fn compact(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e16).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

fn unavailable(kind: fmi2StatusKind, function: &str, available: &str) -> Problem {
    Problem::discard(format!(
        "status kind {kind} is not available from {function} (only {available} is)"
    ))
}

/// Runs model code, turning a panic into an fmi2Error naming where it happened. The instance
/// then is in the Error state, so the half-updated model is never stepped again (fmi2Reset
/// or fmi2SetFMUstate start over).
pub(crate) fn run_model<T>(what: &str, call: impl FnOnce() -> T) -> Result<T, Problem> {
    catch_unwind(AssertUnwindSafe(call)).map_err(|payload| {
        Problem::error(format!(
            "the model panicked in {what}: {}",
            panic_message(payload.as_ref())
        ))
    })
}

pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(text) = payload.downcast_ref::<&str>() {
        (*text).to_owned()
    } else if let Some(text) = payload.downcast_ref::<String>() {
        text.clone()
    } else {
        "(no message)".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::{all_finite, runs};

    #[test]
    fn a_single_non_finite_value_anywhere_is_found() {
        for length in 0..11 {
            let values = vec![1e308; length];
            assert!(all_finite(&values));
            for at in 0..length {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut with_bad = values.clone();
                    with_bad[at] = bad;
                    assert!(!all_finite(&with_bad), "{bad} at {at} of {length}");
                }
            }
        }
    }

    #[test]
    fn references_are_grouped_in_consecutive_runs() {
        let grouped = runs([3, 4, 5, 9, 11, 12].into_iter());
        assert_eq!(&*grouped, &[3..6, 9..10, 11..13]);
        assert!(runs(std::iter::empty()).is_empty());
    }
}
