//! The human driver: a PI controller on the speed error whose output is one pedal signal
//! `u` in −1..1, split into accelerator (positive part) and brake (negative part).
//!
//! ```text
//! e       = v_target − v                                   [m/s]
//! u_ff    = k_ff · (v_ahead − v_target) / T_ahead          [pedal]
//! u       = clamp(kp · e + I + u_ff, −1, 1)
//! dI/dt   = ki · e      unless u is saturated and e pushes it further (conditional integration)
//! ```
//!
//! At standstill (target and vehicle speed both below `stop_speed`) the driver holds the brake
//! pedal at `hold_brake_pedal` and resets the integrator, so the car does not creep on the
//! torque converter and every launch starts from the same state.
//!
//! That is the continuous driver ([`SpeedControl::Continuous`]): its gains are for a loop
//! sampled far faster than the car responds (kp 10 pedal per m/s is full pedal for 0.1 m/s),
//! and at a communication step near the engine–converter time constant (about 0.05 s) the
//! loop rings. The sampled driver ([`SpeedControl::Sampled`], [`SpeedController::advance_sampled`])
//! is designed for its sample time `h` instead: it asks for the acceleration
//!
//! ```text
//! a     = (v_trace(t + h) − v_target) / h + kd · e + I_k         [m/s²]
//! kd    = 0.5 / h,   I_{k+1} = I_k + (kd² / 4) · h · e_k           (both poles at z = 0.75)
//! F     = M a + F_road(v + a h / 2)                                [N]
//! ```
//!
//! and turns the wheel force `F` into pedals through the gear, the converter and the engine's
//! curves (see [`crate::car_model`]). The trace's slope over the coming step is the
//! feed-forward. The driver sees the trace `T_ahead` ahead (`cycle.speedAhead`), and remembers
//! what it saw: the trace at `t + h` is what it saw `T_ahead − h` ago ([`TraceMemory`]). The
//! slope over the whole look-ahead instead, `(v_ahead − v_target) / T_ahead`, mixes the next
//! second's slopes into this step's: with 1 Hz traces it asked for up to half a second of the
//! next segment's acceleration early, and at a 0.1 s step (`kd` 5/s) the car ran ahead of the
//! trace and behind it by turns, enough to move the transmission's kick-down and upshift
//! decisions (US06 0.85 % less fuel than the converged run; with the slope over the step
//! +0.14 %). It is the fallback until the memory reaches back far enough (the first `T_ahead`
//! of a run) and when the step is longer than `T_ahead`.
//!
//! The PI only corrects what the model misses (grade, converter slip, a shift); `I` is held
//! within ±[`SAMPLED_INTEGRAL_LIMIT_M_S2`] and not integrated while a saturated pedal pushes
//! further.

use serde::{Deserialize, Serialize};

use crate::car_model::CarModel;

/// How the speed controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedControl {
    /// The PI with the continuous gains, sampled at the communication step.
    Continuous,
    /// The discrete-time controller for the sample time: feed-forward from the car model and
    /// a PI discretised for the step.
    Sampled,
}

/// The sampled driver's proportional gain times the sample time: the error would fall by half
/// per step from it alone.
pub const SAMPLED_GAIN_TIMES_STEP: f64 = 0.5;
/// The sampled driver's integral term is held within this, m/s² (a 20 % grade is 1.9 m/s²).
pub const SAMPLED_INTEGRAL_LIMIT_M_S2: f64 = 3.0;

/// What the sampled driver needs of the car at the sample: the gear engaged and the engine's
/// speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrivelineState {
    pub gear: usize,
    pub engine_speed_rad_s: f64,
}

/// Gains and thresholds of the driver. Pedals are fractions (0..1), speeds m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriverParameters {
    /// Proportional gain, pedal per m/s of speed error (10: 0.1 m/s of error is full pedal).
    pub kp: f64,
    /// Integral gain, pedal per metre of integrated speed error (m/s · s).
    pub ki: f64,
    /// Feed-forward gain, pedal per m/s² of acceleration the trace asks for ahead; 0 switches
    /// the feed-forward off.
    pub feed_forward_gain: f64,
    /// How far ahead `target_speed_ahead` looks, s.
    pub look_ahead_time: f64,
    /// Below this speed the car counts as stopped and a target below it as zero, m/s.
    pub stop_speed: f64,
    /// Brake pedal held while stopped with a zero target.
    pub hold_brake_pedal: f64,
    /// Width of the band of the PI output just below zero where neither pedal is pressed (the
    /// car coasts on the engine's motoring torque); the brake pedal rises from 0 at
    /// `−coast_band` to 1 at −1.
    pub coast_band: f64,
}

