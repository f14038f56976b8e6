//! The plant: the vehicle components assembled into one ODE, its integration over a
//! communication step, and its energy accounting.
//!
//! States (an `nalgebra` vector, [`State`]): engine speed, vehicle speed, distance, fuel mass
//! and the cumulative energies; besides them, between steps, the lock-up clutch's state and the
//! gearbox's ([`Gearbox`]: the gear engaged and the shift under way). The equations:
//!
//! - Engine and converter pump are one inertia: `J_e dw_e/dt = T_e - T_pump`.
//! - In gear the converter turbine is tied rigidly to the wheels through the gearbox and the
//!   differential (`w_turbine = w_wheel i_diff i_gear`), so the vehicle equation carries the
//!   turbine torque through both gear pairs, each losing power in the direction of power flow:
//!   `M_i dv/dt = F_tractive + F_brake + F_rolling + F_aero + F_grade`, `M_i` the car's mass
//!   plus its wheels' and driveline's rotating inertia as an equivalent mass `J / r^2` (the
//!   data's; zero for the reference car), with `F_tractive = T_wheel / r` within the grip (the driven axle's,
//!   with its load transfer: see `vehicle::wheel`).
//! - Beyond the grip the wheels slip (see [`Plant::slipping_driveline`]): with no wheel inertia
//!   the driveline torque at the wheels is held at grip x radius, the wheel speed is the one at
//!   which the converter delivers it (no longer `v / r`), the tractive force is the grip, and
//!   the tyres dissipate `F (w_wheel r - v)` (never negative). The brakes get the grip left
//!   after the drive force. The lock-up clutch opens while the wheels slip (see [`Lockup`]).
//! - Neutral (gear 0) disconnects the turbine from the gearbox; having no inertia of its own it
//!   turns with the pump, so the converter transmits nothing and loads the engine with nothing.
//! - A gear change is a clutch-to-clutch shift (see `vehicle::shift` and `Plant::clutches`):
//!   a torque phase, in which the output torque follows the blend of the two ratios, and an
//!   inertia phase, in which a clutch slips at the torque the shift law sets and the turbine,
//!   having no inertia, turns where the converter passes that torque, until it reaches the new
//!   gear's speed and the on-coming clutch locks. What the clutches dissipate is their own
//!   integral. Without shift settings (`transmission.shiftModel` = 0) a gear change is an
//!   instantaneous change of ratio: the turbine speed jumps with it and the converter's slip
//!   takes up the mismatch.
//! - Lock-up clutch (optional, [`Lockup`]; the reference study's converter has none): when engaged it ties
//!   the pump to the turbine, so the engine turns with the wheels and its inertia joins the
//!   car's. The engagement is decided at the start of each communication step (see
//!   [`Plant::lockup_after`]); engaging is an inelastic coupling of the engine to the car that
//!   conserves angular momentum through the gears, and what it dissipates is the clutch's loss.
//!   While engaged the converter's fluid passes no torque (its speed ratio is 1) and loses
//!   nothing.
//! - The engine cannot stall in the plant: its stall guard (see `vehicle::engine`) adds torque
//!   below idle speed.
//! - Brakes are stiction elements (see `vehicle::wheel`): a held car stays at exactly zero
//!   speed. If a substep would carry the speed through zero, the substep is cut at the crossing
//!   (linear estimate of its time), the speed set to exactly zero (the tiny kinetic energy left
//!   is booked as brake energy, so the balance still closes), and the rest of the substep starts
//!   from standstill, where the stiction decides whether the car stays or breaks away.
//!
//! The energy integrals are states of the same ODE, so every balance closes to round-off: what
//! the solver's accuracy decides is only how exactly each integral matches the trajectory.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use vehicle::body::{Body, RoadConditions};
use vehicle::data::{DataError, VehicleData};
use vehicle::differential::Differential;
use vehicle::engine::Engine;
use vehicle::gearing::Gearing;
use vehicle::shift::{Phase, Sequence, Shift, ShiftSettings, Slipping};
use vehicle::torque_converter::TorqueConverter;
use vehicle::transmission::Transmission;
use vehicle::wheel::Wheel;

/// Indices of the state vector.
pub mod state {
    pub const ENGINE_SPEED: usize = 0;
    pub const VEHICLE_SPEED: usize = 1;
    pub const DISTANCE: usize = 2;
    pub const FUEL_MASS: usize = 3;
    pub const ENGINE_WORK: usize = 4;
    pub const ENGINE_LOSS: usize = 5;
    pub const CONVERTER_LOSS: usize = 6;
    pub const TRANSMISSION_LOSS: usize = 7;
    pub const DIFFERENTIAL_LOSS: usize = 8;
    pub const TIRE_SLIP_LOSS: usize = 9;
    pub const WHEEL_WORK: usize = 10;
    pub const WHEEL_TRACTION_WORK: usize = 11;
    pub const BRAKE: usize = 12;
    pub const AERO: usize = 13;
    pub const ROLLING: usize = 14;
    pub const GRADE: usize = 15;
    pub const LOCKUP_LOSS: usize = 16;
    pub const SHIFT_CLUTCH_LOSS: usize = 17;
    pub const COUNT: usize = 18;
}

pub type State = SVector<f64, { state::COUNT }>;

/// Inputs, held over a communication step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    pub engine_torque_command_nm: f64,
    /// 0 neutral, 1..n: the command at the plant's boundary; inside a step, the gear engaged
    /// (the one being left while a shift runs).
    pub gear: usize,
    pub brake_torque_command_nm: f64,
    pub road: RoadConditions,
    /// The shift under way (inside a step only; `None` at the boundary).
    pub shift: Option<Shift>,
    /// Set inside a linearly implicit step: the shift clutches' slip speed is found to a
    /// relative [`COARSE_SLIP_TOLERANCE`] by the Illinois method instead of bisected to
    /// round-off (the explicit default step untouched).
    pub coarse: bool,
}

/// The gearbox's state between steps: the gear engaged and the shift under way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Gearbox {
    pub gear: usize,
    pub shift: Option<Shift>,
}

impl Inputs {
    /// The inputs `dt` later within a substep: the same, with the shift's clock moved on.
    #[inline(always)]
    fn later(&self, dt: f64) -> Inputs {
        let mut u = *self;
        if let Some(shift) = &mut u.shift {
            shift.elapsed_s += dt;
        }
        u
    }
}

impl Gearbox {
    /// `transmission.shiftPhase`: 0 none, 1 torque phase, 2 inertia phase.
    pub fn phase_number(&self) -> i32 {
        self.shift.map_or(0, |s| s.phase.number())
    }
}

/// Everything the outputs need at one state, besides the state itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Signals {
    pub engine_torque_nm: f64,
    pub fuel_rate_g_per_s: f64,
    pub pump_torque_nm: f64,
    pub turbine_torque_nm: f64,
    pub turbine_speed_rad_s: f64,
    pub transmission_output_speed_rad_s: f64,
    pub wheel_speed_rad_s: f64,
    pub speed_ratio: f64,
    pub tractive_force_n: f64,
    pub acceleration_m_s2: f64,
}

/// Below the engage speed by this much the lock-up clutch opens again, so a turbine speed
/// hovering about the engage speed does not open and close it at every step.
pub const LOCKUP_RELEASE_BAND_RAD_S: f64 = 100.0 * vehicle::units::RAD_PER_S_PER_RPM;

/// Relative mismatch of the engine and turbine speeds beyond which a locked step has let the
/// engine leave the wheels (far above the round-off of the tied integration).
const LOCKUP_TIE_TOLERANCE: f64 = 1e-9;

/// When the torque converter's lock-up clutch engages (a control inside the plant, like a
/// transmission controller's lock-up schedule).
///
/// It engages in gear `min_gear` or higher, with no brake applied, when the turbine turns at
/// `engage_speed_rad_s` or faster and the converter is near coupling: turbine / pump speed
/// (or its inverse in overrun) at least `engage_speed_ratio`. It opens on a gear change (and
/// engages again when the conditions hold in the new gear), when the brake is applied, and
/// when the turbine slows below the engage speed less [`LOCKUP_RELEASE_BAND_RAD_S`]. It
/// neither engages nor holds while the locked driveline would exceed the tyres' grip: the
/// wheels would slip, and it opens for them (the open converter's slip model applies).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lockup {
    pub min_gear: usize,
    pub engage_speed_ratio: f64,
    pub engage_speed_rad_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plant {
    pub engine: Engine,
    pub converter: TorqueConverter,
    pub transmission: Transmission,
    pub differential: Differential,
    pub wheel: Wheel,
    pub body: Body,
    /// `None`: no lock-up clutch, the converter always slips.
    pub lockup: Option<Lockup>,
    /// `None`: a gear change is an instantaneous change of ratio; else clutch-to-clutch
    /// shifts (see [`vehicle::shift`]).
    pub shift: Option<ShiftSettings>,
}

