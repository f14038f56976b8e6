//! Fixed-step co-simulation (being written).

pub mod names;