impl DriverParameters {
    /// The values the FMU starts with: the PI gains of the reference study (Jafar 2022); the feed-forward gain that gave the
    /// smallest RMS speed error over the bundled cycles with the reference car (0.2; 0 and 0.5
    /// are both worse); the others chosen in the module docs' terms.
    pub const DEFAULT: DriverParameters = DriverParameters {
        kp: 10.0,
        ki: 1.0,
        feed_forward_gain: 0.2,
        look_ahead_time: 1.0,
        stop_speed: 0.05,
        hold_brake_pedal: 0.5,
        coast_band: 0.05,
    };

    /// Every parameter finite and in its physical range; the error names the parameter.
    pub fn check(&self) -> Result<(), String> {
        let non_negative = [
            ("driver.kp", self.kp),
            ("driver.ki", self.ki),
            ("driver.feedForwardGain", self.feed_forward_gain),
            ("driver.stopSpeed", self.stop_speed),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} = {value}: must be finite and >= 0"));
            }
        }
        if !(self.look_ahead_time.is_finite() && self.look_ahead_time > 0.0) {
            return Err(format!(
                "driver.lookAheadTime = {}: must be finite and > 0",
                self.look_ahead_time
            ));
        }
        if !(0.0..0.5).contains(&self.coast_band) {
            return Err(format!(
                "driver.coastBand = {}: must be within 0..0.5",
                self.coast_band
            ));
        }
        if !(0.0..=1.0).contains(&self.hold_brake_pedal) {
            return Err(format!(
                "driver.holdBrakePedal = {}: must be within 0..1",
                self.hold_brake_pedal
            ));
        }
        Ok(())
    }
}

/// What the driver sees at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverInputs {
    /// The trace speed now, m/s.
    pub target_speed: f64,
    /// The trace speed `look_ahead_time` ahead, m/s.
    pub target_speed_ahead: f64,
    /// The car's speed, m/s.
    pub vehicle_speed: f64,
}

/// The driver's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pedals {
    /// 0..1
    pub accelerator: f64,
    /// 0..1
    pub brake: f64,
    /// True while the car is held on the brakes at standstill.
    pub standstill_hold: bool,
}

/// The trace as the sampled driver saw it ahead: the latest `cycle.speedAhead` samples, newest
/// last, one per step of `step_s` (see the module docs). Cleared when the step changes.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TraceMemory {
    step_s: f64,
    seen_ahead: std::collections::VecDeque<f64>,
    /// What the step and the look-ahead give, worked out once for them (the rounding
    /// functions are calls on the baseline x86-64): not part of the memory's value.
    #[serde(skip)]
    reach: Option<Reach>,
}

/// How far back the memory reaches for a step and a look-ahead (see [`TraceMemory`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Reach {
    step_s: f64,
    look_ahead_s: f64,
    /// Samples kept: enough to reach back `look_ahead - step`, and one more to interpolate.
    needed: usize,
    /// `look_ahead / step - 1` steps back (`None` when negative or not a number): whole steps
    /// and the fraction of one more.
    back: Option<(usize, f64)>,
}

impl PartialEq for TraceMemory {
    fn eq(&self, other: &TraceMemory) -> bool {
        self.step_s == other.step_s && self.seen_ahead == other.seen_ahead
    }
}

impl Reach {
    fn of(step: f64, look_ahead: f64) -> Reach {
        let needed = ((look_ahead / step).ceil() as usize).saturating_add(1);
        let back = look_ahead / step - 1.0;
        let back = if back.is_nan() || back < 0.0 {
            None
        } else {
            // Round-off of whole numbers of steps (1 / 0.1 - 1 = 8.999999999999998) is no
            // fraction.
            let nearest = back.round();
            let back = if (back - nearest).abs() < 1e-9 {
                nearest
            } else {
                back
            };
            Some((back.floor() as usize, back - back.floor()))
        };
        Reach {
            step_s: step,
            look_ahead_s: look_ahead,
            needed,
            back,
        }
    }

