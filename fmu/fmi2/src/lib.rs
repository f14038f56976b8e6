//! Model-agnostic FMI 2.0 co-simulation export layer.
//!
//! A model implements [`Model`]; `fmi2::export_fmu!(MyModel);` in the model's `cdylib` crate
//! exports every function of the FMI 2.0 co-simulation API for it. This crate knows nothing
//! about cars.

pub mod model;
pub mod variables;

pub use model::{Failure, Log, LogLevel, Model, Store};
pub use variables::*;
