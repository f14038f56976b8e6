//! The `vehsim` command line: `run` (the whole car over a cycle), `cycles` (the bundled cycles)
//! and `info` (an FMU's variables); `energy` (the backward model of a cycle), `compare` (run
//! folders side by side) and `report` (a run folder's report.html).
//!
//! A thin layer: it turns the arguments into a [`CarSetup`] and hands it to the run pipeline
//! ([`crate::car::pipeline`], which the library API uses too), then prints what was written.
//! [`cycle`] is `vehsim cycle build|capability`.

pub mod cycle;

use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use vehicle::data::VehicleData;

use crate::car::capability::Capability;
use crate::car::pipeline::{self, FinishedRun, WriteOptions};
use crate::car::{self, CarFmus, CarSetup, DEFAULT_STEP_S, FmuSource};
use crate::cosim::fmu::variable_of;
use crate::cycles::{BUNDLED, Cycle};
use crate::fmi::{self, Fmu, ModelDescription};
use crate::results::analysis::{LABEL_WIDTH, Summary};
use crate::results::{backward, compare, report};

#[derive(Debug, Parser)]
#[command(
    name = "vehsim",
    version,
    about = "Fuel economy of a conventional car over drive cycles: FMI 2.0 co-simulation of a \
             driver/controller FMU and a powertrain FMU"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// End the process with an error when a call into an FMU (fmi2DoStep, fmi2FreeInstance, …)
    /// has not returned after this many seconds.
    #[arg(long, global = true, value_name = "SECONDS")]
    pub fmu_timeout: Option<f64>,
}

// Parsed once; the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole car (cycle → driver → powertrain → driver) over a drive cycle: prints a
    /// summary and writes result.csv and summary.json, the figures, the backward model of the
    /// cycle and report.html. Several cycles (`--cycle udds,hwfet`) are run and compared. Or run
    /// a system file (`vehsim run system.toml`) or an SSP archive (`vehsim run car.ssp`).
    Run(RunArgs),
    /// List the bundled drive cycles with their statistics.
    Cycles,
    /// List the vehicle library (the names `--vehicle` takes besides a file): mass, rated
    /// power, road load at 50 and 100 km/h, published fuel economy.
    Vehicles,
    /// List an FMU's variables (a .fmu file or folder, or `powertrain`, `driver` or `cycle` for
    /// the embedded ones).
    Info {
        /// Path of a .fmu archive or an unpacked FMU folder, or `powertrain`, `driver` or
        /// `cycle`.
        fmu: String,
    },
    /// The backward model of a cycle: the wheel power and energy needed to follow it, split
    /// into inertial, aerodynamic, rolling and grade terms; prints a table and writes
    /// backward.json, backward.csv and a figure.
    Energy(EnergyArgs),
    /// Compare run folders: their summaries side by side, and speed and fuel overlaid against
    /// distance.
    Compare(CompareArgs),
    /// Write report.html in a run folder from what the run wrote there.
    Report {
        /// A run folder (with summary.json).
        dir: PathBuf,
    },
    /// Drive cycles: from logged trips (`vehsim cycle build`), or capability cycles (`vehsim
    /// cycle capability`).
    Cycle(crate::cli::cycle::CycleArgs),
    /// Run a grid or a list of parameter variations over cycles on every core; writes the
    /// table of their summaries, sweep.csv.
    Sweep(crate::sweep::SweepArgs),
    /// The performance tests with the accelerator floored: 0-100 km/h, 0-60 mph, passing,
    /// the quarter mile, the top speed and the steepest grade held from rest, at 50 and at
    /// 100 km/h, with and without a towed load; prints a table and writes performance.json
    /// and figures.
    Performance(crate::car::performance::PerformanceArgs),
    /// Powertrain sizing: each cycle's wheel power demand against what the powertrain can
    /// deliver at each speed, and the smallest engine (a torque scale factor) that follows
    /// the cycles within the EPA tolerance and meets a 0-100 km/h time and a grade at a speed.
    Sizing(crate::car::sizing::SizingArgs),
    /// Write the built-in car (cycle, driver and powertrain FMUs) as an SSP 1.0 archive that
    /// other SSP tools can run; the cycle is a small FMU holding the cycle's table.
    ExportSsp(ExportSspArgs),
}

