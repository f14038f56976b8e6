//! The whole car, the default system: `cycle` → `driver` → `powertrain` → `driver`.
//!
//! Components, in stepping order: `cycle` (a [`CycleSource`]), `driver` (driver.fmu) and
//! `powertrain` (powertrain.fmu). Connections:
//!
//! | from | to |
//! |---|---|
//! | `cycle.speed` | `driver.cycle.speed` |
//! | `cycle.speedAhead` | `driver.cycle.speedAhead` (when the driver has this input) |
//! | `powertrain.vehicle.speed` | `driver.vehicle.speed` |
//! | `powertrain.engine.speed` | `driver.engine.speed` |
//! | `driver.engine.torqueCommand` | `powertrain.engine.torqueCommand` |
//! | `driver.transmission.gearCommand` | `powertrain.transmission.gearCommand` |
//! | `driver.brake.torqueCommand` | `powertrain.brake.torqueCommand` |
//! | `cycle.grade` | `powertrain.road.grade` |
//!
//! `powertrain.road.windSpeed` keeps its start value. The FMUs are the ones embedded in the
//! binary at build time, unless a directory or explicit files are given.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use crate::cosim::{CycleSource, Experiment, FmuComponent, System};
use crate::cycle::Cycle;
use crate::fmi::{Fmu, ModelDescription};
use crate::recording::Recording;

/// powertrain.fmu as built with this binary.
pub static EMBEDDED_POWERTRAIN_FMU: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/powertrain.fmu"));

/// driver.fmu as built with this binary.
pub static EMBEDDED_DRIVER_FMU: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/driver.fmu"));

/// The folder the build wrote `powertrain.fmu` and `driver.fmu` to (on the build machine).
pub const BUILT_FMU_DIR: &str = env!("VEHSIM_FMU_DIR");

/// The default system's connections (from, to).
pub const CONNECTIONS: [(&str, &str); 7] = [
    ("cycle.speed", "driver.cycle.speed"),
    ("powertrain.vehicle.speed", "driver.vehicle.speed"),
    ("powertrain.engine.speed", "driver.engine.speed"),
    (
        "driver.engine.torqueCommand",
        "powertrain.engine.torqueCommand",
    ),
    (
        "driver.transmission.gearCommand",
        "powertrain.transmission.gearCommand",
    ),
    (
        "driver.brake.torqueCommand",
        "powertrain.brake.torqueCommand",
    ),
    ("cycle.grade", "powertrain.road.grade"),
];

/// Made only when the driver has the (optional) look-ahead input.
pub const LOOK_AHEAD_CONNECTION: (&str, &str) = ("cycle.speedAhead", "driver.cycle.speedAhead");

/// Recorded whatever else is asked for: the summary needs them.
pub const SUMMARY_VARIABLES: [&str; 4] = [
    "cycle.speed",
    "powertrain.vehicle.speed",
    "powertrain.vehicle.distance",
    "powertrain.engine.fuelMass",
];

/// Recorded by default besides every `powertrain.energy.*` and every driver output: what the
/// summary and the plots use.
pub const DEFAULT_RECORD: [&str; 17] = [
    "cycle.speed",
    "cycle.grade",
    "powertrain.vehicle.speed",
    "powertrain.vehicle.acceleration",
    "powertrain.vehicle.distance",
    "powertrain.engine.speed",
    "powertrain.engine.torque",
    "powertrain.engine.power",
    "powertrain.engine.fuelRate",
    "powertrain.engine.fuelMass",
    "powertrain.transmission.gear",
    "powertrain.transmission.inputSpeed",
    "powertrain.transmission.outputSpeed",
    "powertrain.torqueConverter.speedRatio",
    "powertrain.torqueConverter.turbineTorque",
    "powertrain.wheel.speed",
    "powertrain.wheel.tractiveForce",
];

/// Where the two FMUs come from: for each, an explicit file, else `<directory>/<name>.fmu`,
/// else the one embedded in the binary.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FmuSource {
    pub directory: Option<PathBuf>,
    pub powertrain: Option<PathBuf>,
    pub driver: Option<PathBuf>,
}

/// The two FMUs of the car, loaded (unpacked) once; each run instantiates them anew.
pub struct CarFmus {
    pub powertrain: Arc<Fmu>,
    pub driver: Arc<Fmu>,
}

