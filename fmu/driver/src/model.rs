//! The driver FMU's model: the four controllers behind the FMI variable table.
//!
//! Timing. `do_step(t, h)` samples the inputs at `t` (trace, vehicle and engine speed), holds
//! them over the step, advances every controller state (the PI integral, the governor
//! integral, the TCU's timers) to `t + h`, and writes the commands computed from the inputs at
//! `t` and the states at `t + h`. In the Gauss-Seidel scheme of the default system (cycle →
//! driver → powertrain in each step) the powertrain then applies exactly these commands over
//! `t → t + h`, so the commands act without a step's delay. The outputs written at
//! initialization are those for the inputs at the start time.

use std::path::Path;

use fmi2::{Failure, Log, LogLevel, ModelInfo, Store};
use serde::{Deserialize, Serialize};
use vehicle::data::VehicleData;
use vehicle::engine::Engine;
use vehicle::units::{RAD_PER_S_PER_RPM, rpm_to_rad_per_s};

use crate::brake::BrakeController;
use crate::car_model::CarModel;
use crate::driver::{
    DrivelineState, DriverInputs, DriverParameters, Pedals, SpeedControl, SpeedController,
};
use crate::ecu::{Ecu, EcuParameters};
use crate::full_pedal;
use crate::tcu::{ShiftSchedule, Tcu, TcuInputs, TcuParameters};
use crate::variables::{MODEL_INFO, vr};

/// Above `driver.kp × step` = this (s²/m), the speed loop of a PI driver sampled at the
/// communication step starts to ring with the reference car: with kp = 10 that is a step of
/// 0.025 s. The model warns once.
const LARGE_STEP_KP_TIMES_STEP: f64 = 0.25;

/// Which speed controller runs (`driver.speedControl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedControlChoice {
    /// By the step: [`SpeedControl::Continuous`] while `kp × step` is at most
    /// [`LARGE_STEP_KP_TIMES_STEP`], [`SpeedControl::Sampled`] above.
    Automatic,
    Fixed(SpeedControl),
}

impl SpeedControlChoice {
    fn from_parameter(value: i32) -> Result<SpeedControlChoice, String> {
        use crate::variables::{
            SPEED_CONTROL_AUTOMATIC, SPEED_CONTROL_CONTINUOUS, SPEED_CONTROL_SAMPLED,
        };
        match value {
            SPEED_CONTROL_AUTOMATIC => Ok(SpeedControlChoice::Automatic),
            SPEED_CONTROL_CONTINUOUS => Ok(SpeedControlChoice::Fixed(SpeedControl::Continuous)),
            SPEED_CONTROL_SAMPLED => Ok(SpeedControlChoice::Fixed(SpeedControl::Sampled)),
            other => Err(format!(
                "driver.speedControl = {other}: 0 (automatic), 1 (continuous PI) or 2 (sampled)"
            )),
        }
    }

    /// The controller for a communication step of `step` with the proportional gain `kp`.
    pub fn for_step(self, step: f64, kp: f64) -> SpeedControl {
        match self {
            SpeedControlChoice::Fixed(control) => control,
            SpeedControlChoice::Automatic if kp * step > LARGE_STEP_KP_TIMES_STEP => {
                SpeedControl::Sampled
            }
            SpeedControlChoice::Automatic => SpeedControl::Continuous,
        }
    }
}

/// The controllers, built at initialization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controllers {
    pub speed: SpeedController,
    pub speed_control: SpeedControlChoice,
    /// The car as the sampled driver's feed-forward sees it.
    pub car: CarModel,
    pub ecu: Ecu,
    pub tcu: Tcu,
    pub brake: BrakeController,
    /// `driver.acceleratorFloor`: 0, or the least accelerator pedal (see [`full_pedal`]).
    pub accelerator_floor: f64,
    /// True when the TCU's latest change of gear (between two gears, not neutral) was upwards:
    /// the ECU's torque intervention is for upshifts.
    pub upshifting: bool,
}

/// The driver/controller FMU model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Driver {
    controllers: Option<Controllers>,
    large_step_warned: bool,
}

/// The inputs at one communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Inputs {
    driver: DriverInputs,
    engine_speed: f64,
}

