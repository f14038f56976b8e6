//! What a run of the car means: distance, fuel, fuel economy in the usual units, how well the
//! driver followed the trace, the energy balance and the gear shifts. Computed from a
//! [`Recording`] with the default system's column names, and the cycle it drove.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::{Result, bail};
use serde::Serialize;
use vehicle::data::BodyData;

use crate::cycles::{Cycle, CycleStatistics, SegmentCursor};
use crate::results::backward::BackwardResult;
use crate::results::forward_backward::{
    BackwardWheelEnergy, ForwardBackward, TractionExcess, WheelEnergy, ratio,
};
use crate::results::recording::{
    ENERGY_PREFIX, FUEL_MASS, GEAR, Recording, VEHICLE_DISTANCE, VEHICLE_SPEED,
};

/// Gasoline density used to turn fuel mass into volume, kg/L: the figure the reference study's
/// model used (see [`REFERENCE_STUDY`]), so that our km/L compare with its published ones.
pub const FUEL_DENSITY_KG_PER_L: f64 = 0.7197;
/// US liquid gallon, L (exact by definition).
pub const LITRES_PER_US_GALLON: f64 = 3.785411784;
/// International mile, km (exact by definition).
pub const KM_PER_MILE: f64 = 1.609344;
/// m/s per mph (exact by definition).
pub const MPS_PER_MPH: f64 = 0.44704;
/// The EPA driver's trace tolerance (40 CFR 86.115-78): within 2 mph of the highest and lowest
/// trace speed within 1 s of the moment.
pub const EPA_SPEED_TOLERANCE_MPH: f64 = 2.0;
pub const EPA_TIME_TOLERANCE_S: f64 = 1.0;

/// The published study whose car and data vehsim's reference vehicle reproduces.
pub const REFERENCE_STUDY: &str = "J. Jafar, \"Forward energy-based fuel consumption model of a \
                                   conventional vehicle in MATLAB and Simulink\", project report, 2022";

/// How the summary names [`REFERENCE_STUDY`].
pub const REFERENCE_STUDY_SHORT: &str = "Jafar 2022";

/// Fuel economy the reference study's Simulink model published ([`REFERENCE_STUDY`]), km/L,
/// per cycle.
pub const REFERENCE_STUDY_KM_PER_L: [(&str, f64); 2] = [("udds", 14.2054), ("hwfet", 16.5012)];

/// Width of the label column of [`Summary::table`] (and of lines printed after it).
pub const LABEL_WIDTH: usize = 28;

/// How the run was made, for the summary.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunInfo {
    pub step_s: f64,
    pub stop_time_s: f64,
    pub steps: u64,
    /// Wall-clock time of initialization and stepping.
    pub wall_time_s: f64,
    /// The vehicle data file, or "built-in reference vehicle".
    pub vehicle: String,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub cycle: String,
    /// Simulated time, s.
    pub duration_s: f64,
    pub step_s: f64,
    pub stop_time_s: f64,
    pub steps: u64,
    pub vehicle: String,
    pub distance_km: f64,
    /// The cycle's own distance (trapezoidal integral of the trace), km.
    pub cycle_distance_km: f64,
    pub fuel_mass_g: f64,
    /// The density the fuel volume and economy are counted at: the vehicle data's
    /// (`engine.fuel_density_kg_per_l`), [`FUEL_DENSITY_KG_PER_L`] when none is known.
    pub fuel_density_kg_per_l: f64,
    pub fuel_volume_l: f64,
    pub fuel_economy_km_per_l: f64,
    pub fuel_consumption_l_per_100km: f64,
    pub fuel_economy_mpg: f64,
    /// The fuel economy the reference study ([`REFERENCE_STUDY`]) published for this cycle,
    /// km/L, if it has one.
    pub reference_study_km_per_l: Option<f64>,
    pub trace: TraceStatistics,
    /// When the energies were recorded.
    pub energy: Option<EnergyBalance>,
    /// The wheel energy split as the backward model splits it, when the energies were recorded.
    pub wheel_energy: Option<WheelEnergy>,
    /// The backward model over the same part of the cycle, and how the run compares with it
    /// (set by [`Summary::compare_with_backward`]).
    pub backward: Option<ForwardBackward>,
    /// Gear changes of `powertrain.transmission.gear`, when recorded.
    pub shifts: Option<usize>,
    pub wall_time_s: f64,
    pub cycle_statistics: CycleStatistics,
}

