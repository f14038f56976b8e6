//! The driver model closing the loop around a point-mass car written here (not the powertrain
//! plant: the two FMU crates never link together). The car: the reference engine's torque
//! limits, a rigid driveline (gear × final drive, 89 % efficient) with a clutch slipping below
//! idle, service brakes that hold at standstill, drag and rolling resistance. The coupling is
//! the default system's: at each step the driver sees the trace and the car at t, then the car
//! runs t → t + h on the driver's commands.

use driver::Driver;
use driver::variables::vr;
use fmi2::{Log, LogLevel, Model, Store};
use vehicle::data::VehicleData;
use vehicle::engine::Engine;
use vehicle::units::M_PER_S_PER_MPH;

struct Quiet;

impl Log for Quiet {
    fn log(&self, _level: LogLevel, _message: &str) {}
}

struct PointMassCar {
    engine: Engine,
    gear_ratios: Vec<f64>,
    final_drive: f64,
    wheel_radius: f64,
    mass: f64,
    idle_speed: f64,
    speed: f64,
}

impl PointMassCar {
    fn reference() -> PointMassCar {
        let car = VehicleData::reference();
        PointMassCar {
            engine: Engine::new(&car.engine).unwrap(),
            gear_ratios: car.transmission.gear_ratios.clone(),
            final_drive: car.differential.ratio,
            wheel_radius: car.wheel.radius_m,
            mass: car.body.mass_kg,
            idle_speed: car.engine.idle_speed_rpm * std::f64::consts::PI / 30.0,
            speed: 0.0,
        }
    }

    fn ratio(&self, gear: i32) -> Option<f64> {
        usize::try_from(gear - 1)
            .ok()
            .and_then(|i| self.gear_ratios.get(i))
            .map(|r| r * self.final_drive)
    }

    fn engine_speed(&self, gear: i32) -> f64 {
        match self.ratio(gear) {
            Some(ratio) => (self.speed / self.wheel_radius * ratio).max(self.idle_speed),
            None => self.idle_speed,
        }
    }

    fn run(&mut self, torque_command: f64, gear: i32, brake_torque: f64, step: f64) {
        let substeps = 10;
        let h = step / f64::from(substeps);
        for _ in 0..substeps {
            let engine_torque = self
                .engine
                .operate(self.engine_speed(gear), torque_command)
                .torque_nm;
            let drive = self.ratio(gear).map_or(0.0, |ratio| {
                engine_torque * ratio * 0.89 / self.wheel_radius
            });
            let road = 0.5 * 1.225 * 0.33 * 2.0 * self.speed * self.speed + 0.015 * 1500.0 * 9.81;
            let brake = brake_torque / self.wheel_radius;
            if self.speed <= 0.0 && drive.abs() <= brake + road {
                self.speed = 0.0;
                continue;
            }
            let force = drive - road - brake;
            self.speed = (self.speed + h * force / self.mass).max(0.0);
        }
    }
}

/// A trace sampled at 1 Hz and interpolated linearly, as the master's cycle source does.
struct Trace(Vec<f64>);

impl Trace {
    fn at(&self, time: f64) -> f64 {
        let last = self.0.len() - 1;
        let t = time.clamp(0.0, last as f64);
        let i = (t.floor() as usize).min(last - 1);
        let f = t - i as f64;
        self.0[i] + f * (self.0[i + 1] - self.0[i])
    }

    /// The EPA band at `time`: ±2 mph about the highest and lowest trace speed within ±1 s.
    fn band(&self, time: f64) -> (f64, f64) {
        let (lo, hi) = (time - 1.0, time + 1.0);
        let mut speeds = vec![self.at(lo), self.at(hi)];
        let first = lo.max(0.0).ceil() as usize;
        let last = (hi.floor() as usize).min(self.0.len() - 1);
        speeds.extend((first..=last).map(|i| self.0[i]));
        let min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
        let max = speeds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let tolerance = 2.0 * M_PER_S_PER_MPH;
        (min - tolerance, max + tolerance)
    }
}

/// 0 → 15 m/s in 10 s (1.5 m/s²), 15 s at 15 m/s, back to rest in 10 s, 5 s stopped.
fn ramp_trace() -> Trace {
    let mut speeds = Vec::new();
    speeds.extend((0..=10).map(|t| 1.5 * f64::from(t)));
    speeds.extend(std::iter::repeat_n(15.0, 15));
    speeds.extend((1..=10).map(|t| 15.0 - 1.5 * f64::from(t)));
    speeds.extend(std::iter::repeat_n(0.0, 5));
    Trace(speeds)
}

#[derive(Debug)]
struct Run {
    rms_error: f64,
    max_error_moving: f64,
    outside_band_s: f64,
    gears: Vec<i32>,
    upshift_while_braking: bool,
    both_pedals: bool,
    final_speed: f64,
    final_brake_pedal: f64,
    final_gear: i32,
    final_accelerator: f64,
    /// Trace minus car speed at the end.
    final_error: f64,
}