fn read_inputs(store: &Store) -> Inputs {
    let real = &store.real[..vr::COUNT];
    let target_speed = real[vr::CYCLE_SPEED as usize];
    // Never set by the importer: no look-ahead, so no feed-forward.
    let target_speed_ahead = if store.assigned[vr::CYCLE_SPEED_AHEAD as usize] {
        real[vr::CYCLE_SPEED_AHEAD as usize]
    } else {
        target_speed
    };
    Inputs {
        driver: DriverInputs {
            target_speed,
            target_speed_ahead,
            vehicle_speed: real[vr::VEHICLE_SPEED as usize],
        },
        engine_speed: real[vr::ENGINE_SPEED as usize],
    }
}

fn write_outputs(store: &mut Store, pedals: &Pedals, torque: f64, gear: i32, brake: f64) {
    // One slot per variable (`Store::fits`): with the length known, the constant indices need
    // no bounds checks.
    let real = &mut store.real[..vr::COUNT];
    real[vr::ACCELERATOR_PEDAL as usize] = pedals.accelerator;
    real[vr::BRAKE_PEDAL as usize] = pedals.brake;
    real[vr::ENGINE_TORQUE_COMMAND as usize] = torque;
    real[vr::BRAKE_TORQUE_COMMAND as usize] = brake;
    store.integer[vr::GEAR_COMMAND as usize] = gear;
}

/// The parameter's value: the importer's if it set it, otherwise the vehicle data's, which is
/// written back so that reading the parameter shows the value in use.
fn vehicle_parameter(store: &mut Store, value_reference: u32, from_vehicle: f64) -> f64 {
    let slot = value_reference as usize;
    if !store.assigned[slot] {
        store.real[slot] = from_vehicle;
    }
    store.real[slot]
}

impl Controllers {
    /// Builds the controllers from the parameters in `store` and the vehicle data; an `Err`
    /// names the parameter, or the vehicle file and its field.
    pub fn from_store(store: &mut Store) -> Result<(Controllers, String), String> {
        let file = store.string[vr::VEHICLE_FILE as usize].trim().to_owned();
        let (car, source) = if file.is_empty() {
            (
                VehicleData::reference(),
                "the built-in reference vehicle".to_owned(),
            )
        } else {
            let car = VehicleData::from_path(Path::new(&file))
                .map_err(|e| format!("vehicle.file: {e}"))?;
            (car, format!("vehicle file {file}"))
        };
        let engine = Engine::new(&car.engine).map_err(|e| format!("{source}: {e}"))?;
        let schedule = ShiftSchedule::from_data(
            &car.shift_schedule,
            &car.transmission.gear_ratios,
            engine.clone(),
        )
        .map_err(|e| format!("{source}: {e}"))?;

        // The vehicle's own choice of neutral at standstill, unless the importer set it.
        let neutral = vr::NEUTRAL_AT_STANDSTILL as usize;
        if let Some(from_vehicle) = car.shift_schedule.neutral_at_standstill
            && !store.assigned[neutral]
        {
            store.boolean[neutral] = from_vehicle;
        }
        let real = |store: &Store, value_reference: u32| store.real[value_reference as usize];
        let driver = DriverParameters {
            kp: real(store, vr::KP),
            ki: real(store, vr::KI),
            feed_forward_gain: real(store, vr::FEED_FORWARD_GAIN),
            look_ahead_time: real(store, vr::LOOK_AHEAD_TIME),
            stop_speed: real(store, vr::STOP_SPEED),
            hold_brake_pedal: real(store, vr::HOLD_BRAKE_PEDAL),
            coast_band: real(store, vr::COAST_BAND),
        };
        driver.check()?;
        let tcu = TcuParameters {
            dwell_time: real(store, vr::DWELL_TIME),
            shift_delay: real(store, vr::SHIFT_DELAY),
            neutral_at_standstill: store.boolean[vr::NEUTRAL_AT_STANDSTILL as usize],
            shift_speed_scale: real(store, vr::SHIFT_SPEED_SCALE),
            kick_down_delay: real(store, vr::KICK_DOWN_DELAY),
        };
        tcu.check()?;
        let idle_speed = vehicle_parameter(
            store,
            vr::IDLE_SPEED,
            rpm_to_rad_per_s(car.engine.idle_speed_rpm),
        );
        let ecu = EcuParameters {
            idle_speed,
            governor_kp: real(store, vr::GOVERNOR_KP),
            governor_ki: real(store, vr::GOVERNOR_KI),
            shift_torque_reduction: real(store, vr::SHIFT_TORQUE_REDUCTION),
        };
        ecu.check(engine.max_speed_rad_s())?;
        let brake_max_torque =
            vehicle_parameter(store, vr::BRAKE_MAX_TORQUE, car.wheel.max_brake_torque_nm);
        let brake = BrakeController::new(brake_max_torque)?;
        let speed_control =
            SpeedControlChoice::from_parameter(store.integer[vr::SPEED_CONTROL as usize])?;
        let car_model =
            CarModel::new(&car, brake_max_torque).map_err(|e| format!("{source}: {e}"))?;
        let accelerator_floor = real(store, vr::ACCELERATOR_FLOOR);
        full_pedal::check_accelerator_floor(accelerator_floor)?;

        let inputs = read_inputs(store);
        let speed = SpeedController::new(driver);
        let held = speed.holds(&inputs.driver) && !full_pedal::is_active(accelerator_floor);
        let summary = format!(
            "driver: {source} ({}); idle {:.0} rpm, {} gears, brakes {:.0} N.m",
            car.name,
            idle_speed / RAD_PER_S_PER_RPM,
            schedule.gear_count(),
            brake_max_torque
        );
        let controllers = Controllers {
            speed,
            speed_control,
            car: car_model,
            ecu: Ecu::new(ecu, engine),
            tcu: Tcu::new(tcu, schedule, held),
            brake,
            accelerator_floor,
            upshifting: false,
        };
        Ok((controllers, summary))
    }