impl CarFmus {
    pub fn load(source: &FmuSource) -> Result<CarFmus> {
        let load = |explicit: &Option<PathBuf>, name: &str, embedded: &[u8]| {
            let path = explicit.clone().or_else(|| {
                let dir = source.directory.as_ref()?;
                Some(dir.join(format!("{name}.fmu")))
            });
            match path {
                Some(path) => {
                    Fmu::open(&path).with_context(|| format!("cannot load FMU {}", path.display()))
                }
                None => Fmu::from_archive_bytes(&format!("{name}.fmu"), embedded)
                    .with_context(|| format!("cannot load the embedded {name}.fmu")),
            }
        };
        Ok(CarFmus {
            powertrain: Arc::new(load(
                &source.powertrain,
                "powertrain",
                EMBEDDED_POWERTRAIN_FMU,
            )?),
            driver: Arc::new(load(&source.driver, "driver", EMBEDDED_DRIVER_FMU)?),
        })
    }

    /// The default recorded variables: [`DEFAULT_RECORD`], every `energy.*` output of the
    /// powertrain and every output of the driver (those the FMUs have).
    pub fn default_record(&self) -> Vec<String> {
        let has = |d: &ModelDescription, name: &str| d.variable(name).is_some();
        let (p, d) = (self.powertrain.description(), self.driver.description());
        let mut names: Vec<String> = DEFAULT_RECORD
            .iter()
            .filter(|n| match n.split_once('.') {
                Some(("powertrain", v)) => has(p, v),
                _ => true,
            })
            .map(|n| n.to_string())
            .collect();
        let outputs = |d: &'_ ModelDescription| {
            d.variables
                .iter()
                .filter(|v| v.causality == crate::fmi::Causality::Output)
                .map(|v| v.name.clone())
                .collect::<Vec<_>>()
        };
        names.extend(
            outputs(p)
                .into_iter()
                .filter(|n| n.starts_with("energy."))
                .map(|n| format!("powertrain.{n}")),
        );
        names.extend(outputs(d).into_iter().map(|n| format!("driver.{n}")));
        names
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct CarSetup {
    pub cycle: Cycle,
    /// Communication step, s.
    pub step_s: f64,
    /// Stop time, s; by default the last whole step within the cycle.
    pub stop_s: Option<f64>,
    /// Time between recorded rows, s; by default every step.
    pub output_interval_s: Option<f64>,
    /// A vehicle data file given to both FMUs (`vehicle.file`).
    pub vehicle_file: Option<PathBuf>,
    /// `(component.variable, value)` pairs, values parsed by the variable's type.
    pub parameters: Vec<(String, String)>,
    /// Variables to record besides [`SUMMARY_VARIABLES`]; by default
    /// [`CarFmus::default_record`].
    pub record: Option<Vec<String>>,
    /// Ask the FMUs to log (their messages go to the importer's logger).
    pub fmu_logging: bool,
}

/// The communication step used unless another is asked for, s.
pub const DEFAULT_STEP_S: f64 = 0.01;

impl CarSetup {
    pub fn new(cycle: Cycle) -> CarSetup {
        CarSetup {
            cycle,
            step_s: DEFAULT_STEP_S,
            stop_s: None,
            output_interval_s: None,
            vehicle_file: None,
            parameters: Vec::new(),
            record: None,
            fmu_logging: false,
        }
    }

