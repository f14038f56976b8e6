//! `Powertrain`: the plant as an FMI model. `initialize` builds the plant from the vehicle data
//! and the parameters and sets the initial state; `do_step` holds the inputs over the step,
//! integrates (see [`crate::plant`]) and writes the outputs.

use std::path::{Path, PathBuf};

use fmi2::{Failure, Log, LogLevel, ModelInfo, Store};
use serde::{Deserialize, Serialize};
use vehicle::body::RoadConditions;
use vehicle::data::VehicleData;

use crate::parameters::{self, Settings};
use crate::plant::{self, Gearbox, Inputs, LockupState, Plant, State, state};
use crate::variables::{MODEL_INFO, vr};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Powertrain {
    resource_dir: Option<PathBuf>,
    running: Option<Running>,
}

/// What exists after initialization.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Running {
    plant: Plant,
    settings: Settings,
    state: State,
    /// The lock-up clutch: engaged in this gear, or open.
    lockup: LockupState,
    /// The gear engaged and the shift under way.
    gearbox: Gearbox,
    /// Road conditions for the last (grade, wind) seen: the trigonometry runs only on a change.
    road_inputs: (f64, f64),
    #[serde(skip, default)]
    road: Option<RoadConditions>,
    /// The communication step last found to need at most `plant::MAX_SUBSTEPS_PER_STEP`
    /// substeps (0: none yet): the count is worked out again only for a new step size.
    #[serde(skip, default)]
    step_within_limit_s: f64,
    /// The inputs the last step was made with, for the deferred outputs (an FMU state is taken
    /// with them written, so a restored one needs none).
    #[serde(skip, default)]
    step_inputs: Option<Inputs>,
}

/// The outputs a step leaves to be written when read (see `fmi2::Model::deferred_outputs`):
/// those of an evaluation of the plant's equations at the step's end, which a master that
/// reads the speeds and the fuel at every step and the rest at its recording interval needs
/// only then.
const DEFERRED_OUTPUTS: [u32; 10] = [
    vr::VEHICLE_ACCELERATION,
    vr::ENGINE_TORQUE,
    vr::ENGINE_POWER,
    vr::ENGINE_FUEL_RATE,
    vr::TRANSMISSION_INPUT_SPEED,
    vr::TRANSMISSION_OUTPUT_SPEED,
    vr::CONVERTER_SPEED_RATIO,
    vr::CONVERTER_TURBINE_TORQUE,
    vr::WHEEL_SPEED,
    vr::WHEEL_TRACTIVE_FORCE,
];

/// The Real inputs, in the order they are checked and reported.
const REAL_INPUTS: [(u32, &str); 4] = [
    (vr::ENGINE_TORQUE_COMMAND, "engine.torqueCommand"),
    (vr::BRAKE_TORQUE_COMMAND, "brake.torqueCommand"),
    (vr::ROAD_GRADE, "road.grade"),
    (vr::WIND_SPEED, "road.windSpeed"),
];

/// Which Real input is not finite, named (fmi2SetReal refuses such values, but a restored FMU
/// state is only as good as its bytes). Out of line: stepping checks the inputs with a few
/// comparisons and comes here only when one fails.
#[cold]
#[inline(never)]
fn non_finite_input(store: &Store) -> String {
    REAL_INPUTS
        .iter()
        .map(|&(value_reference, name)| (name, store.real[value_reference as usize]))
        .find(|(_, value)| !value.is_finite())
        .map_or_else(
            || "an input is not finite".to_owned(),
            |(name, value)| format!("{name} = {value}: must be finite"),
        )
}

#[cold]
#[inline(never)]
fn bad_gear(gear: i32, gears: usize) -> String {
    format!("transmission.gearCommand = {gear}: the gearbox has 0 (neutral) to {gears}")
}

