//! The car: its components as plain Rust (parameters, state, functions from inputs to outputs)
//! and its data (the reference vehicle and the vehicle-file schema). No FMI here.

pub mod data;
pub mod engine;
pub mod table;
pub mod units;