    /// The commands for the inputs in `store` with the current states, written to `store`.
    fn write_current(&self, store: &mut Store) {
        let inputs = read_inputs(store);
        let pedals = full_pedal::apply(self.speed.pedals(&inputs.driver), self.accelerator_floor);
        let torque = self
            .ecu
            .torque_command(pedals.accelerator, inputs.engine_speed);
        let brake = self.brake.torque(pedals.brake);
        write_outputs(store, &pedals, torque, self.tcu.gear(), brake);
    }

    /// One communication step: states to `t + h` with the inputs in `store` held, commands
    /// written to `store`.
    pub fn step(&mut self, store: &mut Store, step: f64) {
        let inputs = read_inputs(store);
        let control = self
            .speed_control
            .for_step(step, self.speed.parameters().kp);
        let pedals = full_pedal::apply(
            match control {
                SpeedControl::Continuous => self.speed.advance(&inputs.driver, step),
                SpeedControl::Sampled => self.speed.advance_sampled(
                    &inputs.driver,
                    step,
                    &self.car,
                    &DrivelineState {
                        gear: usize::try_from(self.tcu.gear()).unwrap_or(0),
                        engine_speed_rad_s: inputs.engine_speed,
                    },
                ),
            },
            self.accelerator_floor,
        );
        // Looked up once for the ECU and the TCU's shift checks (the same engine data).
        let full_load = self.ecu.full_load_torque(inputs.engine_speed);
        let previous_gear = self.tcu.gear();
        let gear = self.tcu.advance_with_full_load(
            &TcuInputs {
                vehicle_speed: inputs.driver.vehicle_speed,
                accelerator_pedal: pedals.accelerator,
                braking: pedals.brake > 0.0,
                standstill_hold: pedals.standstill_hold,
                engine_speed: inputs.engine_speed,
            },
            step,
            full_load,
        );
        let torque = match control {
            SpeedControl::Continuous => self.ecu.advance_with_full_load(
                pedals.accelerator,
                inputs.engine_speed,
                full_load,
                step,
            ),
            // The coarse step's governor, on the car model's converter load in the new gear.
            SpeedControl::Sampled => {
                let (car, speed, gear) = (&self.car, inputs.driver.vehicle_speed, gear);
                let gear = usize::try_from(gear).unwrap_or(0);
                self.ecu.advance_implicit(
                    pedals.accelerator,
                    inputs.engine_speed,
                    full_load,
                    step,
                    |w| car.engine_load_and_slope(w, speed, gear),
                )
            }
        };
        if gear != previous_gear && gear != 0 && previous_gear != 0 {
            self.upshifting = gear > previous_gear;
        }
        // The plant's shift state at the start of the step.
        let shift_phase = store.integer[vr::SHIFT_PHASE as usize];
        let torque = self
            .ecu
            .shift_intervention(torque, shift_phase, self.upshifting);
        let brake = self.brake.torque(pedals.brake);
        write_outputs(store, &pedals, torque, gear, brake);
    }
}

impl Driver {
    pub fn new() -> Driver {
        Driver {
            controllers: None,
            large_step_warned: false,
        }
    }

    /// The controllers, once initialized.
    pub fn controllers(&self) -> Option<&Controllers> {
        self.controllers.as_ref()
    }
}