fn gear_input(store: &Store, plant: &Plant) -> Result<usize, String> {
    let gear = store.integer[vr::GEAR_COMMAND as usize];
    let gears = plant.transmission.gear_count();
    match usize::try_from(gear) {
        Ok(g) if g <= gears => Ok(g),
        _ => Err(bad_gear(gear, gears)),
    }
}

impl Running {
    fn road(&mut self, grade: f64, wind: f64) -> RoadConditions {
        match self.road {
            Some(road) if self.road_inputs == (grade, wind) => road,
            _ => {
                let road = self.plant.body.road_conditions(grade, wind);
                self.road = Some(road);
                self.road_inputs = (grade, wind);
                road
            }
        }
    }

    fn inputs(&mut self, store: &Store) -> Result<Inputs, String> {
        // One slot per variable (`Store::fits`): constant indices without bounds checks.
        let real = &store.real[..vr::COUNT];
        let engine_torque_command_nm = real[vr::ENGINE_TORQUE_COMMAND as usize];
        let brake_torque_command_nm = real[vr::BRAKE_TORQUE_COMMAND as usize];
        let grade = real[vr::ROAD_GRADE as usize];
        let wind = real[vr::WIND_SPEED as usize];
        let finite = engine_torque_command_nm.is_finite()
            & brake_torque_command_nm.is_finite()
            & grade.is_finite()
            & wind.is_finite();
        if !finite {
            return Err(non_finite_input(store));
        }
        Ok(Inputs {
            engine_torque_command_nm,
            gear: gear_input(store, &self.plant)?,
            brake_torque_command_nm,
            road: self.road(grade, wind),
            shift: None,
            coarse: false,
        })
    }

    /// Every output at the end of a step (or at initialization) made with inputs `u`.
    fn write_outputs(&mut self, store: &mut Store, u: &Inputs) {
        self.write_step_outputs(store, u);
        self.write_signal_outputs(store);
    }

    /// The outputs a step writes at once (the state's), and the inputs it was made with for
    /// the [`DEFERRED_OUTPUTS`].
    fn write_step_outputs(&mut self, store: &mut Store, u: &Inputs) {
        self.write_state_outputs(store);
        self.step_inputs = Some(*u);
    }

    /// The outputs that take an evaluation of the plant's equations at the state: the
    /// [`DEFERRED_OUTPUTS`], at the state the last step ended in with its inputs.
    fn write_signal_outputs(&self, store: &mut Store) {
        let Some(u) = &self.step_inputs else {
            return;
        };
        let x = &self.state;
        let engaged = Inputs {
            gear: self.gearbox.gear,
            shift: self.gearbox.shift,
            ..*u
        };
        let (_, s) = self.plant.rates(x, &engaged, self.lockup);
        let engine_speed = x[state::ENGINE_SPEED];
        // One slot per variable (`Store::fits`): with the length known, the constant indices
        // below need no bounds checks.
        let real = &mut store.real[..vr::COUNT];
        let mut set = |value_reference: u32, value: f64| real[value_reference as usize] = value;
        set(vr::VEHICLE_ACCELERATION, s.acceleration_m_s2);
        set(vr::ENGINE_TORQUE, s.engine_torque_nm);
        set(vr::ENGINE_POWER, s.engine_torque_nm * engine_speed);
        set(vr::ENGINE_FUEL_RATE, s.fuel_rate_g_per_s);
        set(vr::TRANSMISSION_INPUT_SPEED, s.turbine_speed_rad_s);
        set(
            vr::TRANSMISSION_OUTPUT_SPEED,
            s.transmission_output_speed_rad_s,
        );
        set(vr::CONVERTER_SPEED_RATIO, s.speed_ratio);
        set(vr::CONVERTER_TURBINE_TORQUE, s.turbine_torque_nm);
        set(vr::WHEEL_SPEED, s.wheel_speed_rad_s);
        set(vr::WHEEL_TRACTIVE_FORCE, s.tractive_force_n);
    }

