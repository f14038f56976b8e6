//! The one trait a model implements to become an FMU. The layer owns the C API, the state
//! machine, argument checks and the variable store; the model owns its physics.

use std::path::Path;

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::variables::{ModelInfo, Start};

/// Values of every variable, indexed by value reference (one slot per variable in each vector;
/// only the slot of the variable's own kind is meaningful). Parameters and inputs are written by
/// the importer through fmi2Set*, outputs by the model.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Store {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
    pub string: Vec<String>,
    /// `assigned[vr]` is true once the importer has set that variable (so a model can tell an
    /// explicit parameter from a start value, e.g. to let it override a vehicle file).
    pub assigned: Vec<bool>,
}

impl Store {
    /// One slot per variable in each vector, each variable's own slot holding its start value
    /// (zero, false or empty where it has none), nothing assigned yet.
    pub fn from_start_values(info: &ModelInfo) -> Store {
        let count = info.variables.len();
        let mut store = Store {
            real: vec![0.0; count],
            integer: vec![0; count],
            boolean: vec![false; count],
            string: vec![String::new(); count],
            assigned: vec![false; count],
        };
        for (slot, variable) in info.variables.iter().enumerate() {
            match variable.start {
                Some(Start::Real(value)) => store.real[slot] = value,
                Some(Start::Integer(value)) => store.integer[slot] = value,
                Some(Start::Boolean(value)) => store.boolean[slot] = value,
                Some(Start::String(value)) => store.string[slot] = value.to_owned(),
                None => {}
            }
        }
        store
    }

    /// Whether every vector has one slot per variable of `info` (a deserialized store from
    /// another table would not).
    pub fn fits(&self, info: &ModelInfo) -> bool {
        let count = info.variables.len();
        self.real.len() == count
            && self.integer.len() == count
            && self.boolean.len() == count
            && self.string.len() == count
            && self.assigned.len() == count
    }
}

/// Severity of a message the model sends to the importer's logger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    Info,
    Warning,
}

/// The importer's logger, as the model sees it.
pub trait Log {
    fn log(&self, level: LogLevel, message: &str);
}

/// Why a step did not complete. The layer maps each to the FMI status of the same name and
/// logs the message; Error and Fatal end the instance as the standard says.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// The step was not taken (for example the input is outside what the model can handle);
    /// the importer may retry with a smaller step after restoring an FMU state (the instance
    /// is in StepFailed, where fmi2DoStep is not allowed). Leave the model as it was at `time`.
    Discard(String),
    Error(String),
    Fatal(String),
}

/// A co-simulation model. `Clone` and serde are what FMU-state get/set and serialization use:
/// the model's state must be plain data (no pointers, no handles), so a clone is a snapshot.
pub trait Model: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// The static description: identifier, units, variables, default experiment.
    fn info() -> &'static ModelInfo;

    /// A fresh model at fmi2Instantiate. `resource_dir` is the unpacked `resources/` folder when
    /// the importer gave a `file:` resource location.
    fn instantiate(resource_dir: Option<&Path>) -> Result<Self, String>;

    /// Read parameters and inputs from `store`, check them, set the initial state, and write
    /// every output for `start_time`. Called when outputs are read during initialization mode and
    /// at fmi2ExitInitializationMode, so it must be idempotent. An `Err` names what is wrong.
    fn initialize(
        &mut self,
        store: &mut Store,
        start_time: f64,
        log: &dyn Log,
    ) -> Result<(), String>;

    /// Check a model decoded from serialized FMU-state bytes (fmi2DeSerializeFMUstate) as
    /// initialization checks its parameters, so that a crafted state cannot make the next step
    /// compute with values initialization would refuse. The layer has already checked that the
    /// bytes are intact, and that every parameter and input in `store` is one fmi2Set* would
    /// accept. The default finds nothing more.
    fn check_restored(&self, store: &Store) -> Result<(), String> {
        let _ = store;
        Ok(())
    }

    /// Outputs whose values `do_step` may leave to [`Model::write_deferred_outputs`], by value
    /// reference: outputs that cost an evaluation of the model and that an importer often
    /// does not read at every step. The default: none.
    fn deferred_outputs() -> &'static [u32] {
        &[]
    }

    /// Write the [`Model::deferred_outputs`] at the end of the last step, as they were when it
    /// ended (the inputs set since do not change them). The layer calls it once after a step,
    /// before the first Get of one of them and before an FMU state is taken; the values are
    /// then checked as the other outputs are after a step.
    fn write_deferred_outputs(&mut self, store: &mut Store) {
        let _ = store;
    }

    /// Advance from `time` to `time + step` with the inputs in `store` held over the step, and
    /// write the outputs at `time + step` (the deferred ones may be left to
    /// [`Model::write_deferred_outputs`]).
    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &dyn Log,
    ) -> Result<(), Failure>;
}
