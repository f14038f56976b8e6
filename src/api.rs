//! The library API: the car (its two FMUs, embedded in the library), a drive cycle, the options
//! of a run, and the result of a run with its summary (the fields of `summary.json`) and its
//! recorded series (the columns of `result.csv`, SI units). The same pipeline as `vehsim run`:
//! the same options give the same figures bit for bit. Errors are [`Error`]s, one line each,
//! worded as the command line prints them.
//!
//! ```
//! use vehsim::api::{Car, Cycle, RunOptions};
//!
//! let car = Car::embedded()?;
//! let cycle = Cycle::bundled("udds")?;
//! let options = RunOptions::new()
//!     .stop_s(60.0)
//!     .parameter("powertrain.vehicle.mass", 1600);
//! let run = car.run(&cycle, &options)?;
//! let summary = run.summary();
//! assert!(summary.fuel_mass_g > 0.0 && summary.distance_km > 0.1);
//! let speed = run.series().column("powertrain.vehicle.speed").unwrap();
//! assert_eq!(speed.len(), run.series().time.len());
//! # Ok::<(), vehsim::api::Error>(())
//! ```
//!
//! Many runs of one car (a sweep): [`Car::run_point`] gives the headline figures of one row of
//! `vehsim sweep`, with the car's FMU instances reset and reused between runs.
//!
//! ```
//! use vehsim::api::{Car, Error, Point};
//!
//! let car = Car::embedded()?;
//! let point = Point::new("udds").parameter("powertrain.vehicle.mass", 1300);
//! let outcome = car.run_point(&point, vehsim::api::DEFAULT_STEP_S)?;
//! assert!(outcome.fuel_mass_g > 0.0);
//! let unknown = Point::new("udds").parameter("powertrain.vehicle.mas", 1300);
//! let Err(Error::Setup(message)) = car.run_point(&unknown, 0.01) else { panic!() };
//! assert!(message.contains("vehicle.mass"), "{message}");
//! # Ok::<(), Error>(())
//! ```

use std::fmt::Display;
use std::path::{Path, PathBuf};

use crate::car::pipeline::{self, FinishedRun};
use crate::car::{self, CarFmus, CarSetup, FmuSource, Instances};
use crate::cosim::RunError;

pub use crate::car::DEFAULT_STEP_S;
pub use crate::cycles::CycleStatistics;
pub use crate::results::analysis::Summary;
pub use crate::results::recording::Recording;
pub use crate::sweep::{OUTCOME_COLUMNS, Outcome, SWEEP_STEP_S};

/// What went wrong, by stage; the message is the line `vehsim` prints after `error: `.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An unknown cycle, or a cycle file that cannot be read.
    #[error("{0}")]
    Cycle(String),
    /// The FMUs cannot be loaded.
    #[error("{0}")]
    Fmu(String),
    /// Refused before the run started: a bad time grid, an unknown variable, a bad value, a
    /// bad vehicle file.
    #[error("{0}")]
    Setup(String),
    /// The co-simulation failed part way (an FMU error, a value out of its range, …).
    #[error("{0}")]
    Run(String),
}

impl Error {
    /// The message alone.
    pub fn message(&self) -> &str {
        match self {
            Error::Cycle(m) | Error::Fmu(m) | Error::Setup(m) | Error::Run(m) => m,
        }
    }

    /// A run's error: [`Error::Run`] when the co-simulation had started, else [`Error::Setup`].
    fn of_run(e: &anyhow::Error) -> Error {
        if e.downcast_ref::<RunError>().is_some() {
            Error::Run(one_line(e))
        } else {
            Error::Setup(one_line(e))
        }
    }
}

/// An error and its causes on one line, as `vehsim` prints it.
pub(crate) fn one_line(e: &anyhow::Error) -> String {
    const MAX_ERROR_CHARS: usize = 2000;
    let message = format!("{e:#}").replace(['\n', '\r'], " ");
    crate::util::text::cap_line(
        &crate::util::printable::printable(&message),
        MAX_ERROR_CHARS,
    )
}