    /// The outputs that are the state or simple functions of it.
    fn write_state_outputs(&self, store: &mut Store) {
        let x = &self.state;
        let engine_speed = x[state::ENGINE_SPEED];
        let speed = x[state::VEHICLE_SPEED];
        // One slot per variable (`Store::fits`): with the length known, the constant indices
        // below need no bounds checks.
        let real = &mut store.real[..vr::COUNT];
        let mut set = |value_reference: u32, value: f64| real[value_reference as usize] = value;
        set(vr::VEHICLE_SPEED, speed);
        set(vr::VEHICLE_DISTANCE, x[state::DISTANCE]);
        set(vr::ENGINE_SPEED, engine_speed);
        set(vr::ENGINE_FUEL_MASS, x[state::FUEL_MASS]);
        set(
            vr::ENERGY_FUEL,
            x[state::FUEL_MASS] * self.plant.engine.fuel_lhv_j_per_g(),
        );
        set(vr::ENERGY_ENGINE, x[state::ENGINE_WORK]);
        set(vr::ENERGY_ENGINE_LOSS, x[state::ENGINE_LOSS]);
        set(
            vr::ENERGY_ENGINE_INERTIA,
            0.5 * self.plant.engine.inertia_kg_m2() * engine_speed * engine_speed,
        );
        set(vr::ENERGY_CONVERTER_LOSS, x[state::CONVERTER_LOSS]);
        set(vr::ENERGY_LOCKUP_LOSS, x[state::LOCKUP_LOSS]);
        set(vr::ENERGY_TRANSMISSION_LOSS, x[state::TRANSMISSION_LOSS]);
        set(vr::ENERGY_DIFFERENTIAL_LOSS, x[state::DIFFERENTIAL_LOSS]);
        set(vr::ENERGY_TIRE_SLIP_LOSS, x[state::TIRE_SLIP_LOSS]);
        set(vr::ENERGY_WHEEL, x[state::WHEEL_WORK]);
        set(vr::ENERGY_WHEEL_TRACTION, x[state::WHEEL_TRACTION_WORK]);
        set(vr::ENERGY_BRAKE, x[state::BRAKE]);
        set(vr::ENERGY_AERO, x[state::AERO]);
        set(vr::ENERGY_ROLLING, x[state::ROLLING]);
        set(vr::ENERGY_GRADE, x[state::GRADE]);
        set(vr::ENERGY_KINETIC, self.plant.body.kinetic_energy_j(speed));
        set(vr::ENERGY_SHIFT_CLUTCH_LOSS, x[state::SHIFT_CLUTCH_LOSS]);
        // The gear engaged: it changes as the on-coming clutch locks.
        store.integer[vr::GEAR as usize] = self.gearbox.gear as i32;
        store.integer[vr::SHIFT_PHASE as usize] = self.gearbox.phase_number();
    }
}

impl Powertrain {
    /// A model that is not yet initialized; `resource_dir` is where relative vehicle files are
    /// looked up first.
    pub fn new(resource_dir: Option<&Path>) -> Powertrain {
        Powertrain {
            resource_dir: resource_dir.map(Path::to_path_buf),
            running: None,
        }
    }

    /// The current state vector (after initialization).
    pub fn state(&self) -> Option<&State> {
        self.running.as_ref().map(|r| &r.state)
    }

    /// The lock-up clutch's state (after initialization): `Some(gear)` while engaged.
    pub fn lockup(&self) -> Option<LockupState> {
        self.running.as_ref().map(|r| r.lockup)
    }

    /// The gearbox's state (after initialization): the gear engaged and the shift under way.
    pub fn gearbox(&self) -> Option<Gearbox> {
        self.running.as_ref().map(|r| r.gearbox)
    }

    /// The assembled plant (after initialization).
    pub fn plant(&self) -> Option<&Plant> {
        self.running.as_ref().map(|r| &r.plant)
    }
}

impl fmi2::Model for Powertrain {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn instantiate(resource_dir: Option<&Path>) -> Result<Self, String> {
        Ok(Powertrain::new(resource_dir))
    }

