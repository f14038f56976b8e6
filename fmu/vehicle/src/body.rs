//! The car body on the road: the road load
//! `F = 1/2 rho Af Cd (v + v_wind)|v + v_wind| + Cr M g cos(a) + M g sin(a)`, `a = atan(grade)`,
//! with the rolling term only while the car moves or is pushed (at standstill rolling
//! resistance is a static reaction, resolved with the brakes in [`crate::wheel`]).

use crate::data::{BodyData, DataError};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    pub mass_kg: f64,
    pub drag_coefficient: f64,
    pub frontal_area_m2: f64,
    pub rolling_resistance_coefficient: f64,
    pub air_density_kg_per_m3: f64,
    pub gravity_m_per_s2: f64,
}

/// The road-load terms that depend only on the road (grade) and the wind: computed once per
/// communication step, since those inputs are held over it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadConditions {
    /// `1/2 rho Af Cd`.
    pub aero_coefficient_kg_per_m: f64,
    /// Head wind positive.
    pub wind_speed_m_s: f64,
    /// `M g sin(a)`, positive uphill.
    pub grade_force_n: f64,
    /// `Cr M g cos(a)`: the rolling resistance while moving, its static capacity at rest.
    pub rolling_force_n: f64,
    /// `M g cos(a)`.
    pub normal_force_n: f64,
}

impl RoadConditions {
    /// Aerodynamic drag at a speed, signed against the air speed.
    #[inline]
    pub fn aero_force_n(&self, speed_m_s: f64) -> f64 {
        let air_speed = speed_m_s + self.wind_speed_m_s;
        self.aero_coefficient_kg_per_m * air_speed * air_speed.abs()
    }
}

impl Body {
    pub fn new(data: &BodyData) -> Result<Body, DataError> {
        data.validate()?;
        Ok(Body {
            mass_kg: data.mass_kg,
            drag_coefficient: data.drag_coefficient,
            frontal_area_m2: data.frontal_area_m2,
            rolling_resistance_coefficient: data.rolling_resistance_coefficient,
            air_density_kg_per_m3: data.air_density_kg_per_m3,
            gravity_m_per_s2: data.gravity_m_per_s2,
        })
    }

    /// The road-load terms for a grade (rise over run) and a head wind.
    pub fn road_conditions(&self, grade: f64, wind_speed_m_s: f64) -> RoadConditions {
        let angle = grade.atan();
        let weight = self.mass_kg * self.gravity_m_per_s2;
        RoadConditions {
            aero_coefficient_kg_per_m: 0.5
                * self.air_density_kg_per_m3
                * self.frontal_area_m2
                * self.drag_coefficient,
            wind_speed_m_s,
            grade_force_n: weight * angle.sin(),
            rolling_force_n: self.rolling_resistance_coefficient * weight * angle.cos(),
            normal_force_n: weight * angle.cos(),
        }
    }

    /// The road load of a moving car (the formula above, rolling resistance against the
    /// direction of motion); at exactly zero speed the rolling term is left out.
    pub fn road_load_n(&self, speed_m_s: f64, grade: f64, wind_speed_m_s: f64) -> f64 {
        let road = self.road_conditions(grade, wind_speed_m_s);
        let rolling = if speed_m_s == 0.0 {
            0.0
        } else {
            road.rolling_force_n * speed_m_s.signum()
        };
        road.aero_force_n(speed_m_s) + rolling + road.grade_force_n
    }

    /// Kinetic energy of the car at a speed.
    #[inline]
    pub fn kinetic_energy_j(&self, speed_m_s: f64) -> f64 {
        0.5 * self.mass_kg * speed_m_s * speed_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::VehicleData;

    fn reference() -> Body {
        Body::new(&VehicleData::reference().body).unwrap()
    }

    #[test]
    fn road_load_matches_the_formula_by_hand() {
        let body = reference();
        // 25 m/s, 3 m/s head wind, 5 % grade.
        // aero = 0.5 * 1.225 * 2.0 * 0.33 * 28^2 = 316.932 N
        // a = atan(0.05) = 0.0499583957 rad; cos a = 0.9987523389, sin a = 0.0499376169
        // rolling = 0.015 * 1500 * 9.81 * cos a = 220.4496 N
        // grade = 1500 * 9.81 * sin a = 734.8320 N
        let expected = 316.932 + 220.449_610_0 + 734.832_033_3;
        let load = body.road_load_n(25.0, 0.05, 3.0);
        assert!((load - expected).abs() < 1e-3, "{load}");
    }

    #[test]
    fn tail_wind_faster_than_the_car_pushes_it() {
        let body = reference();
        // Car at 2 m/s, 5 m/s tail wind: air speed -3 m/s pushes forward.
        let road = body.road_conditions(0.0, -5.0);
        let aero = road.aero_force_n(2.0);
        assert!((aero + 0.5 * 1.225 * 2.0 * 0.33 * 9.0).abs() < 1e-12);
    }

    #[test]
    fn rolling_resistance_opposes_motion_and_vanishes_at_rest() {
        let body = reference();
        let rolling = 0.015 * 1500.0 * 9.81;
        let aero_1 = 0.5 * 1.225 * 2.0 * 0.33;
        assert!((body.road_load_n(1.0, 0.0, 0.0) - (rolling + aero_1)).abs() < 1e-9);
        assert!((body.road_load_n(-1.0, 0.0, 0.0) + (rolling + aero_1)).abs() < 1e-9);
        assert_eq!(body.road_load_n(0.0, 0.0, 0.0), 0.0);
        assert!((body.kinetic_energy_j(10.0) - 75_000.0).abs() < 1e-9);
    }
}