/// How well the actual speed followed the trace, on the recorded time grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TraceStatistics {
    pub rms_error_kmh: f64,
    pub max_abs_error_kmh: f64,
    /// Time during which the speed was above the highest trace speed within ±1 s plus 2 mph, or
    /// below the lowest trace speed within ±1 s minus 2 mph.
    pub epa_violation_s: f64,
}

/// The energies over the run and how well they balance.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnergyBalance {
    /// Change over the run of every recorded `powertrain.energy.*` (named without the prefix),
    /// J: the total for the cumulative ones, the change in stored energy for `kinetic` and
    /// `engineInertia`.
    pub change_j: BTreeMap<String, f64>,
    pub residuals: Vec<Residual>,
}

/// One energy identity `lhs = Σ rhs`, evaluated over the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Residual {
    pub name: String,
    pub identity: String,
    pub lhs_j: f64,
    pub rhs_j: f64,
    /// `lhs − Σ rhs`, J.
    pub residual_j: f64,
    /// The residual over the largest term of the identity.
    pub relative: f64,
}

/// The identities the powertrain's energies satisfy: (name, lhs, rhs terms, optional rhs terms).
const IDENTITIES: [(&str, &str, &[&str], &[&str]); 3] = [
    ("engine", "fuel", &["engine", "engineLoss"], &[]),
    (
        "driveline",
        "engine",
        &[
            "engineInertia",
            "torqueConverterLoss",
            "transmissionLoss",
            "differentialLoss",
            "wheel",
        ],
        &["tireSlipLoss", "lockupClutchLoss", "shiftClutchLoss"],
    ),
    (
        "vehicle",
        "wheel",
        &["kinetic", "aero", "rolling", "grade", "brake"],
        &[],
    ),
];

impl Summary {
    pub fn new(recording: &Recording, cycle: &Cycle, info: &RunInfo) -> Result<Summary> {
        if recording.len() < 2 {
            bail!(
                "the recording has {} row(s), too few to analyse",
                recording.len()
            );
        }
        let time = &recording.time;
        let duration_s = time[time.len() - 1] - time[0];
        let distance_km = change(recording.require(VEHICLE_DISTANCE)?) / 1000.0;
        let fuel_mass_g = change(recording.require(FUEL_MASS)?);
        let economy = FuelEconomy::new(distance_km, fuel_mass_g, FUEL_DENSITY_KG_PER_L);
        let speed = recording.require(VEHICLE_SPEED)?;
        let cycle_statistics = cycle.statistics();
        let published = REFERENCE_STUDY_KM_PER_L
            .iter()
            .find(|(name, _)| name.eq_ignore_ascii_case(&cycle.name))
            .map(|&(_, km_per_l)| km_per_l);
        let energy = EnergyBalance::new(recording);
        Ok(Summary {
            cycle: cycle.name.clone(),
            duration_s,
            step_s: info.step_s,
            stop_time_s: info.stop_time_s,
            steps: info.steps,
            vehicle: info.vehicle.clone(),
            distance_km,
            cycle_distance_km: cycle_statistics.distance_m / 1000.0,
            fuel_mass_g,
            fuel_density_kg_per_l: FUEL_DENSITY_KG_PER_L,
            fuel_volume_l: economy.volume_l,
            fuel_economy_km_per_l: economy.km_per_l,
            fuel_consumption_l_per_100km: economy.l_per_100km,
            fuel_economy_mpg: economy.mpg,
            reference_study_km_per_l: published,
            trace: TraceStatistics::new(time, speed, cycle),
            wheel_energy: wheel_energy(energy.as_ref()),
            backward: None,
            energy,
            shifts: recording.column(GEAR).map(count_changes),
            wall_time_s: info.wall_time_s,
            cycle_statistics,
        })
    }

    /// Counts the fuel's volume and economy at another density (the vehicle's fuel).
    pub fn set_fuel_density(&mut self, density_kg_per_l: f64) {
        let economy = FuelEconomy::new(self.distance_km, self.fuel_mass_g, density_kg_per_l);
        self.fuel_density_kg_per_l = density_kg_per_l;
        self.fuel_volume_l = economy.volume_l;
        self.fuel_economy_km_per_l = economy.km_per_l;
        self.fuel_consumption_l_per_100km = economy.l_per_100km;
        self.fuel_economy_mpg = economy.mpg;
    }

