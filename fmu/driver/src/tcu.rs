//! The transmission control unit: the gear command from the shift schedule.
//!
//! The schedule gives, for each gear, the vehicle speed above which to leave it upwards and
//! below which to leave it downwards, both against the accelerator pedal; the gap between a
//! gear's up curve and the next gear's down curve is the hysteresis. On top of the schedule:
//!
//! - a shift is made only once its condition has held for `shift_delay` without a break, and
//!   only after the current gear has been engaged for `dwell_time` (no gear hunting);
//! - no upshift while the brake pedal is pressed; downshifts follow the schedule as the car
//!   slows, and once it is held at standstill the gear goes straight to 1st;
//! - the car starts in 1st and never selects neutral, unless `neutral_at_standstill` asks for
//!   neutral while held stopped on the brakes. Leaving neutral for 1st when the hold ends is
//!   immediate: the driver does not wait for the dwell time to drive off.
//!
//! Shifts are sequential (one gear per shift) except that one to 1st at standstill.

use serde::{Deserialize, Serialize};
use vehicle::data::ShiftScheduleData;
use vehicle::table::Table1;

/// m/s per mph.
pub const MPS_PER_MPH: f64 = 0.44704;

/// Tolerance on timer comparisons: timers are sums of steps.
const TIME_EPSILON: f64 = 1e-9;

/// Shift thresholds as vehicle speed (m/s) against accelerator pedal (fraction 0..1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShiftSchedule {
    /// `up[g - 1]`: leave gear g upwards above this speed (gears 1..n-1).
    up: Vec<Table1>,
    /// `down[g - 2]`: leave gear g downwards below this speed (gears 2..n).
    down: Vec<Table1>,
}