#[derive(Debug, Args)]
pub struct ExportSspArgs {
    /// The .ssp file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// A bundled cycle or a CSV file `time_s,speed_mps[,grade]`.
    #[arg(long, value_name = "NAME|PATH", default_value = "udds")]
    pub cycle: String,
    /// Communication step written into the SSD, s.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_STEP_S)]
    pub step: f64,
    /// A parameter bound in the SSD, e.g. `powertrain.vehicle.mass=1600` (repeatable).
    #[arg(long = "param", value_name = "COMPONENT.VARIABLE=VALUE")]
    pub params: Vec<String>,
    /// A vehicle of the library (see `vehsim vehicles`), bound as `vehicle.file` of the
    /// driver and the powertrain: both FMUs hold the library, so the archive runs anywhere.
    #[arg(long, value_name = "NAME")]
    pub vehicle: Option<String>,
}

#[derive(Debug, Args)]
pub struct EnergyArgs {
    /// A bundled cycle (see `vehsim cycles`) or a CSV file `time_s,speed_mps[,grade]`.
    #[arg(long, value_name = "NAME|PATH")]
    pub cycle: String,
    /// A vehicle of the library (see `vehsim vehicles`) or a vehicle data file (TOML or JSON)
    /// [default: the built-in reference vehicle].
    #[arg(long, value_name = "NAME|FILE")]
    pub vehicle: Option<PathBuf>,
    /// Output folder [default: out/<cycle>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Run folders (each with summary.json, and result.csv for the figure).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Folder for the overlay figure compare.svg / compare.png.
    #[arg(long, value_name = "DIR", default_value = "out/compare")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// A system file (TOML, e.g. docs/systems/car.toml) to run instead of the built-in car.
    #[arg(value_name = "SYSTEM", conflicts_with_all = SYSTEM_CONFLICTS)]
    pub system: Option<PathBuf>,
    /// The same as the positional SYSTEM.
    #[arg(long = "system", value_name = "FILE", conflicts_with_all = SYSTEM_CONFLICTS)]
    pub system_file: Option<PathBuf>,
    /// A bundled cycle (see `vehsim cycles`) or a CSV file `time_s,speed_mps[,grade]`, or a
    /// comma-separated list of them (e.g. `udds,hwfet`): each is run, then all are compared.
    /// Without it, a menu is shown when run from a terminal.
    #[arg(long, value_name = "NAME|PATH[,...]")]
    pub cycle: Option<String>,
    /// Output folder [default: out/<cycle>]; with several cycles, the root of their folders
    /// `<DIR>/<cycle>/` and of the comparison `<DIR>/compare/` [default: out].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Communication step, s.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_STEP_S, allow_hyphen_values = true)]
    pub step: f64,
    /// Stop time, s [default: the end of the cycle].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub stop: Option<f64>,
    /// Time between rows of result.csv, s (a whole number of steps; `--output-interval 0.01`
    /// records every 0.01 s step) [default: 0.1, or the whole number of steps closest below
    /// it]. The summary's trace statistics are computed on these rows.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub output_interval: Option<f64>,
    /// A vehicle of the library (see `vehsim vehicles`) or a vehicle data file (TOML or JSON),
    /// given to both FMUs as `vehicle.file` [default: the built-in reference vehicle].
    #[arg(long, value_name = "NAME|FILE")]
    pub vehicle: Option<PathBuf>,
    /// Set a parameter or start value before initialization, e.g.
    /// `powertrain.vehicle.mass=1600` (repeatable).
    #[arg(long = "param", value_name = "COMPONENT.VARIABLE=VALUE")]
    pub params: Vec<String>,
    /// Variables to record, comma-separated `component.variable` names [default: what the
    /// summary and the plots use]. Speed, distance and fuel mass are always recorded.
    #[arg(long, value_name = "VAR,VAR,...", value_delimiter = ',')]
    pub record: Option<Vec<String>>,
    /// Write the units of result.csv's columns as its second line (`s,m/s,...`), for readers
    /// that take two header lines (pandas: `header=[0, 1]`); fmpy's `read_csv` does not.
    /// summary.json lists the columns with their units either way (`result_columns`).
    #[arg(long)]
    pub csv_units: bool,
    /// Folder with powertrain.fmu and driver.fmu to use instead of the embedded ones.
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// The powertrain FMU to use (overrides --fmu-dir).
    #[arg(long, value_name = "FILE")]
    pub powertrain_fmu: Option<PathBuf>,
    /// The driver/controller FMU to use (overrides --fmu-dir).
    #[arg(long, value_name = "FILE")]
    pub driver_fmu: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Write no figures (the backward model and report.html are still written).
    #[arg(long)]
    pub no_plots: bool,
    /// Turn the FMUs' logging on and print their messages of every level (Info included).
    #[arg(long)]
    pub fmu_log: bool,
}

/// What a system file describes itself, so these options do not go with it.
const SYSTEM_CONFLICTS: [&str; 10] = [
    "cycle",
    "step",
    "stop",
    "output_interval",
    "vehicle",
    "params",
    "record",
    "fmu_dir",
    "powertrain_fmu",
    "driver_fmu",
];