    fn is_for(&self, step: f64, look_ahead: f64) -> bool {
        self.step_s == step && self.look_ahead_s == look_ahead
    }
}

impl TraceMemory {
    /// The reach for `step` and `look_ahead`, from the one worked out last when it is for them.
    fn reach(&self, step: f64, look_ahead: f64) -> Reach {
        match self.reach {
            Some(reach) if reach.is_for(step, look_ahead) => reach,
            _ => Reach::of(step, look_ahead),
        }
    }

    /// Remembers `speed_ahead`, the trace `look_ahead` after now, seen at a step of `step`.
    fn remember(&mut self, speed_ahead: f64, step: f64, look_ahead: f64) {
        if step != self.step_s {
            self.step_s = step;
            self.seen_ahead.clear();
        }
        let reach = self.reach(step, look_ahead);
        self.reach = Some(reach);
        let needed = reach.needed;
        if self.seen_ahead.len() >= needed {
            self.seen_ahead.pop_front();
        }
        if needed <= 1 << 16 {
            self.seen_ahead.push_back(speed_ahead);
        }
    }

    /// The trace `step` after now, from what was seen `look_ahead - step` ago (linear between
    /// two samples when that is not a whole number of steps); `None` while the memory does not
    /// reach back that far, or when the step is longer than the look-ahead.
    fn trace_after_step(&self, step: f64, look_ahead: f64) -> Option<f64> {
        if step != self.step_s {
            return None;
        }
        let (newer, fraction) = self.reach(step, look_ahead).back?;
        let newest = self.seen_ahead.len().checked_sub(1)?;
        let at = |k: usize| newest.checked_sub(k).map(|i| self.seen_ahead[i]);
        let near = at(newer)?;
        if fraction == 0.0 {
            return Some(near);
        }
        Some(near + fraction * (at(newer + 1)? - near))
    }
}

/// The PI driver and its one state, the integral term.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedController {
    params: DriverParameters,
    /// `∫ ki · e dt`, in pedal units, kept within −1..1.
    integral: f64,
    /// The sampled driver's integral term, m/s².
    #[serde(default)]
    sampled_integral: f64,
    /// What the sampled driver saw of the trace ahead.
    #[serde(default)]
    trace_memory: TraceMemory,
}

impl SpeedController {
    pub fn new(params: DriverParameters) -> Self {
        SpeedController {
            params,
            integral: 0.0,
            sampled_integral: 0.0,
            trace_memory: TraceMemory::default(),
        }
    }

    pub fn parameters(&self) -> &DriverParameters {
        &self.params
    }

    /// The integral term, pedal units.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// True when the car is stopped and the trace asks for zero speed.
    pub fn holds(&self, inputs: &DriverInputs) -> bool {
        inputs.target_speed < self.params.stop_speed
            && inputs.vehicle_speed < self.params.stop_speed
    }

    /// The feed-forward pedal from the acceleration the trace asks for over the look-ahead.
    pub fn feed_forward(&self, inputs: &DriverInputs) -> f64 {
        let required_acceleration =
            (inputs.target_speed_ahead - inputs.target_speed) / self.params.look_ahead_time;
        self.params.feed_forward_gain * required_acceleration
    }

    /// The unsaturated pedal demand `kp · e + I + u_ff`.
    pub fn demand(&self, inputs: &DriverInputs) -> f64 {
        let error = inputs.target_speed - inputs.vehicle_speed;
        self.params.kp * error + self.integral + self.feed_forward(inputs)
    }

    /// The pedals for these inputs with the current integral.
    pub fn pedals(&self, inputs: &DriverInputs) -> Pedals {
        if self.holds(inputs) {
            return self.holding_pedals();
        }
        self.pedals_for_demand(self.demand(inputs))
    }

    /// The pedals while the car is held at standstill.
    fn holding_pedals(&self) -> Pedals {
        Pedals {
            accelerator: 0.0,
            brake: self.params.hold_brake_pedal,
            standstill_hold: true,
        }
    }