    /// The summary as an aligned text table.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let mut line = |label: &str, value: String| {
            let _ = writeln!(out, "  {label:<LABEL_WIDTH$}{value}");
        };
        let c = &self.cycle_statistics;
        line(
            "cycle",
            format!(
                "{} ({:.0} s, {:.3} km, max {:.2} km/h)",
                self.cycle,
                c.duration_s,
                c.distance_m / 1000.0,
                c.max_speed_mps * 3.6
            ),
        );
        line("vehicle", self.vehicle.clone());
        line(
            "simulated",
            format!(
                "{:.2} s in {} steps of {} s",
                self.duration_s, self.steps, self.step_s
            ),
        );
        let distance_error = relative(self.distance_km, self.cycle_distance_km) * 100.0;
        line(
            "distance",
            format!(
                "{:.3} km (cycle {:.3} km, {distance_error:+.2} %)",
                self.distance_km, self.cycle_distance_km
            ),
        );
        line(
            "fuel",
            format!(
                "{:.1} g = {:.4} L at {} kg/L",
                self.fuel_mass_g, self.fuel_volume_l, self.fuel_density_kg_per_l
            ),
        );
        line(
            "fuel economy",
            format!(
                "{:.4} km/L   {:.3} L/100 km   {:.2} mpg (US)",
                self.fuel_economy_km_per_l,
                self.fuel_consumption_l_per_100km,
                self.fuel_economy_mpg
            ),
        );
        if let Some(published) = self.reference_study_km_per_l {
            let difference = relative(self.fuel_economy_km_per_l, published) * 100.0;
            line(
                &format!("{REFERENCE_STUDY_SHORT} (published)"),
                format!("{published:.4} km/L (vehsim {difference:+.2} %)"),
            );
        }
        line(
            "trace error",
            format!(
                "rms {:.3} km/h, max {:.3} km/h",
                self.trace.rms_error_kmh, self.trace.max_abs_error_kmh
            ),
        );
        line(
            "outside EPA tolerance",
            format!(
                "{:.2} s (±{EPA_SPEED_TOLERANCE_MPH} mph within ±{EPA_TIME_TOLERANCE_S} s)",
                self.trace.epa_violation_s
            ),
        );
        if let Some(shifts) = self.shifts {
            line("gear changes", shifts.to_string());
        }
        if let Some(energy) = &self.energy {
            for (name, joules) in &energy.change_j {
                line(
                    &format!("energy.{name}"),
                    format!("{:>10.4} MJ", joules / 1e6),
                );
            }
            for r in &energy.residuals {
                line(
                    &format!("balance: {}", r.name),
                    format!(
                        "{} → residual {:.1} J ({:.2e})",
                        r.identity, r.residual_j, r.relative
                    ),
                );
            }
        }
        if let (Some(forward), Some(backward)) = (&self.wheel_energy, &self.backward) {
            for (label, value) in backward.table_lines(forward) {
                line(&label, value);
            }
        }
        let rate = self.steps as f64 / self.wall_time_s.max(1e-12);
        line(
            "wall time",
            format!("{:.3} s ({:.2} M steps/s)", self.wall_time_s, rate / 1e6),
        );
        out
    }
}

/// Fuel volume and economy from a distance and a fuel mass of a fuel of this density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuelEconomy {
    pub volume_l: f64,
    pub km_per_l: f64,
    pub l_per_100km: f64,
    pub mpg: f64,
}

impl FuelEconomy {
    pub fn new(distance_km: f64, fuel_mass_g: f64, density_kg_per_l: f64) -> FuelEconomy {
        let volume_l = fuel_mass_g / 1000.0 / density_kg_per_l;
        FuelEconomy {
            volume_l,
            km_per_l: distance_km / volume_l,
            l_per_100km: 100.0 * volume_l / distance_km,
            mpg: (distance_km / KM_PER_MILE) / (volume_l / LITRES_PER_US_GALLON),
        }
    }
}

