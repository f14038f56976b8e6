//! The torque converter: pump (engine side) and turbine (gearbox side) torques from the two
//! speeds, through the speed-ratio tables.
//!
//! Driving (turbine at or below pump speed), with SR = turbine / pump speed:
//! pump torque = K(SR) x n_pump[rpm]^2, turbine torque = TR(SR) x pump torque.
//!
//! Overrun (turbine faster than pump: the wheels drive the engine): the converter is used
//! backwards, the turbine acting as the pump. Torque flows from turbine to pump, with the
//! capacity factor at the inverse ratio 1/SR and the turbine speed, and no multiplication:
//! pump torque = turbine torque = -K(1/SR) x n_turbine[rpm]^2 (TR = 1; a converter's stator
//! freewheels in this direction, so it multiplies nothing). Since K(1) = 0 (checked by the data)
//! both branches give zero at SR = 1, and with K linear near 1 their slopes match there too, so
//! the torque is smooth through coupling.
//!
//! Pump speed near zero: the ratio is taken against the faster of the two shafts, so it is
//! always finite; with both shafts at rest nothing is transmitted. A turbine turning backwards
//! (SR < 0) is treated as stalled (the tables hold their SR = 0 values).

use crate::data::{DataError, TorqueConverterData};
use crate::table::Table1;
use crate::units::{RAD_PER_S_PER_RPM, rad_per_s_to_rpm};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConverterTorques {
    /// Torque the converter takes from the engine (negative in overrun: it drives the engine).
    pub pump_torque_nm: f64,
    /// Torque the converter gives to the gearbox input (negative in overrun).
    pub turbine_torque_nm: f64,
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TorqueConverter {
    torque_ratio: Table1,
    capacity_factor_nm_per_rpm2: Table1,
}

impl TorqueConverter {
    pub fn new(data: &TorqueConverterData) -> Result<TorqueConverter, DataError> {
        data.validate()?;
        let invalid = |field: &str, e: crate::table::TableError| DataError::Invalid {
            path: None,
            field: field.to_string(),
            problem: e.to_string(),
        };
        Ok(TorqueConverter {
            torque_ratio: Table1::new(data.speed_ratio.clone(), data.torque_ratio.clone())
                .map_err(|e| invalid("torque_converter.torque_ratio", e))?,
            capacity_factor_nm_per_rpm2: Table1::new(
                data.speed_ratio.clone(),
                data.capacity_factor_nm_per_rpm2.clone(),
            )
            .map_err(|e| invalid("torque_converter.capacity_factor_nm_per_rpm2", e))?,
        })
    }

    /// Torque ratio TR at a speed ratio (table, held at its ends).
    #[inline]
    pub fn torque_ratio(&self, speed_ratio: f64) -> f64 {
        self.torque_ratio.eval(speed_ratio)
    }

    /// Capacity factor K [N.m/rpm^2] at a speed ratio (table, held at its ends).
    #[inline]
    pub fn capacity_factor_nm_per_rpm2(&self, speed_ratio: f64) -> f64 {
        self.capacity_factor_nm_per_rpm2.eval(speed_ratio)
    }

    /// Turbine / pump speed, the reported speed ratio: 0 with the pump at rest.
    #[inline]
    pub fn speed_ratio(pump_speed_rad_s: f64, turbine_speed_rad_s: f64) -> f64 {
        if pump_speed_rad_s > 0.0 {
            turbine_speed_rad_s / pump_speed_rad_s
        } else {
            0.0
        }
    }

    /// Pump and turbine torques at the given shaft speeds.
    #[inline(always)]
    pub fn torques(&self, pump_speed_rad_s: f64, turbine_speed_rad_s: f64) -> ConverterTorques {
        let pump = pump_speed_rad_s.max(0.0);
        if turbine_speed_rad_s <= pump {
            self.driving_torques(pump, turbine_speed_rad_s)
        } else {
            self.overrun_torques(pump, turbine_speed_rad_s)
        }
    }

    /// The pump torque at the given shaft speeds and its derivative with respect to the pump
    /// speed at a fixed turbine speed, N.m per rad/s, from the capacity factor's segment (the
    /// right-hand slope at a breakpoint). Driving, `T = K(w_t / w) n^2` gives
    /// `dT/dw = 2 K n / c - K' w_t n^2 / w^2` (`n = w / c`, `c` rad/s per rpm); in overrun
    /// `T = -K(w / w_t) n_t^2` gives `dT/dw = -K' n_t^2 / w_t`.
    #[inline]
    pub fn pump_torque_and_slope(
        &self,
        pump_speed_rad_s: f64,
        turbine_speed_rad_s: f64,
    ) -> (f64, f64) {
        // The branches of `torques`: driving (a pump at rest passes nothing), or overrun.
        let pump = pump_speed_rad_s.max(0.0);
        if turbine_speed_rad_s <= pump {
            if pump <= 0.0 {
                return (0.0, 0.0);
            }
            let (k, k_slope) = self
                .capacity_factor_nm_per_rpm2
                .value_and_slope(turbine_speed_rad_s / pump);
            let n = rad_per_s_to_rpm(pump);
            let torque = k * n * n;
            let slope = 2.0 * k * n / RAD_PER_S_PER_RPM
                - k_slope * turbine_speed_rad_s * n * n / (pump * pump);
            (torque, slope)
        } else {
            let (k, k_slope) = self
                .capacity_factor_nm_per_rpm2
                .value_and_slope(pump / turbine_speed_rad_s);
            let n_t = rad_per_s_to_rpm(turbine_speed_rad_s);
            (-k * n_t * n_t, -k_slope * n_t * n_t / turbine_speed_rad_s)
        }
    }

    #[inline(always)]
    fn driving_torques(&self, pump_rad_s: f64, turbine_rad_s: f64) -> ConverterTorques {
        if pump_rad_s <= 0.0 {
            return ConverterTorques {
                pump_torque_nm: 0.0,
                turbine_torque_nm: 0.0,
            };
        }
        // Both tables share the speed-ratio axis: locate once.
        let at_ratio = self.torque_ratio.segment(turbine_rad_s / pump_rad_s);
        let pump_rpm = rad_per_s_to_rpm(pump_rad_s);
        let capacity = self.capacity_factor_nm_per_rpm2.eval_segment(at_ratio);
        let pump_torque = capacity * pump_rpm * pump_rpm;
        ConverterTorques {
            pump_torque_nm: pump_torque,
            turbine_torque_nm: self.torque_ratio.eval_segment(at_ratio) * pump_torque,
        }
    }

    #[inline(always)]
    fn overrun_torques(&self, pump_rad_s: f64, turbine_rad_s: f64) -> ConverterTorques {
        let inverse_ratio = pump_rad_s / turbine_rad_s;
        let turbine_rpm = rad_per_s_to_rpm(turbine_rad_s);
        let torque = -self.capacity_factor_nm_per_rpm2(inverse_ratio) * turbine_rpm * turbine_rpm;
        ConverterTorques {
            pump_torque_nm: torque,
            turbine_torque_nm: torque,
        }
    }

    /// A bound on how steeply the pump torque changes with the pump speed over
    /// `lo_rad_s..=hi_rad_s` (`0 < lo <= hi`) at a turbine speed, in N.m per rad/s, from the
    /// capacity factor's values and slopes on the speed ratios that interval covers. Driving,
    /// `T = K(w_t / w) n^2` gives `dT/dw = (2 w K - K' w_t) / c^2` (`c` rad/s per rpm); in
    /// overrun `T = -K(w / w_t) n_t^2` gives `dT/dw = -K' w_t / c^2`. `None` when the interval
    /// holds the turbine speed (the two branches meet there) or is not positive.
    #[inline]
    pub fn pump_torque_slope_bound(
        &self,
        lo_rad_s: f64,
        hi_rad_s: f64,
        turbine_speed_rad_s: f64,
    ) -> Option<f64> {
        let t = turbine_speed_rad_s;
        if !(lo_rad_s > 0.0 && lo_rad_s <= hi_rad_s && hi_rad_s.is_finite() && t.is_finite()) {
            return None;
        }
        let per_rpm2 = 1.0 / (RAD_PER_S_PER_RPM * RAD_PER_S_PER_RPM);
        if t <= lo_rad_s {
            let (a, b) = (t / lo_rad_s, t / hi_rad_s);
            let k = self
                .capacity_factor_nm_per_rpm2
                .bounds_over(a.min(b), a.max(b));
            Some((2.0 * hi_rad_s * k.max_abs_value + k.max_abs_slope * t.abs()) * per_rpm2)
        } else if t > hi_rad_s {
            let k = self
                .capacity_factor_nm_per_rpm2
                .bounds_over(lo_rad_s / t, hi_rad_s / t);
            Some(k.max_abs_slope * t * per_rpm2)
        } else {
            None
        }
    }

    /// Power dissipated in the converter: pump power in minus turbine power out (never
    /// negative).
    #[inline]
    pub fn loss_power_w(
        torques: &ConverterTorques,
        pump_speed_rad_s: f64,
        turbine_speed_rad_s: f64,
    ) -> f64 {
        torques.pump_torque_nm * pump_speed_rad_s - torques.turbine_torque_nm * turbine_speed_rad_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::VehicleData;
    use crate::units::rpm_to_rad_per_s;

    fn reference() -> (TorqueConverter, TorqueConverterData) {
        let data = VehicleData::reference().torque_converter;
        (TorqueConverter::new(&data).unwrap(), data)
    }

    #[test]
    fn the_pump_torque_s_slope_is_its_derivative_driving_and_in_overrun() {
        let (converter, _) = reference();
        let pump = |w: f64, t: f64| converter.torques(w, t).pump_torque_nm;
        for (w, t) in [
            (150.0, 40.0),
            (200.0, 150.0),
            (90.0, 85.0),
            (120.0, 160.0),
            (60.0, 200.0),
        ] {
            let (torque, slope) = converter.pump_torque_and_slope(w, t);
            assert_eq!(torque, pump(w, t), "{w} {t}");
            let h = 1e-6 * w;
            let central = (pump(w + h, t) - pump(w - h, t)) / (2.0 * h);
            assert!(
                (slope - central).abs() <= 1e-5 * central.abs().max(1.0),
                "{w} {t}: {slope} against {central}"
            );
        }
        assert_eq!(converter.pump_torque_and_slope(0.0, 0.0), (0.0, 0.0));
    }

    #[test]
    fn tables_hold_their_points() {
        let (tc, data) = reference();
        for (i, &sr) in data.speed_ratio.iter().enumerate() {
            assert_eq!(tc.torque_ratio(sr), data.torque_ratio[i]);
            assert_eq!(
                tc.capacity_factor_nm_per_rpm2(sr),
                data.capacity_factor_nm_per_rpm2[i]
            );
        }
        // Between points: linear.
        assert!((tc.torque_ratio(0.25) - 0.5 * (2.232 + 1.5462)).abs() < 1e-12);
    }

    #[test]
    fn stall_torques_follow_k_times_rpm_squared_and_tr() {
        let (tc, _) = reference();
        let pump = rpm_to_rad_per_s(2000.0);
        let t = tc.torques(pump, 0.0);
        let expected_pump = 7.2558e-05 * 2000.0 * 2000.0;
        assert!((t.pump_torque_nm - expected_pump).abs() < 1e-9);
        assert!((t.turbine_torque_nm - 2.232 * expected_pump).abs() < 1e-9);
        // SR = 0.8 at 3000 rpm.
        let t = tc.torques(rpm_to_rad_per_s(3000.0), rpm_to_rad_per_s(2400.0));
        let expected_pump = 5.1331e-05 * 9.0e6;
        assert!((t.pump_torque_nm - expected_pump).abs() < 1e-6);
        assert!((t.turbine_torque_nm - 1.1528 * expected_pump).abs() < 1e-6);
    }

    #[test]
    fn overrun_mirrors_the_table_with_the_turbine_speed() {
        let (tc, _) = reference();
        // Turbine at 2000 rpm, pump at 1600 rpm: inverse ratio 0.8.
        let t = tc.torques(rpm_to_rad_per_s(1600.0), rpm_to_rad_per_s(2000.0));
        let expected = -5.1331e-05 * 2000.0 * 2000.0;
        assert!((t.pump_torque_nm - expected).abs() < 1e-6);
        assert_eq!(t.turbine_torque_nm, t.pump_torque_nm);
    }

    #[test]
    fn torque_is_continuous_and_smooth_through_coupling() {
        let (tc, _) = reference();
        let pump = rpm_to_rad_per_s(2000.0);
        let at = |sr: f64| tc.torques(pump, sr * pump).pump_torque_nm;
        assert_eq!(at(1.0), 0.0);
        let eps = 1e-4;
        let below = at(1.0 - eps);
        let above = at(1.0 + eps);
        assert!(below > 0.0 && above < 0.0);
        // Slopes on both sides agree to first order (K linear near SR = 1).
        let slope_below = (at(1.0) - below) / eps;
        let slope_above = (above - at(1.0)) / eps;
        assert!(
            ((slope_above - slope_below) / slope_below).abs() < 1e-3,
            "{slope_below} {slope_above}"
        );
    }

    #[test]
    fn pump_at_rest_is_handled() {
        let (tc, _) = reference();
        let t = tc.torques(0.0, 0.0);
        assert_eq!((t.pump_torque_nm, t.turbine_torque_nm), (0.0, 0.0));
        // The wheels turn a stopped engine: full overrun capacity at inverse ratio 0.
        let t = tc.torques(0.0, rpm_to_rad_per_s(1000.0));
        assert!((t.pump_torque_nm + 7.2558e-05 * 1.0e6).abs() < 1e-9);
        assert_eq!(TorqueConverter::speed_ratio(0.0, 10.0), 0.0);
        // A turbine turning backwards is stalled for the tables.
        let pump = rpm_to_rad_per_s(1000.0);
        assert_eq!(tc.torques(pump, -5.0), tc.torques(pump, 0.0));
    }

    #[test]
    fn pump_torque_slope_bound_holds() {
        let (tc, _) = reference();
        for turbine_rpm in [-300.0, 0.0, 500.0, 1500.0, 2900.0, 4000.0] {
            let turbine = rpm_to_rad_per_s(turbine_rpm);
            for n in (100..=6000).step_by(13) {
                let lo = rpm_to_rad_per_s(n as f64);
                let hi = lo * 1.002;
                let Some(bound) = tc.pump_torque_slope_bound(lo, hi, turbine) else {
                    assert!(lo <= turbine && turbine < hi);
                    continue;
                };
                let rise =
                    tc.torques(hi, turbine).pump_torque_nm - tc.torques(lo, turbine).pump_torque_nm;
                assert!(
                    rise.abs() <= bound * (hi - lo) * (1.0 + 1e-9) + 1e-12,
                    "{n} rpm at {turbine_rpm}"
                );
            }
        }
        // Near coupling at high speed the capacity falls steeply: a large bound.
        let w = rpm_to_rad_per_s(3000.0);
        let steep = tc.pump_torque_slope_bound(w, w * 1.002, 0.965 * w).unwrap();
        assert!(steep > 10.0, "{steep}");
        assert_eq!(tc.pump_torque_slope_bound(0.0, 1.0, 0.0), None);
        assert_eq!(tc.pump_torque_slope_bound(w, w * 1.002, w * 1.001), None);
    }

    #[test]
    fn converter_never_creates_power() {
        let (tc, _) = reference();
        let pump = rpm_to_rad_per_s(2500.0);
        for k in 0..=300 {
            let turbine = pump * k as f64 / 200.0;
            let t = tc.torques(pump, turbine);
            let loss = TorqueConverter::loss_power_w(&t, pump, turbine);
            assert!(loss >= -1e-9, "SR {}: loss {loss}", k as f64 / 200.0);
        }
    }
}