/// The whole program: parse the arguments, run, and turn any error into one line on stderr.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let timeout = match cli.fmu_timeout {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 && s < 1e9 => {
            Some(std::time::Duration::from_secs_f64(s))
        }
        Some(s) => {
            errln!(
                "error: --fmu-timeout {}: give a positive number of seconds",
                crate::util::text::number(s)
            );
            return ExitCode::from(2);
        }
    };
    crate::util::guard::install(timeout);
    let result = execute(cli).and_then(|()| crate::util::console::check_stdout());
    // Stopped by a signal: say so, and exit as a process ended by it does (128 + signal).
    if let Some(signal) = crate::util::guard::pending_signal() {
        let why = match &result {
            Err(e) => one_line(e),
            Ok(()) => crate::util::guard::interruption_message(),
        };
        errln!("error: {why}");
        return ExitCode::from((128 + signal).clamp(1, 255) as u8);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            errln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// An error and its causes on one line of bounded length (what is quoted from the input is cut
/// before, see [`crate::util::text::quote`]; this is the backstop).
fn one_line(e: &anyhow::Error) -> String {
    crate::api::one_line(e)
}

fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            }
        }
        _ => {
            errln!("{}", usage_error_line(&e.render().to_string()));
            ExitCode::from(2)
        }
    }
}

/// clap's message on one line: the error, then its tips (`a similar argument exists: …`) and
/// the usage it printed below, then where the help is, e.g. `error: unexpected argument
/// '--cylce' found; tip: a similar argument exists: '--cycle'; usage: vehsim run --cycle
/// <NAME|PATH[,...]> (see `vehsim run --help`)`.
fn usage_error_line(rendered: &str) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut usage: Option<String> = None;
    for line in rendered.lines().map(str::trim) {
        if line.is_empty() || line.starts_with("For more information") {
            continue;
        }
        if let Some(first) = line.strip_prefix("Usage:") {
            usage = Some(first.trim().to_owned());
        } else if let Some(usage) = usage.as_mut() {
            // A usage clap wrapped over several lines.
            usage.push(' ');
            usage.push_str(line);
        } else {
            parts.push(line.to_owned());
        }
    }
    if parts.is_empty() {
        parts.push("error: bad arguments".to_owned());
    }
    // The command the usage is of: its words up to the first option or placeholder.
    let mut command = "vehsim".to_owned();
    if let Some(usage) = &usage {
        let words: Vec<&str> = usage
            .split_whitespace()
            .take_while(|w| !w.starts_with(['-', '<', '[']))
            .collect();
        if words.first() == Some(&"vehsim") {
            command = words.join(" ");
        }
        parts.push(format!("usage: {usage}"));
    }
    format!("{} (see `{command} --help`)", parts.join("; "))
}

pub fn execute(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(args) => run(&args),
        Command::Cycles => {
            out!("{}", cycles_table()?);
            Ok(())
        }
        Command::Vehicles => {
            out!("{}", vehicles_table()?);
            Ok(())
        }
        Command::Info { fmu } => {
            out!("{}", info(&fmu)?);
            Ok(())
        }
        Command::Energy(args) => energy(&args),
        Command::Compare(args) => compare_runs(&args),
        Command::Report { dir } => {
            outln!("wrote {}", report::write_run_report(&dir)?.display());
            Ok(())
        }
        Command::Cycle(args) => crate::cli::cycle::execute(&args),
        Command::Sweep(args) => crate::sweep::execute(&args),
        Command::Performance(args) => crate::car::performance::execute(&args),
        Command::Sizing(args) => crate::car::sizing::execute(&args),
        Command::ExportSsp(args) => export_ssp(&args),
    }
}