    fn initialize(
        &mut self,
        store: &mut Store,
        _start_time: f64,
        log: &dyn Log,
    ) -> Result<(), String> {
        let data = parameters::vehicle_data(store, self.resource_dir.as_deref())?;
        let settings = parameters::settings(store, data.transmission.gear_ratios.len())?;
        let plant = build_plant(&data, &settings)?;
        let mut running = Running {
            state: State::zeros(),
            lockup: None,
            gearbox: Gearbox::default(),
            plant,
            settings,
            road_inputs: (0.0, 0.0),
            road: None,
            step_within_limit_s: 0.0,
            step_inputs: None,
        };
        let inputs = running.inputs(store)?;
        running.state = running
            .plant
            .initial_state(settings.initial_speed_m_s, inputs.gear);
        running.gearbox.gear = inputs.gear;
        running.write_outputs(store, &inputs);
        log.log(LogLevel::Info, &format!("vehicle: {}", data.name));
        self.running = Some(running);
        Ok(())
    }

    /// The restored plant must be the one initialization builds from the restored parameters
    /// (the same checks, the same vehicle data), and its state finite.
    fn check_restored(&self, store: &Store) -> Result<(), String> {
        let Some(running) = &self.running else {
            return Ok(());
        };
        let mut parameters = store.clone();
        let data = parameters::vehicle_data(&mut parameters, self.resource_dir.as_deref())?;
        let settings = parameters::settings(&parameters, data.transmission.gear_ratios.len())?;
        let plant = build_plant(&data, &settings)?;
        if plant != running.plant || settings != running.settings {
            return Err("its plant is not the one its parameters and vehicle data build".into());
        }
        if !running.state.iter().all(|x| x.is_finite()) {
            return Err("its plant state holds a value that is not finite".into());
        }
        if running
            .lockup
            .is_some_and(|gear| gear > running.plant.transmission.gear_count())
        {
            return Err("its lock-up clutch is engaged in a gear the gearbox lacks".into());
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        _time: f64,
        step: f64,
        _log: &dyn Log,
    ) -> Result<(), Failure> {
        let running = self
            .running
            .as_mut()
            .ok_or_else(|| Failure::Error("doStep before initialization".to_string()))?;
        let inputs = running.inputs(store).map_err(Failure::Error)?;
        if step != running.step_within_limit_s {
            let substeps = plant::substep_count(step, running.settings.solver_step_s);
            if substeps > plant::MAX_SUBSTEPS_PER_STEP {
                // Refused rather than computed for hours: the importer may retry with a smaller
                // step.
                return Err(Failure::Discard(format!(
                    "a communication step of {step} s needs {substeps} substeps of solver.step = {} s, \
                     more than {}",
                    running.settings.solver_step_s,
                    plant::MAX_SUBSTEPS_PER_STEP
                )));
            }
            running.step_within_limit_s = step;
        }
        running.state = running.plant.advance(
            &running.state,
            &mut running.lockup,
            &mut running.gearbox,
            &inputs,
            step,
            running.settings.solver_step_s,
            running.settings.solver_method,
        );
        running.write_step_outputs(store, &inputs);
        Ok(())
    }

    fn deferred_outputs() -> &'static [u32] {
        &DEFERRED_OUTPUTS
    }

    fn write_deferred_outputs(&mut self, store: &mut Store) {
        if let Some(running) = &self.running {
            running.write_signal_outputs(store);
        }
    }
}

/// The plant that vehicle data and settings make: initialization builds it, and a restored
/// state must hold the same one.
fn build_plant(data: &VehicleData, settings: &Settings) -> Result<Plant, String> {
    Ok(Plant::new(data, settings.fuel_cutoff)
        .map_err(|e| e.to_string())?
        .with_lockup(settings.lockup)
        .with_shifts(settings.shifts(data.engine.inertia_kg_m2)))
}
