//! A gear pair with a ratio and an efficiency, shared by the transmission and the
//! differential. The efficiency loss applies in the direction of power flow: driving
//! (power from input to output) the output torque is `ratio x efficiency x input torque`;
//! driven (overrun, power from output to input) the input receives `efficiency` of the output
//! power, so the output torque is `ratio / efficiency x input torque`. Both directions lose
//! power. With no speed (standstill) the torque is treated as driving.

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gearing {
    /// Input speed / output speed.
    pub ratio: f64,
    pub efficiency: f64,
}

impl Gearing {
    #[inline]
    pub fn input_speed(&self, output_speed_rad_s: f64) -> f64 {
        output_speed_rad_s * self.ratio
    }

    #[inline]
    pub fn output_speed(&self, input_speed_rad_s: f64) -> f64 {
        input_speed_rad_s / self.ratio
    }

    /// Output torque for a torque applied at the input turning at `input_speed_rad_s`.
    #[inline]
    pub fn output_torque(&self, input_torque_nm: f64, input_speed_rad_s: f64) -> f64 {
        let driving = input_torque_nm * input_speed_rad_s >= 0.0;
        let factor = if driving {
            self.efficiency
        } else {
            1.0 / self.efficiency
        };
        input_torque_nm * self.ratio * factor
    }

    /// Power lost: input power minus output power (never negative).
    #[inline]
    pub fn loss_power_w(&self, input_torque_nm: f64, input_speed_rad_s: f64) -> f64 {
        let output_torque = self.output_torque(input_torque_nm, input_speed_rad_s);
        input_torque_nm * input_speed_rad_s - output_torque * self.output_speed(input_speed_rad_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAIR: Gearing = Gearing {
        ratio: 3.0,
        efficiency: 0.9,
    };

    #[test]
    fn driving_output_power_is_input_power_times_efficiency() {
        let (torque, speed) = (100.0, 300.0);
        let out_power = PAIR.output_torque(torque, speed) * PAIR.output_speed(speed);
        assert!((out_power - 0.9 * torque * speed).abs() < 1e-9);
        assert!((PAIR.loss_power_w(torque, speed) - 0.1 * torque * speed).abs() < 1e-9);
    }

    #[test]
    fn driven_input_power_is_output_power_times_efficiency() {
        // The output drives the input: negative torque at positive speed.
        let (torque, speed) = (-100.0, 300.0);
        let out_power = PAIR.output_torque(torque, speed) * PAIR.output_speed(speed);
        let in_power = torque * speed;
        // Both powers negative (flowing backwards); the input gets 90 % of what the output gives.
        assert!((in_power - 0.9 * out_power).abs() < 1e-9);
        assert!(PAIR.loss_power_w(torque, speed) > 0.0);
    }

    #[test]
    fn speeds_follow_the_ratio() {
        assert_eq!(PAIR.input_speed(10.0), 30.0);
        assert_eq!(PAIR.output_speed(30.0), 10.0);
        assert!((PAIR.output_torque(10.0, 0.0) - 27.0).abs() < 1e-12);
    }
}