impl ShiftSchedule {
    /// Build from the vehicle file's schedule (mph against pedal %), for `gear_count` gears.
    /// The error names the field.
    pub fn from_data(data: &ShiftScheduleData, gear_count: usize) -> Result<Self, String> {
        if gear_count < 1 {
            return Err("transmission.gear_ratios: needs at least one gear".to_string());
        }
        let curves = |pedal_pct: &[f64], mph: &[Vec<f64>], field: &str| {
            if mph.len() != gear_count - 1 {
                return Err(format!(
                    "shift_schedule.{field}_mph: {} curves for {gear_count} gears (needs {})",
                    mph.len(),
                    gear_count - 1
                ));
            }
            let pedal: Vec<f64> = pedal_pct.iter().map(|p| p / 100.0).collect();
            mph.iter()
                .enumerate()
                .map(|(i, curve)| {
                    if let Some(bad) = curve.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                        return Err(format!(
                            "shift_schedule.{field}_mph[{i}]: speed {bad} mph must be finite and >= 0"
                        ));
                    }
                    let speeds = curve.iter().map(|v| v * MPS_PER_MPH).collect();
                    Table1::new(pedal.clone(), speeds).map_err(|e| {
                        format!("shift_schedule.{field}_pedal_pct / {field}_mph[{i}]: {e}")
                    })
                })
                .collect::<Result<Vec<_>, String>>()
        };
        let up = curves(&data.up_pedal_pct, &data.up_mph, "up")?;
        let down = curves(&data.down_pedal_pct, &data.down_mph, "down")?;
        // Gear g's up curve must lie above gear g+1's down curve everywhere, or the two would
        // chase each other: check at every breakpoint of both.
        for (i, (up_curve, down_curve)) in up.iter().zip(&down).enumerate() {
            let pedals = up_curve
                .breakpoints()
                .iter()
                .chain(down_curve.breakpoints());
            for &pedal in pedals {
                if up_curve.eval(pedal) <= down_curve.eval(pedal) {
                    return Err(format!(
                        "shift_schedule: at {} % pedal the upshift speed of gear {} ({:.1} mph) \
                         is not above the downshift speed of gear {} ({:.1} mph)",
                        pedal * 100.0,
                        i + 1,
                        up_curve.eval(pedal) / MPS_PER_MPH,
                        i + 2,
                        down_curve.eval(pedal) / MPS_PER_MPH
                    ));
                }
            }
        }
        Ok(ShiftSchedule { up, down })
    }

    /// Number of forward gears.
    pub fn gear_count(&self) -> i32 {
        self.up.len() as i32 + 1
    }

    /// Speed above which `gear` shifts up at `pedal`, m/s; `None` in the top gear.
    pub fn upshift_speed(&self, gear: i32, pedal: f64) -> Option<f64> {
        let index = usize::try_from(gear - 1).ok()?;
        self.up.get(index).map(|t| t.eval(pedal))
    }

    /// Speed below which `gear` shifts down at `pedal`, m/s; `None` in 1st.
    pub fn downshift_speed(&self, gear: i32, pedal: f64) -> Option<f64> {
        let index = usize::try_from(gear - 2).ok()?;
        self.down.get(index).map(|t| t.eval(pedal))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TcuParameters {
    /// Least time a gear stays engaged, s.
    pub dwell_time: f64,
    /// How long a shift condition must hold before the shift, s.
    pub shift_delay: f64,
    /// Select neutral while held at standstill on the brakes.
    pub neutral_at_standstill: bool,
}

impl TcuParameters {
    pub const DEFAULT: TcuParameters = TcuParameters {
        dwell_time: 2.0,
        shift_delay: 0.2,
        neutral_at_standstill: false,
    };

    pub fn check(&self) -> Result<(), String> {
        for (name, value) in [
            ("tcu.dwellTime", self.dwell_time),
            ("tcu.shiftDelay", self.shift_delay),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} = {value}: must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// What the TCU sees at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TcuInputs {
    /// m/s
    pub vehicle_speed: f64,
    /// 0..1
    pub accelerator_pedal: f64,
    /// The brake pedal is pressed.
    pub braking: bool,
    /// The driver holds the car at standstill.
    pub standstill_hold: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tcu {
    params: TcuParameters,
    schedule: ShiftSchedule,
    /// The commanded gear, 0 = neutral.
    gear: i32,
    /// Time since the current gear was engaged, s.
    time_in_gear: f64,
    /// The gear the schedule has asked for since `pending_time`; equal to `gear` when none.
    pending_gear: i32,
    /// How long the schedule has asked for `pending_gear` without a break, s.
    pending_time: f64,
}

impl Tcu {
    /// A TCU with the car at rest in 1st (or neutral if held and so configured).
    pub fn new(params: TcuParameters, schedule: ShiftSchedule, standstill_hold: bool) -> Self {
        let gear = if standstill_hold && params.neutral_at_standstill {
            0
        } else {
            1
        };
        Tcu {
            params,
            schedule,
            gear,
            time_in_gear: 0.0,
            pending_gear: gear,
            pending_time: 0.0,
        }
    }

    pub fn parameters(&self) -> &TcuParameters {
        &self.params
    }

    pub fn schedule(&self) -> &ShiftSchedule {
        &self.schedule
    }

    /// The commanded gear, 0 = neutral.
    pub fn gear(&self) -> i32 {
        self.gear
    }

    /// The gear the schedule asks for now, before delay and dwell.
    pub fn wanted_gear(&self, inputs: &TcuInputs) -> i32 {
        if inputs.standstill_hold {
            return if self.params.neutral_at_standstill {
                0
            } else {
                1
            };
        }
        if self.gear == 0 {
            return 1;
        }
        let pedal = inputs.accelerator_pedal;
        let speed = inputs.vehicle_speed;
        if !inputs.braking
            && self
                .schedule
                .upshift_speed(self.gear, pedal)
                .is_some_and(|up| speed > up)
        {
            return self.gear + 1;
        }
        if self
            .schedule
            .downshift_speed(self.gear, pedal)
            .is_some_and(|down| speed < down)
        {
            return self.gear - 1;
        }
        self.gear
    }

    /// Advance the timers over `step` seconds with `inputs` held and return the gear command
    /// at the end of the step.
    pub fn advance(&mut self, inputs: &TcuInputs, step: f64) -> i32 {
        self.time_in_gear += step;
        let wanted = self.wanted_gear(inputs);
        if wanted == self.gear {
            self.pending_gear = wanted;
            self.pending_time = 0.0;
            return self.gear;
        }
        if wanted != self.pending_gear {
            self.pending_gear = wanted;
            self.pending_time = 0.0;
        }
        self.pending_time += step;
        let launching = self.gear == 0;
        let condition_held = self.pending_time >= self.params.shift_delay - TIME_EPSILON;
        let dwelt = self.time_in_gear >= self.params.dwell_time - TIME_EPSILON;
        if launching || (condition_held && dwelt) {
            self.gear = wanted;
            self.time_in_gear = 0.0;
            self.pending_time = 0.0;
        }
        self.gear
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The reference schedule (MATLAB sf_car shift logic), mph against pedal %.
    fn reference_schedule_data() -> ShiftScheduleData {
        ShiftScheduleData {
            up_pedal_pct: vec![0.0, 25.0, 35.0, 50.0, 90.0, 100.0],
            up_mph: vec![
                vec![10.0, 10.0, 15.0, 23.0, 40.0, 40.0],
                vec![30.0, 30.0, 30.0, 41.0, 70.0, 70.0],
                vec![50.0, 50.0, 50.0, 60.0, 100.0, 100.0],
            ],
            down_pedal_pct: vec![0.0, 5.0, 40.0, 50.0, 90.0, 100.0],
            down_mph: vec![
                vec![5.0, 5.0, 5.0, 5.0, 30.0, 30.0],
                vec![20.0, 20.0, 25.0, 30.0, 50.0, 50.0],
                vec![35.0, 35.0, 40.0, 50.0, 80.0, 80.0],
            ],
        }
    }

    fn schedule() -> ShiftSchedule {
        ShiftSchedule::from_data(&reference_schedule_data(), 4).unwrap()
    }

    fn tcu(params: TcuParameters) -> Tcu {
        Tcu::new(params, schedule(), false)
    }

    fn drive(speed_mph: f64, pedal: f64) -> TcuInputs {
        TcuInputs {
            vehicle_speed: speed_mph * MPS_PER_MPH,
            accelerator_pedal: pedal,
            braking: false,
            standstill_hold: false,
        }
    }

    fn immediate() -> TcuParameters {
        TcuParameters {
            dwell_time: 0.0,
            shift_delay: 0.0,
            neutral_at_standstill: false,
        }
    }

    #[test]
    fn thresholds_come_from_the_table_in_si_units() {
        let s = schedule();
        assert_eq!(s.gear_count(), 4);
        // 1 → 2 at 50 % pedal: 23 mph; half-way between 50 and 90 %: (23 + 40) / 2 mph.
        assert_relative_eq!(s.upshift_speed(1, 0.5).unwrap(), 23.0 * MPS_PER_MPH);
        assert_relative_eq!(
            s.upshift_speed(1, 0.7).unwrap(),
            31.5 * MPS_PER_MPH,
            epsilon = 1e-12
        );
        assert_relative_eq!(s.upshift_speed(3, 1.0).unwrap(), 100.0 * MPS_PER_MPH);
        assert_relative_eq!(s.downshift_speed(4, 0.0).unwrap(), 35.0 * MPS_PER_MPH);
        assert_relative_eq!(
            s.downshift_speed(3, 0.45).unwrap(),
            27.5 * MPS_PER_MPH,
            epsilon = 1e-12
        );
        assert_eq!(s.upshift_speed(4, 0.5), None);
        assert_eq!(s.downshift_speed(1, 0.5), None);
        assert_eq!(s.upshift_speed(0, 0.5), None);
    }

    #[test]
    fn upshifts_at_the_scheduled_speed_for_the_pedal() {
        // At 50 % pedal: 1→2 at 23 mph, 2→3 at 41 mph, 3→4 at 60 mph.
        let mut t = tcu(immediate());
        assert_eq!(t.advance(&drive(22.9, 0.5), 0.01), 1);
        assert_eq!(t.advance(&drive(23.1, 0.5), 0.01), 2);
        assert_eq!(t.advance(&drive(40.9, 0.5), 0.01), 2);
        assert_eq!(t.advance(&drive(41.1, 0.5), 0.01), 3);
        assert_eq!(t.advance(&drive(59.9, 0.5), 0.01), 3);
        assert_eq!(t.advance(&drive(60.1, 0.5), 0.01), 4);
        assert_eq!(t.advance(&drive(120.0, 1.0), 0.01), 4);
        // At full pedal 1st is held to 40 mph.
        let mut t = tcu(immediate());
        assert_eq!(t.advance(&drive(39.9, 1.0), 0.01), 1);
        assert_eq!(t.advance(&drive(40.1, 1.0), 0.01), 2);
    }

    #[test]
    fn downshifts_at_the_scheduled_speed_and_kicks_down_on_full_pedal() {
        let mut t = tcu(immediate());
        for speed in [15.0, 35.0, 55.0] {
            t.advance(&drive(speed, 0.1), 0.01);
        }
        assert_eq!(t.gear(), 4);
        // At 0 % pedal: 4→3 below 35 mph, 3→2 below 20, 2→1 below 5.
        assert_eq!(t.advance(&drive(35.1, 0.0), 0.01), 4);
        assert_eq!(t.advance(&drive(34.9, 0.0), 0.01), 3);
        assert_eq!(t.advance(&drive(20.1, 0.0), 0.01), 3);
        assert_eq!(t.advance(&drive(19.9, 0.0), 0.01), 2);
        assert_eq!(t.advance(&drive(5.1, 0.0), 0.01), 2);
        assert_eq!(t.advance(&drive(4.9, 0.0), 0.01), 1);
        // Kick-down: 4th at 60 mph drops to 3rd when the pedal goes to the floor (< 80 mph).
        let mut t = tcu(immediate());
        for speed in [15.0, 35.0, 60.0] {
            t.advance(&drive(speed, 0.1), 0.01);
        }
        assert_eq!(t.gear(), 4);
        assert_eq!(t.advance(&drive(60.0, 0.3), 0.01), 4);
        assert_eq!(t.advance(&drive(60.0, 1.0), 0.01), 3);
    }

    #[test]
    fn hysteresis_between_up_and_down_curves() {
        // Upshifted 1→2 at 10 mph with a light pedal; 2nd is only left below 5 mph.
        let mut t = tcu(immediate());
        assert_eq!(t.advance(&drive(10.5, 0.1), 0.01), 2);
        for speed in [9.0, 7.0, 5.5] {
            assert_eq!(t.advance(&drive(speed, 0.1), 0.01), 2);
        }
        assert_eq!(t.advance(&drive(4.5, 0.1), 0.01), 1);
    }

    #[test]
    fn shift_waits_for_the_delay_and_a_broken_condition_restarts_it() {
        let params = TcuParameters {
            dwell_time: 0.0,
            shift_delay: 0.5,
            neutral_at_standstill: false,
        };
        let mut t = tcu(params);
        // 0.4 s above the 1→2 point, one sample below, then above again: the count restarts.
        for _ in 0..40 {
            assert_eq!(t.advance(&drive(12.0, 0.1), 0.01), 1);
        }
        assert_eq!(t.advance(&drive(9.0, 0.1), 0.01), 1);
        for _ in 0..49 {
            assert_eq!(t.advance(&drive(12.0, 0.1), 0.01), 1);
        }
        assert_eq!(t.advance(&drive(12.0, 0.1), 0.01), 2);
    }

    #[test]
    fn dwell_time_is_respected_in_a_speed_sweep() {
        // Full-pedal acceleration 0 → 95 mph in 9.5 s (a 10 mph/s sweep, sampled at 0.01 s):
        // the schedule alone would go 1→2 at 40 mph and 2→3 at 70 mph, 3 s apart; with a dwell
        // of 4 s the second shift must wait until 4 s after the first.
        let params = TcuParameters {
            dwell_time: 4.0,
            shift_delay: 0.0,
            neutral_at_standstill: false,
        };
        let mut t = tcu(params);
        let mut shifts = Vec::new();
        let mut gear = t.gear();
        for n in 1..=950 {
            let time = f64::from(n) * 0.01;
            let g = t.advance(&drive(10.0 * (time - 0.01), 1.0), 0.01);
            if g != gear {
                shifts.push((time, g));
                gear = g;
            }
        }
        assert_eq!(shifts.len(), 2);
        let (t12, g12) = shifts[0];
        let (t23, g23) = shifts[1];
        assert_eq!((g12, g23), (2, 3));
        // First sample above 40 mph, and 1st had been engaged for 4 s already.
        assert_relative_eq!(t12, 4.02, epsilon = 1e-9);
        assert_relative_eq!(t23 - t12, 4.0, epsilon = 1e-9);
        assert!(t23 > 7.0, "the schedule alone would have shifted at 7 s");
    }

    #[test]
    fn no_hunting_when_speed_oscillates_around_a_threshold() {
        // Speed ±1 mph about the 2→3 point at 30 % pedal (30 mph), 2 s period, for 60 s: one
        // upshift and then 3rd is kept (3rd is only left below 23.6 mph).
        let mut t = tcu(TcuParameters::DEFAULT);
        for speed in [12.0, 20.0] {
            for _ in 0..300 {
                t.advance(&drive(speed, 0.3), 0.01);
            }
        }
        assert_eq!(t.gear(), 2);
        let mut shifts = 0;
        let mut gear = t.gear();
        for n in 0..6000 {
            let phase = f64::from(n) * 0.01 * std::f64::consts::PI;
            let g = t.advance(&drive(30.0 + phase.sin(), 0.3), 0.01);
            if g != gear {
                shifts += 1;
                gear = g;
            }
        }
        assert_eq!((shifts, gear), (1, 3));
    }

    #[test]
    fn pedal_pumping_cannot_shift_faster_than_the_dwell_time() {
        // At 60 mph a pedal alternating between 30 % and the floor every 0.5 s asks for 3rd and
        // 4th in turn (kick-down at full pedal, upshift above 50 mph at 30 %): with a dwell
        // of 2 s, shifts are at least 2 s apart.
        let mut t = tcu(TcuParameters::DEFAULT);
        for speed in [15.0, 35.0, 55.0, 60.0] {
            for _ in 0..300 {
                t.advance(&drive(speed, 0.3), 0.01);
            }
        }
        assert_eq!(t.gear(), 4);
        let mut last_shift = None::<f64>;
        let mut gear = t.gear();
        let mut shifts = 0;
        for n in 0..3000 {
            let time = f64::from(n) * 0.01;
            let pedal = if (n / 50) % 2 == 0 { 1.0 } else { 0.3 };
            let g = t.advance(&drive(60.0, pedal), 0.01);
            if g != gear {
                if let Some(last) = last_shift {
                    assert!(time - last >= 2.0 - 1e-9, "shifts {last} s and {time} s");
                }
                last_shift = Some(time);
                gear = g;
                shifts += 1;
            }
        }
        assert!(
            shifts >= 2,
            "the schedule asked for shifts; {shifts} happened"
        );
        assert!(shifts <= 15);
    }

    #[test]
    fn braking_to_a_stop_never_upshifts_and_ends_in_first() {
        let mut t = tcu(TcuParameters::DEFAULT);
        for speed in [15.0, 35.0, 55.0, 60.0] {
            for _ in 0..300 {
                t.advance(&drive(speed, 0.3), 0.01);
            }
        }
        assert_eq!(t.gear(), 4);
        // Brake from 60 mph to rest at 3 m/s² (9 s); then held at standstill.
        let mut gear = t.gear();
        for n in 0..1000 {
            let speed = (60.0 * MPS_PER_MPH - 0.03 * f64::from(n)).max(0.0);
            let g = t.advance(
                &TcuInputs {
                    vehicle_speed: speed,
                    accelerator_pedal: 0.0,
                    braking: true,
                    standstill_hold: speed < 0.1,
                },
                0.01,
            );
            assert!(g <= gear, "upshift {gear} → {g} while braking");
            gear = g;
        }
        assert_eq!(gear, 1);
        // Braking above an upshift point at zero pedal (10 mph in 1st) does not upshift.
        let mut t = tcu(immediate());
        let braking_at_12_mph = TcuInputs {
            braking: true,
            ..drive(12.0, 0.0)
        };
        assert_eq!(t.advance(&braking_at_12_mph, 0.01), 1);
    }

    #[test]
    fn standstill_hold_goes_to_first_directly() {
        // A hard stop leaves 3rd engaged at rest; once held, 1st is engaged after the delay.
        let mut t = tcu(immediate());
        for speed in [15.0, 35.0] {
            t.advance(&drive(speed, 0.1), 0.01);
        }
        assert_eq!(t.gear(), 3);
        let held = TcuInputs {
            vehicle_speed: 0.0,
            accelerator_pedal: 0.0,
            braking: true,
            standstill_hold: true,
        };
        assert_eq!(t.advance(&held, 0.01), 1);
    }

    #[test]
    fn neutral_at_standstill_only_when_asked_and_launch_is_immediate() {
        let held = TcuInputs {
            vehicle_speed: 0.0,
            accelerator_pedal: 0.0,
            braking: true,
            standstill_hold: true,
        };
        let mut t = tcu(TcuParameters::DEFAULT);
        for _ in 0..1000 {
            assert_eq!(t.advance(&held, 0.01), 1);
        }
        let params = TcuParameters {
            neutral_at_standstill: true,
            ..TcuParameters::DEFAULT
        };
        // Starting held: neutral from the start.
        let mut t = Tcu::new(params, schedule(), true);
        assert_eq!(t.gear(), 0);
        assert_eq!(t.advance(&held, 0.01), 0);
        // Released: 1st at once, without waiting for the dwell time.
        assert_eq!(t.advance(&drive(0.0, 0.4), 0.01), 1);
        // Stopped again: neutral after dwell time (2 s) and delay.
        let mut neutral_at = None;
        for n in 1..=300 {
            if t.advance(&held, 0.01) == 0 && neutral_at.is_none() {
                neutral_at = Some(f64::from(n) * 0.01);
            }
        }
        assert_relative_eq!(neutral_at.unwrap(), 2.0, epsilon = 1e-9);
        // Starting moving with neutral allowed: 1st.
        assert_eq!(Tcu::new(params, schedule(), false).gear(), 1);
    }

    #[test]
    fn malformed_schedules_are_refused_naming_the_field() {
        let mut data = reference_schedule_data();
        data.up_mph.pop();
        let err = ShiftSchedule::from_data(&data, 4).unwrap_err();
        assert!(err.contains("shift_schedule.up_mph"), "{err}");
        let mut data = reference_schedule_data();
        data.down_mph[1].pop();
        let err = ShiftSchedule::from_data(&data, 4).unwrap_err();
        assert!(err.contains("down_mph[1]"), "{err}");
        let mut data = reference_schedule_data();
        data.up_pedal_pct[2] = 10.0;
        let err = ShiftSchedule::from_data(&data, 4).unwrap_err();
        assert!(err.contains("up_pedal_pct"), "{err}");
        // Up curve of 1st below the down curve of 2nd: would hunt.
        let mut data = reference_schedule_data();
        data.down_mph[0] = vec![12.0; 6];
        let err = ShiftSchedule::from_data(&data, 4).unwrap_err();
        assert!(err.contains("gear 1") && err.contains("gear 2"), "{err}");
        let mut data = reference_schedule_data();
        data.up_mph[0][0] = f64::NAN;
        assert!(
            ShiftSchedule::from_data(&data, 4)
                .unwrap_err()
                .contains("up_mph[0]")
        );
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        let bad = TcuParameters {
            dwell_time: -1.0,
            ..TcuParameters::DEFAULT
        };
        assert!(bad.check().unwrap_err().contains("tcu.dwellTime"));
        assert_eq!(TcuParameters::DEFAULT.check(), Ok(()));
    }
}