impl TraceStatistics {
    /// `speed` (m/s) at `time` against the cycle's trace.
    pub fn new(time: &[f64], speed: &[f64], cycle: &Cycle) -> TraceStatistics {
        let n = time.len().min(speed.len());
        let (mut sum_squares, mut max_abs) = (0.0_f64, 0.0_f64);
        let mut cursor = SegmentCursor::default();
        for i in 0..n {
            let target = cursor.interpolate(&cycle.time_s, &cycle.speed_mps, time[i]);
            let error = speed[i] - target;
            sum_squares += error * error;
            max_abs = max_abs.max(error.abs());
        }
        let rms = if n > 0 {
            (sum_squares / n as f64).sqrt()
        } else {
            0.0
        };
        TraceStatistics {
            rms_error_kmh: rms * 3.6,
            max_abs_error_kmh: max_abs * 3.6,
            epa_violation_s: epa_violation_s(&time[..n], &speed[..n], cycle),
        }
    }
}

/// Time outside the EPA tolerance band: sample `i` counts for the interval to the next sample
/// when its speed is above the highest trace speed within ±1 s plus 2 mph, or below the lowest
/// minus 2 mph. The trace is the cycle's linear interpolation, so its extremes over a window are
/// at the window's ends or at samples inside it.
pub fn epa_violation_s(time: &[f64], speed: &[f64], cycle: &Cycle) -> f64 {
    let tolerance = EPA_SPEED_TOLERANCE_MPH * MPS_PER_MPH;
    let (knots, trace) = (&cycle.time_s, &cycle.speed_mps);
    let (mut before, mut after) = (SegmentCursor::default(), SegmentCursor::default());
    // Samples strictly inside the window are knots[inside_from..inside_to].
    let (mut inside_from, mut inside_to) = (0, 0);
    let mut violation = 0.0;
    for i in 0..time.len().min(speed.len()).saturating_sub(1) {
        let (lo_t, hi_t) = (
            time[i] - EPA_TIME_TOLERANCE_S,
            time[i] + EPA_TIME_TOLERANCE_S,
        );
        while inside_from < knots.len() && knots[inside_from] <= lo_t {
            inside_from += 1;
        }
        inside_to = inside_to.max(inside_from);
        while inside_to < knots.len() && knots[inside_to] < hi_t {
            inside_to += 1;
        }
        let ends = [
            before.interpolate(knots, trace, lo_t),
            after.interpolate(knots, trace, hi_t),
        ];
        let window = ends.iter().chain(&trace[inside_from..inside_to]);
        let (low, high) = window.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        if speed[i] > high + tolerance || speed[i] < low - tolerance {
            violation += time[i + 1] - time[i];
        }
    }
    violation
}

impl EnergyBalance {
    /// From the recorded `powertrain.energy.*` columns; `None` when there are none.
    pub fn new(recording: &Recording) -> Option<EnergyBalance> {
        let change_j: BTreeMap<String, f64> = recording
            .names
            .iter()
            .zip(&recording.columns)
            .filter_map(|(name, column)| {
                let short = name.strip_prefix(ENERGY_PREFIX)?;
                Some((short.to_owned(), change(column)))
            })
            .collect();
        if change_j.is_empty() {
            return None;
        }
        let residuals = IDENTITIES
            .iter()
            .filter_map(|&(name, lhs, required, optional)| {
                let lhs_j = *change_j.get(lhs)?;
                let mut terms = Vec::new();
                for term in required {
                    terms.push((*term, *change_j.get(*term)?));
                }
                for term in optional {
                    if let Some(&j) = change_j.get(*term) {
                        terms.push((*term, j));
                    }
                }
                Some(Residual::new(name, lhs, lhs_j, &terms))
            })
            .collect();
        Some(EnergyBalance {
            change_j,
            residuals,
        })
    }

    /// The largest relative residual, 0 when there is no identity to check.
    pub fn worst_relative(&self) -> f64 {
        self.residuals
            .iter()
            .map(|r| r.relative.abs())
            .fold(0.0, f64::max)
    }
}