fn drive(trace: &Trace, parameters: &[(u32, f64)]) -> Run {
    let step = 0.01;
    let mut store = Store::from_start_values(Driver::info());
    for &(value_reference, value) in parameters {
        store.real[value_reference as usize] = value;
        store.assigned[value_reference as usize] = true;
    }
    let mut car = PointMassCar::reference();
    let mut driver = Driver::instantiate(None).unwrap();
    driver.initialize(&mut store, 0.0, &Quiet).unwrap();
    let mut gear = store.integer[vr::GEAR_COMMAND as usize];
    let steps = ((trace.0.len() - 1) as f64 / step).round() as usize;
    let mut run = Run {
        rms_error: 0.0,
        max_error_moving: 0.0,
        outside_band_s: 0.0,
        gears: vec![gear],
        upshift_while_braking: false,
        both_pedals: false,
        final_speed: 0.0,
        final_brake_pedal: 0.0,
        final_gear: 0,
        final_accelerator: 0.0,
        final_error: 0.0,
    };
    let mut squared = 0.0;
    for n in 0..steps {
        let time = n as f64 * step;
        let inputs = [
            (vr::CYCLE_SPEED, trace.at(time)),
            (vr::CYCLE_SPEED_AHEAD, trace.at(time + 1.0)),
            (vr::VEHICLE_SPEED, car.speed),
            (vr::ENGINE_SPEED, car.engine_speed(gear)),
        ];
        for (value_reference, value) in inputs {
            store.real[value_reference as usize] = value;
            store.assigned[value_reference as usize] = true;
        }
        driver.do_step(&mut store, time, step, &Quiet).unwrap();
        let accelerator = store.real[vr::ACCELERATOR_PEDAL as usize];
        let brake_pedal = store.real[vr::BRAKE_PEDAL as usize];
        let new_gear = store.integer[vr::GEAR_COMMAND as usize];
        run.both_pedals |= accelerator > 0.0 && brake_pedal > 0.0;
        run.upshift_while_braking |= brake_pedal > 0.0 && new_gear > gear;
        if new_gear != gear {
            run.gears.push(new_gear);
            gear = new_gear;
        }
        car.run(
            store.real[vr::ENGINE_TORQUE_COMMAND as usize],
            gear,
            store.real[vr::BRAKE_TORQUE_COMMAND as usize],
            step,
        );
        let after = time + step;
        let error = trace.at(after) - car.speed;
        squared += error * error;
        if after > 1.0 && trace.at(after) > 0.0 {
            run.max_error_moving = run.max_error_moving.max(error.abs());
        }
        let (low, high) = trace.band(after);
        if car.speed < low || car.speed > high {
            run.outside_band_s += step;
        }
        run.final_accelerator = accelerator;
        run.final_brake_pedal = brake_pedal;
        run.final_error = error;
    }
    run.rms_error = (squared / steps as f64).sqrt();
    run.final_speed = car.speed;
    run.final_gear = gear;
    run
}

#[test]
fn follows_a_ramp_trace_and_stops_held_in_first() {
    let run = drive(&ramp_trace(), &[]);
    assert_eq!(run.outside_band_s, 0.0, "{run:?}");
    // The PI at kp = 10 keeps the car within a few cm/s of a 1.5 m/s² ramp.
    assert!(run.max_error_moving < 0.15, "{run:?}");
    assert!(run.rms_error < 0.05, "{run:?}");
    assert!(!run.both_pedals, "{run:?}");
    assert!(!run.upshift_while_braking, "{run:?}");
    // Up through the gears and back to 1st by the stop: 15 m/s = 33.6 mph is above the 1→2
    // point at any pedal up to 73 %.
    assert_eq!(run.gears.first(), Some(&1));
    assert!(run.gears.iter().max().is_some_and(|&g| g >= 2), "{run:?}");
    assert_eq!(run.final_gear, 1);
    // Held on the brakes at rest, no creeping.
    assert_eq!(run.final_speed, 0.0);
    assert_eq!(run.final_brake_pedal, 0.5);
    assert_eq!(run.final_accelerator, 0.0);
}

#[test]
fn feed_forward_improves_tracking() {
    let with = drive(&ramp_trace(), &[]);
    let without = drive(&ramp_trace(), &[(vr::FEED_FORWARD_GAIN, 0.0)]);
    assert!(
        with.rms_error < 0.9 * without.rms_error,
        "with {} m/s, without {} m/s",
        with.rms_error,
        without.rms_error
    );
}

#[test]
fn integral_term_removes_the_cruise_error() {
    // Up to 15 m/s and 20 s of cruise. Without the integral term the road load's pedal
    // (about 0.2) must come from a steady error of pedal / kp, about 0.02 m/s; with ki = 1
    // the error decays with kp / ki = 10 s.
    let mut trace = ramp_trace();
    trace.0.truncate(11);
    trace.0.extend(std::iter::repeat_n(15.0, 20));
    let without = drive(&trace, &[(vr::KI, 0.0), (vr::FEED_FORWARD_GAIN, 0.0)]);
    let pedal = without.final_accelerator;
    assert!(pedal > 0.1 && pedal < 0.4, "{without:?}");
    assert!(
        (without.final_error - pedal / 10.0).abs() < 0.1 * pedal / 10.0,
        "{without:?}"
    );
    let with = drive(&trace, &[(vr::FEED_FORWARD_GAIN, 0.0)]);
    assert!(
        with.final_error.abs() < 0.25 * without.final_error,
        "{with:?}"
    );
}