/// The lock-up clutch's state between steps: `Some(gear)` while engaged in that gear.
pub type LockupState = Option<usize>;

/// Shaft speeds and torques down the driveline at one state.
struct Driveline {
    turbine_speed_rad_s: f64,
    output_speed_rad_s: f64,
    wheel_speed_rad_s: f64,
    pump_torque_nm: f64,
    turbine_torque_nm: f64,
    output_torque_nm: f64,
    wheel_torque_nm: f64,
    /// Power dissipated in the slipping shift clutches (zero out of a shift).
    shift_clutch_loss_w: f64,
}

/// What the two clutches of a shift do at one state: the input-shaft speeds of the old and
/// the new gear, the turbine's speed, and each clutch's torque on the input shaft.
struct Clutches {
    old_speed: f64,
    new_speed: f64,
    turbine_speed: f64,
    offgoing_nm: f64,
    oncoming_nm: f64,
    state: ClutchState,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum ClutchState {
    /// Torque phase: one clutch holds, the other's share ramps.
    Handing,
    /// Inertia phase, one clutch slipping at its held torque.
    Slipping,
    /// Inertia phase, the input at the new gear's speed: the on-coming clutch holds it.
    Synchronous,
    /// Inertia phase on the off-going clutch, which holds the input at the old gear's speed.
    Stuck,
}

/// A phase's end is reached this close to its duration (the substeps add up with round-off).
const PHASE_TIME_TOLERANCE_S: f64 = 1e-9;

/// How a substep is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Bogacki-Shampine (ode3), explicit, third order; substeps shortened where the
    /// engine-speed loop is too stiff for them (see [`stable_substep_count`]).
    Explicit,
    /// A linearly implicit (Rosenbrock) step, second order and L-stable, on the engine and
    /// vehicle speeds with their 2 x 2 Jacobian; the integrals follow the same stages
    /// explicitly (see [`Plant::rosenbrock_step`]). Stable at any substep, so it takes no extra ones.
    LinearlyImplicit,
}

/// The longest substep while a shift runs with the linearly implicit method, s: its phases
/// (0.15 s and 0.35 s by default, whole multiples of it) end and its clutches lock at substep
/// ends, and the ode3 shortens it further where the loop is stiff. At the fast setting
/// 0.025 s moves the fuel of UDDS, HWFET, US06 and WLTC 3b by at most 0.02 % from 0.01 s at
/// 40 % of its shifting substeps; 0.05 s moved WLTC 3b's by 1.6 %.
pub const SHIFTING_SUBSTEP_MAX_S: f64 = 0.025;

/// The relative width to which the turbine speed between the converter and a slipping shift
/// clutch is found inside a linearly implicit step: a micro-radian per second, far below what
/// a 0.1 s step resolves.
pub const COARSE_SLIP_TOLERANCE: f64 = 1e-9;

/// The most iterations of [`illinois`] before the bisection takes over.
const MAX_ILLINOIS_ITERATIONS: usize = 40;

/// The root of `f` in `[low, high]`, where `f(low) > 0 >= f(high)` and `f` falls monotonically,
/// to within `width` (the middle of a bracket narrower than it): the Illinois method (regula
/// falsi that halves the weight of an end kept twice in a row, so both ends close in),
/// superlinear on the converter's smooth stretches where bisection gains a bit an evaluation.
/// `None` when the ends do not bracket a root or the bracket has not closed (the caller
/// bisects).
fn illinois(f: impl Fn(f64) -> f64, low: f64, high: f64, width: f64) -> Option<f64> {
    let (mut a, mut b) = (low, high);
    let (mut fa, mut fb) = (f(a), f(b));
    if !(fa > 0.0 && fb <= 0.0) {
        return None;
    }
    // Which end the last point replaced: -1 `a`, +1 `b`, 0 none yet.
    let mut replaced = 0;
    for _ in 0..MAX_ILLINOIS_ITERATIONS {
        if b - a < width {
            return Some(0.5 * (a + b));
        }
        let x = b - fb * (b - a) / (fb - fa);
        if !(x > a && x < b) {
            return None;
        }
        let fx = f(x);
        if fx > 0.0 {
            (a, fa) = (x, fx);
            if replaced == -1 {
                fb *= 0.5;
            }
            replaced = -1;
        } else {
            (b, fb) = (x, fx);
            if replaced == 1 {
                fa *= 0.5;
            }
            replaced = 1;
        }
    }
    None
}

/// `gamma` of the Rosenbrock step: `1 + 1/sqrt(2)`, the L-stable one of the second-order pair.
const ROSENBROCK_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

impl Plant {
    pub fn new(data: &VehicleData, fuel_cutoff: bool) -> Result<Plant, DataError> {
        Ok(Plant {
            engine: Engine::new(&data.engine)?.with_fuel_cutoff(fuel_cutoff),
            converter: TorqueConverter::new(&data.torque_converter)?,
            transmission: Transmission::new(&data.transmission)?,
            differential: Differential::new(&data.differential)?,
            wheel: Wheel::new(&data.wheel)?,
            body: Body::new(&data.body)?
                .with_rotating_mass(data.wheel.rotating_equivalent_mass_total_kg()),
            lockup: None,
            shift: None,
        })
    }

    /// The plant with clutch-to-clutch shifts (`None`: instantaneous gear changes).
    pub fn with_shifts(mut self, shift: Option<ShiftSettings>) -> Plant {
        self.shift = shift;
        self
    }

    /// The plant with a lock-up clutch (`None`: without).
    pub fn with_lockup(mut self, lockup: Option<Lockup>) -> Plant {
        self.lockup = lockup;
        self
    }

    /// The state at the start: the given vehicle speed, the engine at the turbine speed in
    /// gear (so the converter starts at coupling), at least idle; all integrals zero.
    pub fn initial_state(&self, vehicle_speed_m_s: f64, gear: usize) -> State {
        let mut x = State::zeros();
        x[state::VEHICLE_SPEED] = vehicle_speed_m_s;
        let turbine_speed = self
            .transmission
            .gearing(gear)
            .map_or(0.0, |g| self.rolling_turbine_speed(g, vehicle_speed_m_s));
        x[state::ENGINE_SPEED] = turbine_speed.max(self.engine.idle_speed_rad_s());
        x
    }

    /// The turbine speed in `gearing` with the wheels rolling at `vehicle_speed` (no slip).
    #[inline]
    fn rolling_turbine_speed(&self, gearing: Gearing, vehicle_speed: f64) -> f64 {
        let wheel_speed = self.wheel.speed_rad_s(vehicle_speed);
        gearing.input_speed(self.differential.gearing.input_speed(wheel_speed))
    }

    #[inline(always)]
    fn driveline(&self, engine_speed: f64, vehicle_speed: f64, gear: usize) -> Driveline {
        let wheel_speed = self.wheel.speed_rad_s(vehicle_speed);
        let output_speed = self.differential.gearing.input_speed(wheel_speed);
        let Some(gearing) = self.transmission.gearing(gear) else {
            return Driveline {
                turbine_speed_rad_s: engine_speed,
                output_speed_rad_s: output_speed,
                wheel_speed_rad_s: wheel_speed,
                pump_torque_nm: 0.0,
                turbine_torque_nm: 0.0,
                output_torque_nm: 0.0,
                wheel_torque_nm: 0.0,
                shift_clutch_loss_w: 0.0,
            };
        };
        let turbine_speed = gearing.input_speed(output_speed);
        let torques = self.converter.torques(engine_speed, turbine_speed);
        let output_torque = gearing.output_torque(torques.turbine_torque_nm, turbine_speed);
        Driveline {
            turbine_speed_rad_s: turbine_speed,
            output_speed_rad_s: output_speed,
            wheel_speed_rad_s: wheel_speed,
            pump_torque_nm: torques.pump_torque_nm,
            turbine_torque_nm: torques.turbine_torque_nm,
            output_torque_nm: output_torque,
            wheel_torque_nm: self.differential.output_torque(output_torque, output_speed),
            shift_clutch_loss_w: 0.0,
        }
    }

