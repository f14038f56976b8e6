//! What the sampled driver knows of the car (see [`crate::driver`]): its road load and inertia,
//! and the way from a wheel force to the pedals through the gear, the torque converter and the
//! engine's curves, all from the same vehicle data the powertrain runs.
//!
//! ```text
//! F_road(v)  = 1/2 rho Af Cd v|v| + Cr M g sign(v)           (level road, still air)
//! G          = i_gear i_diff / r                              (engine rad/s per m/s, in gear)
//! T_engine   = F r / (i_gear eta_gear i_diff eta_diff TR(SR)) + J_e G a
//! accelerator = T_engine / T_full(w_e)                        (T_engine > 0)
//! brake       = (F_coast - F) r / T_brake,max                 (F below the closed-throttle force)
//! ```
//!
//! `TR(SR)` is the converter's torque ratio at the speed ratio of the engine speed and the
//! turbine speed the car's speed gives in the gear; `J_e G a` the torque that accelerates the
//! engine's inertia along with the car. Below the force the engine's closed-throttle torque
//! gives (`F_coast`, through the gear pairs in overrun) the brakes make up the rest.

use serde::{Deserialize, Serialize};
use vehicle::body::Body;
use vehicle::data::{DataError, VehicleData};
use vehicle::differential::Differential;
use vehicle::engine::Engine;
use vehicle::torque_converter::TorqueConverter;
use vehicle::transmission::Transmission;

/// The car as the sampled driver's feed-forward sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CarModel {
    body: Body,
    engine: Engine,
    converter: TorqueConverter,
    transmission: Transmission,
    differential: Differential,
    wheel_radius_m: f64,
    brake_max_torque_nm: f64,
}

/// The pedals a wheel force needs, before the driver's split and limits: the accelerator as a
/// share of full load (above 1 when the engine cannot give it) or the brake as a share of the
/// brake's torque (above 1 likewise); at most one of them nonzero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PedalDemand {
    pub accelerator: f64,
    pub brake: f64,
}

impl CarModel {
    pub fn new(data: &VehicleData, brake_max_torque_nm: f64) -> Result<CarModel, DataError> {
        Ok(CarModel {
            body: Body::new(&data.body)?,
            engine: Engine::new(&data.engine)?,
            converter: TorqueConverter::new(&data.torque_converter)?,
            transmission: Transmission::new(&data.transmission)?,
            differential: Differential::new(&data.differential)?,
            wheel_radius_m: data.wheel.radius_m,
            brake_max_torque_nm,
        })
    }

    pub fn mass_kg(&self) -> f64 {
        self.body.mass_kg
    }

    /// The road load on a level road in still air at `speed`, N.
    pub fn road_load_n(&self, speed_m_s: f64) -> f64 {
        self.body.road_load_n(speed_m_s, 0.0, 0.0)
    }

    /// Engine speed per vehicle speed in `gear` (0 in neutral), rad/s per m/s.
    fn engine_speed_per_speed(&self, gear: usize) -> f64 {
        self.transmission.gearing(gear).map_or(0.0, |g| {
            g.ratio * self.differential.gearing.ratio / self.wheel_radius_m
        })
    }

    /// The torque the converter's pump takes from the engine at `engine_speed` with the car at
    /// `speed` in `gear` (the turbine turning with the wheels; nothing in neutral), N.m.
    pub fn engine_load_nm(&self, engine_speed_rad_s: f64, speed_m_s: f64, gear: usize) -> f64 {
        self.engine_load_and_slope(engine_speed_rad_s, speed_m_s, gear)
            .0
    }

    /// [`CarModel::engine_load_nm`] and its derivative with respect to the engine speed at the
    /// car's speed, N.m per rad/s (see `TorqueConverter::pump_torque_and_slope`).
    pub fn engine_load_and_slope(
        &self,
        engine_speed_rad_s: f64,
        speed_m_s: f64,
        gear: usize,
    ) -> (f64, f64) {
        if self.transmission.gearing(gear).is_none() {
            return (0.0, 0.0);
        }
        let turbine_speed = speed_m_s.max(0.0) * self.engine_speed_per_speed(gear);
        self.converter
            .pump_torque_and_slope(engine_speed_rad_s, turbine_speed)
    }