/// A drive cycle: speed (and grade) against time.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle(pub(crate) crate::cycles::Cycle);

impl Cycle {
    /// A bundled cycle by name (`udds`, `hwfet`, `us06`, …; see [`bundled_cycles`]).
    pub fn bundled(name: &str) -> Result<Cycle, Error> {
        crate::cycles::Cycle::bundled(name)
            .map(Cycle)
            .map_err(|e| Error::Cycle(one_line(&e)))
    }

    /// A CSV file `time_s,speed_mps[,grade]`, named after its file stem.
    pub fn from_csv(path: &Path) -> Result<Cycle, Error> {
        crate::cycles::Cycle::from_csv(path)
            .map(Cycle)
            .map_err(|e| Error::Cycle(one_line(&e)))
    }

    /// A bundled cycle's name or a CSV file's path, as `vehsim run --cycle` takes it.
    pub fn load(name_or_path: &str) -> Result<Cycle, Error> {
        crate::cycles::Cycle::load(name_or_path)
            .map(Cycle)
            .map_err(|e| Error::Cycle(one_line(&e)))
    }

    pub fn name(&self) -> &str {
        &self.0.name
    }

    /// Duration, distance, speeds, stops, idle time.
    pub fn statistics(&self) -> CycleStatistics {
        self.0.statistics()
    }
}

/// A bundled cycle: its name and description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BundledCycle {
    pub name: &'static str,
    pub description: &'static str,
}

/// The bundled cycles, in the order of `vehsim cycles`.
pub fn bundled_cycles() -> Vec<BundledCycle> {
    crate::cycles::BUNDLED
        .iter()
        .map(|c| BundledCycle {
            name: c.name,
            description: c.description,
        })
        .collect()
}

/// A car of the vehicle library (or the built-in reference), as `vehsim vehicles` lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct LibraryVehicle {
    /// The name [`RunOptions::vehicle_file`] (and `vehsim run --vehicle`) takes.
    pub name: String,
    /// Which car it is, from its file.
    pub description: String,
    pub mass_kg: f64,
    /// The rated power of its engine map, W.
    pub rated_power_w: f64,
    /// Road load on the level at 50 km/h, N.
    pub road_load_50_km_h_n: f64,
    /// Road load on the level at 100 km/h, N.
    pub road_load_100_km_h_n: f64,
    /// The EPA label's city and highway figures, mpg (US), where the file gives them.
    pub label_city_mpg: Option<f64>,
    pub label_highway_mpg: Option<f64>,
}

/// The vehicle library, the reference first, in the order of `vehsim vehicles`.
///
/// ```
/// let cars = vehsim::api::vehicles()?;
/// assert_eq!(cars[0].name, "reference");
/// let car = |name: &str| cars.iter().find(|c| c.name == name).unwrap();
/// // The compact car is lighter and less powerful than the full-size pickup.
/// let (corolla, f150) = (car("toyota-corolla-2016"), car("ford-f150-2017"));
/// assert!(corolla.mass_kg < f150.mass_kg && corolla.rated_power_w < f150.rated_power_w);
/// # Ok::<(), vehsim::api::Error>(())
/// ```
pub fn vehicles() -> Result<Vec<LibraryVehicle>, Error> {
    let setup_error = |e: anyhow::Error| Error::Setup(one_line(&e));
    vehicle::library::names()
        .map(|name| {
            let car = vehicle::library::vehicle(name).map_err(|e| setup_error(e.into()))?;
            let body = vehicle::body::Body::new(&car.body).map_err(|e| setup_error(e.into()))?;
            let road_load_n = |km_h: f64| body.road_load_n(km_h / 3.6, 0.0, 0.0);
            Ok(LibraryVehicle {
                name: name.to_owned(),
                description: car.name.clone(),
                mass_kg: car.body.mass_kg,
                rated_power_w: car.engine.scaled().map_rated_power_w(),
                road_load_50_km_h_n: road_load_n(50.0),
                road_load_100_km_h_n: road_load_n(100.0),
                label_city_mpg: car.published.as_ref().and_then(|p| p.label_city_mpg),
                label_highway_mpg: car.published.as_ref().and_then(|p| p.label_highway_mpg),
            })
        })
        .collect()
}