    /// The driveline with the wheels slipping, for a driveline torque at the rolling wheel
    /// speed `v / r` beyond the grip. Without wheel inertia the wheel's torque balance holds
    /// the driveline torque at the grip force times the radius (sign of the drive), and the
    /// wheel turns at whatever speed makes the converter's turbine deliver exactly that. The
    /// turbine torque falls in magnitude toward coupling (K(1) = 0), so that speed lies between
    /// the rolling speed and the synchronous one (engine speed over the overall ratio): above
    /// `v / r` in traction (the wheels spin), below it in engine braking (they slow). Found by
    /// bisection on the wheel's circumferential speed, to round-off, and returned from the
    /// side within the grip, so the tractive force is the driveline's and the slip power
    /// `T_wheel w_wheel - F v = F (w_wheel r - v)` is never negative.
    fn slipping_driveline(
        &self,
        engine_speed: f64,
        vehicle_speed: f64,
        gear: usize,
        road: &RoadConditions,
    ) -> Driveline {
        let Some(gearing) = self.transmission.gearing(gear) else {
            return self.driveline(engine_speed, vehicle_speed, gear);
        };
        let radius = self.wheel.radius_m;
        let synchronous_wheel_speed = self
            .differential
            .gearing
            .output_speed(gearing.output_speed(engine_speed));
        // Circumferential wheel speeds (m/s) bracketing the solution.
        let mut beyond = vehicle_speed;
        let mut within = synchronous_wheel_speed * radius;
        let mut solution = self.driveline(engine_speed, within, gear);
        for _ in 0..MAX_SLIP_BISECTIONS {
            let middle = 0.5 * (beyond + within);
            if middle == beyond || middle == within {
                break;
            }
            let d = self.driveline(engine_speed, middle, gear);
            let force = d.wheel_torque_nm / radius;
            if force.abs() > self.wheel.drive_grip_n(road.normal_force_n, force) {
                beyond = middle;
            } else {
                within = middle;
                solution = d;
            }
        }
        solution
    }

    /// Time derivative of the state, and the signals at that state, with the lock-up clutch
    /// engaged in the gear `lockup` names (`None`: open).
    #[inline]
    pub fn rates(&self, x: &State, u: &Inputs, lockup: LockupState) -> (State, Signals) {
        let (engine_speed, speed) = (x[state::ENGINE_SPEED], x[state::VEHICLE_SPEED]);
        self.rates_moving(
            engine_speed,
            speed,
            u,
            motion_of(x),
            lockup_engaged(lockup, u),
        )
    }

    /// [`Plant::rates`] at the engine and vehicle speeds (the only states the rates depend
    /// on), with the friction acting against `motion` (see [`Wheel::forces_moving`]).
    /// Inlined into its callers so that what a caller drops (the signals in the solver's
    /// stages) is not computed.
    #[inline(always)]
    fn rates_moving(
        &self,
        engine_speed: f64,
        speed: f64,
        u: &Inputs,
        motion: f64,
        locked: bool,
    ) -> (State, Signals) {
        if let Some(shift) = &u.shift {
            return self.rates_shifting(engine_speed, speed, u, motion, shift);
        }
        if locked && let Some(rates) = self.rates_locked(engine_speed, speed, u, motion) {
            return rates;
        }
        let engine = self
            .engine
            .operate(engine_speed, u.engine_torque_command_nm);
        self.rates_open(engine_speed, speed, u, motion, &engine)
    }

    /// [`Plant::rates_moving`] with the lock-up clutch open, out of a shift, for the engine's
    /// output at `engine_speed` (which does not depend on the vehicle speed: the Jacobian's
    /// vehicle-speed column reuses it).
    #[inline(always)]
    fn rates_open(
        &self,
        engine_speed: f64,
        speed: f64,
        u: &Inputs,
        motion: f64,
        engine: &vehicle::engine::EngineOutput,
    ) -> (State, Signals) {
        let mut d = self.driveline(engine_speed, speed, u.gear);
        let mut forces = self.wheel.forces_moving(
            speed,
            motion,
            d.wheel_torque_nm,
            u.brake_torque_command_nm,
            &u.road,
        );
        let mut slip_power = forces.slip_force_n * speed;
        if forces.slip_force_n != 0.0 {
            // Beyond the grip the wheels slip: see [`Plant::slipping_driveline`].
            d = self.slipping_driveline(engine_speed, speed, u.gear, &u.road);
            forces = self.wheel.forces_moving(
                speed,
                motion,
                d.wheel_torque_nm,
                u.brake_torque_command_nm,
                &u.road,
            );
            slip_power = d.wheel_torque_nm * d.wheel_speed_rad_s - forces.tractive_force_n * speed;
        }
        self.rates_of(engine_speed, speed, engine, &d, &forces, slip_power)
    }

    /// The rates and signals from the engine's output, the driveline's shafts and the wheel
    /// forces at one state (`slip_power`: what the tyres dissipate).
    #[inline(always)]
    fn rates_of(
        &self,
        engine_speed: f64,
        speed: f64,
        engine: &vehicle::engine::EngineOutput,
        d: &Driveline,
        forces: &vehicle::wheel::WheelForces,
        slip_power: f64,
    ) -> (State, Signals) {
        let acceleration = forces.net_force_n / self.body.inertial_mass_kg;
        let engine_power = engine.torque_nm * engine_speed;
        let pump_power = d.pump_torque_nm * engine_speed;
        let turbine_power = d.turbine_torque_nm * d.turbine_speed_rad_s;
        let output_power = d.output_torque_nm * d.output_speed_rad_s;
        let wheel_power = forces.tractive_force_n * speed;

        let mut dx = State::zeros();
        dx[state::ENGINE_SPEED] = self
            .engine
            .acceleration_rad_s2(engine.torque_nm, d.pump_torque_nm);
        dx[state::VEHICLE_SPEED] = acceleration;
        dx[state::DISTANCE] = speed;
        dx[state::FUEL_MASS] = engine.fuel_rate_g_per_s;
        dx[state::ENGINE_WORK] = engine_power;
        dx[state::ENGINE_LOSS] =
            engine.fuel_rate_g_per_s * self.engine.fuel_lhv_j_per_g() - engine_power;
        dx[state::CONVERTER_LOSS] = pump_power - turbine_power;
        dx[state::TRANSMISSION_LOSS] = turbine_power - output_power - d.shift_clutch_loss_w;
        dx[state::SHIFT_CLUTCH_LOSS] = d.shift_clutch_loss_w;
        dx[state::DIFFERENTIAL_LOSS] = output_power - d.wheel_torque_nm * d.wheel_speed_rad_s;
        dx[state::TIRE_SLIP_LOSS] = slip_power;
        dx[state::WHEEL_WORK] = wheel_power;
        dx[state::WHEEL_TRACTION_WORK] = wheel_power.max(0.0);
        dx[state::BRAKE] = -forces.brake_force_n * speed;
        dx[state::AERO] = -forces.aero_force_n * speed;
        dx[state::ROLLING] = -forces.rolling_force_n * speed;
        dx[state::GRADE] = -forces.grade_force_n * speed;

        let signals = Signals {
            engine_torque_nm: engine.torque_nm,
            fuel_rate_g_per_s: engine.fuel_rate_g_per_s,
            pump_torque_nm: d.pump_torque_nm,
            turbine_torque_nm: d.turbine_torque_nm,
            turbine_speed_rad_s: d.turbine_speed_rad_s,
            transmission_output_speed_rad_s: d.output_speed_rad_s,
            wheel_speed_rad_s: d.wheel_speed_rad_s,
            speed_ratio: TorqueConverter::speed_ratio(engine_speed, d.turbine_speed_rad_s),
            tractive_force_n: forces.tractive_force_n,
            acceleration_m_s2: acceleration,
        };
        (dx, signals)
    }