/// `vehsim run`: one cycle into `--out` (default `out/<cycle>`), or a comma-separated list of
/// cycles, each into `<out>/<cycle>/` (default root `out`), then compared into `<out>/compare/`.
pub fn run(args: &RunArgs) -> Result<()> {
    if let Some(file) = args.system.as_ref().or(args.system_file.as_ref()) {
        if args.system.is_some() && args.system_file.is_some() {
            bail!("give the system file once: as SYSTEM or as --system");
        }
        return run_system(args, file);
    }
    let mut cycles = match &args.cycle {
        Some(names) => cycle_list(names)?,
        None if std::io::stdin().is_terminal() => vec![choose_cycle()?],
        None => bail!(
            "no --cycle given (bundled cycles: {}; or a CSV file)",
            Cycle::bundled_names().collect::<Vec<_>>().join(", ")
        ),
    };
    if cycles.len() == 1 {
        let cycle = cycles.remove(0);
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| Path::new("out").join(&cycle.name));
        return run_cycle(args, cycle, &out);
    }
    let root = args.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    let mut dirs = Vec::with_capacity(cycles.len());
    for cycle in cycles {
        let (name, dir) = (cycle.name.clone(), root.join(&cycle.name));
        run_cycle(args, cycle, &dir).with_context(|| format!("cycle `{name}`"))?;
        dirs.push(dir);
    }
    let compare_dir = root.join("compare");
    if args.no_plots {
        let runs = dirs
            .iter()
            .map(|d| compare::Run::load(d))
            .collect::<Result<Vec<_>>>()?;
        if !args.quiet {
            outln!("vehsim compare");
            out!("{}", compare::table(&runs));
        }
        return Ok(());
    }
    let comparison = compare::compare(&dirs, &compare_dir)?;
    for note in &comparison.notes {
        errln!("warning: not in the figure: {note}");
    }
    if !args.quiet {
        outln!("vehsim compare");
        out!("{}", comparison.table);
        if let Some(figure) = &comparison.figure {
            outln!("wrote {}, {}", figure.svg.display(), figure.png.display());
        }
    }
    Ok(())
}

/// The cycles of `--cycle`: one name or file, or a comma-separated list of them (a file whose
/// name has a comma is taken whole), each name once.
fn cycle_list(names: &str) -> Result<Vec<Cycle>> {
    if !names.contains(',') || Path::new(names).is_file() {
        return Ok(vec![Cycle::load(names)?]);
    }
    let mut cycles: Vec<Cycle> = Vec::new();
    for name in names.split(',').map(str::trim) {
        if name.is_empty() {
            bail!("--cycle `{names}`: an empty name in the list");
        }
        let cycle = Cycle::load(name)?;
        if cycles.iter().any(|c| c.name == cycle.name) {
            bail!(
                "--cycle `{names}`: `{}` is listed twice (each cycle runs into its own folder)",
                cycle.name
            );
        }
        cycles.push(cycle);
    }
    Ok(cycles)
}

/// One run of the car over `cycle`, its results written into `out`.
fn run_cycle(args: &RunArgs, cycle: Cycle, out: &Path) -> Result<()> {
    // A capability cycle's towed load comes first, so that `--param` can override it.
    let capability = match &args.cycle {
        Some(names) => crate::car::capability::of_cycle_argument(names, &cycle.name)?,
        None => None,
    };
    let mut setup = CarSetup::new(cycle);
    setup.step_s = args.step;
    setup.stop_s = args.stop;
    setup.output_interval_s = args.output_interval;
    setup.vehicle_file = args.vehicle.clone();
    // Refuse a bad vehicle file here, in one line, rather than from inside both FMUs.
    if let Some(file) = &args.vehicle {
        VehicleData::from_path(file)?;
    }
    setup.record = args.record.clone();
    setup.fmu_logging = args.fmu_log;
    setup.parameters = args
        .params
        .iter()
        .map(|p| car::parse_assignment(p))
        .collect::<Result<_>>()?;
    if let Some(towed) = capability.as_ref().and_then(|c| c.towed) {
        let vehicle = load_vehicle(args.vehicle.as_deref())?;
        let mut parameters = towed.parameters(&vehicle)?;
        parameters.append(&mut setup.parameters);
        setup.parameters = parameters;
    }
    // Refuse a bad time grid before loading anything.
    let experiment = pipeline::prepare(&setup)?;
    let fmus = CarFmus::load(&FmuSource {
        directory: args.fmu_dir.clone(),
        powertrain: args.powertrain_fmu.clone(),
        driver: args.driver_fmu.clone(),
    })?;
    let finished = match car::run(&fmus, &setup) {
        Ok(finished) => finished,
        Err(e) => return Err(pipeline::keep_rows_of_failed_run(e, out)),
    };
    let run = FinishedRun::of_setup(&setup, &experiment, &finished);
    write_car_run(args, &run, capability.as_ref(), out)
}

/// Write a car run's results into `out` ([`pipeline::write`]) and say what was written.
fn write_car_run(
    args: &RunArgs,
    run: &FinishedRun,
    capability: Option<&Capability>,
    out: &Path,
) -> Result<()> {
    let options = WriteOptions {
        plots: !args.no_plots,
        csv_units: args.csv_units,
    };
    let written = pipeline::write(run, capability, options, out)?;
    let summary = &written.summary;
    if !args.quiet {
        outln!("vehsim run: {}", summary.cycle);
        out!("{}", summary.table());
        if let Some(c) = &written.capability {
            out!("{}", crate::car::capability::table(c));
        }
        outln!(
            "  {:<w$}{}, {}",
            "wrote",
            out.join("result.csv").display(),
            out.join("summary.json").display(),
            w = LABEL_WIDTH
        );
        outln!("  {:<w$}{}", "", written.files.join(", "), w = LABEL_WIDTH);
    }
    warn_if_off_the_trace(summary);
    Ok(())
}