    /// The pedals for an unsaturated demand (not holding).
    fn pedals_for_demand(&self, demand: f64) -> Pedals {
        let pedal = demand.clamp(-1.0, 1.0);
        let band = self.params.coast_band;
        Pedals {
            accelerator: pedal.max(0.0),
            brake: ((-pedal - band) / (1.0 - band)).max(0.0),
            standstill_hold: false,
        }
    }

    /// Advance the integral over `step` seconds with `inputs` held, and return the pedals at
    /// the end of the step.
    pub fn advance(&mut self, inputs: &DriverInputs, step: f64) -> Pedals {
        if self.holds(inputs) {
            self.integral = 0.0;
            return self.holding_pedals();
        }
        // The terms of `demand`, found once for the demands before and after the update.
        let error = inputs.target_speed - inputs.vehicle_speed;
        let proportional = self.params.kp * error;
        let feed_forward = self.feed_forward(inputs);
        let demand = proportional + self.integral + feed_forward;
        // Conditional integration: an output saturated in the direction the error pushes
        // would only wind the integral up.
        let pushing_past_limit = (demand >= 1.0 && error > 0.0) || (demand <= -1.0 && error < 0.0);
        if !pushing_past_limit {
            self.integral = (self.integral + self.params.ki * error * step).clamp(-1.0, 1.0);
        }
        self.pedals_for_demand(proportional + self.integral + feed_forward)
    }

    /// The sampled driver's integral term, m/s².
    pub fn sampled_integral(&self) -> f64 {
        self.sampled_integral
    }