    /// The rates with the lock-up clutch engaged: engine and turbine one shaft, tied to the
    /// wheels, so the engine's inertia joins the car's. With `T_c` the clutch torque (into the
    /// gearbox), `G` the turbine speed per vehicle speed and `k` the wheel force per clutch
    /// torque (both gear ratios and efficiencies in the direction of power flow, over the
    /// radius): `J G a = T_e - T_c` and `M a = k T_c + F_road`, so
    /// `a = (k T_e + F_road) / (M + k J G)`. The direction of power flow is that of `T_c`,
    /// which is positive exactly when the car alone would fall behind the engine alone
    /// (`F_road / M < T_e / (J G)`). The clutch is never engaged with the brakes applied, so
    /// `F_road` (drag, rolling, grade) does not depend on the drive. `None` in neutral (never
    /// engaged there) and beyond the grip: the clutch cannot hold slipping wheels to the
    /// engine, so it opens while they slip and the open converter's rates apply (see
    /// [`Plant::lockup_after`] and [`Plant::advance`]).
    #[inline(always)]
    fn rates_locked(
        &self,
        engine_speed: f64,
        speed: f64,
        u: &Inputs,
        motion: f64,
    ) -> Option<(State, Signals)> {
        let gearing = self.transmission.gearing(u.gear)?;
        let engine = self
            .engine
            .operate(engine_speed, u.engine_torque_command_nm);
        let wheel_speed = self.wheel.speed_rad_s(speed);
        let output_speed = self.differential.gearing.input_speed(wheel_speed);
        let turbine_speed = gearing.input_speed(output_speed);
        let final_drive = self.differential.gearing;
        let radius = self.wheel.radius_m;
        let mass = self.body.inertial_mass_kg;
        let inertia = self.engine.inertia_kg_m2();
        let turbine_per_speed = gearing.ratio * final_drive.ratio / radius;
        let road = self
            .wheel
            .forces_moving(speed, motion, 0.0, u.brake_torque_command_nm, &u.road)
            .net_force_n;
        let driving = road * inertia * turbine_per_speed <= mass * engine.torque_nm;
        let efficiency = gearing.efficiency * final_drive.efficiency;
        let force_per_torque = turbine_per_speed
            * if driving {
                efficiency
            } else {
                1.0 / efficiency
            };
        let acceleration = (force_per_torque * engine.torque_nm + road)
            / (mass + force_per_torque * inertia * turbine_per_speed);
        let drive =
            force_per_torque * (engine.torque_nm - inertia * turbine_per_speed * acceleration);
        if drive.abs() > self.wheel.drive_grip_n(u.road.normal_force_n, drive) {
            return None;
        }
        let clutch_torque = engine.torque_nm - inertia * turbine_per_speed * acceleration;
        let output_torque = gearing.output_torque(clutch_torque, turbine_speed);
        let wheel_torque = self.differential.output_torque(output_torque, output_speed);
        let forces = self.wheel.forces_moving(
            speed,
            motion,
            wheel_torque,
            u.brake_torque_command_nm,
            &u.road,
        );
        // The forces give the same acceleration to round-off; the engine follows it exactly,
        // so the two speeds stay tied.
        let acceleration = forces.net_force_n / mass;
        let engine_power = engine.torque_nm * engine_speed;
        let clutch_power = clutch_torque * engine_speed;
        let turbine_power = clutch_torque * turbine_speed;
        let output_power = output_torque * output_speed;
        let wheel_power = forces.tractive_force_n * speed;

        let mut dx = State::zeros();
        dx[state::ENGINE_SPEED] = turbine_per_speed * acceleration;
        dx[state::VEHICLE_SPEED] = acceleration;
        dx[state::DISTANCE] = speed;
        dx[state::FUEL_MASS] = engine.fuel_rate_g_per_s;
        dx[state::ENGINE_WORK] = engine_power;
        dx[state::ENGINE_LOSS] =
            engine.fuel_rate_g_per_s * self.engine.fuel_lhv_j_per_g() - engine_power;
        // Zero but for the round-off between the two tied speeds.
        dx[state::LOCKUP_LOSS] = clutch_power - turbine_power;
        dx[state::TRANSMISSION_LOSS] = turbine_power - output_power;
        dx[state::DIFFERENTIAL_LOSS] = output_power - wheel_torque * wheel_speed;
        dx[state::TIRE_SLIP_LOSS] = forces.slip_force_n * speed;
        dx[state::WHEEL_WORK] = wheel_power;
        dx[state::WHEEL_TRACTION_WORK] = wheel_power.max(0.0);
        dx[state::BRAKE] = -forces.brake_force_n * speed;
        dx[state::AERO] = -forces.aero_force_n * speed;
        dx[state::ROLLING] = -forces.rolling_force_n * speed;
        dx[state::GRADE] = -forces.grade_force_n * speed;

        let signals = Signals {
            engine_torque_nm: engine.torque_nm,
            fuel_rate_g_per_s: engine.fuel_rate_g_per_s,
            pump_torque_nm: clutch_torque,
            turbine_torque_nm: clutch_torque,
            turbine_speed_rad_s: turbine_speed,
            transmission_output_speed_rad_s: output_speed,
            wheel_speed_rad_s: wheel_speed,
            speed_ratio: TorqueConverter::speed_ratio(engine_speed, turbine_speed),
            tractive_force_n: forces.tractive_force_n,
            acceleration_m_s2: acceleration,
        };
        Some((dx, signals))
    }

    /// The input-shaft speeds of the two gears of `shift` at `vehicle_speed` (rolling wheels):
    /// (old, new). `None` for a shift that involves neutral (never started, see
    /// [`Plant::begin_shift`]).
    #[inline]
    fn shift_speeds(&self, shift: &Shift, vehicle_speed: f64) -> Option<(f64, f64)> {
        let old = self.transmission.gearing(shift.from)?;
        let new = self.transmission.gearing(shift.to)?;
        Some((
            self.rolling_turbine_speed(old, vehicle_speed),
            self.rolling_turbine_speed(new, vehicle_speed),
        ))
    }

    /// The converter's turbine torque at the engine speed with the turbine at `turbine_speed`.
    #[inline]
    fn turbine_torque(&self, engine_speed: f64, turbine_speed: f64) -> f64 {
        self.converter
            .torques(engine_speed, turbine_speed)
            .turbine_torque_nm
    }

    /// Where the two clutches of `shift` stand at one state.
    fn clutches(
        &self,
        engine_speed: f64,
        vehicle_speed: f64,
        shift: &Shift,
        coarse: bool,
    ) -> Clutches {
        let (old_speed, new_speed) = self
            .shift_speeds(shift, vehicle_speed)
            .unwrap_or((engine_speed, engine_speed));
        let elapsed = shift.elapsed_s;
        let settings = self.shift_settings();
        let at = |turbine_speed: f64, offgoing: f64, oncoming: f64, state| Clutches {
            old_speed,
            new_speed,
            turbine_speed,
            offgoing_nm: offgoing,
            oncoming_nm: oncoming,
            state,
        };
        match (shift.sequence, shift.phase) {
            (Sequence::OncomingFirst, Phase::Torque) => {
                // The off-going clutch holds the input at the old gear's speed; the on-coming
                // clutch takes a growing share, if its slip lets it carry torque that way.
                let torque = self.turbine_torque(engine_speed, old_speed);
                let share = if torque * (old_speed - new_speed) > 0.0 {
                    shift.handover(elapsed, &settings)
                } else {
                    0.0
                };
                let oncoming = torque * share;
                at(old_speed, torque - oncoming, oncoming, ClutchState::Handing)
            }
            (Sequence::OffgoingFirst, Phase::Torque) => {
                // The on-coming clutch holds the input at the new gear's speed.
                let torque = self.turbine_torque(engine_speed, new_speed);
                let offgoing = shift.offgoing_ramp(elapsed, &settings);
                at(new_speed, offgoing, torque - offgoing, ClutchState::Handing)
            }
            (_, Phase::Inertia) => {
                let capacity = shift.clutch_torque_nm;
                // +1: the input must speed up (downshift).
                let direction = (new_speed - old_speed).signum();
                let at_new = self.turbine_torque(engine_speed, new_speed);
                // The turbine torque falls as its speed rises: at the new gear's speed it
                // would pass on at least the capacity the slipping clutch pulls with, so the
                // input has reached that speed and the on-coming clutch holds it.
                if direction * (at_new - capacity) >= 0.0 {
                    return match shift.slipping {
                        Slipping::Oncoming => at(new_speed, 0.0, at_new, ClutchState::Synchronous),
                        Slipping::Offgoing => at(
                            new_speed,
                            capacity,
                            at_new - capacity,
                            ClutchState::Synchronous,
                        ),
                    };
                }
                if shift.slipping == Slipping::Offgoing {
                    let at_old = self.turbine_torque(engine_speed, old_speed);
                    if direction * (at_old - capacity) <= 0.0 {
                        // The off-going clutch can hold the input at the old gear's speed.
                        return at(old_speed, at_old, 0.0, ClutchState::Stuck);
                    }
                }
                let tolerance = if coarse { COARSE_SLIP_TOLERANCE } else { 0.0 };
                let (turbine_speed, torque) =
                    self.turbine_at_torque(engine_speed, old_speed, new_speed, capacity, tolerance);
                match shift.slipping {
                    Slipping::Oncoming => at(turbine_speed, 0.0, torque, ClutchState::Slipping),
                    Slipping::Offgoing => at(turbine_speed, torque, 0.0, ClutchState::Slipping),
                }
            }
        }
    }

