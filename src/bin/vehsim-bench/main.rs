//! `cargo run --release --bin vehsim-bench`: how fast the co-simulation of the car runs, in one
//! invocation, each figure beside its baseline measured in the same invocation:
//!
//! - the wall time of each bundled cycle at 0.01 s with both FMUs, and the real-time factor;
//! - the master's own cost per step, measured with trivial FMUs (`trivial.c`, compiled here with
//!   the system C compiler, exchanging exactly the variables of the real FMUs) against the FMUs'
//!   cost, recording at the default output interval (0.1 s, as `vehsim run`), every step, and
//!   the summary's columns only;
//! - peak memory (the process's resident high-water mark);
//! - the time fmpy takes to drive the same two FMUs with the same step in a Python loop
//!   (`tests/fmpy/cosim_loop.py`, with the repository's `.venv`), and the ratio;
//! - the time to write result.csv after a run at the default output interval;
//! - runs per second on UDDS with 1 and 2 worker threads (as `vehsim sweep` runs them: one FMU
//!   instance set per worker, reset between runs, beside new instances per run) and the
//!   scaling.
//!
//! - accuracy against cost for communication steps of 0.01 to 0.2 s on UDDS, HWFET, US06 and
//!   WLTC 3b, each with one solver step per communication step
//!   ([`car::coarse_step_parameters`]): fuel and distance against a converged reference
//!   (0.00125 s), seconds outside the EPA tolerance, CPU ms per run;
//! - FASTSim 3.1 (`fastsim_udds.py`, with the repository's `.venv`) on UDDS with its bundled
//!   2012 Ford Fusion set to the reference car's figures, timed in its own process with the
//!   import excluded: vehsim's UDDS time at the fast setting against FASTSim's per run, and
//!   `vehsim sweep`'s runs per second on two workers at the fast setting against FASTSim's in
//!   one process.
//!
//! Options: `--repeat N` (runs per timing, the fastest is kept; default 3), `--no-fmpy`,
//! `--throughput-runs N` (runs per worker in each throughput measurement; default 8; the
//! fastest of `--repeat` measurements is kept).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use vehsim::car::{self, BUILT_FMU_DIR, CarFmus, CarSetup, FmuSource};
use vehsim::cycles::{BUNDLED, Cycle};
use vehsim::sweep;

const TRIVIAL_FMU_SOURCE: &str = include_str!("trivial.c");
const FASTSIM_SCRIPT: &str = include_str!("fastsim_udds.py");
const POWERTRAIN_DESCRIPTION: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/modelDescription/powertrain.xml"
));
const DRIVER_DESCRIPTION: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/modelDescription/driver.xml"
));
const REPO_ROOT: &str = env!("CARGO_MANIFEST_DIR");

const USAGE: &str = "usage: vehsim-bench [--repeat N] [--throughput-runs N] [--no-fmpy] [--no-fastsim] [--no-accuracy]";

struct Options {
    repeat: usize,
    fmpy: bool,
    fastsim: bool,
    accuracy: bool,
    throughput_runs: usize,
}

fn options() -> Result<Options> {
    let mut options = Options {
        repeat: 3,
        fmpy: true,
        fastsim: true,
        accuracy: true,
        throughput_runs: 8,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut count = |name: &str| -> Result<usize> {
            let value = args
                .next()
                .with_context(|| format!("{name} needs a number"))?;
            match value.parse::<usize>() {
                Ok(n) if n >= 1 => Ok(n),
                _ => bail!("{name} `{value}`: expected a whole number ≥ 1"),
            }
        };
        match arg.as_str() {
            "--repeat" => options.repeat = count("--repeat")?,
            "--throughput-runs" => options.throughput_runs = count("--throughput-runs")?,
            "--no-fmpy" => options.fmpy = false,
            "--no-fastsim" => options.fastsim = false,
            "--no-accuracy" => options.accuracy = false,
            "--bench" => {} // passed by `cargo bench`
            "--help" | "-h" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => bail!("unknown argument `{other}` ({USAGE})"),
        }
    }
    Ok(options)
}

#[repr(C)]
struct Timespec {
    seconds: i64,
    nanoseconds: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
}

/// CPU time of the calling thread, s: on a shared machine it shows the cost of a run
/// whatever the load, where the wall time also counts the time the thread waited for a core.
fn thread_cpu_s() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut time = Timespec {
        seconds: 0,
        nanoseconds: 0,
    };
    // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux) into `time`.
    let status = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut time) };
    if status != 0 {
        return f64::NAN;
    }
    time.seconds as f64 + time.nanoseconds as f64 * 1e-9
}

