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
//! | `powertrain.transmission.shiftPhase` | `driver.transmission.shiftPhase` (when both have it) |
//!
//! `powertrain.road.windSpeed` keeps its start value. The FMUs are the ones embedded in the
//! binary at build time, unless a directory or explicit files are given.
//!
//! What the car is run for: [`pipeline`] (a run, its summary and its run folder, for `vehsim
//! run` and [`crate::api`]), [`performance`] (the accelerator floored), [`capability`]
//! (capability cycles) and [`sizing`] (the smallest engine that does).

pub mod capability;
pub mod performance;
pub mod pipeline;
pub mod sizing;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use crate::cosim::{
    Component, ComponentError, Counts, CycleSource, Exchange, Experiment, FmuComponent, Outputs,
    Role, STEP_COUNT_TOLERANCE, System, Value, Values, Variable,
};
use crate::cycles::Cycle;
use crate::fmi::{Fmu, ModelDescription};
use crate::results::recording::Recording;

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

/// The shift state for the ECU's torque intervention; made only when the driver has the input
/// and the powertrain the output.
pub const SHIFT_PHASE_CONNECTION: (&str, &str) = (
    "powertrain.transmission.shiftPhase",
    "driver.transmission.shiftPhase",
);

/// Recorded whatever else is asked for: the summary needs them.
pub const SUMMARY_VARIABLES: [&str; 4] = [
    "cycle.speed",
    "powertrain.vehicle.speed",
    "powertrain.vehicle.distance",
    "powertrain.engine.fuelMass",
];

/// Recorded by default besides every `powertrain.energy.*` and every driver output: what the
/// summary and the plots use.
pub const DEFAULT_RECORD: [&str; 18] = [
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
    "powertrain.transmission.shiftPhase",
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
    /// Time between recorded rows, s (a whole number of steps); by default
    /// [`default_output_interval_s`].
    pub output_interval_s: Option<f64>,
    /// A vehicle data file given to both FMUs (`vehicle.file`).
    pub vehicle_file: Option<PathBuf>,
    /// `(component.variable, value)` pairs, values parsed by the variable's type.
    pub parameters: Vec<(String, String)>,
    /// Take the plant's solver step from the communication step where it is longer than the
    /// default ([`coarse_step_parameters`], the fast setting at [`FAST_STEP_S`]): applied
    /// before `parameters`, when the plant has that parameter and `parameters` do not set it.
    pub coarse_solver: bool,
    /// Variables to record besides [`SUMMARY_VARIABLES`]; by default
    /// [`CarFmus::default_record`].
    pub record: Option<Vec<String>>,
    /// Ask the FMUs to log (their messages go to the importer's logger).
    pub fmu_logging: bool,
}

/// The communication step used unless another is asked for, s.
pub const DEFAULT_STEP_S: f64 = 0.01;

/// The communication step of the fast setting, s: with [`coarse_step_parameters`], a tenth of
/// the default's steps for a fuel figure within 0.5 % of the converged one (BENCHMARKS.md).
pub const FAST_STEP_S: f64 = 0.1;

/// The parameters that let a run at a communication step of `step_s` take one solver step per
/// communication step: `powertrain.solver.step` set to the step when it is longer than the
/// plant's default solver step (the automatic `solver.method` then integrates it linearly
/// implicitly; the driver's automatic `driver.speedControl` samples at it). Shorter steps need
/// nothing: the plant's substep is never longer than the communication step.
pub fn coarse_step_parameters(step_s: f64) -> Vec<(String, String)> {
    if step_s > DEFAULT_STEP_S {
        vec![("powertrain.solver.step".to_owned(), format!("{step_s}"))]
    } else {
        Vec::new()
    }
}

/// The time between recorded rows unless another is asked for, s: 10 rows a second follow
/// every gear change and pedal move of the car, where a row every 0.01 s step made result.csv
/// 45 MB for UDDS and writing it took longer than the co-simulation.
pub const DEFAULT_OUTPUT_INTERVAL_S: f64 = 0.1;