/// A warning on stderr when the car left the EPA tolerance around the trace: the run's
/// figures then describe a different drive than the cycle's.
fn warn_if_off_the_trace(summary: &Summary) {
    let outside_s = summary.trace.epa_violation_s;
    if outside_s > 0.0 {
        errln!(
            "warning: the car was outside the EPA tolerance (±2 mph within ±1 s) of the {} \
             trace for {outside_s:.2} s (rms error {:.3} km/h, max {:.3} km/h); a shorter \
             --step follows it closer, --fmu-log shows the driver's messages",
            summary.cycle,
            summary.trace.rms_error_kmh,
            summary.trace.max_abs_error_kmh
        );
    }
}

/// The output folder of a system file's or SSP archive's run: `--out`, else `out/<file stem>`.
fn system_output_folder(args: &RunArgs, file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or_else(|| "system".to_owned(), |s| s.to_string_lossy().into_owned());
    args.out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(stem))
}

/// Runs `system` over `experiment`: the recording and the wall time of the run, s. A failed
/// run keeps the rows it recorded in `out` (see [`pipeline::keep_rows_of_failed_run`]).
fn run_timed(
    system: crate::cosim::System,
    experiment: &crate::cosim::Experiment,
    out: &Path,
) -> Result<(crate::results::recording::Recording, f64)> {
    let clock = std::time::Instant::now();
    match system.run(experiment) {
        Ok(recording) => Ok((recording, clock.elapsed().as_secs_f64())),
        Err(e) => Err(pipeline::keep_rows_of_failed_run(
            anyhow::Error::new(*e),
            out,
        )),
    }
}

/// `vehsim run car.ssp`: result.csv, and the fuel and distance when the system has the car's
/// powertrain.
fn run_ssp(args: &RunArgs, file: &Path) -> Result<()> {
    let loaded = crate::systems::ssp::load(file, args.fmu_log)?;
    // The SSD gives no output interval: the default of every run.
    let experiment = loaded
        .experiment
        .with_output_interval(car::default_output_interval_s(loaded.experiment.step()))?;
    let out = system_output_folder(args, file);
    let (recording, wall_time_s) = run_timed(loaded.system, &experiment, &out)?;
    let result_csv = pipeline::write_rows_only(&recording, &out, args.csv_units)?;
    if !args.quiet {
        outln!(
            "vehsim run: {} ({} steps of {} s in {wall_time_s:.3} s)",
            file.display(),
            experiment.steps(),
            experiment.step()
        );
        let last = |name: &str| recording.column(name).and_then(|c| c.last().copied());
        if let (Some(fuel), Some(distance)) = (
            last("powertrain.engine.fuelMass"),
            last("powertrain.vehicle.distance"),
        ) {
            outln!("  fuel {fuel:.3} g over {:.4} km", distance / 1000.0);
        }
        outln!("  wrote {}", result_csv.display());
    }
    Ok(())
}

/// `vehsim export-ssp`.
fn export_ssp(args: &ExportSspArgs) -> Result<()> {
    let cycle = Cycle::load(&args.cycle)?;
    let parameters = args
        .params
        .iter()
        .map(|p| car::parse_assignment(p))
        .collect::<Result<Vec<_>>>()?;
    let mut parameters = parameters;
    if let Some(name) = &args.vehicle {
        if std::path::Path::new(name).extension().is_some() {
            bail!(
                "export-ssp --vehicle {name}: takes a library vehicle's name (see `vehsim \
                 vehicles`); a vehicle file would not travel with the archive"
            );
        }
        vehicle::library::vehicle(name).map_err(|e| anyhow::anyhow!("--vehicle: {e}"))?;
        for component in ["driver", "powertrain"] {
            parameters.push((format!("{component}.vehicle.file"), name.clone()));
        }
    }
    crate::systems::ssp::export_car(&args.out, &cycle, args.step, &parameters)?;
    outln!("wrote {}", args.out.display());
    Ok(())
}