    pub fn experiment(&self) -> Result<Experiment> {
        let start = self.cycle.start_s();
        let experiment = match self.stop_s {
            Some(stop) => Experiment::new(start, stop, self.step_s)?,
            None => Experiment::up_to(start, self.cycle.end_s(), self.step_s)?,
        };
        Ok(match self.output_interval_s {
            Some(interval) => experiment.with_output_interval(interval)?,
            None => experiment,
        })
    }
}

/// Split `component.variable=value` at the first `=`.
pub fn parse_assignment(text: &str) -> Result<(String, String)> {
    match text.split_once('=') {
        Some((name, value)) if name.trim().contains('.') && !name.trim().starts_with('.') => {
            Ok((name.trim().to_owned(), value.to_owned()))
        }
        _ => bail!("bad parameter `{text}`: expected component.variable=value"),
    }
}

/// Build the default system for `setup`.
pub fn build(fmus: &CarFmus, setup: &CarSetup) -> Result<System> {
    let mut system = System::new();
    system.add(Box::new(CycleSource::new("cycle", setup.cycle.clone())))?;
    let instantiate = |fmu: &Arc<Fmu>, name: &str| {
        FmuComponent::new(fmu.clone(), name, setup.fmu_logging)
            .with_context(|| format!("cannot instantiate `{name}` from {}", fmu.label()))
    };
    system.add(Box::new(instantiate(&fmus.driver, "driver")?))?;
    system.add(Box::new(instantiate(&fmus.powertrain, "powertrain")?))?;
    // A connection refused names the FMU files: one of them does not have the interface.
    let files = || {
        format!(
            "{} and {} do not fit together",
            fmus.driver.label(),
            fmus.powertrain.label()
        )
    };
    for (from, to) in CONNECTIONS {
        system.connect(from, to).with_context(files)?;
    }
    let driver_has_look_ahead = fmus
        .driver
        .description()
        .variable("cycle.speedAhead")
        .is_some_and(|v| v.causality == crate::fmi::Causality::Input);
    if driver_has_look_ahead {
        system
            .connect(LOOK_AHEAD_CONNECTION.0, LOOK_AHEAD_CONNECTION.1)
            .with_context(files)?;
    }
    if let Some(file) = &setup.vehicle_file {
        let absolute = std::fs::canonicalize(file)
            .with_context(|| format!("vehicle file {}", file.display()))?;
        let text = absolute.to_string_lossy();
        for component in ["powertrain", "driver"] {
            system.set_text(&format!("{component}.vehicle.file"), &text)?;
        }
    }
    for (name, value) in &setup.parameters {
        system.set_text(name, value)?;
    }
    for name in SUMMARY_VARIABLES {
        system.record(name)?;
    }
    match &setup.record {
        Some(names) => {
            for name in names {
                system.record(name)?;
            }
        }
        None => {
            for name in fmus.default_record() {
                system.record(&name)?;
            }
        }
    }
    Ok(system)
}

/// A finished run of the car.
pub struct CarRun {
    pub recording: Recording,
    pub experiment: Experiment,
    /// Wall-clock time of initialization and stepping, s.
    pub wall_time_s: f64,
}

/// Build and run the car. A failure mid-run is a [`RunError`](crate::cosim::RunError) inside
/// the error (downcast it for the rows recorded before the failure).
pub fn run(fmus: &CarFmus, setup: &CarSetup) -> Result<CarRun> {
    let experiment = setup.experiment()?;
    let system = build(fmus, setup)?;
    let clock = Instant::now();
    let recording = system
        .run(&experiment)
        .map_err(|e| anyhow::Error::new(*e))?;
    Ok(CarRun {
        recording,
        experiment,
        wall_time_s: clock.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_split_at_the_first_equals_sign() {
        assert_eq!(
            parse_assignment("powertrain.vehicle.mass=1500").unwrap(),
            ("powertrain.vehicle.mass".into(), "1500".into())
        );
        assert_eq!(
            parse_assignment("driver.vehicle.file=a=b.toml").unwrap(),
            ("driver.vehicle.file".into(), "a=b.toml".into())
        );
        for bad in ["mass=1500", "powertrain.vehicle.mass", "=3", ".x=1"] {
            let e = parse_assignment(bad).unwrap_err().to_string();
            assert!(e.contains("expected component.variable=value"), "{e}");
        }
    }

    #[test]
    fn the_default_stop_is_the_last_whole_step_of_the_cycle() {
        let cycle = Cycle::new("c", vec![0.0, 10.005], vec![0.0, 1.0], None).unwrap();
        let mut setup = CarSetup::new(cycle);
        assert_eq!(setup.experiment().unwrap().steps(), 1000);
        setup.stop_s = Some(10.005);
        assert!(setup.experiment().is_err());
        setup.stop_s = Some(5.0);
        setup.output_interval_s = Some(0.1);
        let e = setup.experiment().unwrap();
        assert_eq!((e.steps(), e.output_every()), (500, 10));
    }
}