impl Default for Driver {
    fn default() -> Self {
        Driver::new()
    }
}

impl fmi2::Model for Driver {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn instantiate(_resource_dir: Option<&Path>) -> Result<Self, String> {
        Ok(Driver::new())
    }

    fn initialize(
        &mut self,
        store: &mut Store,
        _start_time: f64,
        log: &dyn Log,
    ) -> Result<(), String> {
        let (controllers, summary) = Controllers::from_store(store)?;
        controllers.write_current(store);
        log.log(LogLevel::Info, &summary);
        self.controllers = Some(controllers);
        self.large_step_warned = false;
        Ok(())
    }

    /// The restored controllers' parameters are checked as initialization checks them.
    fn check_restored(&self, store: &Store) -> Result<(), String> {
        if self.controllers.is_some() {
            Controllers::from_store(&mut store.clone())?;
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &dyn Log,
    ) -> Result<(), Failure> {
        let Some(controllers) = self.controllers.as_mut() else {
            return Err(Failure::Error(
                "driver: doStep before initialization".to_owned(),
            ));
        };
        let kp = controllers.speed.parameters().kp;
        let continuous = controllers.speed_control.for_step(step, kp) == SpeedControl::Continuous;
        if !self.large_step_warned && continuous && kp * step > LARGE_STEP_KP_TIMES_STEP {
            self.large_step_warned = true;
            log.log(
                LogLevel::Warning,
                &format!(
                    "driver: communication step {step} s at t = {time} s is large for driver.kp = {kp} s/m: \
                     the speed loop may oscillate; use a step of at most {:.3} s, a smaller driver.kp \
                     or the sampled driver (driver.speedControl = 0 or 2)",
                    LARGE_STEP_KP_TIMES_STEP / kp
                ),
            );
        }
        controllers.step(store, step);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use fmi2::Model;
    use std::cell::RefCell;

    /// Collects what the model logs.
    #[derive(Default)]
    struct Messages(RefCell<Vec<(LogLevel, String)>>);

    impl Log for Messages {
        fn log(&self, level: LogLevel, message: &str) {
            self.0.borrow_mut().push((level, message.to_owned()));
        }
    }

    fn store() -> Store {
        Store::from_start_values(&MODEL_INFO)
    }

    fn set_real(store: &mut Store, value_reference: u32, value: f64) {
        store.real[value_reference as usize] = value;
        store.assigned[value_reference as usize] = true;
    }

    fn real(store: &Store, value_reference: u32) -> f64 {
        store.real[value_reference as usize]
    }

    fn initialized(store: &mut Store) -> Driver {
        let mut driver = Driver::instantiate(None).unwrap();
        driver.initialize(store, 0.0, &Messages::default()).unwrap();
        driver
    }

    /// The reference vehicle with changes, written as a JSON vehicle file.
    fn vehicle_file(change: impl FnOnce(&mut VehicleData)) -> tempfile::NamedTempFile {
        let mut car = VehicleData::reference();
        change(&mut car);
        let file = tempfile::Builder::new().suffix(".json").tempfile().unwrap();
        std::fs::write(file.path(), serde_json::to_string(&car).unwrap()).unwrap();
        file
    }

    #[test]
    fn outputs_at_the_start_hold_the_car_in_first() {
        let mut s = store();
        let messages = Messages::default();
        let mut driver = Driver::instantiate(None).unwrap();
        driver.initialize(&mut s, 0.0, &messages).unwrap();
        // Trace and car at rest: brake held at 0.5 × 5150 N.m, no accelerator, 1st gear, and
        // the engine at idle with nothing for the governor to add.
        assert_eq!(real(&s, vr::ACCELERATOR_PEDAL), 0.0);
        assert_eq!(real(&s, vr::BRAKE_PEDAL), 0.5);
        assert_eq!(real(&s, vr::BRAKE_TORQUE_COMMAND), 2575.0);
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 1);
        assert_eq!(real(&s, vr::ENGINE_TORQUE_COMMAND), 0.0);
        // The vehicle-derived parameters read back as the values in use.
        assert_relative_eq!(real(&s, vr::IDLE_SPEED), 800.0 * RAD_PER_S_PER_RPM);
        assert_eq!(real(&s, vr::BRAKE_MAX_TORQUE), 5150.0);
        let log = messages.0.borrow();
        assert!(log[0].1.contains("built-in reference vehicle"), "{log:?}");
    }

    #[test]
    fn a_full_accelerator_floor_launches_from_standstill_with_full_torque() {
        let mut s = store();
        set_real(&mut s, vr::ACCELERATOR_FLOOR, 1.0);
        let mut driver = initialized(&mut s);
        // Trace and car at rest, yet full pedal, no brake, 1st gear from the start.
        assert_eq!(real(&s, vr::ACCELERATOR_PEDAL), 1.0);
        assert_eq!(real(&s, vr::BRAKE_PEDAL), 0.0);
        assert_eq!(real(&s, vr::BRAKE_TORQUE_COMMAND), 0.0);
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 1);
        // At 2000 rpm the command is the full-load torque there, as the ECU gives for a full
        // pedal; a car faster than the trace still gets it (the floor, not the PI).
        set_real(&mut s, vr::ENGINE_SPEED, 2000.0 * RAD_PER_S_PER_RPM);
        set_real(&mut s, vr::CYCLE_SPEED, 5.0);
        set_real(&mut s, vr::VEHICLE_SPEED, 8.0);
        driver
            .do_step(&mut s, 0.0, 0.01, &Messages::default())
            .unwrap();
        let full_load = driver
            .controllers()
            .unwrap()
            .ecu
            .full_load_torque(2000.0 * RAD_PER_S_PER_RPM);
        assert_eq!(real(&s, vr::ACCELERATOR_PEDAL), 1.0);
        assert_eq!(real(&s, vr::BRAKE_PEDAL), 0.0);
        assert_relative_eq!(
            real(&s, vr::ENGINE_TORQUE_COMMAND),
            full_load,
            epsilon = 1e-9
        );
    }