    /// The turbine speed at which the converter passes `torque` at the engine speed, and the
    /// torque it passes there: with no inertia of its own, the turbine between the converter
    /// and a slipping clutch turns where the two torques balance. The turbine torque falls
    /// monotonically with the turbine speed (zero at the engine speed), so bisection over the
    /// speeds of the engine and the two gears finds it to round-off (or, with a tolerance, the
    /// Illinois method to within it); the torque is returned from the converter, so the
    /// energies close exactly.
    fn turbine_at_torque(
        &self,
        engine_speed: f64,
        old_speed: f64,
        new_speed: f64,
        torque: f64,
        relative_tolerance: f64,
    ) -> (f64, f64) {
        let mut low = engine_speed.min(old_speed).min(new_speed).max(0.0);
        let mut high = engine_speed.max(old_speed).max(new_speed);
        // Zero tolerance: to round-off (the width is never negative).
        let width = relative_tolerance * high;
        if width > 0.0 {
            let excess = |speed: f64| self.turbine_torque(engine_speed, speed) - torque;
            if let Some(speed) = illinois(excess, low, high, width) {
                return (speed, self.turbine_torque(engine_speed, speed));
            }
        }
        for _ in 0..MAX_SLIP_BISECTIONS {
            let middle = 0.5 * (low + high);
            if middle == low || middle == high || high - low < width {
                break;
            }
            if self.turbine_torque(engine_speed, middle) > torque {
                low = middle;
            } else {
                high = middle;
            }
        }
        let speed = 0.5 * (low + high);
        (speed, self.turbine_torque(engine_speed, speed))
    }

    /// The shift settings (only consulted while a shift runs, which needs them).
    fn shift_settings(&self) -> ShiftSettings {
        self.shift.unwrap_or(ShiftSettings {
            torque_phase_s: 0.0,
            inertia_phase_s: 0.0,
            clutch_capacity_nm: f64::INFINITY,
            engine_inertia_kg_m2: self.engine.inertia_kg_m2(),
        })
    }

    /// The driveline while `shift` runs: the turbine at the speed the clutches give it, the
    /// output torque the sum of what each clutch passes through its gear, each clutch
    /// dissipating its torque times its slip.
    fn shifting_driveline(
        &self,
        engine_speed: f64,
        vehicle_speed: f64,
        shift: &Shift,
        coarse: bool,
    ) -> Driveline {
        let (Some(old), Some(new)) = (
            self.transmission.gearing(shift.from),
            self.transmission.gearing(shift.to),
        ) else {
            return self.driveline(engine_speed, vehicle_speed, shift.to);
        };
        let c = self.clutches(engine_speed, vehicle_speed, shift, coarse);
        let wheel_speed = self.wheel.speed_rad_s(vehicle_speed);
        let output_speed = self.differential.gearing.input_speed(wheel_speed);
        let torques = self.converter.torques(engine_speed, c.turbine_speed);
        let output_torque = old.output_torque(c.offgoing_nm, c.old_speed)
            + new.output_torque(c.oncoming_nm, c.new_speed);
        Driveline {
            turbine_speed_rad_s: c.turbine_speed,
            output_speed_rad_s: output_speed,
            wheel_speed_rad_s: wheel_speed,
            pump_torque_nm: torques.pump_torque_nm,
            turbine_torque_nm: c.offgoing_nm + c.oncoming_nm,
            output_torque_nm: output_torque,
            wheel_torque_nm: self.differential.output_torque(output_torque, output_speed),
            shift_clutch_loss_w: c.offgoing_nm * (c.turbine_speed - c.old_speed)
                + c.oncoming_nm * (c.turbine_speed - c.new_speed),
        }
    }

    /// The rates while a shift runs (the lock-up clutch is open). Beyond the grip the excess
    /// driveline force is booked as tyre slip at the rolling speed: the clutch torques, not the
    /// wheel speed, set the driveline torque here.
    #[inline(never)]
    fn rates_shifting(
        &self,
        engine_speed: f64,
        speed: f64,
        u: &Inputs,
        motion: f64,
        shift: &Shift,
    ) -> (State, Signals) {
        let engine = self
            .engine
            .operate(engine_speed, u.engine_torque_command_nm);
        let d = self.shifting_driveline(engine_speed, speed, shift, u.coarse);
        let forces = self.wheel.forces_moving(
            speed,
            motion,
            d.wheel_torque_nm,
            u.brake_torque_command_nm,
            &u.road,
        );
        let slip_power = forces.slip_force_n * speed;
        self.rates_of(engine_speed, speed, &engine, &d, &forces, slip_power)
    }

    /// Starts the shift to the commanded `gear` if none runs (a command during a shift waits
    /// until it has completed). Changes to or from neutral, changes at standstill (no speed to
    /// change) and every change with instantaneous shifts take effect at once.
    /// The shift is planned on [`Plant::shift_input_torque`].
    pub fn begin_shift(&self, x: &State, gearbox: &mut Gearbox, u: &Inputs) {
        let gear = u.gear;
        if gearbox.shift.is_some() || gear == gearbox.gear {
            return;
        }
        let speed = x[state::VEHICLE_SPEED];
        let speeds = (
            self.transmission.gearing(gearbox.gear),
            self.transmission.gearing(gear),
        );
        let (Some(settings), (Some(old), Some(new))) = (self.shift, speeds) else {
            gearbox.gear = gear;
            return;
        };
        let old_speed = self.rolling_turbine_speed(old, speed);
        let new_speed = self.rolling_turbine_speed(new, speed);
        if old_speed == new_speed {
            gearbox.gear = gear;
            return;
        }
        let engine_speed = x[state::ENGINE_SPEED];
        let input_torque = self.shift_input_torque(engine_speed, old_speed, u);
        gearbox.shift = Some(Shift::start(
            gearbox.gear,
            gear,
            input_torque,
            new_speed - old_speed,
            &settings,
        ));
    }

    /// The input torque a shift is planned on, as a transmission controller estimates it: the
    /// engine's torque at the command (the torque signal it gets from the engine controller)
    /// times the converter's torque ratio at the present speed ratio (1 in overrun), with the
    /// turbine at `turbine_speed`. Not the turbine torque of the moment, which lags a pedal
    /// step while the engine's speed moves (and, while a clutch slips, is the clutch's).
    fn shift_input_torque(&self, engine_speed: f64, turbine_speed: f64, u: &Inputs) -> f64 {
        let engine_torque = self
            .engine
            .delivered_torque_nm(engine_speed, u.engine_torque_command_nm);
        if engine_torque > 0.0 && turbine_speed < engine_speed && engine_speed > 0.0 {
            engine_torque * self.converter.torque_ratio(turbine_speed / engine_speed)
        } else {
            engine_torque
        }
    }

    /// Moves the shift on by a substep `dt` that ended at `x`: the next phase, the on-coming
    /// clutch's lock, the end of the shift (see [`vehicle::shift`]).
    fn update_shift(&self, x: &State, gearbox: &mut Gearbox, u: &Inputs, dt: f64) {
        let (Some(mut shift), Some(settings)) = (gearbox.shift, self.shift) else {
            return;
        };
        shift.elapsed_s += dt;
        let (engine_speed, speed) = (x[state::ENGINE_SPEED], x[state::VEHICLE_SPEED]);
        let c = self.clutches(engine_speed, speed, &shift, u.coarse);
        let phase_over = shift.elapsed_s >= settings.torque_phase_s - PHASE_TIME_TOLERANCE_S;
        let input_torque = self.shift_input_torque(engine_speed, c.turbine_speed, u);
        match (shift.sequence, shift.phase) {
            (Sequence::OncomingFirst, Phase::Torque) if phase_over => {
                shift.apply_oncoming(input_torque, &settings, false);
            }
            (Sequence::OffgoingFirst, Phase::Torque) if phase_over => {
                gearbox.gear = shift.to;
                gearbox.shift = None;
                return;
            }
            (_, Phase::Inertia) => match c.state {
                ClutchState::Synchronous => {
                    // The on-coming clutch locks: the gear is engaged.
                    gearbox.gear = shift.to;
                    if shift.sequence == Sequence::OncomingFirst {
                        gearbox.shift = None;
                        return;
                    }
                    shift.phase = Phase::Torque;
                    shift.elapsed_s = 0.0;
                }
                // The speed change does not come: the off-going clutch still holds (the
                // engine's torque fell under it) or the slipping clutch cannot pull the input
                // over. The on-coming clutch takes over, then at full capacity.
                _ if shift.inertia_phase_overdue(&settings) => {
                    let full = shift.slipping == Slipping::Oncoming;
                    shift.apply_oncoming(input_torque, &settings, full);
                }
                _ => shift.replan(input_torque, &settings),
            },
            _ => {}
        }
        gearbox.shift = Some(shift);
    }

