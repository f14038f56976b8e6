//! The driver/controller FMU of vehicle simulation (`driver.fmu`).
pub mod brake;
pub mod driver;
pub mod ecu;
pub mod tcu;