    /// The sampled driver (see the module docs): the pedals for the step of `step` seconds
    /// starting with `inputs` and the driveline in `driveline`, and its integral moved on.
    pub fn advance_sampled(
        &mut self,
        inputs: &DriverInputs,
        step: f64,
        car: &CarModel,
        driveline: &DrivelineState,
    ) -> Pedals {
        let look_ahead = self.params.look_ahead_time;
        self.trace_memory
            .remember(inputs.target_speed_ahead, step, look_ahead);
        if self.holds(inputs) {
            self.integral = 0.0;
            self.sampled_integral = 0.0;
            return self.holding_pedals();
        }
        let error = inputs.target_speed - inputs.vehicle_speed;
        let trace_acceleration = match self.trace_memory.trace_after_step(step, look_ahead) {
            Some(next) => (next - inputs.target_speed) / step,
            None => (inputs.target_speed_ahead - inputs.target_speed) / look_ahead,
        };
        let gain = SAMPLED_GAIN_TIMES_STEP / step;
        let acceleration = trace_acceleration + gain * error + self.sampled_integral;
        let mid_step_speed = inputs.vehicle_speed + 0.5 * step * acceleration;
        let force = car.mass_kg() * acceleration + car.road_load_n(mid_step_speed);
        let needed = car.pedals_for_force(
            force,
            inputs.vehicle_speed,
            driveline.engine_speed_rad_s,
            driveline.gear,
            acceleration,
        );
        let band = self.params.coast_band;
        let demand = if needed.accelerator > 0.0 {
            needed.accelerator
        } else if needed.brake > 0.0 {
            -(band + needed.brake * (1.0 - band))
        } else {
            0.0
        };
        let pushing_past_limit = (demand >= 1.0 && error > 0.0) || (demand <= -1.0 && error < 0.0);
        if !pushing_past_limit {
            // Both poles of the error's loop at 1 - gain step / 2 (critically damped).
            self.sampled_integral = (self.sampled_integral + 0.25 * gain * gain * step * error)
                .clamp(-SAMPLED_INTEGRAL_LIMIT_M_S2, SAMPLED_INTEGRAL_LIMIT_M_S2);
        }
        self.pedals_for_demand(demand)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn inputs(target: f64, ahead: f64, speed: f64) -> DriverInputs {
        DriverInputs {
            target_speed: target,
            target_speed_ahead: ahead,
            vehicle_speed: speed,
        }
    }

    fn pi_only() -> DriverParameters {
        DriverParameters {
            feed_forward_gain: 0.0,
            ..DriverParameters::DEFAULT
        }
    }

    #[test]
    fn proportional_term_is_kp_times_error() {
        let driver = SpeedController::new(pi_only());
        // 0.03 m/s too slow: 10 · 0.03 = 0.3 accelerator.
        let p = driver.pedals(&inputs(10.0, 10.0, 9.97));
        assert_relative_eq!(p.accelerator, 0.3, epsilon = 1e-12);
        assert_eq!(p.brake, 0.0);
        // 0.05 m/s too fast: output −0.5, brake (0.5 − 0.05) / (1 − 0.05) past the coast band.
        let p = driver.pedals(&inputs(10.0, 10.0, 10.05));
        assert_eq!(p.accelerator, 0.0);
        assert_relative_eq!(p.brake, 0.45 / 0.95, epsilon = 1e-12);
        // 0.1 m/s of error is full pedal, more stays full.
        assert_relative_eq!(
            driver.pedals(&inputs(10.0, 10.0, 9.9)).accelerator,
            1.0,
            epsilon = 1e-12
        );
        assert_eq!(driver.pedals(&inputs(10.0, 10.0, 5.0)).accelerator, 1.0);
        assert_eq!(driver.pedals(&inputs(10.0, 10.0, 15.0)).brake, 1.0);
    }

    #[test]
    fn integral_term_accumulates_ki_times_error() {
        let mut driver = SpeedController::new(pi_only());
        // e = 0.02 m/s held for 100 steps of 0.01 s: I = 1 · 0.02 · 1 s = 0.02.
        let i = inputs(10.0, 10.0, 9.98);
        let mut last = driver.pedals(&i);
        for _ in 0..100 {
            last = driver.advance(&i, 0.01);
        }
        assert_relative_eq!(driver.integral(), 0.02, epsilon = 1e-12);
        // pedal = kp e + I = 0.2 + 0.02
        assert_relative_eq!(last.accelerator, 0.22, epsilon = 1e-12);
        // With zero error the integral alone holds the pedal (the cruise state).
        let p = driver.advance(&inputs(10.0, 10.0, 10.0), 0.01);
        assert_relative_eq!(p.accelerator, 0.02, epsilon = 1e-12);
    }

    #[test]
    fn anti_windup_stops_integrating_at_saturation() {
        let mut driver = SpeedController::new(pi_only());
        // 1 m/s too slow: demand 10, saturated; 10 s of this must not wind the integral up.
        for _ in 0..1000 {
            let p = driver.advance(&inputs(10.0, 10.0, 9.0), 0.01);
            assert_eq!(p.accelerator, 1.0);
        }
        assert_eq!(driver.integral(), 0.0);
        // So the pedal comes off as soon as the car is 0.1 m/s fast, not seconds later.
        let p = driver.advance(&inputs(10.0, 10.0, 10.1), 0.01);
        assert_eq!(p.accelerator, 0.0);
        assert!(p.brake > 0.9);
        // Braking saturated the other way: likewise frozen.
        let mut driver = SpeedController::new(pi_only());
        for _ in 0..1000 {
            driver.advance(&inputs(5.0, 5.0, 7.0), 0.01);
        }
        assert_eq!(driver.integral(), 0.0);
    }

    #[test]
    fn saturated_output_still_integrates_when_the_error_pulls_back() {
        // The feed-forward saturates the pedal although the car is slightly fast: the error
        // pulls the output back inside, so the integral keeps following it.
        let params = DriverParameters {
            feed_forward_gain: 0.5,
            ..DriverParameters::DEFAULT
        };
        let mut driver = SpeedController::new(params);
        let fast_while_trace_climbs = inputs(10.0, 13.0, 10.02);
        assert!(driver.demand(&fast_while_trace_climbs) > 1.0);
        let p = driver.advance(&fast_while_trace_climbs, 0.01);
        assert_eq!(p.accelerator, 1.0);
        assert_relative_eq!(driver.integral(), -0.0002, epsilon = 1e-12);
    }

    #[test]
    fn coast_band_separates_accelerator_and_brake() {
        let driver = SpeedController::new(pi_only());
        // Outputs 0 .. −0.05 (0 .. 5 mm/s too fast): neither pedal.
        for speed in [10.0, 10.002, 10.0049] {
            let p = driver.pedals(&inputs(10.0, 10.0, speed));
            assert_eq!((p.accelerator, p.brake), (0.0, 0.0), "{speed}");
        }
        // Past the band the brake rises continuously from 0, and reaches 1 at output −1.
        let p = driver.pedals(&inputs(10.0, 10.0, 10.0051));
        assert_relative_eq!(p.brake, 0.001 / 0.95, epsilon = 1e-9);
        assert_relative_eq!(
            driver.pedals(&inputs(10.0, 10.0, 10.1)).brake,
            1.0,
            epsilon = 1e-12
        );
        // No band: the split is the plain sign of the output.
        let driver = SpeedController::new(DriverParameters {
            coast_band: 0.0,
            ..pi_only()
        });
        assert_relative_eq!(
            driver.pedals(&inputs(10.0, 10.0, 10.03)).brake,
            0.3,
            epsilon = 1e-12
        );
    }

    #[test]
    fn pedals_are_never_both_pressed_and_stay_within_range() {
        let driver = SpeedController::new(DriverParameters::DEFAULT);
        for k in -300..=300 {
            let speed = 10.0 + f64::from(k) * 0.001;
            let p = driver.pedals(&inputs(10.0, 10.5, speed));
            assert!((0.0..=1.0).contains(&p.accelerator));
            assert!((0.0..=1.0).contains(&p.brake));
            assert!(p.accelerator == 0.0 || p.brake == 0.0);
        }
    }

    #[test]
    fn feed_forward_adds_the_pedal_for_the_acceleration_ahead() {
        let params = DriverParameters {
            feed_forward_gain: 0.2,
            ..DriverParameters::DEFAULT
        };
        let driver = SpeedController::new(params);
        // Trace 1.5 m/s higher 1 s ahead: 1.5 m/s² · 0.2 = 0.3 pedal at zero error.
        let p = driver.pedals(&inputs(10.0, 11.5, 10.0));
        assert_relative_eq!(p.accelerator, 0.3, epsilon = 1e-12);
        // Decelerating trace: brake ahead of the error (output −0.2, past the coast band).
        let p = driver.pedals(&inputs(10.0, 9.0, 10.0));
        assert_relative_eq!(p.brake, 0.15 / 0.95, epsilon = 1e-12);
        // Gain 0 switches it off.
        let driver = SpeedController::new(pi_only());
        assert_eq!(driver.pedals(&inputs(10.0, 11.5, 10.0)).accelerator, 0.0);
    }

    #[test]
    fn brake_is_held_at_standstill_and_the_integral_reset() {
        let mut driver = SpeedController::new(DriverParameters::DEFAULT);
        for _ in 0..100 {
            driver.advance(&inputs(3.0, 3.0, 2.99), 0.01);
        }
        assert!(driver.integral() > 0.0);
        // Trace at zero, car stopped: hold brake, no accelerator, integral cleared, even though
        // the trace starts to move within the look-ahead.
        let p = driver.advance(&inputs(0.0, 1.2, 0.0), 0.01);
        assert_eq!(
            p,
            Pedals {
                accelerator: 0.0,
                brake: 0.5,
                standstill_hold: true
            }
        );
        assert_eq!(driver.integral(), 0.0);
        // Trace at zero but the car still rolling: the PI brakes it (full pedal at 0.5 m/s).
        let p = driver.advance(&inputs(0.0, 0.0, 0.5), 0.01);
        assert!(!p.standstill_hold);
        assert_eq!(p.brake, 1.0);
        // The trace moves off: the hold is released and the pedal follows the PI.
        let p = driver.advance(&inputs(0.3, 1.5, 0.0), 0.01);
        assert!(!p.standstill_hold);
        assert_eq!(p.accelerator, 1.0);
    }

    /// A 1 Hz trace of changing slopes, linear between its seconds, as the cycles are.
    fn trace(t: f64) -> f64 {
        let knots = [
            0.0, 0.0, 1.5, 4.0, 4.5, 4.5, 3.0, 1.0, 1.0, 2.5, 2.5, 2.5, 2.5, 2.5,
        ];
        let k = (t.floor() as usize).min(knots.len() - 2);
        let f = (t - k as f64).min(1.0);
        knots[k] + f * (knots[k + 1] - knots[k])
    }

    #[test]
    fn the_trace_memory_gives_the_trace_one_step_on() {
        for (step, look_ahead) in [(0.1, 1.0), (0.05, 1.0), (0.3, 1.0), (0.1, 0.45)] {
            let mut memory = TraceMemory::default();
            let steps = (10.0 / step) as usize;
            for k in 0..steps {
                let t = k as f64 * step;
                memory.remember(trace(t + look_ahead), step, look_ahead);
                match memory.trace_after_step(step, look_ahead) {
                    // Once it reaches back far enough: the trace at t + h (to the
                    // interpolation between two samples where the look-ahead is not a whole
                    // number of steps, exact within a segment).
                    Some(next) => {
                        let expected = trace(t + step);
                        let tolerance = if (look_ahead / step).fract().abs() < 1e-9
                            || (look_ahead / step).fract() > 1.0 - 1e-9
                        {
                            1e-12
                        } else {
                            0.5
                        };
                        assert!(
                            (next - expected).abs() <= tolerance,
                            "h {step} T {look_ahead} t {t}: {next} against {expected}"
                        );
                    }
                    None => assert!(t < look_ahead, "h {step}: nothing at t {t}"),
                }
            }
        }
        // A step longer than the look-ahead: nothing to remember of the step ahead.
        let mut memory = TraceMemory::default();
        for _ in 0..10 {
            memory.remember(3.0, 2.0, 1.0);
        }
        assert_eq!(memory.trace_after_step(2.0, 1.0), None);
        // A new step starts the memory afresh.
        memory.remember(3.0, 0.5, 1.0);
        assert_eq!(memory.trace_after_step(0.5, 1.0), None);
        memory.remember(4.0, 0.5, 1.0);
        assert_eq!(memory.trace_after_step(0.5, 1.0), Some(3.0));
    }

    #[test]
    fn the_sampled_driver_asks_for_this_step_s_slope_not_the_next_second_s() {
        let car = CarModel::new(&vehicle::data::VehicleData::reference(), 5150.0).unwrap();
        let driveline = DrivelineState {
            gear: 2,
            engine_speed_rad_s: 250.0,
        };
        let step = 0.1;
        let mut driver = SpeedController::new(DriverParameters::DEFAULT);
        let mut pedals = Vec::new();
        // On the trace at every sample: no error, so the pedal is the feed-forward's alone.
        for k in 0..60 {
            let t = 2.0 + k as f64 * step;
            let inputs = DriverInputs {
                target_speed: trace(t),
                target_speed_ahead: trace(t + 1.0),
                vehicle_speed: trace(t),
            };
            pedals.push((t, driver.advance_sampled(&inputs, step, &car, &driveline)));
        }
        // In 3..4 s the trace climbs 0.5 m/s, in 4..5 s it is level: once the memory reaches
        // a second back (from 3 s), the pedal within each second is that second's, the same
        // at every sample of it, and the level second takes less pedal than the climbing one.
        let within = |from: f64| {
            pedals
                .iter()
                .filter(|(t, _)| *t > from + 1e-9 && *t < from + 1.0 - step - 1e-9)
                .map(|(_, p)| p.accelerator)
                .collect::<Vec<_>>()
        };
        let (climbing, level) = (within(3.0), within(4.0));
        assert!(climbing.iter().all(|&p| p > 0.0));
        assert!(
            climbing.windows(2).all(|w| (w[0] - w[1]).abs() < 0.02),
            "{climbing:?}"
        );
        assert!(
            level.iter().all(|&p| p < climbing[0]),
            "{level:?} {climbing:?}"
        );
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        let bad = DriverParameters {
            kp: -1.0,
            ..DriverParameters::DEFAULT
        };
        assert!(bad.check().unwrap_err().contains("driver.kp"));
        let bad = DriverParameters {
            hold_brake_pedal: 1.5,
            ..DriverParameters::DEFAULT
        };
        assert!(bad.check().unwrap_err().contains("driver.holdBrakePedal"));
        let bad = DriverParameters {
            look_ahead_time: 0.0,
            ..DriverParameters::DEFAULT
        };
        assert!(bad.check().unwrap_err().contains("driver.lookAheadTime"));
        assert_eq!(DriverParameters::DEFAULT.check(), Ok(()));
    }
}