    /// How fast the engine-speed loop settles while `u.shift` runs, by a central difference of
    /// the shifting rates (the stiffness bound is for a gear engaged).
    fn shifting_stiffness(&self, x: &State, u: &Inputs) -> f64 {
        let speed = x[state::VEHICLE_SPEED];
        let (below, above) = stiffness_interval(x[state::ENGINE_SPEED]);
        let rate =
            |w: f64| self.rates_moving(w, speed, u, motion_of(x), false).0[state::ENGINE_SPEED];
        (-(rate(above) - rate(below)) / (above - below)).max(0.0)
    }

    /// The lock-up clutch's state for the step about to start from `x` with inputs `u`, given
    /// its state `before` (see [`Lockup`] for the rule).
    pub fn lockup_after(&self, x: &State, u: &Inputs, before: LockupState) -> LockupState {
        let lockup = self.lockup?;
        if u.gear < lockup.min_gear || u.brake_torque_command_nm > 0.0 {
            return None;
        }
        let gearing = self.transmission.gearing(u.gear)?;
        let turbine_speed = self.rolling_turbine_speed(gearing, x[state::VEHICLE_SPEED]);
        if before == Some(u.gear) {
            let holds = turbine_speed >= lockup.engage_speed_rad_s - LOCKUP_RELEASE_BAND_RAD_S;
            return (holds && self.locked_within_grip(x, u)).then_some(u.gear);
        }
        let engine_speed = x[state::ENGINE_SPEED];
        let near_coupling = if turbine_speed <= engine_speed {
            turbine_speed >= lockup.engage_speed_ratio * engine_speed
        } else {
            engine_speed >= lockup.engage_speed_ratio * turbine_speed
        };
        (turbine_speed >= lockup.engage_speed_rad_s
            && near_coupling
            && self.locked_within_grip(x, u))
        .then_some(u.gear)
    }

    /// True when the locked driveline at `x` stays within the grip (the clutch neither engages
    /// nor holds on slipping wheels).
    fn locked_within_grip(&self, x: &State, u: &Inputs) -> bool {
        let (engine_speed, speed) = (x[state::ENGINE_SPEED], x[state::VEHICLE_SPEED]);
        self.rates_locked(engine_speed, speed, u, motion_of(x))
            .is_some()
    }

    /// Engages the lock-up clutch in `gear`: an inelastic coupling of the engine to the car.
    /// The clutch's angular impulse `P` (engine to turbine) brings both to one speed:
    /// `J (w - w_e) = -P` and `M (v' - v) = k P` (`k` as in [`Plant::rates_locked`], in the
    /// direction of `P`), `w = G v'`. The car's energy change is booked as wheel work, and what
    /// the two bodies lose together (never negative, gear losses included) as the clutch's loss.
    fn engage_lockup(&self, x: &mut State, gear: usize) {
        let Some(gearing) = self.transmission.gearing(gear) else {
            return;
        };
        let final_drive = self.differential.gearing;
        let turbine_per_speed = gearing.ratio * final_drive.ratio / self.wheel.radius_m;
        let engine_speed = x[state::ENGINE_SPEED];
        let speed = x[state::VEHICLE_SPEED];
        let turbine_speed = turbine_per_speed * speed;
        let efficiency = gearing.efficiency * final_drive.efficiency;
        let force_per_torque = turbine_per_speed
            * if engine_speed >= turbine_speed {
                efficiency
            } else {
                1.0 / efficiency
            };
        let inertia = self.engine.inertia_kg_m2();
        let coupling = turbine_per_speed * force_per_torque * inertia / self.body.inertial_mass_kg;
        let common_speed = (turbine_speed + coupling * engine_speed) / (1.0 + coupling);
        let speed_after = common_speed / turbine_per_speed;
        let engine_gain =
            0.5 * inertia * (common_speed * common_speed - engine_speed * engine_speed);
        let car_gain = self.body.kinetic_energy_j(speed_after) - self.body.kinetic_energy_j(speed);
        x[state::ENGINE_SPEED] = common_speed;
        x[state::VEHICLE_SPEED] = speed_after;
        x[state::WHEEL_WORK] += car_gain;
        x[state::WHEEL_TRACTION_WORK] += car_gain.max(0.0);
        x[state::LOCKUP_LOSS] += -(engine_gain + car_gain);
    }

    /// One Bogacki-Shampine (ode3) step of length `h`: three stages, third order. The friction
    /// direction is the motion at the start of the step for all three stages. The stages need
    /// only the two speeds of the intermediate states (the integrals do not feed back).
    fn ode3_step(&self, x: &State, u: &Inputs, h: f64, locked: bool) -> State {
        const E: usize = state::ENGINE_SPEED;
        const V: usize = state::VEHICLE_SPEED;
        let motion = motion_of(x);
        let k1 = self.rates_moving(x[E], x[V], u, motion, locked).0;
        let (e2, v2) = (x[E] + k1[E] * (0.5 * h), x[V] + k1[V] * (0.5 * h));
        let k2 = self
            .rates_moving(e2, v2, &u.later(0.5 * h), motion, locked)
            .0;
        let (e3, v3) = (x[E] + k2[E] * (0.75 * h), x[V] + k2[V] * (0.75 * h));
        let k3 = self
            .rates_moving(e3, v3, &u.later(0.75 * h), motion, locked)
            .0;
        // x + (k1 2/9 + k2 1/3 + k3 4/9) h, element by element in one pass.
        let mut next = *x;
        for i in 0..state::COUNT {
            next[i] += (k1[i] * (2.0 / 9.0) + k2[i] * (1.0 / 3.0) + k3[i] * (4.0 / 9.0)) * h;
        }
        next
    }

    /// The rates at `x` with the lock-up clutch open, and the Jacobian of the two speeds' rates
    /// with respect to the engine and vehicle speeds by forward differences (the friction
    /// direction `motion` held), row-major: `[d(dw_e/dt)/dw_e, d(dw_e/dt)/dv, d(dv/dt)/dw_e,
    /// d(dv/dt)/dv]`. Out of a shift the vehicle-speed column reuses the engine's output at `x`
    /// (it does not depend on the vehicle speed); only the two speeds' rates are used of the
    /// differenced evaluations, so the integrals' part of them is not computed.
    fn open_rates_and_jacobian(&self, x: &State, u: &Inputs, motion: f64) -> (State, [f64; 4]) {
        const E: usize = state::ENGINE_SPEED;
        const V: usize = state::VEHICLE_SPEED;
        let dw = 1e-5 * x[E].abs().max(10.0);
        // Toward the motion's side, so a car at rest is not differenced in reverse.
        let dv = 1e-5 * x[V].abs().max(1.0) * if motion < 0.0 { -1.0 } else { 1.0 };
        let (f, at_speed) = if u.shift.is_none() {
            let engine = self.engine.operate(x[E], u.engine_torque_command_nm);
            (
                self.rates_open(x[E], x[V], u, motion, &engine).0,
                self.rates_open(x[E], x[V] + dv, u, motion, &engine).0,
            )
        } else {
            (
                self.rates_moving(x[E], x[V], u, motion, false).0,
                self.rates_moving(x[E], x[V] + dv, u, motion, false).0,
            )
        };
        let at_engine_speed = self.rates_moving(x[E] + dw, x[V], u, motion, false).0;
        let jacobian = [
            (at_engine_speed[E] - f[E]) / dw,
            (at_speed[E] - f[E]) / dv,
            (at_engine_speed[V] - f[V]) / dw,
            (at_speed[V] - f[V]) / dv,
        ];
        (f, jacobian)
    }