/// `vehsim run SYSTEM`: a system file. The car's outputs (summary, figures, report) when it
/// has the car's signals (a cycle source `cycle` and the recorded
/// [`car::SUMMARY_VARIABLES`]), else result.csv alone.
fn run_system(args: &RunArgs, file: &Path) -> Result<()> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
    {
        return run_ssp(args, file);
    }
    let loaded = crate::systems::file::load(file, args.fmu_log)?;
    let out = system_output_folder(args, file);
    let names = loaded.system.recorded_names();
    let (recording, wall_time_s) = run_timed(loaded.system, &loaded.experiment, &out)?;
    let has_car_signals = car::SUMMARY_VARIABLES
        .iter()
        .all(|v| names.iter().any(|n| n == v));
    if let Some((_, cycle)) = loaded
        .cycle
        .as_ref()
        .filter(|(n, _)| n == "cycle" && has_car_signals)
    {
        let stop = loaded.experiment.stop();
        let run = FinishedRun {
            recording: &recording,
            experiment: &loaded.experiment,
            wall_time_s,
            cycle,
            vehicle_file: loaded.vehicle_file.as_deref(),
            parameters: &loaded.parameters,
            stop_s: (stop < cycle.end_s() - loaded.experiment.step()).then_some(stop),
        };
        return write_car_run(args, &run, None, &out);
    }
    let result_csv = pipeline::write_rows_only(&recording, &out, args.csv_units)?;
    if !args.quiet {
        outln!(
            "vehsim run: {} ({} steps of {} s in {wall_time_s:.3} s); wrote {}",
            file.display(),
            loaded.experiment.steps(),
            loaded.experiment.step(),
            result_csv.display()
        );
    }
    Ok(())
}

/// The vehicle of the library or data file, or the built-in reference vehicle.
fn load_vehicle(file: Option<&Path>) -> Result<VehicleData> {
    Ok(match file {
        Some(path) => VehicleData::from_path(path)?,
        None => VehicleData::reference(),
    })
}

/// `vehsim energy`.
pub fn energy(args: &EnergyArgs) -> Result<()> {
    let cycle = Cycle::load(&args.cycle)?;
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let model = backward::compute(&cycle, &vehicle.body)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&cycle.name));
    let files = backward::write_outputs(&model, &out, true)?;
    outln!("{}", model.result);
    let mut written = vec![
        files.json.display().to_string(),
        files.csv.display().to_string(),
    ];
    if let Some(figure) = &files.figure {
        written.push(figure.svg.display().to_string());
        written.push(figure.png.display().to_string());
    }
    outln!("  wrote {}", written.join(", "));
    Ok(())
}

/// `vehsim compare`.
pub fn compare_runs(args: &CompareArgs) -> Result<()> {
    let comparison = compare::compare(&args.dirs, &args.out)?;
    out!("{}", comparison.table);
    for note in &comparison.notes {
        errln!("warning: not in the figure: {note}");
    }
    if let Some(figure) = &comparison.figure {
        outln!("wrote {}, {}", figure.svg.display(), figure.png.display());
    }
    Ok(())
}

/// The numbered menu of bundled cycles, read from the terminal.
fn choose_cycle() -> Result<Cycle> {
    let mut stdout = std::io::stdout();
    writeln!(stdout, "Drive cycles:")?;
    for (i, c) in BUNDLED.iter().enumerate() {
        writeln!(stdout, "  {}) {:<8} {}", i + 1, c.name, c.description)?;
    }
    let stdin = std::io::stdin();
    let mut line = String::new();
    loop {
        write!(stdout, "Choose a cycle [1-{}]: ", BUNDLED.len())?;
        stdout.flush()?;
        line.clear();
        if stdin.lock().read_line(&mut line)? == 0 {
            bail!("no cycle chosen");
        }
        let answer = line.trim();
        let by_number = answer
            .parse::<usize>()
            .ok()
            .and_then(|n| n.checked_sub(1))
            .and_then(|i| BUNDLED.get(i));
        if let Some(c) = by_number {
            return Cycle::bundled(c.name);
        }
        match Cycle::bundled(answer) {
            Ok(c) => return Ok(c),
            Err(e) => writeln!(stdout, "{e:#}")?,
        }
    }
}

/// `vehsim cycles`: one line per bundled cycle.
pub fn cycles_table() -> Result<String> {
    let mut rows = vec![[
        "cycle".to_owned(),
        "duration s".to_owned(),
        "distance km".to_owned(),
        "max km/h".to_owned(),
        "mean km/h".to_owned(),
        "stops".to_owned(),
        "idle".to_owned(),
        "description".to_owned(),
    ]];
    for bundled in &BUNDLED {
        let s = Cycle::bundled(bundled.name)?.statistics();
        rows.push([
            bundled.name.to_owned(),
            format!("{:.0}", s.duration_s),
            format!("{:.3}", s.distance_m / 1000.0),
            format!("{:.2}", s.max_speed_mps * 3.6),
            format!("{:.2}", s.mean_speed_mps * 3.6),
            s.stops.to_string(),
            format!("{:.1} %", s.idle_fraction * 100.0),
            bundled.description.to_owned(),
        ]);
    }
    Ok(aligned(
        &rows,
        &[false, true, true, true, true, true, true, false],
    ))
}