    #[test]
    fn neutral_at_standstill_is_read_from_its_boolean_parameter() {
        let mut s = store();
        s.boolean[vr::NEUTRAL_AT_STANDSTILL as usize] = true;
        s.assigned[vr::NEUTRAL_AT_STANDSTILL as usize] = true;
        let mut driver = initialized(&mut s);
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 0);
        // The trace moves off: 1st at once.
        set_real(&mut s, vr::CYCLE_SPEED, 0.5);
        driver
            .do_step(&mut s, 0.0, 0.01, &Messages::default())
            .unwrap();
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 1);
        assert!(real(&s, vr::ACCELERATOR_PEDAL) > 0.0);
    }

    /// A vehicle file's `shift_schedule.neutral_at_standstill` is the parameter's default; set,
    /// the parameter wins. The gear count is the file's.
    #[test]
    fn neutral_at_standstill_and_the_gear_count_come_from_the_vehicle_file() {
        let dir = std::env::temp_dir().join(format!("driver-neutral-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("neutral.toml");
        let six = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/fixtures/vehicles/six_speed.toml"
        );
        let text = std::fs::read_to_string(six).unwrap().replace(
            "[shift_schedule]",
            "[shift_schedule]\nneutral_at_standstill = true",
        );
        std::fs::write(&path, text).unwrap();
        let with_file = |s: &mut Store| {
            s.string[vr::VEHICLE_FILE as usize] = path.to_string_lossy().into_owned();
            s.assigned[vr::VEHICLE_FILE as usize] = true;
        };
        let mut s = store();
        with_file(&mut s);
        let driver = initialized(&mut s);
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 0);
        assert!(s.boolean[vr::NEUTRAL_AT_STANDSTILL as usize]);
        assert_eq!(driver.controllers().unwrap().tcu.schedule().gear_count(), 6);
        let mut s = store();
        with_file(&mut s);
        s.boolean[vr::NEUTRAL_AT_STANDSTILL as usize] = false;
        s.assigned[vr::NEUTRAL_AT_STANDSTILL as usize] = true;
        initialized(&mut s);
        assert_eq!(s.integer[vr::GEAR_COMMAND as usize], 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn shift_speed_scale_reaches_the_schedule_and_is_checked() {
        let mut s = store();
        set_real(&mut s, vr::SHIFT_SPEED_SCALE, 0.8);
        let driver = initialized(&mut s);
        let schedule = driver.controllers().unwrap().tcu.schedule();
        assert_eq!(schedule.speed_scale(), 0.8);
        // 1 → 2 at 10 % pedal: 8 mph instead of 10 mph.
        assert_relative_eq!(
            schedule.upshift_speed(1, 0.1).unwrap(),
            8.0 * vehicle::units::M_PER_S_PER_MPH,
            epsilon = 1e-12
        );
        let mut s = store();
        set_real(&mut s, vr::SHIFT_SPEED_SCALE, 0.0);
        let mut driver = Driver::instantiate(None).unwrap();
        let error = driver
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap_err();
        assert!(error.contains("tcu.shiftSpeedScale"), "{error}");
    }

    #[test]
    fn initialization_outputs_follow_the_inputs_and_are_idempotent() {
        let mut s = store();
        set_real(&mut s, vr::CYCLE_SPEED, 10.0);
        set_real(&mut s, vr::VEHICLE_SPEED, 9.97);
        set_real(&mut s, vr::ENGINE_SPEED, 3000.0 * RAD_PER_S_PER_RPM);
        let mut driver = initialized(&mut s);
        // 0.03 m/s slow: 0.3 pedal, 0.3 × 162.24 N.m at 3000 rpm.
        assert_relative_eq!(real(&s, vr::ACCELERATOR_PEDAL), 0.3, epsilon = 1e-9);
        assert_relative_eq!(real(&s, vr::ENGINE_TORQUE_COMMAND), 48.672, epsilon = 1e-6);
        let first = s.clone();
        driver
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap();
        assert_eq!(s, first);
    }

    #[test]
    fn do_step_writes_commands_from_the_inputs_at_the_start_of_the_step() {
        let mut s = store();
        let mut driver = initialized(&mut s);
        set_real(&mut s, vr::CYCLE_SPEED, 10.0);
        set_real(&mut s, vr::VEHICLE_SPEED, 9.98);
        set_real(&mut s, vr::ENGINE_SPEED, 2000.0 * RAD_PER_S_PER_RPM);
        driver
            .do_step(&mut s, 0.0, 0.01, &Messages::default())
            .unwrap();
        // kp e + I(t + h) = 10 · 0.02 + 1 · 0.02 · 0.01; no feed-forward (speedAhead unset).
        let pedal = 0.2 + 0.0002;
        assert_relative_eq!(real(&s, vr::ACCELERATOR_PEDAL), pedal, epsilon = 1e-12);
        assert_relative_eq!(
            real(&s, vr::ENGINE_TORQUE_COMMAND),
            pedal * 158.34,
            epsilon = 1e-9
        );
        assert_eq!(real(&s, vr::BRAKE_TORQUE_COMMAND), 0.0);
        // The trace 1 s ahead is 1.5 m/s faster: feed-forward 0.2 · 1.5 on top.
        set_real(&mut s, vr::CYCLE_SPEED_AHEAD, 11.5);
        driver
            .do_step(&mut s, 0.01, 0.01, &Messages::default())
            .unwrap();
        let pedal = 0.2 + 0.0004 + 0.3;
        assert_relative_eq!(real(&s, vr::ACCELERATOR_PEDAL), pedal, epsilon = 1e-12);
    }

    /// One step of a driver at 15 m/s behind a trace at 15.03 m/s (30 % pedal and rising), the
    /// engine at 2500 rpm, with the plant's shift phase given: the torque command and the gear.
    fn step_at_speed(driver: &mut Driver, s: &mut Store, t: f64, shift_phase: i32) -> (f64, i32) {
        set_real(s, vr::CYCLE_SPEED, 15.03);
        set_real(s, vr::VEHICLE_SPEED, 15.0);
        set_real(s, vr::ENGINE_SPEED, 2500.0 * RAD_PER_S_PER_RPM);
        s.integer[vr::SHIFT_PHASE as usize] = shift_phase;
        driver.do_step(s, t, 0.01, &Messages::default()).unwrap();
        (
            real(s, vr::ENGINE_TORQUE_COMMAND),
            s.integer[vr::GEAR_COMMAND as usize],
        )
    }

    #[test]
    fn the_torque_command_drops_in_an_upshift_s_inertia_phase_and_comes_back() {
        // Two drivers with the same inputs, one with the intervention switched off, the other
        // with the default reduction.
        let (mut plain_store, mut reduced_store) = (store(), store());
        set_real(&mut plain_store, vr::SHIFT_TORQUE_REDUCTION, 0.0);
        let mut plain = initialized(&mut plain_store);
        let mut reduced = initialized(&mut reduced_store);
        let kept = 1.0 - EcuParameters::DEFAULT_SHIFT_TORQUE_REDUCTION;
        assert!(kept < 1.0, "the intervention is on by default");
        let mut t = 0.0;
        let mut both = |phase: i32| {
            let (a, gear_a) = step_at_speed(&mut plain, &mut plain_store, t, phase);
            let (b, gear_b) = step_at_speed(&mut reduced, &mut reduced_store, t, phase);
            t += 0.01;
            assert_eq!(gear_a, gear_b);
            (a, b, gear_a)
        };
        // In first, before any upshift, an inertia phase (a downshift's) changes nothing.
        let (a, b, gear) = both(2);
        assert_eq!((a, b, gear), (a, a, 1));
        let mut gear = 1;
        for _ in 0..2000 {
            let (a, b, g) = both(0);
            assert_eq!(a, b);
            gear = g;
            if gear > 1 {
                break;
            }
        }
        assert!(gear > 1, "the TCU shifts up at 15 m/s");
        for _ in 0..10 {
            let (a, b, _) = both(1);
            assert_eq!(a, b, "torque phase");
        }
        for _ in 0..30 {
            let (a, b, _) = both(2);
            assert!(a > 0.0);
            assert_relative_eq!(b, kept * a, epsilon = 1e-9);
        }
        // The inertia phase has ended: the full command again, and after the shift the torque
        // phase of the next one is not reduced either.
        let (a, b, _) = both(0);
        assert_eq!(a, b);
        let (a, b, _) = both(1);
        assert_eq!(a, b);
    }

    #[test]
    fn assigned_parameters_override_the_vehicle_file() {
        let file = vehicle_file(|car| {
            car.engine.idle_speed_rpm = 900.0;
            car.wheel.max_brake_torque_nm = 4000.0;
        });
        let mut s = store();
        s.string[vr::VEHICLE_FILE as usize] = file.path().display().to_string();
        let messages = Messages::default();
        let mut driver = Driver::instantiate(None).unwrap();
        driver.initialize(&mut s, 0.0, &messages).unwrap();
        assert_relative_eq!(real(&s, vr::IDLE_SPEED), 900.0 * RAD_PER_S_PER_RPM);
        assert_eq!(real(&s, vr::BRAKE_TORQUE_COMMAND), 0.5 * 4000.0);
        assert!(messages.0.borrow()[0].1.contains("idle 900 rpm"));
        // Set explicitly: the parameter wins over the file.
        set_real(&mut s, vr::BRAKE_MAX_TORQUE, 3000.0);
        set_real(&mut s, vr::IDLE_SPEED, 750.0 * RAD_PER_S_PER_RPM);
        driver
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap();
        assert_eq!(real(&s, vr::BRAKE_TORQUE_COMMAND), 1500.0);
        let ecu = driver.controllers().unwrap().ecu.parameters();
        assert_relative_eq!(ecu.idle_speed, 750.0 * RAD_PER_S_PER_RPM);
    }

    #[test]
    fn bad_vehicle_files_are_refused_naming_file_and_field() {
        let mut s = store();
        s.string[vr::VEHICLE_FILE as usize] = "no/such/car.toml".to_owned();
        let err = Driver::instantiate(None)
            .unwrap()
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap_err();
        assert!(
            err.contains("vehicle.file") && err.contains("no/such/car.toml"),
            "{err}"
        );

        let file = vehicle_file(|car| car.engine.idle_speed_rpm = -5.0);
        s.string[vr::VEHICLE_FILE as usize] = file.path().display().to_string();
        let err = Driver::instantiate(None)
            .unwrap()
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap_err();
        assert!(err.contains(&file.path().display().to_string()), "{err}");
        assert!(err.contains("engine.idle_speed_rpm"), "{err}");

        // Valid for the plant but not for the TCU: up curve of 1st below the down curve of 2nd.
        let file = vehicle_file(|car| car.shift_schedule.down_mph[0] = vec![12.0; 6]);
        s.string[vr::VEHICLE_FILE as usize] = file.path().display().to_string();
        let err = Driver::instantiate(None)
            .unwrap()
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap_err();
        assert!(err.contains(&file.path().display().to_string()), "{err}");
        assert!(err.contains("shift_schedule"), "{err}");
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        for (value_reference, value, name) in [
            (vr::LOOK_AHEAD_TIME, 0.0, "driver.lookAheadTime"),
            (vr::KP, -1.0, "driver.kp"),
            (vr::COAST_BAND, 0.5, "driver.coastBand"),
            (vr::SHIFT_DELAY, -0.1, "tcu.shiftDelay"),
            (vr::IDLE_SPEED, 7000.0 * RAD_PER_S_PER_RPM, "ecu.idleSpeed"),
            (vr::BRAKE_MAX_TORQUE, -1.0, "brake.maxTorque"),
            (vr::ACCELERATOR_FLOOR, 1.5, "driver.acceleratorFloor"),
        ] {
            let mut s = store();
            set_real(&mut s, value_reference, value);
            let err = Driver::instantiate(None)
                .unwrap()
                .initialize(&mut s, 0.0, &Messages::default())
                .unwrap_err();
            assert!(err.contains(name), "{name}: {err}");
        }
    }

    #[test]
    fn do_step_before_initialization_is_an_error() {
        let mut s = store();
        let result = Driver::new().do_step(&mut s, 0.0, 0.01, &Messages::default());
        assert!(matches!(result, Err(Failure::Error(m)) if m.contains("before initialization")));
    }

    #[test]
    fn a_large_step_is_warned_about_once() {
        let mut s = store();
        s.integer[vr::SPEED_CONTROL as usize] = crate::variables::SPEED_CONTROL_CONTINUOUS;
        s.assigned[vr::SPEED_CONTROL as usize] = true;
        let mut driver = initialized(&mut s);
        let messages = Messages::default();
        for n in 0..3 {
            driver
                .do_step(&mut s, f64::from(n) * 0.01, 0.01, &messages)
                .unwrap();
        }
        assert!(messages.0.borrow().is_empty());
        for n in 0..3 {
            driver
                .do_step(&mut s, 0.03 + f64::from(n) * 0.05, 0.05, &messages)
                .unwrap();
        }
        let log = messages.0.borrow();
        assert_eq!(log.len(), 1);
        assert_eq!(log[0].0, LogLevel::Warning);
        assert!(log[0].1.contains("0.025 s"), "{}", log[0].1);
    }

    #[test]
    fn the_automatic_choice_samples_large_steps_without_a_warning() {
        let mut s = store();
        let mut driver = initialized(&mut s);
        let control = driver.controllers().unwrap().speed_control;
        assert_eq!(control, SpeedControlChoice::Automatic);
        assert_eq!(control.for_step(0.01, 10.0), SpeedControl::Continuous);
        assert_eq!(control.for_step(0.025, 10.0), SpeedControl::Continuous);
        assert_eq!(control.for_step(0.05, 10.0), SpeedControl::Sampled);
        let messages = Messages::default();
        set_real(&mut s, vr::CYCLE_SPEED, 10.0);
        set_real(&mut s, vr::CYCLE_SPEED_AHEAD, 10.0);
        set_real(&mut s, vr::VEHICLE_SPEED, 9.9);
        set_real(&mut s, vr::ENGINE_SPEED, 2000.0 * RAD_PER_S_PER_RPM);
        driver.do_step(&mut s, 0.0, 0.1, &messages).unwrap();
        assert!(messages.0.borrow().is_empty());
        // 0.1 m/s slow on a level trace: the sampled driver asks for 0.5 / 0.1 x 0.1 = 0.5
        // m/s2 on top of the road load, far less than the continuous PI's full pedal.
        let pedal = real(&s, vr::ACCELERATOR_PEDAL);
        assert!(pedal > 0.0 && pedal < 1.0, "{pedal}");
        assert!(driver.controllers().unwrap().speed.sampled_integral() > 0.0);
        // A value outside 0..2 is refused by name.
        let mut s = store();
        s.integer[vr::SPEED_CONTROL as usize] = 3;
        s.assigned[vr::SPEED_CONTROL as usize] = true;
        let error = Driver::instantiate(None)
            .unwrap()
            .initialize(&mut s, 0.0, &Messages::default())
            .unwrap_err();
        assert!(error.contains("driver.speedControl"), "{error}");
    }

    #[test]
    fn a_snapshot_restores_the_controller_states() {
        let mut s = store();
        let mut driver = initialized(&mut s);
        set_real(&mut s, vr::CYCLE_SPEED, 5.0);
        set_real(&mut s, vr::VEHICLE_SPEED, 4.99);
        for n in 0..100 {
            driver
                .do_step(&mut s, f64::from(n) * 0.01, 0.01, &Messages::default())
                .unwrap();
        }
        let snapshot = serde_json::to_string(&driver).unwrap();
        let (mut a, mut b) = (s.clone(), s.clone());
        driver
            .do_step(&mut a, 1.0, 0.01, &Messages::default())
            .unwrap();
        let mut restored: Driver = serde_json::from_str(&snapshot).unwrap();
        restored
            .do_step(&mut b, 1.0, 0.01, &Messages::default())
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(restored, driver);
    }
}
