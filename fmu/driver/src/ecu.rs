//! The engine control unit: accelerator pedal → engine torque command, with an idle-speed
//! governor.
//!
//! ```text
//! T_gov = clamp(kp_gov · (ω_idle − ω) + I_gov, T_closed(ω), T_max(ω))
//! T_cmd = max(pedal · T_max(ω), T_gov, 0)      pedal > 0
//! T_cmd = T_gov                                pedal = 0
//! ```
//!
//! `T_max` is the engine's full-load torque including its rev limiter and `T_closed` its
//! closed-throttle (motoring) torque, both from the vehicle data through the plant's own
//! [`Engine`], so the ECU and the plant agree on the limits.
//!
//! Far above idle the governor term sits on its lower clamp, so a released pedal commands the
//! motoring torque: a command ≤ 0, on which the plant decides whether fuel is cut (its fuel
//! cut-off switch and speed) and delivers the motoring torque. Near and below idle the governor
//! takes over and holds idle speed against the torque converter's load, in gear at standstill
//! as well as in neutral. A pressed pedal commands at least zero torque: a fuelled engine is
//! never asked for its motoring torque.
//!
//! `I_gov` integrates `ki_gov · (ω_idle − ω)` while the governor sets the command (and is below
//! full load), and discharges while the engine runs above idle; it stays within
//! `0..T_max(ω_idle)`, the most the governor may ever need to carry.
//!
//! That is the governor sampled at a step far shorter than its loop with the engine settles in
//! (`J_e / (kp_gov + dT_load/dω)`, about 0.03 s with the reference car at idle). At a coarse
//! step (the sampled driver's, see [`crate::driver`]) the same law sampled at `ω` overshoots
//! and rings: at 0.1 s the engine at idle swung ±10 % for good, held up by the plant's stall
//! guard. There [`Ecu::advance_implicit`] evaluates the law at the engine speed the step ends
//! with instead, predicted from the engine's inertia and the driveline's load `T_load(ω)` by
//! one linearly implicit (backward Euler) step of `J_e dω/dt = T_gov(ω) − T_load(ω)`, the
//! integral charged with the deficit at that speed too:
//!
//! ```text
//! ω'    = ω + (k (ω_idle − ω) + I_gov − T_load(ω)) / (J_e / h + k + dT_load/dω),  k = kp_gov + ki_gov h
//! I_gov' = I_gov + ki_gov h (ω_idle − ω'),   T_gov = kp_gov (ω_idle − ω') + I_gov'
//! ```
//!
//! so the governor holds the same idle speed and carries the same load as the fast-sampled
//! one, without ringing (tested from 0.02 to 0.2 s).

use serde::{Deserialize, Serialize};
use vehicle::engine::Engine;

/// Idle governor settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EcuParameters {
    /// Idle speed the governor holds, rad/s.
    pub idle_speed: f64,
    /// Governor proportional gain, N.m per rad/s below idle.
    pub governor_kp: f64,
    /// Governor integral gain, N.m per rad of accumulated speed deficit.
    pub governor_ki: f64,
    /// Share of a positive torque command taken off during an upshift's inertia phase (0..1).
    pub shift_torque_reduction: f64,
}

impl EcuParameters {
    /// Default governor gains. With the reference engine inertia (0.1 kg.m²) they give a
    /// natural frequency of about 14 rad/s and a damping ratio of about 0.7, and the loop stays
    /// stable for communication steps up to about 0.05 s.
    pub const DEFAULT_GOVERNOR_KP: f64 = 2.0;
    pub const DEFAULT_GOVERNOR_KI: f64 = 20.0;
    /// 30 % of the torque off in an upshift's inertia phase. The inertia phase must take the
    /// engine's speed down by the gear step: with the reference engine (0.1 kg.m²) and the
    /// plant's 0.35 s target that is an inertia torque of 29 N.m (2→3) to 35 N.m (1→2) from
    /// 2500 rpm, about a third of the 90 to 110 N.m a part-load upshift carries. Taking that
    /// much off the engine keeps the output torque near its new gear's level through the
    /// phase instead of a hump, which is what production shift energy management aims at (the
    /// clutch energy reduced "without interrupting the tractive drive"; engine torque cut by
    /// ignition retard on the TCU's request). The plant's inertia-phase clutch follows the
    /// torque signal, so the shift takes as long and its clutch dissipates less.
    pub const DEFAULT_SHIFT_TORQUE_REDUCTION: f64 = 0.3;