/// `vehsim vehicles`: the reference vehicle and the library.
pub fn vehicles_table() -> Result<String> {
    let mut rows = vec![[
        "name".to_owned(),
        "mass kg".to_owned(),
        "power kW".to_owned(),
        "road load 50 km/h N".to_owned(),
        "100 km/h N".to_owned(),
        "label mpg city/hwy".to_owned(),
        "vehicle".to_owned(),
    ]];
    for car in crate::api::vehicles()? {
        let published = match (car.label_city_mpg, car.label_highway_mpg) {
            (Some(city), Some(highway)) => format!("{city:.0}/{highway:.0}"),
            _ => "-".to_owned(),
        };
        rows.push([
            car.name,
            format!("{:.0}", car.mass_kg),
            format!("{:.1}", car.rated_power_w / 1000.0),
            format!("{:.0}", car.road_load_50_km_h_n),
            format!("{:.0}", car.road_load_100_km_h_n),
            published,
            car.description,
        ]);
    }
    Ok(aligned(
        &rows,
        &[false, true, true, true, true, true, false],
    ))
}

/// `vehsim info`: the model and its variables.
pub fn info(fmu: &str) -> Result<String> {
    let path = Path::new(fmu);
    let loaded = if path.exists() {
        Fmu::open(path).with_context(|| format!("cannot load FMU {}", path.display()))?
    } else {
        let embedded = embedded_archive(fmu)?;
        Fmu::from_archive_bytes(&format!("{fmu}.fmu"), embedded)
            .with_context(|| format!("cannot load the embedded {fmu}.fmu"))?
    };
    let identifier = loaded
        .description()
        .co_simulation
        .as_ref()
        .map_or("", |cs| cs.model_identifier.as_str());
    let names = entry_names(path, fmu)?;
    let platforms = fmi::binary_platforms(names.iter().map(String::as_str), identifier);
    let host = fmi::host_platform().unwrap_or("none");
    Ok(describe(
        loaded.description(),
        &format!("{} (this host loads {host})", platforms.join(", ")),
    ))
}

/// The file names of the FMU `info` shows, `/`-separated: an archive's entries, or a folder's
/// files below `binaries/`.
fn entry_names(path: &Path, fmu: &str) -> Result<Vec<String>> {
    if path.is_dir() {
        let mut names = Vec::new();
        let folders = std::fs::read_dir(path.join("binaries"))
            .into_iter()
            .flatten();
        for folder in folders.flatten() {
            let files = std::fs::read_dir(folder.path()).into_iter().flatten();
            for file in files.flatten() {
                names.push(format!(
                    "binaries/{}/{}",
                    folder.file_name().to_string_lossy(),
                    file.file_name().to_string_lossy()
                ));
            }
        }
        return Ok(names);
    }
    let listed = |archive: zip::result::ZipResult<Vec<String>>| {
        archive.with_context(|| format!("cannot list the entries of {fmu}"))
    };
    if path.exists() {
        let file = std::fs::File::open(path).with_context(|| path.display().to_string())?;
        return listed(
            zip::ZipArchive::new(file).map(|a| a.file_names().map(str::to_owned).collect()),
        );
    }
    listed(
        zip::ZipArchive::new(std::io::Cursor::new(embedded_archive(fmu)?))
            .map(|a| a.file_names().map(str::to_owned).collect()),
    )
}

/// The embedded FMU named `name` (`powertrain`, `driver` or `cycle`), or an error naming them.
fn embedded_archive(name: &str) -> Result<&'static [u8]> {
    crate::systems::ssp::embedded_fmu(name).with_context(|| {
        format!(
            "no FMU at `{name}`{} (give a .fmu file or folder, or the name of an embedded one: \
             {})",
            crate::util::names::did_you_mean(name, crate::systems::ssp::EMBEDDED_FMUS),
            crate::systems::ssp::EMBEDDED_FMUS.join(", ")
        )
    })
}