/// The default time between recorded rows for steps of `step_s`: the whole number of steps
/// closest to [`DEFAULT_OUTPUT_INTERVAL_S`] without exceeding it, at least one step (every
/// step when the step is 0.1 s or longer).
pub fn default_output_interval_s(step_s: f64) -> f64 {
    let ratio = DEFAULT_OUTPUT_INTERVAL_S / step_s;
    // The tolerance keeps 0.1 / 0.01 = 9.999999999999998 at 10 steps.
    let steps = (ratio * (1.0 + STEP_COUNT_TOLERANCE)).floor();
    if steps.is_finite() && steps > 1.0 {
        steps * step_s
    } else {
        step_s
    }
}

impl CarSetup {
    pub fn new(cycle: Cycle) -> CarSetup {
        CarSetup {
            cycle,
            step_s: DEFAULT_STEP_S,
            stop_s: None,
            output_interval_s: None,
            vehicle_file: None,
            parameters: Vec::new(),
            coarse_solver: false,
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
        let interval = self
            .output_interval_s
            .unwrap_or_else(|| default_output_interval_s(self.step_s));
        Ok(experiment.with_output_interval(interval)?)
    }
}

/// The vehicle a run's summary describes: `vehicle_file` when given, else a vehicle of the
/// library named through the plant's own `powertrain.vehicle.file` parameter (a file named
/// there is the FMUs' business: its path is relative to where they were given it).
pub fn described_vehicle(
    vehicle_file: Option<&Path>,
    parameters: &[(String, String)],
) -> Option<PathBuf> {
    vehicle_file.map(Path::to_path_buf).or_else(|| {
        parameters
            .iter()
            .find(|(name, value)| {
                name == "powertrain.vehicle.file" && vehicle::library::vehicle(value).is_ok()
            })
            .map(|(_, value)| PathBuf::from(value))
    })
}

/// Split `component.variable=value` at the first `=`.
pub fn parse_assignment(text: &str) -> Result<(String, String)> {
    match text.split_once('=') {
        Some((name, value)) if name.trim().contains('.') && !name.trim().starts_with('.') => {
            Ok((name.trim().to_owned(), value.to_owned()))
        }
        _ => bail!(
            "bad parameter `{}`: expected component.variable=value",
            crate::util::text::quote(text)
        ),
    }
}

/// Build the default system for `setup`.
pub fn build(fmus: &CarFmus, setup: &CarSetup) -> Result<System> {
    build_with(fmus, setup, None)
}

/// [`build`], taking the FMU instances from `instances` (reset) when it holds them; they go
/// back there when the system is dropped.
pub fn build_reusing(fmus: &CarFmus, setup: &CarSetup, instances: &Instances) -> Result<System> {
    build_with(fmus, setup, Some(instances))
}

fn build_with(fmus: &CarFmus, setup: &CarSetup, instances: Option<&Instances>) -> Result<System> {
    let mut system = System::new();
    system.add(Box::new(CycleSource::new("cycle", setup.cycle.clone())))?;
    let instantiate = |fmu: &Arc<Fmu>, name: &str| -> Result<Box<dyn Component>> {
        let logging_on = setup.fmu_logging;
        if let Some(instances) = instances {
            return instances.lend(fmu, name, logging_on);
        }
        let component = FmuComponent::new(fmu.clone(), name, logging_on)
            .with_context(|| format!("cannot instantiate `{name}` from {}", fmu.label()))?;
        Ok(Box::new(component))
    };
    system.add(instantiate(&fmus.driver, "driver")?)?;
    system.add(instantiate(&fmus.powertrain, "powertrain")?)?;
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
    let has = |fmu: &Fmu, name: &str, causality: crate::fmi::Causality| {
        fmu.description()
            .variable(name)
            .is_some_and(|v| v.causality == causality)
    };
    if has(
        &fmus.driver,
        "transmission.shiftPhase",
        crate::fmi::Causality::Input,
    ) && has(
        &fmus.powertrain,
        "transmission.shiftPhase",
        crate::fmi::Causality::Output,
    ) {
        system
            .connect(SHIFT_PHASE_CONNECTION.0, SHIFT_PHASE_CONNECTION.1)
            .with_context(files)?;
    }
    if let Some(file) = &setup.vehicle_file {
        // A name without an extension is a vehicle of the library, which both FMUs hold.
        let text = if file.extension().is_none() {
            file.to_string_lossy().into_owned()
        } else {
            let absolute = std::fs::canonicalize(file)
                .with_context(|| format!("vehicle file {}", file.display()))?;
            absolute.to_string_lossy().into_owned()
        };
        for component in ["powertrain", "driver"] {
            system.set_text(&format!("{component}.vehicle.file"), &text)?;
        }
    }
    if setup.coarse_solver {
        for (name, value) in coarse_step_parameters(setup.step_s) {
            // A plant of another maker may have no such parameter: it keeps its own solver.
            let set_by_setup = setup.parameters.iter().any(|(set, _)| *set == name);
            if !set_by_setup && system.resolve(&name).is_ok() {
                system.set_text(&name, &value)?;
            }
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

/// FMU instances kept from one run to the next of the same thread (a sweep worker's): a system
/// built with [`build_reusing`] borrows them, and they come back when it is dropped (after its
/// run, which terminates them). The next run resets them with fmi2Reset, which the standard
/// defines as the state right after fmi2Instantiate, instead of freeing and instantiating them:
/// the results are the same bit for bit.
#[derive(Default)]
pub struct Instances {
    kept: Arc<Mutex<Vec<Kept>>>,
}

/// An instance between two runs, and what it was instantiated with.
struct Kept {
    fmu: Arc<Fmu>,
    logging_on: bool,
    component: FmuComponent,
}

impl Instances {
    pub fn new() -> Instances {
        Instances::default()
    }

    /// How many instances wait for the next run.
    pub fn len(&self) -> usize {
        self.kept.lock().map_or(0, |kept| kept.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Free every kept instance (after a failed run: the next starts from fresh instances).
    pub fn clear(&self) {
        let kept = match self.kept.lock() {
            Ok(mut kept) => std::mem::take(&mut *kept),
            Err(_) => Vec::new(),
        };
        drop(kept);
    }

    /// A kept instance of `fmu` named `name`, reset, or else a new one; on loan to one system.
    fn lend(&self, fmu: &Arc<Fmu>, name: &str, logging_on: bool) -> Result<Box<dyn Component>> {
        let kept = self.kept.lock().ok().and_then(|mut kept| {
            let k = kept.iter().position(|k| {
                Arc::ptr_eq(&k.fmu, fmu) && k.logging_on == logging_on && k.component.name() == name
            })?;
            Some(kept.swap_remove(k))
        });
        // An instance that does not reset is freed, and a new one made.
        let reset = kept.and_then(|mut k| k.component.instance().reset().is_ok().then_some(k));
        let component = match reset {
            Some(k) => k.component,
            None => FmuComponent::new(fmu.clone(), name, logging_on)
                .with_context(|| format!("cannot instantiate `{name}` from {}", fmu.label()))?,
        };
        Ok(Box::new(OnLoan {
            component: Some(component),
            fmu: fmu.clone(),
            logging_on,
            home: self.kept.clone(),
        }))
    }
}

/// An FMU component lent to one system by [`Instances`]: it behaves as the component, and
/// goes back when the system drops it.
struct OnLoan {
    /// Always `Some` until dropped.
    component: Option<FmuComponent>,
    fmu: Arc<Fmu>,
    logging_on: bool,
    home: Arc<Mutex<Vec<Kept>>>,
}

impl OnLoan {
    #[inline]
    fn inner(&mut self) -> Result<&mut FmuComponent, ComponentError> {
        self.component
            .as_mut()
            .ok_or_else(|| ComponentError::new("reuse", "the instance was given back"))
    }
}

impl Drop for OnLoan {
    fn drop(&mut self) {
        if let (Some(component), Ok(mut kept)) = (self.component.take(), self.home.lock()) {
            kept.push(Kept {
                fmu: self.fmu.clone(),
                logging_on: self.logging_on,
                component,
            });
        }
    }
}

impl Component for OnLoan {
    fn name(&self) -> &str {
        self.component.as_ref().map_or("", |c| c.name())
    }

    fn variables(&self) -> &[Variable] {
        self.component.as_ref().map_or(&[], |c| c.variables())
    }

    fn role(&self) -> Role {
        self.component.as_ref().map_or(Role::Stepped, |c| c.role())
    }

    fn bind(
        &mut self,
        set: &Exchange,
        get: &Exchange,
        connected: Counts,
    ) -> Result<(), ComponentError> {
        self.inner()?.bind(set, get, connected)
    }

    fn set_value(&mut self, variable: usize, value: &Value) -> Result<(), ComponentError> {
        self.inner()?.set_value(variable, value)
    }

    fn setup_experiment(&mut self, start: f64, stop: f64) -> Result<(), ComponentError> {
        self.inner()?.setup_experiment(start, stop)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), ComponentError> {
        self.inner()?.enter_initialization_mode()
    }

    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError> {
        self.inner()?.exit_initialization_mode()
    }

    #[inline]
    fn set_inputs(&mut self, values: &Values) -> Result<(), ComponentError> {
        self.inner()?.set_inputs(values)
    }

    #[inline]
    fn get_outputs(&mut self, values: &mut Values, outputs: Outputs) -> Result<(), ComponentError> {
        self.inner()?.get_outputs(values, outputs)
    }

    #[inline]
    fn do_step(&mut self, time: f64, step: f64) -> Result<(), ComponentError> {
        self.inner()?.do_step(time, step)
    }

    fn set_time(&mut self, time: f64) -> Result<(), ComponentError> {
        self.inner()?.set_time(time)
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        self.inner()?.terminate()
    }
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
    run_with(fmus, setup, None)
}

/// [`run`] with the FMU instances of `instances` (see [`Instances`]); after a failure they are
/// freed, so the next run starts from new ones.
pub fn run_reusing(fmus: &CarFmus, setup: &CarSetup, instances: &Instances) -> Result<CarRun> {
    let result = run_with(fmus, setup, Some(instances));
    if result.is_err() {
        instances.clear();
    }
    result
}

fn run_with(fmus: &CarFmus, setup: &CarSetup, instances: Option<&Instances>) -> Result<CarRun> {
    let experiment = setup.experiment()?;
    let system = build_with(fmus, setup, instances)?;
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
        let e = setup.experiment().unwrap();
        assert_eq!((e.steps(), e.output_every()), (1000, 10));
        setup.stop_s = Some(10.005);
        assert!(setup.experiment().is_err());
        setup.stop_s = Some(5.0);
        setup.output_interval_s = Some(0.01);
        let e = setup.experiment().unwrap();
        assert_eq!((e.steps(), e.output_every()), (500, 1));
    }

    /// 10 rows a second whatever the step, as whole numbers of steps.
    #[test]
    fn the_default_output_interval_is_the_whole_steps_within_a_tenth_of_a_second() {
        for (step_s, every) in [
            (0.01, 10),
            (0.005, 20),
            (0.001, 100),
            (0.02, 5),
            (0.03, 3),
            (0.04, 2),
            (0.05, 2),
            (0.1, 1),
            (0.5, 1),
        ] {
            let cycle = Cycle::new("c", vec![0.0, 30.0], vec![0.0, 1.0], None).unwrap();
            let mut setup = CarSetup::new(cycle);
            setup.step_s = step_s;
            let e = setup.experiment().unwrap();
            assert_eq!(e.output_every(), every, "step {step_s} s");
        }
    }

    /// The car with the embedded FMUs: the master allocates the same whether it runs 1 000 steps or
    /// 10 000, recording every step or every tenth. (The FMUs' own allocations go through their own
    /// allocator and are not counted here.)
    #[test]
    fn stepping_the_car_does_not_allocate() {
        let fmus = CarFmus::load(&FmuSource::default()).unwrap();
        let run = |stop_s: f64, interval_s: f64| {
            let mut setup = CarSetup::new(Cycle::bundled("udds").unwrap());
            setup.stop_s = Some(stop_s);
            setup.output_interval_s = Some(interval_s);
            let experiment = setup.experiment().unwrap();
            let system = build(&fmus, &setup).unwrap();
            let before = crate::cosim::tests::allocations();
            let rec = system.run(&experiment).unwrap();
            let count = crate::cosim::tests::allocations() - before;
            assert_eq!(rec.len(), experiment.rows() - 1);
            count
        };
        for interval_s in [0.01, 0.1] {
            let (short, long) = (run(10.0, interval_s), run(100.0, interval_s));
            assert!(short > 0, "the allocation counter counts nothing");
            assert_eq!(
                short, long,
                "allocations grew with the steps ({interval_s} s rows)"
            );
        }
    }
}
