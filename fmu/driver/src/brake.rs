//! The brake controller: brake pedal → service-brake torque at the wheels.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrakeController {
    /// Total service-brake torque at full pedal, all wheels, N.m.
    max_torque: f64,
}

impl BrakeController {
    /// The error names the parameter.
    pub fn new(max_torque: f64) -> Result<Self, String> {
        if !(max_torque.is_finite() && max_torque >= 0.0) {
            return Err(format!(
                "brake.maxTorque = {max_torque} N.m: must be finite and >= 0"
            ));
        }
        Ok(BrakeController { max_torque })
    }

    pub fn max_torque(&self) -> f64 {
        self.max_torque
    }

    /// Brake torque for `pedal` (clamped to 0..1), N.m.
    pub fn torque(&self, pedal: f64) -> f64 {
        pedal.clamp(0.0, 1.0) * self.max_torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_is_pedal_times_maximum() {
        let brake = BrakeController::new(4000.0).unwrap();
        assert_eq!(brake.torque(0.0), 0.0);
        assert_eq!(brake.torque(0.25), 1000.0);
        assert_eq!(brake.torque(1.0), 4000.0);
        // Outside 0..1 the pedal is at its stop.
        assert_eq!(brake.torque(1.5), 4000.0);
        assert_eq!(brake.torque(-0.2), 0.0);
    }

    #[test]
    fn bad_maximum_is_refused() {
        assert!(
            BrakeController::new(-1.0)
                .unwrap_err()
                .contains("brake.maxTorque")
        );
        assert!(BrakeController::new(f64::INFINITY).is_err());
    }
}