fn describe(d: &ModelDescription, platforms: &str) -> String {
    use crate::util::printable::printable;
    let mut out = String::new();
    let mut line = |label: &str, value: String| {
        out.push_str(&format!("{label:<20}{}\n", printable(&value)));
    };
    line("model", d.model_name.clone());
    if let Some(description) = &d.description {
        line("description", description.clone());
    }
    line("FMI version", d.fmi_version.clone());
    line("GUID", d.guid.clone());
    match &d.co_simulation {
        Some(cs) => line(
            "co-simulation",
            format!("modelIdentifier {}", cs.model_identifier),
        ),
        None => line("co-simulation", "not supported".to_owned()),
    }
    line("platforms", platforms.to_owned());
    if let Some(e) = &d.default_experiment {
        let show = |v: Option<f64>, unit: &str| v.map_or("-".to_owned(), |v| format!("{v}{unit}"));
        line(
            "default experiment",
            format!(
                "start {}, stop {}, step {}, tolerance {}",
                show(e.start_time, " s"),
                show(e.stop_time, " s"),
                show(e.step_size, " s"),
                show(e.tolerance, "")
            ),
        );
    }
    line("variables", d.variables.len().to_string());
    let mut rows = vec![
        [
            "vr",
            "name",
            "causality",
            "variability",
            "type",
            "unit",
            "start",
        ]
        .map(str::to_owned),
    ];
    for v in &d.variables {
        let ours = variable_of(v);
        rows.push([
            v.value_reference.to_string(),
            printable(&v.name).into_owned(),
            ours.causality.to_string(),
            ours.variability.to_string(),
            ours.ty.to_string(),
            printable(&ours.unit.clone().unwrap_or_default()).into_owned(),
            printable(&ours.start.map(|s| s.to_string()).unwrap_or_default()).into_owned(),
        ]);
    }
    out.push('\n');
    out.push_str(&aligned(
        &rows,
        &[true, false, false, false, false, false, false],
    ));
    out
}

/// Rows as columns padded to their widest cell (right-aligned where `right[k]`).
fn aligned<const N: usize>(rows: &[[String; N]], right: &[bool; N]) -> String {
    let mut widths = [0; N];
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for row in rows {
        let mut cells = Vec::with_capacity(N);
        for k in 0..N {
            let pad = widths[k] - row[k].chars().count();
            let cell = if right[k] {
                format!("{}{}", " ".repeat(pad), row[k])
            } else if k + 1 < N {
                format!("{}{}", row[k], " ".repeat(pad))
            } else {
                row[k].clone()
            };
            cells.push(cell);
        }
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn run_arguments_parse() {
        let cli = Cli::try_parse_from([
            "vehsim",
            "run",
            "--cycle",
            "hwfet",
            "--step",
            "-0.01",
            "--param",
            "powertrain.vehicle.mass=1600",
            "--param",
            "driver.driver.kp=8",
            "--record",
            "powertrain.engine.speed,driver.driver.brakePedal",
        ])
        .unwrap();
        let Command::Run(args) = cli.command else {
            panic!("not run")
        };
        assert_eq!(args.step, -0.01);
        assert_eq!(args.params.len(), 2);
        assert_eq!(
            args.record.unwrap(),
            ["powertrain.engine.speed", "driver.driver.brakePedal"]
        );
    }

    #[test]
    fn result_commands_parse() {
        let cli =
            Cli::try_parse_from(["vehsim", "energy", "--cycle", "udds", "--out", "o"]).unwrap();
        let Command::Energy(args) = cli.command else {
            panic!("not energy")
        };
        assert_eq!(
            (args.cycle.as_str(), args.out),
            ("udds", Some(PathBuf::from("o")))
        );
        let cli = Cli::try_parse_from(["vehsim", "compare", "a", "b"]).unwrap();
        let Command::Compare(args) = cli.command else {
            panic!("not compare")
        };
        assert_eq!(args.dirs, [PathBuf::from("a"), PathBuf::from("b")]);
        assert_eq!(args.out, PathBuf::from("out/compare"));
        assert!(
            Cli::try_parse_from(["vehsim", "compare"]).is_err(),
            "needs a folder"
        );
        let cli = Cli::try_parse_from(["vehsim", "run", "--cycle", "udds", "--no-plots"]).unwrap();
        let Command::Run(args) = cli.command else {
            panic!("not run")
        };
        assert!(args.no_plots);
    }

    #[test]
    fn the_cycles_table_lists_every_bundled_cycle_aligned() {
        let table = cycles_table().unwrap();
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 1 + BUNDLED.len());
        assert!(lines[1].starts_with("udds"), "{table}");
        assert!(
            lines[1].contains("1369") && lines[1].contains("11.990"),
            "{table}"
        );
        assert!(
            lines[1].contains("91.25") && lines[1].contains("31.53"),
            "{table}"
        );
        // The distance column ends at the same place on every line.
        let end = lines[0].find("distance km").unwrap() + "distance km".len();
        for l in &lines[1..] {
            assert!(l[..end].ends_with(|c: char| c.is_ascii_digit()), "{l}");
        }
    }
}