/// The options of a run, those of `vehsim run`: step, stop time, output interval, vehicle file,
/// parameters and recorded variables.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Communication step, s.
    pub step_s: f64,
    /// Stop time, s [default: the end of the cycle].
    pub stop_s: Option<f64>,
    /// Time between recorded rows, s [default: 0.1 s, or the whole number of steps closest
    /// below it].
    pub output_interval_s: Option<f64>,
    /// A car of the vehicle library by name (see [`vehicles`]) or a vehicle data file (TOML or
    /// JSON), given to both FMUs [default: the built-in reference vehicle].
    pub vehicle_file: Option<PathBuf>,
    /// `(component.variable, value)`, set before initialization.
    pub parameters: Vec<(String, String)>,
    /// Variables to record besides speed, distance and fuel [default: what the summary and the
    /// plots use].
    pub record: Option<Vec<String>>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions::new()
    }
}

impl RunOptions {
    /// The defaults of `vehsim run`.
    pub fn new() -> RunOptions {
        RunOptions {
            step_s: DEFAULT_STEP_S,
            stop_s: None,
            output_interval_s: None,
            vehicle_file: None,
            parameters: Vec::new(),
            record: None,
        }
    }

    pub fn step_s(mut self, step_s: f64) -> Self {
        self.step_s = step_s;
        self
    }

    pub fn stop_s(mut self, stop_s: f64) -> Self {
        self.stop_s = Some(stop_s);
        self
    }

    pub fn output_interval_s(mut self, interval_s: f64) -> Self {
        self.output_interval_s = Some(interval_s);
        self
    }

    pub fn vehicle_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.vehicle_file = Some(path.into());
        self
    }

    /// Set `component.variable` to `value` (a number's shortest text reads back to it exactly).
    pub fn parameter(mut self, name: &str, value: impl Display) -> Self {
        self.parameters.push((name.to_owned(), value.to_string()));
        self
    }

    pub fn record(mut self, names: Vec<String>) -> Self {
        self.record = Some(names);
        self
    }
}

/// A finished run: its summary and its recorded series.
#[derive(Clone, Debug)]
pub struct RunResult {
    summary: Summary,
    recording: Recording,
}

impl RunResult {
    /// The fields of `summary.json` (without the `run` stamp of the files written).
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// The summary as JSON, as `summary.json` holds it (without the `run` stamp).
    pub fn summary_json(&self) -> serde_json::Value {
        let mut json = serde_json::to_value(&self.summary).unwrap_or(serde_json::Value::Null);
        if let Some(object) = json.as_object_mut() {
            object.insert(
                "result_columns".to_owned(),
                crate::results::recording::result_columns(&self.recording),
            );
        }
        json
    }

    /// The recorded series: `time` and one column per variable, `component.variable` names as
    /// in `result.csv`, SI units.
    pub fn series(&self) -> &Recording {
        &self.recording
    }

    pub fn into_parts(self) -> (Summary, Recording) {
        (self.summary, self.recording)
    }
}

impl Outcome {
    /// The figures in the order of [`OUTCOME_COLUMNS`].
    pub fn values(&self) -> [f64; 8] {
        crate::sweep::outcome_values(self)
    }
}

/// One point of a sweep: a cycle (a bundled name or a CSV file) and the parameters set on it.
pub type Point = crate::sweep::Variation;

impl Point {
    pub fn new(cycle: &str) -> Point {
        Point {
            cycle: cycle.to_owned(),
            parameters: Vec::new(),
        }
    }

    /// Set `component.variable` to `value`.
    pub fn parameter(mut self, name: &str, value: impl Display) -> Self {
        self.parameters.push((name.to_owned(), value.to_string()));
        self
    }
}

/// The car: its powertrain and driver FMUs, unpacked once, and the FMU instances kept between
/// its runs (each run resets them, fmi2Reset, which gives the results of new instances bit
/// for bit). Runs may be made from several threads at once.
pub struct Car {
    fmus: CarFmus,
    instances: Instances,
}