    /// The error names the parameter; `max_speed` is the engine's (rad/s).
    pub fn check(&self, max_speed: f64) -> Result<(), String> {
        if !(self.idle_speed.is_finite() && self.idle_speed > 0.0) {
            return Err(format!(
                "ecu.idleSpeed = {} rad/s: must be finite and > 0",
                self.idle_speed
            ));
        }
        if self.idle_speed >= max_speed {
            return Err(format!(
                "ecu.idleSpeed = {} rad/s: must be below the engine's maximum speed {max_speed} rad/s",
                self.idle_speed
            ));
        }
        let non_negative = [
            ("ecu.governorKp", self.governor_kp),
            ("ecu.governorKi", self.governor_ki),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} = {value}: must be finite and >= 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.shift_torque_reduction) {
            return Err(format!(
                "ecu.shiftTorqueReduction = {}: must be within 0..1",
                self.shift_torque_reduction
            ));
        }
        Ok(())
    }
}

/// The ECU and its one state, the governor's integral term.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ecu {
    params: EcuParameters,
    engine: Engine,
    /// N.m
    governor_integral: f64,
    /// Upper bound of the integral: full-load torque at idle, N.m.
    governor_ceiling: f64,
}

impl Ecu {
    pub fn new(params: EcuParameters, engine: Engine) -> Self {
        let governor_ceiling = engine.max_torque_nm(params.idle_speed).max(0.0);
        Ecu {
            params,
            engine,
            governor_integral: 0.0,
            governor_ceiling,
        }
    }

    pub fn parameters(&self) -> &EcuParameters {
        &self.params
    }

    /// The governor's integral term, N.m.
    pub fn governor_integral(&self) -> f64 {
        self.governor_integral
    }

    /// Full-load torque at `engine_speed` (rad/s), rev limiter included, N.m.
    pub fn full_load_torque(&self, engine_speed: f64) -> f64 {
        self.engine.max_torque_nm(engine_speed)
    }

    /// The governor's unclamped request.
    fn governor_request(&self, engine_speed: f64) -> f64 {
        self.params.governor_kp * (self.params.idle_speed - engine_speed) + self.governor_integral
    }

    fn command(&self, pedal: f64, engine_speed: f64, full: f64) -> f64 {
        let pedal = pedal.clamp(0.0, 1.0);
        let request = self.governor_request(engine_speed);
        if pedal > 0.0 {
            // The result is at least 0, so the governor's lower clamp (the closed-throttle
            // torque, <= 0) cannot matter: skip looking it up.
            return (pedal * full).max(request.min(full.max(0.0))).max(0.0);
        }
        let closed = self.engine.closed_throttle_torque_nm(engine_speed);
        request.clamp(closed, full.max(closed))
    }

    /// The torque command for `pedal` (0..1) at `engine_speed` (rad/s) with the current
    /// governor state, N.m.
    pub fn torque_command(&self, pedal: f64, engine_speed: f64) -> f64 {
        let full = self.engine.max_torque_nm(engine_speed);
        self.command(pedal, engine_speed, full)
    }

    /// Advance the governor over `step` seconds with the inputs held and return the torque
    /// command at the end of the step, N.m.
    pub fn advance(&mut self, pedal: f64, engine_speed: f64, step: f64) -> f64 {
        let full = self.engine.max_torque_nm(engine_speed);
        self.advance_with_full_load(pedal, engine_speed, full, step)
    }