    /// The pedals that give the wheel force `force_n` at `speed` in `gear` with the engine at
    /// `engine_speed`, the car accelerating at `acceleration`. In neutral only the brakes act.
    pub fn pedals_for_force(
        &self,
        force_n: f64,
        speed_m_s: f64,
        engine_speed_rad_s: f64,
        gear: usize,
        acceleration_m_s2: f64,
    ) -> PedalDemand {
        let brake_for = |force: f64| PedalDemand {
            accelerator: 0.0,
            brake: (-force * self.wheel_radius_m / self.brake_max_torque_nm).max(0.0),
        };
        let Some(gearing) = self.transmission.gearing(gear) else {
            return brake_for(force_n);
        };
        let final_drive = self.differential.gearing;
        let ratio = gearing.ratio * final_drive.ratio;
        let efficiency = gearing.efficiency * final_drive.efficiency;
        let engine_speed = engine_speed_rad_s.max(self.engine.idle_speed_rad_s());
        // The engine's braking at closed throttle, through the gears in overrun.
        let coast_force = self.engine.closed_throttle_torque_nm(engine_speed) * ratio
            / efficiency
            / self.wheel_radius_m;
        if force_n <= coast_force.min(0.0) {
            return brake_for(force_n - coast_force);
        }
        let turbine_speed = speed_m_s.max(0.0) * self.engine_speed_per_speed(gear);
        let speed_ratio = TorqueConverter::speed_ratio(engine_speed, turbine_speed).min(1.0);
        let torque_ratio = self.converter.torque_ratio(speed_ratio).max(1.0);
        let engine_torque = force_n * self.wheel_radius_m / (ratio * efficiency * torque_ratio)
            + self.engine.inertia_kg_m2()
                * self.engine_speed_per_speed(gear)
                * acceleration_m_s2.max(0.0);
        let full_load = self.engine.max_torque_nm(engine_speed);
        PedalDemand {
            accelerator: if full_load > 0.0 {
                (engine_torque / full_load).max(0.0)
            } else {
                1.0
            },
            brake: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn reference() -> CarModel {
        CarModel::new(&VehicleData::reference(), 5150.0).unwrap()
    }

    #[test]
    fn road_load_is_drag_plus_rolling() {
        let car = reference();
        let data = VehicleData::reference().body;
        let v = 20.0;
        // The reference car gives its road load by shape and tyres.
        let (area, drag, rolling) = (
            data.frontal_area_m2.unwrap(),
            data.drag_coefficient.unwrap(),
            data.rolling_resistance_coefficient.unwrap(),
        );
        let expected = 0.5 * data.air_density_kg_per_m3 * area * drag * v * v
            + rolling * data.mass_kg * data.gravity_m_per_s2;
        assert_relative_eq!(car.road_load_n(v), expected, epsilon = 1e-9);
    }

    #[test]
    fn the_accelerator_gives_the_force_through_gear_and_converter() {
        let car = reference();
        let data = VehicleData::reference();
        // At coupling (speed ratio 1: torque ratio 1) with no acceleration the engine torque
        // is the wheel torque over ratios and efficiencies.
        let gear = 3;
        let per_speed = car.engine_speed_per_speed(gear);
        let speed = 15.0;
        let engine_speed = per_speed * speed;
        let force = 800.0;
        let demand = car.pedals_for_force(force, speed, engine_speed, gear, 0.0);
        let ratio = data.transmission.gear_ratios[gear - 1] * data.differential.ratio;
        let efficiency =
            data.transmission.efficiency_in_gear(gear).unwrap() * data.differential.efficiency;
        let engine_torque = force * data.wheel.radius_m / (ratio * efficiency);
        let full = Engine::new(&data.engine)
            .unwrap()
            .max_torque_nm(engine_speed);
        assert_relative_eq!(demand.accelerator, engine_torque / full, epsilon = 1e-9);
        assert_eq!(demand.brake, 0.0);
        // At stall the converter multiplies the torque: less pedal for the same force.
        let stalled = car.pedals_for_force(force, 0.0, engine_speed, gear, 0.0);
        assert!(stalled.accelerator < demand.accelerator);
    }

    #[test]
    fn the_engine_s_load_is_the_converter_s_pump_torque() {
        let car = reference();
        let converter = TorqueConverter::new(&VehicleData::reference().torque_converter).unwrap();
        let idle = vehicle::units::rpm_to_rad_per_s(800.0);
        // At standstill in gear: the converter at stall.
        let stall = converter.torques(idle, 0.0).pump_torque_nm;
        assert!(stall > 40.0);
        assert_eq!(car.engine_load_nm(idle, 0.0, 1), stall);
        // Rolling in 2nd: the turbine turns with the wheels, so the pump takes less.
        let turbine = 3.0 * car.engine_speed_per_speed(2);
        let rolling = car.engine_load_nm(idle, 3.0, 2);
        assert_eq!(rolling, converter.torques(idle, turbine).pump_torque_nm);
        assert!(rolling < stall);
        // Neutral: nothing.
        assert_eq!(car.engine_load_nm(idle, 3.0, 0), 0.0);
    }

    #[test]
    fn a_deceleration_beyond_the_engine_s_braking_takes_the_brakes() {
        let car = reference();
        let radius = VehicleData::reference().wheel.radius_m;
        let demand = car.pedals_for_force(-3000.0, 10.0, 150.0, 2, -2.0);
        assert_eq!(demand.accelerator, 0.0);
        assert!(demand.brake > 0.0 && demand.brake < 3000.0 * radius / 5150.0);
        // In neutral the brakes alone.
        let neutral = car.pedals_for_force(-3000.0, 10.0, 150.0, 0, -2.0);
        assert!(neutral.brake > demand.brake);
    }
}