impl Residual {
    fn new(name: &str, lhs: &str, lhs_j: f64, terms: &[(&str, f64)]) -> Residual {
        let rhs_j: f64 = terms.iter().map(|(_, j)| j).sum();
        let scale = terms
            .iter()
            .map(|(_, j)| j.abs())
            .fold(lhs_j.abs(), f64::max);
        let residual_j = lhs_j - rhs_j;
        let names: Vec<&str> = terms.iter().map(|(n, _)| *n).collect();
        Residual {
            name: name.to_owned(),
            identity: format!("{lhs} = {}", names.join(" + ")),
            lhs_j,
            rhs_j,
            residual_j,
            relative: if scale > 0.0 { residual_j / scale } else { 0.0 },
        }
    }
}

/// Last value minus first (0 for an empty column).
fn change(column: &[f64]) -> f64 {
    match (column.first(), column.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    }
}

/// Number of samples whose value differs from the previous one.
pub fn count_changes(column: &[f64]) -> usize {
    column.windows(2).filter(|w| w[1] != w[0]).count()
}

fn relative(value: f64, reference: f64) -> f64 {
    if reference != 0.0 {
        value / reference - 1.0
    } else {
        0.0
    }
}

impl Summary {
    /// Adds the backward model of the driven cycle portion (`backward`, computed for `body`
    /// over `driven`) and how the run in `recording` compares with it.
    pub fn compare_with_backward(
        &mut self,
        recording: &Recording,
        driven: &Cycle,
        body: &BodyData,
        backward: &BackwardResult,
    ) -> Result<()> {
        let Some(forward) = self.wheel_energy else {
            self.backward = None;
            return Ok(());
        };
        let wheel_energy = BackwardWheelEnergy::new(backward);
        self.backward = Some(ForwardBackward {
            wheel_energy,
            road_load_ratio: ratio(forward.road_load_j(), wheel_energy.road_load_j()),
            traction_ratio: ratio(forward.traction_j, wheel_energy.traction_j),
            traction_excess: TractionExcess::new(recording, driven, body, backward)?,
        });
        Ok(())
    }
}