    /// [`Self::advance`] for a caller that has the full-load torque at `engine_speed` already
    /// ([`Self::full_load_torque`]).
    pub fn advance_with_full_load(
        &mut self,
        pedal: f64,
        engine_speed: f64,
        full: f64,
        step: f64,
    ) -> f64 {
        let deficit = self.params.idle_speed - engine_speed;
        let request = self.governor_request(engine_speed);
        let governing = request > pedal.clamp(0.0, 1.0) * full;
        // Charge only while governing and below full load (anti-windup); discharge above idle.
        if deficit < 0.0 || (governing && request < full) {
            self.governor_integral = (self.governor_integral
                + self.params.governor_ki * deficit * step)
                .clamp(0.0, self.governor_ceiling);
        }
        self.command(pedal, engine_speed, full)
    }

    /// [`Self::advance_with_full_load`] at a coarse step `step` (see the module docs): the
    /// governor's law at the engine speed predicted for the end of the step, from the engine's
    /// inertia and `load(ω)`, the torque the driveline takes from the engine at speed ω (N.m)
    /// and its derivative with respect to ω (N.m per rad/s).
    /// Where the governor does not set the command (the pedal asks for more, or the request is
    /// beyond the engine's limits) it is the sampled law, as in [`Self::advance_with_full_load`].
    pub fn advance_implicit(
        &mut self,
        pedal: f64,
        engine_speed: f64,
        full: f64,
        step: f64,
        load: impl Fn(f64) -> (f64, f64),
    ) -> f64 {
        let (kp, ki) = (self.params.governor_kp, self.params.governor_ki);
        let idle = self.params.idle_speed;
        let (load_now, load_slope) = load(engine_speed);
        let k = kp + ki * step;
        let stiffness = self.engine.inertia_kg_m2() / step + k + load_slope;
        if stiffness <= 0.0 || !stiffness.is_finite() {
            return self.advance_with_full_load(pedal, engine_speed, full, step);
        }
        let predicted = engine_speed
            + (k * (idle - engine_speed) + self.governor_integral - load_now) / stiffness;
        let deficit = idle - predicted;
        let integral =
            (self.governor_integral + ki * deficit * step).clamp(0.0, self.governor_ceiling);
        let request = kp * deficit + integral;
        let closed = self.engine.closed_throttle_torque_nm(predicted);
        let governing =
            request > pedal.clamp(0.0, 1.0) * full && request < full && request > closed;
        if !governing {
            return self.advance_with_full_load(pedal, engine_speed, full, step);
        }
        self.governor_integral = integral;
        request
    }
}

/// The plant's `transmission.shiftPhase` during the inertia phase.
pub const INERTIA_PHASE: i32 = 2;