    /// One linearly implicit step of length `h` (Rosenbrock, the second-order L-stable pair of
    /// Verwer et al., a W-method: second order with any Jacobian `J`): with `W = I - gamma h J`,
    /// `W k1 = f(x)`, `W k2 = f(x + h k1) - 2 k1`, `x' = x + h (3/2 k1 + 1/2 k2)`. Only the two
    /// speeds feed back, so `J` is their 2 x 2 block (the integrals' rows zero, which a
    /// W-method allows) and `W` is solved for the two speeds; each integral takes `k_q = r_q`,
    /// the trapezoidal rule between the rates at `x` and at the state the implicit first stage
    /// predicts, so the integrals follow the fast engine speed the way it settles. (With the
    /// integrals' rows of `J` the fuel at the fast setting came out 0.02 to 0.07 % from this on
    /// UDDS, HWFET, US06 and WLTC 3b, at 7 % more instructions a step.) Locked, the engine turns
    /// with the car and nothing is stiff: `J = 0` (so the two speeds stay tied exactly).
    fn rosenbrock_step(&self, x: &State, u: &Inputs, h: f64, locked: bool) -> State {
        const E: usize = state::ENGINE_SPEED;
        const V: usize = state::VEHICLE_SPEED;
        let motion = motion_of(x);
        let g = ROSENBROCK_GAMMA * h;
        let (f1, jacobian) = if locked {
            let f1 = self.rates_moving(x[E], x[V], u, motion, locked).0;
            (f1, [0.0; 4])
        } else {
            self.open_rates_and_jacobian(x, u, motion)
        };
        let (a, b, c, d) = (
            1.0 - g * jacobian[0],
            -g * jacobian[1],
            -g * jacobian[2],
            1.0 - g * jacobian[3],
        );
        let det = a * d - b * c;
        // W^-1 on the two speeds, row-major (the identity where W is singular: explicit).
        let inverse = if det.is_finite() && det.abs() > 1e-12 {
            [d / det, -b / det, -c / det, a / det]
        } else {
            [1.0, 0.0, 0.0, 1.0]
        };
        let solve = |r: &State| {
            let mut k = *r;
            k[E] = inverse[0] * r[E] + inverse[1] * r[V];
            k[V] = inverse[2] * r[E] + inverse[3] * r[V];
            k
        };
        let k1 = solve(&f1);
        let f2 = self
            .rates_moving(
                x[E] + h * k1[E],
                x[V] + h * k1[V],
                &u.later(h),
                motion,
                locked,
            )
            .0;
        let k2 = solve(&(f2 - k1 * 2.0));
        x + (k1 * 1.5 + k2 * 0.5) * h
    }

    /// One step of `method` (see [`Method`]).
    #[inline]
    fn method_step(&self, method: Method, x: &State, u: &Inputs, h: f64, locked: bool) -> State {
        match method {
            Method::Explicit => self.ode3_step(x, u, h, locked),
            Method::LinearlyImplicit => self.rosenbrock_step(x, u, h, locked),
        }
    }

    /// Sets the vehicle speed to exactly zero, booking its remaining kinetic energy as brake
    /// energy (the friction that stops the car dissipates it).
    fn stop_at_zero(&self, x: &mut State) {
        let v = x[state::VEHICLE_SPEED];
        x[state::BRAKE] += self.body.kinetic_energy_j(v);
        x[state::VEHICLE_SPEED] = 0.0;
    }

    /// One substep, never carrying the vehicle speed through zero.
    fn substep(&self, method: Method, x: &State, u: &Inputs, h: f64, locked: bool) -> State {
        let v0 = x[state::VEHICLE_SPEED];
        let next = self.method_step(method, x, u, h, locked);
        let v1 = next[state::VEHICLE_SPEED];
        if v0 == 0.0 || v1 == 0.0 || v0.signum() == v1.signum() {
            return next;
        }
        let to_zero = h * v0 / (v0 - v1);
        let mut at_zero = self.method_step(method, x, u, to_zero, locked);
        self.stop_at_zero(&mut at_zero);
        // From exact standstill the stiction decides: held, or breaking away.
        self.method_step(method, &at_zero, &u.later(to_zero), h - to_zero, locked)
    }

    /// `dw_e/dt` alone (engine torque against the converter pump), for the stiffness estimate.
    fn engine_speed_rate(&self, engine_speed: f64, vehicle_speed: f64, u: &Inputs) -> f64 {
        let engine_torque = self
            .engine
            .delivered_torque_nm(engine_speed, u.engine_torque_command_nm);
        let pump_torque = match self.transmission.gearing(u.gear) {
            None => 0.0,
            Some(gearing) => {
                let turbine_speed = self.rolling_turbine_speed(gearing, vehicle_speed);
                self.converter
                    .torques(engine_speed, turbine_speed)
                    .pump_torque_nm
            }
        };
        self.engine.acceleration_rad_s2(engine_torque, pump_torque)
    }

    /// How fast the engine-speed loop settles, `-d(dw_e/dt)/dw_e` in 1/s (zero if it does not
    /// decay), by a central difference. The converter's capacity falls steeply near coupling
    /// (SR 0.94..1) and the rev limiter's ramp is steep, so at high engine speed the loop can
    /// settle within a few milliseconds.
    pub fn engine_speed_stiffness(&self, x: &State, u: &Inputs) -> f64 {
        let speed = x[state::VEHICLE_SPEED];
        let (below_speed, above_speed) = stiffness_interval(x[state::ENGINE_SPEED]);
        let above = self.engine_speed_rate(above_speed, speed, u);
        let below = self.engine_speed_rate(below_speed, speed, u);
        let slope = (above - below) / (above_speed - below_speed);
        (-slope).max(0.0)
    }

    /// An upper bound on [`Plant::engine_speed_stiffness`] at `x`, from the steepest slopes
    /// the engine's curves and the converter's capacity table have over the same speed
    /// interval (a difference quotient of a function is at most its largest slope): a few
    /// table segments instead of two evaluations of the torques. `None` where no such bound
    /// holds (the torque may jump within the interval, see [`Engine::torque_slope_bound`] and
    /// [`TorqueConverter::pump_torque_slope_bound`]).
    pub fn engine_speed_stiffness_bound(&self, x: &State, u: &Inputs) -> Option<f64> {
        let (lo, hi) = stiffness_interval(x[state::ENGINE_SPEED]);
        let engine = self
            .engine
            .torque_slope_bound(lo, hi, u.engine_torque_command_nm)?;
        let pump = match self.transmission.gearing(u.gear) {
            None => 0.0,
            Some(gearing) => {
                let turbine_speed = self.rolling_turbine_speed(gearing, x[state::VEHICLE_SPEED]);
                self.converter
                    .pump_torque_slope_bound(lo, hi, turbine_speed)?
            }
        };
        Some((engine + pump) / self.engine.inertia_kg_m2())
    }

    /// The substeps over `h` for the engine-speed loop at `x`: `base`, or more where the loop
    /// is stiffer than `base` substeps allow. The estimate of the stiffness is made only where
    /// its bound does not already show that `base` substeps are stable (the margin covers the
    /// estimate's round-off), so the count is the estimate's either way.
    fn stable_substeps(&self, x: &State, u: &Inputs, h: f64, base: usize) -> usize {
        let stable_with_base = STABLE_STEP_TIMES_STIFFNESS * base as f64;
        if let Some(bound) = self.engine_speed_stiffness_bound(x, u)
            && h * bound <= STIFFNESS_BOUND_MARGIN * stable_with_base
        {
            return base;
        }
        base.max(stable_substep_count(h, self.engine_speed_stiffness(x, u)))
    }