/// The run's wheel energy from its energy changes; `None` unless the wheel, traction, brake,
/// aerodynamic, rolling and kinetic energies were recorded (grade counts 0 when it was not).
fn wheel_energy(balance: Option<&EnergyBalance>) -> Option<WheelEnergy> {
    let change = &balance?.change_j;
    let get = |name: &str| change.get(name).copied();
    let traction_j = get("wheelTraction")?;
    Some(WheelEnergy {
        traction_j,
        driveline_braking_j: traction_j - get("wheel")?,
        service_brakes_j: get("brake")?,
        aero_j: get("aero")?,
        rolling_j: get("rolling")?,
        grade_j: get("grade").unwrap_or(0.0),
        kinetic_j: get("kinetic")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MPH: f64 = MPS_PER_MPH;

    fn grid(stop: f64, step: f64) -> Vec<f64> {
        let n = (stop / step).round() as usize;
        (0..=n).map(|i| i as f64 * step).collect()
    }

    #[test]
    fn fuel_economy_of_one_litre_over_ten_km() {
        let fuel_g = 1000.0 * FUEL_DENSITY_KG_PER_L;
        let e = FuelEconomy::new(10.0, fuel_g, FUEL_DENSITY_KG_PER_L);
        assert!((e.volume_l - 1.0).abs() < 1e-15);
        assert!((e.km_per_l - 10.0).abs() < 1e-12);
        assert!((e.l_per_100km - 10.0).abs() < 1e-12);
        // 10 km/L = 10 / 1.609344 mi per (1 / 3.785411784) gal = 23.5214583... mpg.
        assert!((e.mpg - 23.521_458_3).abs() < 1e-6, "{}", e.mpg);
        // The same mass of a denser fuel is fewer litres: 0.746 / 0.7197 times the km/L.
        let denser = FuelEconomy::new(10.0, fuel_g, 0.746);
        assert!((denser.km_per_l / e.km_per_l - 0.746 / FUEL_DENSITY_KG_PER_L).abs() < 1e-12);
        assert!((denser.mpg * denser.l_per_100km - e.mpg * e.l_per_100km).abs() < 1e-9);
    }

    #[test]
    fn a_summary_from_a_synthetic_recording() {
        let cycle = Cycle::new("udds", vec![0.0, 100.0], vec![10.0, 10.0], None).unwrap();
        let time = grid(100.0, 0.5);
        let mut rec = Recording::new(
            [
                VEHICLE_SPEED,
                VEHICLE_DISTANCE,
                FUEL_MASS,
                GEAR,
                "powertrain.energy.fuel",
                "powertrain.energy.engine",
                "powertrain.energy.engineLoss",
                "powertrain.energy.wheel",
                "powertrain.energy.kinetic",
                "powertrain.energy.aero",
                "powertrain.energy.rolling",
                "powertrain.energy.grade",
                "powertrain.energy.brake",
            ]
            .map(String::from)
            .to_vec(),
        );
        for &t in &time {
            let s = t / 100.0;
            let gear = if t < 30.0 {
                1.0
            } else if t < 60.0 {
                2.0
            } else {
                3.0
            };
            rec.push(
                t,
                &[
                    10.0,
                    1000.0 + 10.0 * t,
                    5.0 + 71.97 * s,
                    gear,
                    3.0e6 * s,
                    1.0e6 * s,
                    2.0e6 * s,
                    1.0e6 * s,
                    0.0,
                    0.5e6 * s,
                    0.3e6 * s,
                    0.0,
                    0.19e6 * s,
                ],
            );
        }
        let info = RunInfo {
            step_s: 0.5,
            stop_time_s: 100.0,
            steps: 200,
            wall_time_s: 0.25,
            vehicle: "built-in reference vehicle".into(),
        };
        let s = Summary::new(&rec, &cycle, &info).unwrap();
        // 1 km on 71.97 g = 0.1 L.
        assert!((s.distance_km - 1.0).abs() < 1e-12);
        assert!((s.fuel_volume_l - 0.1).abs() < 1e-12);
        assert!((s.fuel_economy_km_per_l - 10.0).abs() < 1e-9);
        assert!((s.fuel_consumption_l_per_100km - 10.0).abs() < 1e-9);
        assert_eq!(s.reference_study_km_per_l, Some(14.2054));
        assert_eq!(s.shifts, Some(2));
        assert_eq!(s.trace.epa_violation_s, 0.0);
        assert_eq!(s.trace.rms_error_kmh, 0.0);
        let energy = s.energy.as_ref().unwrap();
        assert_eq!(energy.change_j["fuel"], 3.0e6);
        let by_name = |n: &str| energy.residuals.iter().find(|r| r.name == n).unwrap();
        assert_eq!(by_name("engine").residual_j, 0.0);
        // wheel 1 MJ = 0.5 + 0.3 + 0.19 (+ 0 + 0) MJ: 10 kJ missing, 1 % of the largest term.
        let vehicle = by_name("vehicle");
        assert!((vehicle.residual_j - 1.0e4).abs() < 1e-6);
        assert!((vehicle.relative - 0.01).abs() < 1e-12);
        assert_eq!(
            vehicle.identity,
            "wheel = kinetic + aero + rolling + grade + brake"
        );
        // The driveline identity needs terms that were not recorded.
        assert!(energy.residuals.iter().all(|r| r.name != "driveline"));
        let table = s.table();
        assert!(table.contains("10.0000 km/L"), "{table}");
        assert!(table.contains("14.2054 km/L (vehsim -29.60 %)"), "{table}");
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json["fuel_economy_km_per_l"], s.fuel_economy_km_per_l);
        assert_eq!(json["trace"]["epa_violation_s"], 0.0);
    }

    #[test]
    fn missing_columns_are_named() {
        let cycle = Cycle::bundled("udds").unwrap();
        let mut rec = Recording::new(vec![VEHICLE_SPEED.into()]);
        rec.push(0.0, &[0.0]);
        rec.push(1.0, &[0.0]);
        let e = Summary::new(&rec, &cycle, &RunInfo::default()).unwrap_err();
        assert!(e.to_string().contains(VEHICLE_DISTANCE), "{e}");
    }

    /// A trace at 50 km/h from 0 to 20 s, the car 3 mph too fast from 5 to 10 s.
    #[test]
    fn epa_violation_counts_the_time_outside_the_band() {
        let cycle = Cycle::new("c", vec![0.0, 20.0], vec![13.9, 13.9], None).unwrap();
        let time = grid(20.0, 0.01);
        let speed: Vec<f64> = time
            .iter()
            .map(|&t| {
                if (5.0..10.0).contains(&t) {
                    13.9 + 3.0 * MPH
                } else {
                    13.9
                }
            })
            .collect();
        let v = epa_violation_s(&time, &speed, &cycle);
        assert!((v - 5.0).abs() < 1e-9, "{v}");
        // 1 mph too slow is inside the band.
        let slow: Vec<f64> = speed.iter().map(|v| v - 4.0 * MPH).collect();
        let v = epa_violation_s(&time, &slow, &cycle);
        assert!((v - 15.0).abs() < 1e-9, "3 mph slow outside 5..10 s: {v}");
        let one_mph: Vec<f64> = time.iter().map(|_| 13.9 - MPH).collect();
        assert_eq!(epa_violation_s(&time, &one_mph, &cycle), 0.0);
    }

    /// Lagging a ramping trace by half a second stays inside the ±1 s window, however far the
    /// speed is from the trace at the same instant; lagging by 3 s does not.
    #[test]
    fn a_time_shift_within_the_window_is_not_a_violation() {
        let cycle = Cycle::bundled("us06").unwrap();
        let time = grid(600.0, 0.01);
        let lagged =
            |lag: f64| -> Vec<f64> { time.iter().map(|&t| cycle.speed_at(t - lag)).collect() };
        assert_eq!(epa_violation_s(&time, &lagged(0.5), &cycle), 0.0);
        assert_eq!(epa_violation_s(&time, &lagged(-0.99), &cycle), 0.0);
        assert!(epa_violation_s(&time, &lagged(3.0), &cycle) > 10.0);
        // And the RMS error of the 0.5 s lag is not zero: the statistics differ in kind.
        let t = TraceStatistics::new(&time, &lagged(0.5), &cycle);
        assert!(t.rms_error_kmh > 0.5 && t.epa_violation_s == 0.0, "{t:?}");
    }

    #[test]
    fn gear_changes_are_counted() {
        assert_eq!(count_changes(&[1.0, 1.0, 2.0, 3.0, 3.0, 2.0, 0.0]), 4);
        assert_eq!(count_changes(&[]), 0);
    }
}

/// The run against the backward model ([`Summary::compare_with_backward`]).
#[cfg(test)]
mod backward_comparison_tests {
    use super::*;
    use crate::results::backward;
    use crate::results::forward_backward::{BRAKE_PEDAL, KINETIC, WHEEL_TRACTION, html_section};
    use vehicle::data::VehicleData;

    const EXTRA_WHILE_BRAKING_W: f64 = 1000.0;
    const EXTRA_OTHERWISE_W: f64 = 100.0;

    /// A car at constant `speed_mps` for 10 s, recorded every 0.5 s, that delivers the road
    /// load plus 1 kW while its brakes are on (rows 4.5..6 s: four intervals, 2 s) and plus
    /// 100 W otherwise; the brakes dissipate the surplus.
    fn run_at(speed_mps: f64) -> (Summary, Recording, Cycle, BodyData, BackwardResult) {
        let cycle = Cycle::new("flat", vec![0.0, 10.0], vec![speed_mps; 2], None).unwrap();
        let body = VehicleData::reference().body;
        let backward = backward::compute(&cycle, &body).unwrap().result;
        let (aero_w, rolling_w) = (backward.net.aero_j / 10.0, backward.net.rolling_j / 10.0);
        let mut rec = Recording::new(
            [
                VEHICLE_SPEED,
                VEHICLE_DISTANCE,
                FUEL_MASS,
                WHEEL_TRACTION,
                "powertrain.energy.wheel",
                "powertrain.energy.brake",
                "powertrain.energy.aero",
                "powertrain.energy.rolling",
                "powertrain.energy.grade",
                KINETIC,
                BRAKE_PEDAL,
            ]
            .map(String::from)
            .to_vec(),
        );
        let kinetic = 0.5 * body.mass_kg * speed_mps * speed_mps;
        let (mut traction, mut brake) = (0.0, 0.0);
        for i in 0..=20 {
            let t = 0.5 * i as f64;
            let braking = (4.5..=6.0).contains(&t);
            if i > 0 {
                let extra = if braking {
                    EXTRA_WHILE_BRAKING_W
                } else {
                    EXTRA_OTHERWISE_W
                };
                traction += (aero_w + rolling_w + extra) * 0.5;
                brake += extra * 0.5;
            }
            let pedal = if braking { 0.2 } else { 0.0 };
            rec.push(
                t,
                &[
                    speed_mps,
                    speed_mps * t,
                    t,
                    traction,
                    traction,
                    brake,
                    aero_w * t,
                    rolling_w * t,
                    0.0,
                    kinetic,
                    pedal,
                ],
            );
        }
        let summary = Summary::new(&rec, &cycle, &RunInfo::default()).unwrap();
        (summary, rec, cycle, body, backward)
    }

    #[test]
    fn the_extra_traction_is_split_into_its_causes_exactly() {
        let (mut summary, rec, cycle, body, backward) = run_at(5.0);
        let forward = summary.wheel_energy.unwrap();
        assert_eq!(forward.driveline_braking_j, 0.0);
        // 2 s at 1 kW and 8 s at 100 W.
        assert!((forward.service_brakes_j - 2800.0).abs() < 1e-9);
        assert!((forward.traction_j - backward.traction.total_j - 2800.0).abs() < 1e-6);

        summary
            .compare_with_backward(&rec, &cycle, &body, &backward)
            .unwrap();
        let fb = summary.backward.as_ref().unwrap();
        assert!((fb.road_load_ratio - 1.0).abs() < 1e-12, "{fb:?}");
        assert_eq!(fb.wheel_energy.braking_j, 0.0);
        let x = fb.traction_excess.unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
        assert!(close(x.excess_j, 2800.0), "{x:?}");
        assert!(close(x.braking_time_s, 2.0), "{x:?}");
        assert!(close(x.against_brakes_j, 2000.0), "{x:?}");
        assert!(close(x.driver_corrections_j, 800.0), "{x:?}");
        assert!(x.discretisation_j.abs() < 1e-6, "{x:?}");
        assert_eq!(x.extra_acceleration_j, 0.0);
        // 5 m/s = 18 km/h: all of it is creep.
        assert!(close(x.creep_j, 2000.0), "{x:?}");
        assert!(
            close(
                x.excess_j,
                x.against_brakes_j + x.driver_corrections_j + x.discretisation_j
            ),
            "{x:?}"
        );
        assert!(close(x.excess_relative * backward.traction.total_j, 2800.0));

        let table = summary.table();
        assert!(table.contains("wheel aero + rolling"), "{table}");
        assert!(
            table.contains("2.8 kJ = 2.0 against the brakes (2.0 of it creep"),
            "{table}"
        );
        let json = serde_json::to_value(&summary).unwrap();
        assert_eq!(json["wheel_energy"]["traction_j"], forward.traction_j);
        assert_eq!(
            json["backward"]["wheel_energy"]["traction_j"],
            backward.traction.total_j
        );
        assert_eq!(json["backward"]["traction_excess"]["creep_j"], x.creep_j);
        let html = html_section(&json);
        assert!(
            html.contains("Forward run against the backward model"),
            "{html}"
        );
        assert!(
            html.contains("creep of the idling engine, below 20 km/h</td><td class=\"n\">2.0</td>"),
            "{html}"
        );
    }

    #[test]
    fn above_the_creep_speed_traction_against_the_brakes_is_run_down() {
        let (mut summary, rec, cycle, body, backward) = run_at(10.0);
        summary
            .compare_with_backward(&rec, &cycle, &body, &backward)
            .unwrap();
        let x = summary.backward.unwrap().traction_excess.unwrap();
        assert!((x.against_brakes_j - 2000.0).abs() < 1e-6, "{x:?}");
        assert_eq!(x.creep_j, 0.0);
    }

    #[test]
    fn without_the_brake_pedal_there_is_no_split() {
        let (mut summary, mut rec, cycle, body, backward) = run_at(5.0);
        let k = rec.names.iter().position(|n| n == BRAKE_PEDAL).unwrap();
        rec.names.remove(k);
        rec.columns.remove(k);
        summary
            .compare_with_backward(&rec, &cycle, &body, &backward)
            .unwrap();
        let fb = summary.backward.unwrap();
        assert!(fb.traction_excess.is_none());
        assert!(fb.traction_ratio > 1.0);
        assert_eq!(html_section(&serde_json::json!({})), "");
    }
}