impl Ecu {
    /// The torque intervention at shifts: during the inertia phase of an upshift a positive
    /// `command` is reduced by `ecu.shiftTorqueReduction`, as production ECUs retard the
    /// ignition on the TCU's request so the on-coming clutch has less to absorb; otherwise (and
    /// for a command <= 0, the governor's or the motoring torque) it passes unchanged.
    pub fn shift_intervention(&self, command: f64, shift_phase: i32, upshift: bool) -> f64 {
        if shift_phase == INERTIA_PHASE && upshift && command > 0.0 {
            command * (1.0 - self.params.shift_torque_reduction)
        } else {
            command
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use vehicle::data::VehicleData;
    use vehicle::units::rpm_to_rad_per_s as rpm;

    /// The reference engine (full load 158.34 N.m at 2000 rpm, 162.24 N.m at 3000 rpm; motoring
    /// −37.11 and −60.58 N.m), idle 800 rpm.
    fn ecu() -> Ecu {
        let engine = Engine::new(&VehicleData::reference().engine).unwrap();
        Ecu::new(
            EcuParameters {
                idle_speed: rpm(800.0),
                governor_kp: EcuParameters::DEFAULT_GOVERNOR_KP,
                governor_ki: EcuParameters::DEFAULT_GOVERNOR_KI,
                shift_torque_reduction: 0.4,
            },
            engine,
        )
    }

    #[test]
    fn command_is_pedal_times_full_load() {
        let ecu = ecu();
        assert_relative_eq!(ecu.torque_command(1.0, rpm(3000.0)), 162.24, epsilon = 1e-9);
        assert_relative_eq!(ecu.torque_command(0.5, rpm(3000.0)), 81.12, epsilon = 1e-9);
        // 2250 rpm is half-way between 2000 (158.34) and 2500 rpm (165.36).
        assert_relative_eq!(ecu.full_load_torque(rpm(2250.0)), 161.85, epsilon = 1e-9);
        assert_relative_eq!(
            ecu.torque_command(0.25, rpm(2250.0)),
            40.4625,
            epsilon = 1e-9
        );
        // Out-of-range pedals are clamped.
        assert_relative_eq!(ecu.torque_command(1.7, rpm(3000.0)), 162.24, epsilon = 1e-9);
    }

    #[test]
    fn released_pedal_above_idle_commands_the_motoring_torque() {
        let ecu = ecu();
        assert_relative_eq!(ecu.torque_command(0.0, rpm(3000.0)), -60.58, epsilon = 1e-9);
        assert_relative_eq!(ecu.torque_command(0.0, rpm(2000.0)), -37.11, epsilon = 1e-9);
        // A pressed pedal never asks for negative torque.
        assert!(ecu.torque_command(1e-6, rpm(3000.0)) >= 0.0);
    }

    #[test]
    fn full_load_includes_the_rev_limiter() {
        let ecu = ecu();
        assert_relative_eq!(ecu.torque_command(1.0, rpm(6000.0)), 151.32, epsilon = 1e-9);
        // 100 rpm above the 6000 rpm limit the engine is down to motoring: the pedal gets 0,
        // which the plant treats as a closed throttle.
        assert_eq!(ecu.torque_command(1.0, rpm(6100.0)), 0.0);
    }

    #[test]
    fn governor_adds_torque_below_idle() {
        let ecu = ecu();
        // 100 rpm below idle: kp · 10.47 rad/s = 20.9 N.m at zero pedal.
        let below = ecu.torque_command(0.0, rpm(700.0));
        assert_relative_eq!(below, 2.0 * rpm(100.0), epsilon = 1e-9);
        // The larger of pedal and governor: a light pedal does not drop the engine below idle.
        assert_relative_eq!(ecu.torque_command(0.1, rpm(700.0)), below, epsilon = 1e-9);
        // 700 rpm: full load 112.32 + 0.4 · (134.16 − 112.32) = 121.056 N.m.
        assert_relative_eq!(ecu.torque_command(0.5, rpm(700.0)), 60.528, epsilon = 1e-9);
        // Never more than full load, however far below idle (112.32 N.m at 500 rpm and below).
        assert_relative_eq!(ecu.torque_command(0.0, 0.0), 112.32, epsilon = 1e-9);
    }

    /// An engine of inertia 0.1 kg.m² driving a load that the governor must carry.
    fn run_idle(ecu: &mut Ecu, load: impl Fn(f64) -> f64, seconds: f64, step: f64) -> f64 {
        let inertia = 0.1;
        let mut speed = rpm(800.0);
        let mut command = ecu.advance(0.0, speed, step);
        let substeps = 10;
        let n = (seconds / step).round() as usize;
        for _ in 0..n {
            for _ in 0..substeps {
                let h = step / f64::from(substeps);
                speed += h * (command - load(speed)) / inertia;
            }
            command = ecu.advance(0.0, speed, step);
        }
        speed
    }

    /// Torque converter at stall: 7.2558e-5 N.m/rpm² · n², 46.4 N.m at 800 rpm.
    fn stall_load(speed: f64) -> f64 {
        7.2558e-5 * (speed / rpm(1.0)).powi(2)
    }

    /// [`stall_load`] and its derivative (a quadratic in the speed: `2 T / w`), as the
    /// implicit governor takes the load.
    fn stall_load_and_slope(speed: f64) -> (f64, f64) {
        let load = stall_load(speed);
        (load, 2.0 * load / speed)
    }

    #[test]
    fn governor_holds_idle_against_a_converter_load() {
        for step in [0.01, 0.02, 0.05] {
            let mut ecu = ecu();
            let speed = run_idle(&mut ecu, stall_load, 10.0, step);
            assert_relative_eq!(speed, rpm(800.0), epsilon = rpm(2.0));
            // The integral carries the load, so there is no droop.
            assert_relative_eq!(
                ecu.governor_integral(),
                stall_load(rpm(800.0)),
                epsilon = 0.5
            );
        }
    }

    /// The engine of [`run_idle`] over one sample of `step` with `command` held, against the
    /// converter at stall, with the plant's stall guard (10 N.m per rad/s below idle).
    fn sample(speed: f64, command: f64, step: f64) -> f64 {
        let mut speed = speed;
        for _ in 0..200 {
            let torque = command.max(10.0 * (rpm(800.0) - speed));
            speed += step / 200.0 * (torque - stall_load(speed)) / 0.1;
        }
        speed
    }

    /// How far the engine swings over the last half of 40 s at `step`, rpm, and where it ends,
    /// from 40 rpm above idle with the integral carrying the load.
    fn swing(step: f64, mut governor: impl FnMut(f64) -> f64) -> (f64, f64) {
        let mut speed = rpm(840.0);
        let samples = (40.0 / step).round() as usize;
        let (mut lowest, mut highest) = (f64::INFINITY, 0.0f64);
        for k in 0..samples {
            speed = sample(speed, governor(speed), step);
            if k >= samples / 2 {
                lowest = lowest.min(speed);
                highest = highest.max(speed);
            }
        }
        ((highest - lowest) / rpm(1.0), speed)
    }

    /// At a coarse step the governor sampled at the engine's speed rings about idle for good
    /// (the stall guard catching it below); evaluated at the speed predicted for the step's end
    /// it settles at idle and carries the converter's load, at any step.
    #[test]
    fn at_a_coarse_step_the_implicit_governor_settles_at_idle() {
        let mut sampled = ecu();
        sampled.governor_integral = stall_load(rpm(800.0));
        let (ringing, _) = swing(0.1, |speed| sampled.advance(0.0, speed, 0.1));
        assert!(ringing > 50.0, "swing {ringing} rpm");
        for step in [0.02, 0.05, 0.1, 0.2] {
            let mut ecu = ecu();
            ecu.governor_integral = stall_load(rpm(800.0));
            let full = ecu.full_load_torque(rpm(800.0));
            let (settled, speed) = swing(step, |speed| {
                ecu.advance_implicit(0.0, speed, full, step, stall_load_and_slope)
            });
            assert!(settled < 0.01, "{step} s: swing {settled} rpm");
            assert_relative_eq!(speed, rpm(800.0), epsilon = rpm(0.01));
            assert_relative_eq!(
                ecu.governor_integral(),
                stall_load(rpm(800.0)),
                epsilon = 0.01
            );
        }
    }

    /// From a standstill engine at a coarse step: up to idle without overshooting it by more
    /// than the fast-sampled governor does, and held there.
    #[test]
    fn the_implicit_governor_brings_a_slow_engine_up_to_idle() {
        let step = 0.1;
        let mut ecu = ecu();
        let mut speed = rpm(500.0);
        let mut highest = 0.0f64;
        for _ in 0..100 {
            let full = ecu.full_load_torque(speed);
            let command = ecu.advance_implicit(0.0, speed, full, step, stall_load_and_slope);
            speed = sample(speed, command, step);
            highest = highest.max(speed);
        }
        assert_relative_eq!(speed, rpm(800.0), epsilon = rpm(0.5));
        assert!(highest < rpm(800.0 + 60.0), "{} rpm", highest / rpm(1.0));
    }

    /// Where the governor does not set the command the implicit one is the sampled one: a
    /// pressed pedal above idle, a released one far above idle (the motoring torque).
    #[test]
    fn the_implicit_governor_leaves_the_pedal_s_commands_alone() {
        for (pedal, speed) in [(0.5, rpm(3000.0)), (1.0, rpm(2000.0)), (0.0, rpm(3000.0))] {
            let (mut implicit, mut sampled) = (ecu(), ecu());
            let full = implicit.full_load_torque(speed);
            let a = implicit.advance_implicit(pedal, speed, full, 0.1, stall_load_and_slope);
            let b = sampled.advance_with_full_load(pedal, speed, full, 0.1);
            assert_eq!(a, b, "pedal {pedal} at {speed} rad/s");
            assert_eq!(implicit, sampled);
        }
    }

    #[test]
    fn governor_recovers_idle_after_a_load_step() {
        let mut ecu = ecu();
        // Settle unloaded (neutral), then engage: the load jumps to 46 N.m.
        let speed = run_idle(&mut ecu, |_| 0.0, 2.0, 0.01);
        assert_relative_eq!(speed, rpm(800.0), epsilon = rpm(1.0));
        assert_eq!(ecu.governor_integral(), 0.0);
        let mut lowest = f64::INFINITY;
        let mut speed = speed;
        let mut command = ecu.advance(0.0, speed, 0.01);
        for _ in 0..300 {
            for _ in 0..10 {
                speed += 0.001 * (command - 46.0) / 0.1;
            }
            lowest = lowest.min(speed);
            command = ecu.advance(0.0, speed, 0.01);
        }
        // The dip stays within 250 rpm (no stall) and idle is back within 3 s.
        assert!(lowest > rpm(550.0), "dipped to {} rpm", lowest / rpm(1.0));
        assert_relative_eq!(speed, rpm(800.0), epsilon = rpm(5.0));
    }

    #[test]
    fn governor_integral_discharges_above_idle() {
        let mut ecu = ecu();
        run_idle(&mut ecu, stall_load, 5.0, 0.01);
        assert!(ecu.governor_integral() > 40.0);
        // Driving at 2000 rpm: gone within 0.1 s, so coasting down commands the motoring torque.
        for _ in 0..10 {
            ecu.advance(0.3, rpm(2000.0), 0.01);
        }
        assert_eq!(ecu.governor_integral(), 0.0);
        assert_relative_eq!(ecu.torque_command(0.0, rpm(2000.0)), -37.11, epsilon = 1e-9);
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        let max = rpm(6000.0);
        let mut p = *ecu().parameters();
        p.idle_speed = -1.0;
        assert!(p.check(max).unwrap_err().contains("ecu.idleSpeed"));
        let mut p = *ecu().parameters();
        p.governor_ki = f64::NAN;
        assert!(p.check(max).unwrap_err().contains("ecu.governorKi"));
        let mut p = *ecu().parameters();
        p.idle_speed = max + 1.0;
        assert!(p.check(max).unwrap_err().contains("maximum speed"));
        assert_eq!(ecu().parameters().check(max), Ok(()));
    }

    #[test]
    fn the_shift_intervention_cuts_a_positive_command_in_an_upshift_s_inertia_phase() {
        let ecu = ecu();
        assert_relative_eq!(ecu.shift_intervention(100.0, INERTIA_PHASE, true), 60.0);
        // Not in the torque phase, not after a shift, not for a downshift, not for motoring.
        assert_eq!(ecu.shift_intervention(100.0, 1, true), 100.0);
        assert_eq!(ecu.shift_intervention(100.0, 0, true), 100.0);
        assert_eq!(ecu.shift_intervention(100.0, INERTIA_PHASE, false), 100.0);
        assert_eq!(ecu.shift_intervention(-40.0, INERTIA_PHASE, true), -40.0);
        let refused = EcuParameters {
            shift_torque_reduction: 1.5,
            ..*ecu.parameters()
        };
        assert_eq!(
            refused.check(600.0),
            Err("ecu.shiftTorqueReduction = 1.5: must be within 0..1".to_owned())
        );
    }
}