/// The fastest of `repeat` runs of `setup`.
#[derive(Clone, Copy)]
struct Timing {
    /// Wall time of initialization and stepping, s.
    wall_s: f64,
    /// CPU time of the whole run (instantiation, initialization, stepping), s.
    cpu_s: f64,
}

fn fastest(fmus: &CarFmus, setup: &CarSetup, repeat: usize) -> Result<Timing> {
    let mut best = Timing {
        wall_s: f64::INFINITY,
        cpu_s: f64::INFINITY,
    };
    for _ in 0..repeat {
        let cpu = thread_cpu_s();
        let wall = car::run(fmus, setup)?.wall_time_s;
        best.cpu_s = best.cpu_s.min(thread_cpu_s() - cpu);
        best.wall_s = best.wall_s.min(wall);
    }
    Ok(best)
}

/// The resident-set high-water mark of this process, MiB (`VmHWM`, what getrusage reports as
/// ru_maxrss).
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Two trivial FMUs with the real FMUs' model descriptions, in `dir`.
fn trivial_fmus(dir: &Path) -> Result<FmuSource> {
    let source = dir.join("trivial.c");
    std::fs::write(&source, TRIVIAL_FMU_SOURCE)?;
    let mut folders = Vec::new();
    for (id, description) in [
        ("powertrain", POWERTRAIN_DESCRIPTION),
        ("driver", DRIVER_DESCRIPTION),
    ] {
        let folder = dir.join(id);
        let binaries = folder.join("binaries/linux64");
        std::fs::create_dir_all(&binaries)?;
        std::fs::write(folder.join("modelDescription.xml"), description)?;
        let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
        let output = Command::new(&compiler)
            .args(["-O2", "-shared", "-fPIC", "-o"])
            .arg(binaries.join(format!("{id}.so")))
            .arg(&source)
            .output()
            .with_context(|| format!("cannot run the C compiler `{compiler}`"))?;
        if !output.status.success() {
            bail!(
                "compiling the trivial FMU failed: {}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        folders.push(folder);
    }
    Ok(FmuSource {
        directory: None,
        powertrain: Some(folders[0].clone()),
        driver: Some(folders[1].clone()),
    })
}

/// What fmpy's loop reports.
struct Fmpy {
    loop_wall_s: f64,
    loop_cpu_s: f64,
    fuel_mass_g: f64,
}

fn fmpy(cycle: &str) -> Result<Fmpy> {
    let python = Path::new(REPO_ROOT).join(".venv/bin/python");
    if !python.is_file() {
        bail!(
            "no {} (make it with scripts/setup_venv.sh, or pass --no-fmpy)",
            python.display()
        );
    }
    let fmu_dir = PathBuf::from(BUILT_FMU_DIR);
    let output = Command::new(&python)
        .arg(Path::new(REPO_ROOT).join("tests/fmpy/cosim_loop.py"))
        .arg(cycle)
        .arg(fmu_dir.join("powertrain.fmu"))
        .arg(fmu_dir.join("driver.fmu"))
        .output()
        .context("cannot run the fmpy loop")?;
    if !output.status.success() {
        bail!(
            "the fmpy loop failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let report: serde_json::Value =
        serde_json::from_slice(&output.stdout).context("the fmpy loop printed no JSON line")?;
    let number = |key: &str| {
        report[key]
            .as_f64()
            .with_context(|| format!("the fmpy loop's report has no `{key}`"))
    };
    Ok(Fmpy {
        loop_wall_s: number("loop_wall_s")?,
        loop_cpu_s: number("loop_cpu_s")?,
        fuel_mass_g: number("fuel_mass_g")?,
    })
}

/// Runs per second of `runs` UDDS runs on `threads` workers, the instances made as
/// `instancing` says.
fn throughput(
    fmus: &CarFmus,
    udds: &Cycle,
    threads: usize,
    runs: usize,
    instancing: sweep::Instancing,
    step_s: f64,
) -> Result<f64> {
    let setups: Vec<CarSetup> = (0..runs * threads)
        .map(|_| coarse_setup(udds, step_s))
        .collect();
    let clock = Instant::now();
    sweep::run_all_with(fmus, &setups, threads, instancing, &|_| {})?;
    Ok(setups.len() as f64 / clock.elapsed().as_secs_f64())
}

/// The cycles and communication steps of the accuracy table.
const ACCURACY_CYCLES: [&str; 4] = ["udds", "hwfet", "us06", "wltc3b"];
const ACCURACY_STEPS_S: [f64; 5] = [0.01, 0.02, 0.05, 0.1, 0.2];
/// The converged reference's step, s (an eighth of the default).
const REFERENCE_STEP_S: f64 = 0.00125;

/// A run as `vehsim sweep` makes it (the summary's columns only) at `step_s`, with one solver
/// step per communication step above the default.
fn coarse_setup(cycle: &Cycle, step_s: f64) -> CarSetup {
    let variation = sweep::Variation {
        cycle: cycle.name.clone(),
        parameters: Vec::new(),
    };
    sweep::setup(&variation, cycle.clone(), step_s)
}

/// One row of the accuracy table.
struct Accuracy {
    outcome: sweep::Outcome,
    timing: Timing,
}

fn accuracy(fmus: &CarFmus, cycle: &Cycle, step_s: f64, repeat: usize) -> Result<Accuracy> {
    let setup = coarse_setup(cycle, step_s);
    let outcome = sweep::run_one(fmus, &setup, &car::Instances::new())?;
    let timing = fastest(fmus, &setup, repeat)?;
    Ok(Accuracy { outcome, timing })
}

/// Prints the accuracy-against-cost table; returns the UDDS CPU time at the fast setting.
fn accuracy_table(fmus: &CarFmus, repeat: usize) -> Result<Option<Timing>> {
    println!(
        "\naccuracy against cost: one solver step per communication step above 0.01 s \
         (powertrain.solver.step = the step; automatic solver.method and driver.speedControl), \
         the summary's columns; errors against the run at {REFERENCE_STEP_S} s"
    );
    println!(
        "  {:<8}{:>8}{:>11}{:>12}{:>12}{:>13}{:>11}{:>10}{:>10}",
        "cycle",
        "step s",
        "fuel g",
        "fuel err %",
        "dist err %",
        "outside EPA",
        "rms km/h",
        "CPU ms",
        "speed-up"
    );
    let mut fast_udds = None;
    for name in ACCURACY_CYCLES {
        let cycle = Cycle::bundled(name)?;
        let reference = accuracy(fmus, &cycle, REFERENCE_STEP_S, 1)?;
        let mut rows = vec![(REFERENCE_STEP_S, reference)];
        for step_s in ACCURACY_STEPS_S {
            rows.push((step_s, accuracy(fmus, &cycle, step_s, repeat)?));
        }
        let reference = &rows[0].1.outcome;
        let default_cpu = rows[1].1.timing.cpu_s;
        for (step_s, row) in &rows {
            let o = &row.outcome;
            println!(
                "  {:<8}{:>8}{:>11.2}{:>+12.3}{:>+12.3}{:>13.1}{:>11.3}{:>10.1}{:>10.1}",
                name,
                step_s,
                o.fuel_mass_g,
                (o.fuel_mass_g / reference.fuel_mass_g - 1.0) * 100.0,
                (o.distance_km / reference.distance_km - 1.0) * 100.0,
                o.epa_violation_s,
                o.rms_error_kmh,
                row.timing.cpu_s * 1e3,
                default_cpu / row.timing.cpu_s
            );
            if name == "udds" && *step_s == car::FAST_STEP_S {
                fast_udds = Some(row.timing);
            }
        }
    }
    Ok(fast_udds)
}

/// What the FASTSim script reports.
struct Fastsim {
    fastest_run_s: f64,
    fastest_run_cpu_s: f64,
    runs_per_s: f64,
    runs: usize,
    fuel_energy_mj: f64,
    distance_km: f64,
}

fn fastsim(dir: &Path, runs: usize) -> Result<Fastsim> {
    let python = Path::new(REPO_ROOT).join(".venv/bin/python");
    if !python.is_file() {
        bail!(
            "no {} (make it with scripts/setup_venv.sh, or pass --no-fastsim)",
            python.display()
        );
    }
    let script = dir.join("fastsim_udds.py");
    std::fs::write(&script, FASTSIM_SCRIPT)?;
    let output = Command::new(&python)
        .arg(&script)
        .arg(runs.to_string())
        .output()
        .context("cannot run the FASTSim script")?;
    if !output.status.success() {
        bail!(
            "the FASTSim script failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let report: serde_json::Value = serde_json::from_slice(&output.stdout)
        .context("the FASTSim script printed no JSON line")?;
    let number = |key: &str| {
        report[key]
            .as_f64()
            .with_context(|| format!("the FASTSim script's report has no `{key}`"))
    };
    Ok(Fastsim {
        fastest_run_s: number("fastest_run_s")?,
        fastest_run_cpu_s: number("fastest_run_cpu_s")?,
        runs_per_s: number("runs_per_s")?,
        runs: number("runs")? as usize,
        fuel_energy_mj: number("fuel_energy_mj")?,
        distance_km: number("distance_km")?,
    })
}

fn main() -> Result<()> {
    let options = options()?;
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".to_owned());
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("vehsim-bench");
    println!(
        "  machine: {cpu}, {} cores; load average before: {}",
        sweep::default_threads(),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "  timings are the fastest of {} runs; wall: initialization + stepping; CPU: the \
         thread's CPU time of the whole run (instantiation included)",
        options.repeat
    );

    let clock = Instant::now();
    let fmus = CarFmus::load(&FmuSource::default())?;
    let load_s = clock.elapsed().as_secs_f64();
    println!(
        "\nloading the embedded FMUs (unzip + dlopen, once per process): {:.1} ms",
        load_s * 1e3
    );

    let mut instantiation_s = f64::INFINITY;
    for _ in 0..options.repeat {
        let clock = Instant::now();
        drop(car::build(&fmus, &CarSetup::new(Cycle::bundled("udds")?))?);
        instantiation_s = instantiation_s.min(clock.elapsed().as_secs_f64());
    }
    // The same with the instances of the last build reset (fmi2Reset) instead of made anew.
    let instances = car::Instances::new();
    let mut reuse_s = f64::INFINITY;
    for _ in 0..options.repeat + 1 {
        let clock = Instant::now();
        drop(car::build_reusing(
            &fmus,
            &CarSetup::new(Cycle::bundled("udds")?),
            &instances,
        )?);
        reuse_s = reuse_s.min(clock.elapsed().as_secs_f64());
    }
    println!(
        "building the car system (instantiating both FMUs, resolving the connections, once per \
         run): {:.2} ms; with the last run's instances reset instead (as a sweep worker): {:.2} ms",
        instantiation_s * 1e3,
        reuse_s * 1e3
    );

    println!(
        "\nfull co-simulation, driver.fmu + powertrain.fmu, step 0.01 s, default recording (as \
         vehsim run: the default columns every {} s)",
        car::DEFAULT_OUTPUT_INTERVAL_S
    );
    println!(
        "  {:<8}{:>9}{:>10}{:>10}{:>14}{:>13}{:>13}",
        "cycle", "steps", "wall ms", "CPU ms", "CPU ns/step", "real-time x", "(CPU) x"
    );
    // One run first, not counted: the first run of a process also pays for first touching
    // its memory.
    car::run(&fmus, &CarSetup::new(Cycle::bundled("udds")?))?;
    let mut udds_time = None;
    for bundled in &BUNDLED {
        let cycle = Cycle::bundled(bundled.name)?;
        let setup = CarSetup::new(cycle);
        let experiment = setup.experiment()?;
        let timing = fastest(&fmus, &setup, options.repeat)?;
        if bundled.name == "udds" {
            udds_time = Some(timing);
        }
        let simulated = experiment.stop() - experiment.start();
        println!(
            "  {:<8}{:>9}{:>10.1}{:>10.1}{:>14.0}{:>13.0}{:>13.0}",
            bundled.name,
            experiment.steps(),
            timing.wall_s * 1e3,
            timing.cpu_s * 1e3,
            timing.cpu_s / experiment.steps() as f64 * 1e9,
            simulated / timing.wall_s,
            simulated / timing.cpu_s
        );
    }
    let peak_single = peak_memory_mib();

    let udds = Cycle::bundled("udds")?;
    let udds_time = match udds_time {
        Some(t) => t,
        None => fastest(&fmus, &CarSetup::new(udds.clone()), options.repeat)?,
    };
    let steps = CarSetup::new(udds.clone()).experiment()?.steps() as f64;
    let mut summary_only = CarSetup::new(udds.clone());
    summary_only.record = Some(Vec::new());
    let mut every_step = CarSetup::new(udds.clone());
    every_step.output_interval_s = Some(every_step.step_s);
    let mut summary_every_step = summary_only.clone();
    summary_every_step.output_interval_s = Some(summary_every_step.step_s);
    let real_summary_only = fastest(&fmus, &summary_only, options.repeat)?;
    let real_every_step = fastest(&fmus, &every_step, options.repeat)?;
    let real_summary_every_step = fastest(&fmus, &summary_every_step, options.repeat)?;

    let scratch = tempfile::tempdir()?;
    let trivial = CarFmus::load(&trivial_fmus(scratch.path())?)?;
    let trivial_default = fastest(&trivial, &CarSetup::new(udds.clone()), options.repeat)?;
    let trivial_summary_only = fastest(&trivial, &summary_only, options.repeat)?;
    let trivial_every_step = fastest(&trivial, &every_step, options.repeat)?;
    let per_step = |s: f64| s / steps * 1e9;
    println!("\nthe master's own cost, UDDS ({steps} steps), CPU ns per step");
    println!(
        "  {:<52}{:>10}{:>12}{:>10}",
        "", "real FMUs", "trivial", "master %"
    );
    for (label, real, trivial) in [
        (
            "recording the default columns every 0.1 s (default)",
            udds_time,
            trivial_default,
        ),
        (
            "recording the default columns every step",
            real_every_step,
            trivial_every_step,
        ),
        (
            "recording the summary's 4 columns every 0.1 s",
            real_summary_only,
            trivial_summary_only,
        ),
    ] {
        println!(
            "  {:<52}{:>10.0}{:>12.0}{:>9.1}%",
            label,
            per_step(real.cpu_s),
            per_step(trivial.cpu_s),
            trivial.cpu_s / real.cpu_s * 100.0
        );
    }
    println!(
        "  recording the default columns costs {:.1} % of the run every 0.1 s (against the \
         summary's 4 columns every 0.1 s), {:.1} % every step (against the 4 columns every step)",
        (udds_time.cpu_s - real_summary_only.cpu_s) / udds_time.cpu_s * 100.0,
        (real_every_step.cpu_s - real_summary_every_step.cpu_s) / real_every_step.cpu_s * 100.0
    );

    // What a user also waits for after the run: result.csv.
    let recorded = car::run(&fmus, &CarSetup::new(udds.clone()))?.recording;
    let result_csv = scratch.path().join("result.csv");
    let mut write_s = f64::INFINITY;
    for _ in 0..options.repeat {
        let cpu = thread_cpu_s();
        recorded.write_csv(&result_csv)?;
        write_s = write_s.min(thread_cpu_s() - cpu);
    }
    println!(
        "  writing result.csv after the run (default columns every 0.1 s, {} rows, {:.1} MB): \
         {:.1} ms CPU, {:.1} % of the run's",
        recorded.len(),
        std::fs::metadata(&result_csv).map_or(0.0, |m| m.len() as f64 / 1e6),
        write_s * 1e3,
        write_s / udds_time.cpu_s * 100.0
    );

    println!(
        "\nfmpy driving the same FMUs, UDDS, step 0.01 s (the Python loop of \
         tests/fmpy/cosim_loop.py, stepping only)"
    );
    if options.fmpy {
        match fmpy("udds") {
            Ok(f) => {
                let ours = car::run(&fmus, &summary_only)?;
                let fuel = ours
                    .recording
                    .require("powertrain.engine.fuelMass")?
                    .last()
                    .copied()
                    .unwrap_or(f64::NAN);
                println!(
                    "  fmpy loop {:.0} ms wall, {:.0} ms CPU",
                    f.loop_wall_s * 1e3,
                    f.loop_cpu_s * 1e3
                );
                for (label, ours) in [
                    ("vehsim, default recording", udds_time),
                    ("vehsim, summary columns", real_summary_only),
                ] {
                    println!(
                        "  {label:<27}{:>7.1} ms wall, {:>6.1} ms CPU: {:.0} x faster (wall), \
                         {:.0} x (CPU)",
                        ours.wall_s * 1e3,
                        ours.cpu_s * 1e3,
                        f.loop_wall_s / ours.wall_s,
                        f.loop_cpu_s / ours.cpu_s
                    );
                }
                println!(
                    "  fuel {} g (fmpy), {} g (vehsim){}",
                    f.fuel_mass_g,
                    fuel,
                    if f.fuel_mass_g == fuel {
                        ": bit-identical"
                    } else {
                        ""
                    }
                );
            }
            Err(e) => println!("  skipped: {e:#}"),
        }
    } else {
        println!("  skipped (--no-fmpy)");
    }

    println!(
        "\nthroughput, UDDS, summary columns only, {} runs per worker, the best of {} \
         measurements (as vehsim sweep runs: one FMU instance set per worker, reset between runs; \
         beside it new instances per run)",
        options.throughput_runs, options.repeat
    );
    let runs = options.throughput_runs;
    // The best of `repeat` measurements, as for the single runs: a short measurement on a
    // shared machine is easily slowed by other work.
    let best = |threads: usize, instancing: sweep::Instancing, step_s: f64, runs: usize| {
        let mut best = 0.0_f64;
        for _ in 0..options.repeat {
            best = best.max(throughput(&fmus, &udds, threads, runs, instancing, step_s)?);
        }
        anyhow::Ok(best)
    };
    let default_step = car::DEFAULT_STEP_S;
    let one = best(1, sweep::Instancing::PerWorker, default_step, runs)?;
    let one_fresh = best(1, sweep::Instancing::PerRun, default_step, runs)?;
    let two = best(2, sweep::Instancing::PerWorker, default_step, runs)?;
    let two_fresh = best(2, sweep::Instancing::PerRun, default_step, runs)?;
    println!("  1 worker  {one:>7.2} runs/s ({one_fresh:.2} with new instances per run)");
    println!(
        "  2 workers {two:>7.2} runs/s ({two_fresh:.2} with new instances per run): scaling \
         {:.2} x",
        two / one
    );

    // Steps of 0.1 s: the fast setting.
    let fast_runs = runs * 5;
    let one_fast = best(1, sweep::Instancing::PerWorker, car::FAST_STEP_S, fast_runs)?;
    let two_fast = best(2, sweep::Instancing::PerWorker, car::FAST_STEP_S, fast_runs)?;
    println!(
        "  at the fast setting (step {} s, {fast_runs} runs per worker): 1 worker {one_fast:.1} \
         runs/s, 2 workers {two_fast:.1} runs/s",
        car::FAST_STEP_S
    );

    let fast_udds = if options.accuracy {
        accuracy_table(&fmus, options.repeat)?
    } else {
        println!("\naccuracy against cost: skipped (--no-accuracy)");
        None
    };
    let fast_udds = match fast_udds {
        Some(t) => t,
        None => fastest(
            &fmus,
            &coarse_setup(&udds, car::FAST_STEP_S),
            options.repeat,
        )?,
    };

    println!(
        "\nFASTSim 3.1, its 2012 Ford Fusion as the reference car (1500 kg, Cd 0.33, 2.0 m2, Cr \
         0.015, r 0.35 m, 95 kW, driveline 0.891), UDDS at 1 Hz, in one Python process, import \
         and vehicle loading excluded"
    );
    if options.fastsim {
        match fastsim(scratch.path(), 50) {
            Ok(f) => {
                println!(
                    "  {} runs: fastest {:.2} ms wall, {:.2} ms CPU; {:.1} runs/s; fuel {:.2} MJ, \
                     {:.3} km",
                    f.runs,
                    f.fastest_run_s * 1e3,
                    f.fastest_run_cpu_s * 1e3,
                    f.runs_per_s,
                    f.fuel_energy_mj,
                    f.distance_km
                );
                println!(
                    "  vehsim UDDS at {} s: {:.2} ms wall, {:.2} ms CPU: {:.2} x FASTSim's run \
                     (wall), {:.2} x (CPU)",
                    car::FAST_STEP_S,
                    fast_udds.wall_s * 1e3,
                    fast_udds.cpu_s * 1e3,
                    fast_udds.wall_s / f.fastest_run_s,
                    fast_udds.cpu_s / f.fastest_run_cpu_s
                );
                println!(
                    "  vehsim sweep, 2 workers at {} s: {two_fast:.1} runs/s, {:.2} x FASTSim's \
                     {:.1} runs/s in one process; at the default 0.01 s {two:.1} runs/s, {:.2} x",
                    car::FAST_STEP_S,
                    two_fast / f.runs_per_s,
                    f.runs_per_s,
                    two / f.runs_per_s
                );
            }
            Err(e) => println!("  skipped: {e:#}"),
        }
    } else {
        println!("  skipped (--no-fastsim)");
    }

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "\npeak memory: {} MiB after the single runs, {} MiB at the end; load average after: {}",
        peak_single.map_or("?".to_owned(), |m| format!("{m:.1}")),
        peak_memory_mib().map_or("?".to_owned(), |m| format!("{m:.1}")),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    Ok(())
}
