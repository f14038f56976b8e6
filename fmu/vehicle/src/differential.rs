//! The differential (final drive): one ratio and one efficiency, loss in the direction of power
//! flow (see [`crate::gearing`]).

use crate::data::{DataError, DifferentialData};
use crate::gearing::Gearing;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Differential {
    pub gearing: Gearing,
}

impl Differential {
    pub fn new(data: &DifferentialData) -> Result<Differential, DataError> {
        data.validate()?;
        Ok(Differential {
            gearing: Gearing {
                ratio: data.ratio,
                efficiency: data.efficiency,
            },
        })
    }

    /// Wheel (output) torque for a torque at the propeller shaft turning at `input_speed_rad_s`.
    #[inline]
    pub fn output_torque(&self, input_torque_nm: f64, input_speed_rad_s: f64) -> f64 {
        self.gearing
            .output_torque(input_torque_nm, input_speed_rad_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::VehicleData;

    #[test]
    fn power_is_conserved_less_the_efficiency_both_ways() {
        let d = Differential::new(&VehicleData::reference().differential).unwrap();
        assert_eq!(d.gearing.ratio, 3.73);
        let speed = 373.0;
        let wheel_speed = d.gearing.output_speed(speed);
        assert!((wheel_speed - 100.0).abs() < 1e-12);
        // Driving.
        let out = d.output_torque(200.0, speed) * wheel_speed;
        assert!((out - 0.99 * 200.0 * speed).abs() < 1e-9);
        // Driven by the wheels.
        let out = d.output_torque(-200.0, speed) * wheel_speed;
        assert!((-200.0 * speed - 0.99 * out).abs() < 1e-9);
    }
}
