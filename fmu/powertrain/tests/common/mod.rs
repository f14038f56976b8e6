//! A minimal importer for the tests: the variable store, start values, set/get by value
//! reference and stepping through the `Model` trait, no FMI.
#![allow(dead_code)]

use fmi2::{Failure, Log, LogLevel, Model, Start, Store};
use powertrain::Powertrain;
use powertrain::variables::{VARIABLES, vr};

pub struct Quiet;

impl Log for Quiet {
    fn log(&self, _level: LogLevel, _message: &str) {}
}

pub fn start_store() -> Store {
    let n = VARIABLES.len();
    let mut store = Store {
        real: vec![0.0; n],
        integer: vec![0; n],
        boolean: vec![false; n],
        string: vec![String::new(); n],
        assigned: vec![false; n],
    };
    for (i, v) in VARIABLES.iter().enumerate() {
        match v.start {
            Some(Start::Real(x)) => store.real[i] = x,
            Some(Start::Integer(x)) => store.integer[i] = x,
            Some(Start::Boolean(x)) => store.boolean[i] = x,
            Some(Start::String(x)) => store.string[i] = x.to_string(),
            None => {}
        }
    }
    store
}

pub struct Sim {
    pub model: Powertrain,
    pub store: Store,
    pub time: f64,
    pub step: f64,
}

impl Sim {
    /// A model with its start values; `configure` sets parameters and inputs before
    /// initialization.
    pub fn try_new(configure: impl FnOnce(&mut Sim)) -> Result<Sim, String> {
        let mut sim = Sim {
            model: Powertrain::instantiate(None)?,
            store: start_store(),
            time: 0.0,
            step: 0.01,
        };
        configure(&mut sim);
        sim.model.initialize(&mut sim.store, 0.0, &Quiet)?;
        Ok(sim)
    }

    pub fn new(configure: impl FnOnce(&mut Sim)) -> Sim {
        Sim::try_new(configure).unwrap()
    }

    pub fn set(&mut self, value_reference: u32, value: f64) {
        self.store.real[value_reference as usize] = value;
        self.store.assigned[value_reference as usize] = true;
    }

    pub fn set_gear(&mut self, gear: i32) {
        self.store.integer[vr::GEAR_COMMAND as usize] = gear;
        self.store.assigned[vr::GEAR_COMMAND as usize] = true;
    }

    pub fn set_boolean(&mut self, value_reference: u32, value: bool) {
        self.store.boolean[value_reference as usize] = value;
        self.store.assigned[value_reference as usize] = true;
    }

    pub fn set_integer(&mut self, value_reference: u32, value: i32) {
        self.store.integer[value_reference as usize] = value;
        self.store.assigned[value_reference as usize] = true;
    }

    pub fn get(&self, value_reference: u32) -> f64 {
        self.store.real[value_reference as usize]
    }

    pub fn try_step(&mut self) -> Result<(), Failure> {
        self.model
            .do_step(&mut self.store, self.time, self.step, &Quiet)?;
        // Every output read after every step, as the FMI layer writes the deferred ones
        // before a Get.
        self.model.write_deferred_outputs(&mut self.store);
        self.time += self.step;
        Ok(())
    }

    pub fn step(&mut self) {
        self.try_step().unwrap();
    }

    /// Steps until `t_end` (whole communication steps).
    pub fn run_until(&mut self, t_end: f64) {
        while self.time < t_end - 0.5 * self.step {
            self.step();
        }
    }
}

pub fn rpm(speed_rad_s: f64) -> f64 {
    speed_rad_s * 30.0 / std::f64::consts::PI
}