    /// Advances the state over a communication step `h` in whole substeps no longer than
    /// `max_substep_s`, inputs held. Where the engine-speed loop is stiffer than that step
    /// allows, the substeps are shortened further (see [`stable_substep_count`]). The lock-up
    /// clutch's state is decided at the start of the step and held over it.
    ///
    /// `u.gear` is the gear commanded: a change starts a shift (see [`Plant::begin_shift`]),
    /// and while one runs the substeps carry it out (the lock-up clutch open), explicitly and
    /// no longer than [`SHIFTING_SUBSTEP_MAX_S`]; once it has completed, the rest of the step
    /// runs in the new gear. `method` integrates the substeps out of a shift (see [`Method`]).
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &self,
        x: &State,
        lockup: &mut LockupState,
        gearbox: &mut Gearbox,
        u: &Inputs,
        h: f64,
        max_substep_s: f64,
        method: Method,
    ) -> State {
        let mut x = *x;
        self.begin_shift(&x, gearbox, u);
        let u = &Inputs {
            gear: gearbox.gear,
            shift: gearbox.shift,
            coarse: method == Method::LinearlyImplicit,
            ..*u
        };
        if gearbox.shift.is_some() {
            *lockup = None;
            let max_substep_s = match method {
                Method::Explicit => max_substep_s,
                Method::LinearlyImplicit => max_substep_s.min(SHIFTING_SUBSTEP_MAX_S),
            };
            return self.advance_shifting(x, gearbox, u, h, max_substep_s);
        }
        let before = *lockup;
        *lockup = self.lockup_after(&x, u, before);
        if let Some(gear) = *lockup
            && before != *lockup
        {
            self.engage_lockup(&mut x, gear);
        }
        let locked = lockup.is_some();
        let base = substep_count(h, max_substep_s);
        // Locked, the engine has no speed loop of its own: it turns with the car.
        let substeps = if locked || method == Method::LinearlyImplicit {
            base
        } else {
            self.stable_substeps(&x, u, h, base)
        };
        let dt = h / substeps as f64;
        for _ in 0..substeps {
            x = self.substep(method, &x, u, dt, locked);
            // Cannot happen with the stall guard; kept so a broken input never spins the
            // engine backwards.
            x[state::ENGINE_SPEED] = x[state::ENGINE_SPEED].max(0.0);
        }
        // A stage beyond the grip took the open converter's rates (see `Plant::rates_locked`),
        // so the engine has left the wheels: the clutch is open for the next step, and engages
        // again by the usual rule (an inelastic coupling) once the grip holds.
        if locked && !self.engine_tied_to_wheels(&x, u) {
            *lockup = None;
        }
        x
    }

    /// [`Plant::advance`] while a shift runs: substeps as short as the engine-speed loop
    /// needs, the shift moved on after each; once it has completed, the remaining substeps in
    /// the new gear.
    fn advance_shifting(
        &self,
        mut x: State,
        gearbox: &mut Gearbox,
        u: &Inputs,
        h: f64,
        max_substep_s: f64,
    ) -> State {
        let base = substep_count(h, max_substep_s);
        let substeps = base.max(stable_substep_count(h, self.shifting_stiffness(&x, u)));
        let dt = h / substeps as f64;
        for _ in 0..substeps {
            let u = Inputs {
                gear: gearbox.gear,
                shift: gearbox.shift,
                ..*u
            };
            x = self.substep(Method::Explicit, &x, &u, dt, false);
            x[state::ENGINE_SPEED] = x[state::ENGINE_SPEED].max(0.0);
            self.update_shift(&x, gearbox, &u, dt);
        }
        x
    }

    /// True when the engine turns with the turbine tied to the rolling wheels, to round-off.
    fn engine_tied_to_wheels(&self, x: &State, u: &Inputs) -> bool {
        let Some(gearing) = self.transmission.gearing(u.gear) else {
            return false;
        };
        let turbine_speed = self.rolling_turbine_speed(gearing, x[state::VEHICLE_SPEED]);
        let engine_speed = x[state::ENGINE_SPEED];
        (engine_speed - turbine_speed).abs() <= LOCKUP_TIE_TOLERANCE * engine_speed.abs().max(1.0)
    }
}

/// True when the lock-up state is engaged in the gear of the inputs.
#[inline]
fn lockup_engaged(lockup: LockupState, u: &Inputs) -> bool {
    lockup == Some(u.gear) && u.gear > 0
}

/// The sign of the vehicle speed, 0 at exact standstill.
#[inline]
fn motion_of(x: &State) -> f64 {
    let v = x[state::VEHICLE_SPEED];
    if v == 0.0 { 0.0 } else { v.signum() }
}

/// Bound on the bisections of the slipping wheel speed: it halves the bracket to round-off
/// in about 60.
const MAX_SLIP_BISECTIONS: usize = 200;

/// The engine speeds `below..above` the stiffness estimate differences over, about `w`.
#[inline]
fn stiffness_interval(engine_speed: f64) -> (f64, f64) {
    let delta = 1e-3 * engine_speed.max(10.0);
    ((engine_speed - delta).max(0.0), engine_speed + delta)
}

/// The stiffness bound must show stability with this much to spare before the estimate is
/// skipped: far more than the estimate's round-off.
const STIFFNESS_BOUND_MARGIN: f64 = 0.99;

/// ode3's amplification of a decaying mode, `1 + z + z^2/2 + z^3/6` with `z = -h lambda`,
/// stays in [0, 1) (stable and without overshoot) up to `h lambda` = 1.5; it is unstable beyond
/// 2.51.
pub const STABLE_STEP_TIMES_STIFFNESS: f64 = 1.5;
/// Bound on the extra substeps, so a discontinuity (a fuel cut-off switching within the
/// difference) cannot make one step expensive.
pub const MAX_STABILITY_SUBSTEPS: usize = 16;

/// Substeps needed over `h` for a mode settling at `stiffness` (1/s) to stay within
/// [`STABLE_STEP_TIMES_STIFFNESS`].
pub fn stable_substep_count(h: f64, stiffness: f64) -> usize {
    let needed = (h * stiffness / STABLE_STEP_TIMES_STIFFNESS).ceil();
    if needed.is_finite() && needed >= 1.0 {
        (needed as usize).min(MAX_STABILITY_SUBSTEPS)
    } else {
        1
    }
}

/// The most substeps one communication step may take (10 000 s at the default 0.01 s).
pub const MAX_SUBSTEPS_PER_STEP: usize = 1_000_000;

/// The number of equal substeps, each at most `max_substep_s`, covering `h` exactly (a step a
/// hair over a multiple of the substep, from rounding, does not add one).
pub fn substep_count(h: f64, max_substep_s: f64) -> usize {
    let ratio = h / max_substep_s;
    let count = (ratio - 1e-9 * ratio.max(1.0)).ceil();
    if count.is_finite() && count >= 1.0 {
        count as usize
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_illinois_method_closes_in_on_a_root_in_fewer_evaluations_than_bisection() {
        let evaluations = std::cell::Cell::new(0);
        // Falling, with a kink, as the converter's torque over its tables.
        let f = |x: f64| {
            evaluations.set(evaluations.get() + 1);
            if x < 1.0 {
                3.0 - 2.0 * x
            } else {
                2.0 - x * x * x
            }
        };
        let width = 1e-9 * 3.0;
        let root = illinois(f, 0.0, 3.0, width).unwrap();
        assert!((root - 2f64.cbrt()).abs() <= width, "{root}");
        // Bisection needs 31 halvings for the same width.
        assert!(evaluations.get() < 20, "{} evaluations", evaluations.get());
        // Ends that do not bracket a root: the caller bisects.
        assert_eq!(illinois(|x| 1.0 + x, 0.0, 3.0, width), None);
        assert_eq!(illinois(|x| -1.0 - x, 0.0, 3.0, width), None);
    }

    #[test]
    fn substeps_cover_the_step_in_whole_numbers() {
        assert_eq!(substep_count(0.01, 0.01), 1);
        assert_eq!(substep_count(0.1, 0.01), 10);
        assert_eq!(substep_count(0.105, 0.01), 11);
        assert_eq!(substep_count(0.001, 0.01), 1);
        assert_eq!(substep_count(0.3, 0.1), 3);
        assert_eq!(substep_count(1.0, 0.02), 50);
    }

    #[test]
    fn the_stiffness_bound_is_never_below_the_estimate() {
        let data = VehicleData::reference();
        for fuel_cutoff in [false, true] {
            let plant = Plant::new(&data, fuel_cutoff).unwrap();
            let road = plant.body.road_conditions(0.0, 0.0);
            let (mut bounded, mut stiff) = (0, 0);
            for gear in 0..=plant.transmission.gear_count() {
                for command in [-200.0, -30.0, 0.0, 20.0, 80.0, 300.0] {
                    for speed in [0.0, 0.3, 2.0, 5.0, 9.0, 14.0, 20.0, 28.0, 36.0] {
                        for rpm in (0..=6400).step_by(11) {
                            let mut x = State::zeros();
                            x[state::ENGINE_SPEED] = vehicle::units::rpm_to_rad_per_s(rpm as f64);
                            x[state::VEHICLE_SPEED] = speed;
                            let u = Inputs {
                                engine_torque_command_nm: command,
                                gear,
                                brake_torque_command_nm: 0.0,
                                road,
                                shift: None,
                                coarse: false,
                            };
                            let estimate = plant.engine_speed_stiffness(&x, &u);
                            stiff += usize::from(estimate > 150.0);
                            if let Some(bound) = plant.engine_speed_stiffness_bound(&x, &u) {
                                bounded += 1;
                                assert!(
                                    estimate <= bound * (1.0 + 1e-9) + 1e-9,
                                    "gear {gear}, {command} N.m, {speed} m/s, {rpm} rpm: \
                                     {estimate} > {bound}"
                                );
                            }
                        }
                    }
                }
            }
            // The bound is given almost everywhere, and the grid does reach stiff points.
            assert!(bounded > 140_000 && stiff > 1_000, "{bounded} {stiff}");
        }
    }

    #[test]
    fn stiff_loops_get_shorter_substeps() {
        assert_eq!(stable_substep_count(0.01, 100.0), 1);
        assert_eq!(stable_substep_count(0.01, 150.0), 1);
        assert_eq!(stable_substep_count(0.01, 151.0), 2);
        assert_eq!(stable_substep_count(0.01, 700.0), 5);
        assert_eq!(stable_substep_count(0.01, 1e9), MAX_STABILITY_SUBSTEPS);
        assert_eq!(stable_substep_count(0.01, f64::NAN), 1);
    }
}