impl Car {
    /// The FMUs embedded in the library.
    pub fn embedded() -> Result<Car, Error> {
        Car::from_source(&FmuSource::default())
    }

    /// `powertrain.fmu` and `driver.fmu` from a folder.
    pub fn from_fmu_dir(dir: &Path) -> Result<Car, Error> {
        Car::from_source(&FmuSource {
            directory: Some(dir.to_path_buf()),
            ..FmuSource::default()
        })
    }

    fn from_source(source: &FmuSource) -> Result<Car, Error> {
        let fmus = CarFmus::load(source).map_err(|e| Error::Fmu(one_line(&e)))?;
        Ok(Car {
            fmus,
            instances: Instances::new(),
        })
    }

    /// Run the car over `cycle`: the summary and the series `vehsim run` writes.
    pub fn run(&self, cycle: &Cycle, options: &RunOptions) -> Result<RunResult, Error> {
        let mut setup = CarSetup::new(cycle.0.clone());
        setup.step_s = options.step_s;
        setup.stop_s = options.stop_s;
        setup.output_interval_s = options.output_interval_s;
        setup.vehicle_file = options.vehicle_file.clone();
        setup.parameters = options.parameters.clone();
        setup.record = options.record.clone();
        let setup_error = |e: anyhow::Error| Error::Setup(one_line(&e));
        let experiment = pipeline::prepare(&setup).map_err(setup_error)?;
        let finished =
            car::run_reusing(&self.fmus, &setup, &self.instances).map_err(|e| Error::of_run(&e))?;
        let summary = pipeline::summarize(&FinishedRun::of_setup(&setup, &experiment, &finished))
            .map_err(setup_error)?;
        Ok(RunResult {
            summary: summary.summary,
            recording: finished.recording,
        })
    }

    /// One row of `vehsim sweep`: `point` run at `step_s`, its headline figures (the summary's
    /// variables recorded at the default output interval, as the sweep does).
    pub fn run_point(&self, point: &Point, step_s: f64) -> Result<Outcome, Error> {
        let cycle = Cycle::load(&point.cycle)?;
        self.run_point_over(point, &cycle, step_s)
    }

    /// [`Car::run_point`] over a cycle already loaded (it must be the point's).
    pub fn run_point_over(
        &self,
        point: &Point,
        cycle: &Cycle,
        step_s: f64,
    ) -> Result<Outcome, Error> {
        let setup = crate::sweep::setup(point, cycle.0.clone(), step_s);
        setup.experiment().map_err(|e| Error::Setup(one_line(&e)))?;
        crate::sweep::run_one(&self.fmus, &setup, &self.instances).map_err(|e| Error::of_run(&e))
    }

    /// Check `point` against the FMUs (its names and values) without running it: the error
    /// `vehsim sweep` refuses a sweep with before it starts.
    pub fn check_point(&self, point: &Point, cycle: &Cycle, step_s: f64) -> Result<(), Error> {
        let setup = crate::sweep::setup(point, cycle.0.clone(), step_s);
        let setup_error = |e: anyhow::Error| Error::Setup(one_line(&e));
        setup.experiment().map_err(setup_error)?;
        car::build(&self.fmus, &setup).map_err(setup_error)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_their_stage() {
        assert!(matches!(Cycle::bundled("udsd"), Err(Error::Cycle(m)) if m.contains("udds")));
        let car = Car::embedded().unwrap();
        let cycle = Cycle::bundled("udds").unwrap();
        let bad_step = car.run(&cycle, &RunOptions::new().step_s(-1.0));
        assert!(matches!(bad_step, Err(Error::Setup(_))), "{bad_step:?}");
        let bad_value = car.run(
            &cycle,
            &RunOptions::new().parameter("powertrain.vehicle.mass", "heavy"),
        );
        let Err(Error::Setup(message)) = bad_value else {
            panic!("{bad_value:?}")
        };
        assert!(message.contains("powertrain.vehicle.mass"), "{message}");
    }
}
