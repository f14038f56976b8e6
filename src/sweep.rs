//! Batch runs: a grid or a list of parameter variations, each run over one or more cycles, on
//! every core. Each worker thread takes the next variation from an atomic counter and runs the
//! car with its own FMU instances, one set per worker, reset (fmi2Reset) between its runs (the
//! unpacked FMUs are shared); the table of summaries keeps the order of the variations whatever
//! order they finish in.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::analysis::{RunInfo, Summary};
use crate::cosim::car::{self, CarFmus, CarSetup, DEFAULT_STEP_S, FmuSource, Instances};
use crate::cycle::Cycle;

/// One run of a sweep: a cycle and the parameters set on it (`component.variable`, value).
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    pub cycle: String,
    pub parameters: Vec<(String, String)>,
}

/// `NAME=V1,V2,...` of `--grid`: the parameter and its values.
pub fn parse_grid_axis(text: &str) -> Result<(String, Vec<String>)> {
    let Some((name, values)) = text.split_once('=') else {
        bail!("bad --grid `{text}`: expected component.variable=value,value,...");
    };
    let name = name.trim();
    if !name.contains('.') || name.starts_with('.') || name.ends_with('.') {
        bail!("bad --grid `{text}`: `{name}` is not a component.variable name");
    }
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_owned()).collect();
    if values.iter().any(String::is_empty) {
        bail!("bad --grid `{text}`: an empty value in the list");
    }
    Ok((name.to_owned(), values))
}

/// Every combination of the grid's values (the last axis varying fastest), for each cycle (the
/// cycle varying slowest).
pub fn grid(axes: &[(String, Vec<String>)], cycles: &[String]) -> Result<Vec<Variation>> {
    for (i, (name, _)) in axes.iter().enumerate() {
        if axes[..i].iter().any(|(other, _)| other == name) {
            bail!("--grid: `{name}` is given twice");
        }
    }
    let mut combinations: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (name, values) in axes {
        combinations = combinations
            .into_iter()
            .flat_map(|prefix| {
                values.iter().map(move |value| {
                    let mut next = prefix.clone();
                    next.push((name.clone(), value.clone()));
                    next
                })
            })
            .collect();
    }
    Ok(cycles
        .iter()
        .flat_map(|cycle| {
            combinations.iter().map(|parameters| Variation {
                cycle: cycle.clone(),
                parameters: parameters.clone(),
            })
        })
        .collect())
}

/// A CSV list of variations: a header of `component.variable` names (and optionally `cycle`),
/// one variation per row. Without a `cycle` column every row runs over each of `cycles`.
pub fn list(path: &Path, cycles: &[String]) -> Result<Vec<Variation>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("{}: empty file", path.display());
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let cycle_column = names.iter().position(|n| *n == "cycle");
    for (k, name) in names.iter().enumerate() {
        if Some(k) != cycle_column && !name.contains('.') {
            bail!(
                "{}:1: column `{name}` is neither `cycle` nor a component.variable name",
                path.display()
            );
        }
        if names[..k].contains(name) {
            bail!("{}:1: column `{name}` is given twice", path.display());
        }
    }
    let mut variations = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            bail!(
                "{}:{}: {} fields, the header has {}",
                path.display(),
                i + 1,
                fields.len(),
                names.len()
            );
        }
        let parameters: Vec<(String, String)> = names
            .iter()
            .zip(&fields)
            .enumerate()
            .filter(|(k, _)| Some(*k) != cycle_column)
            .map(|(_, (n, v))| ((*n).to_owned(), (*v).to_owned()))
            .collect();
        match cycle_column {
            Some(k) => variations.push(Variation {
                cycle: fields[k].to_owned(),
                parameters,
            }),
            None => variations.extend(cycles.iter().map(|c| Variation {
                cycle: c.clone(),
                parameters: parameters.clone(),
            })),
        }
    }
    if variations.is_empty() {
        bail!("{}: no variations (only a header)", path.display());
    }
    Ok(variations)
}

/// The headline of one run's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub distance_km: f64,
    pub fuel_mass_g: f64,
    pub fuel_economy_km_per_l: f64,
    pub fuel_consumption_l_per_100km: f64,
    pub fuel_economy_mpg: f64,
    pub rms_error_kmh: f64,
    pub epa_violation_s: f64,
    pub wall_time_s: f64,
}

/// The setup of a variation: the summary's variables recorded at the default output interval
/// (the trace statistics use the same rows as `vehsim run`'s), nothing else.
pub fn setup(variation: &Variation, cycle: Cycle, step_s: f64) -> CarSetup {
    let mut setup = CarSetup::new(cycle);
    setup.step_s = step_s;
    setup.parameters = variation.parameters.clone();
    setup.record = Some(Vec::new());
    setup
}

/// Run one variation with the FMU instances of `instances` (new ones when it has none).
pub fn run_one(fmus: &CarFmus, setup: &CarSetup, instances: &Instances) -> Result<Outcome> {
    let experiment = setup.experiment()?;
    let finished = car::run_reusing(fmus, setup, instances)?;
    let info = RunInfo {
        step_s: experiment.step(),
        stop_time_s: experiment.stop(),
        steps: experiment.steps(),
        wall_time_s: finished.wall_time_s,
        vehicle: String::new(),
    };
    let summary = Summary::new(&finished.recording, &setup.cycle, &info)?;
    Ok(Outcome {
        distance_km: summary.distance_km,
        fuel_mass_g: summary.fuel_mass_g,
        fuel_economy_km_per_l: summary.fuel_economy_km_per_l,
        fuel_consumption_l_per_100km: summary.fuel_consumption_l_per_100km,
        fuel_economy_mpg: summary.fuel_economy_mpg,
        rms_error_kmh: summary.trace.rms_error_kmh,
        epa_violation_s: summary.trace.epa_violation_s,
        wall_time_s: summary.wall_time_s,
    })
}

/// Where each run's FMU instances come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Instancing {
    /// One set per worker thread, reset between its runs (what `vehsim sweep` does).
    PerWorker,
    /// New instances for every run, freed after it (for comparison).
    PerRun,
}

/// Run every setup on `threads` worker threads, one FMU instance set per worker; `progress` is
/// called after each run with the number finished. The first failure stops the workers from
/// taking more work and is returned, naming the variation.
pub fn run_all(
    fmus: &CarFmus,
    setups: &[CarSetup],
    threads: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    run_all_with(fmus, setups, threads, Instancing::PerWorker, progress)
}

/// [`run_all`] with the instances made as `instancing` says.
pub fn run_all_with(
    fmus: &CarFmus,
    setups: &[CarSetup],
    threads: usize,
    instancing: Instancing,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<Outcome>>>> =
        Mutex::new((0..setups.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, setups.len().max(1)) {
            scope.spawn(|| {
                let instances = Instances::new();
                while !failed.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(setup) = setups.get(i) else { break };
                    let outcome = run_one(fmus, setup, &instances);
                    if instancing == Instancing::PerRun {
                        instances.clear();
                    }
                    if outcome.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    if let Ok(mut results) = results.lock() {
                        results[i] = Some(outcome);
                    }
                    progress(finished.fetch_add(1, Ordering::Relaxed) + 1);
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a sweep worker panicked"))?;
    let mut outcomes = Vec::with_capacity(setups.len());
    for (i, result) in results.into_iter().enumerate() {
        match result {
            Some(Ok(outcome)) => outcomes.push(outcome),
            Some(Err(e)) => return Err(e.context(format!("variation {}", i + 1))),
            None => bail!("variation {} was not run (an earlier one failed)", i + 1),
        }
    }
    Ok(outcomes)
}

/// The table's columns after `cycle` and the varied parameters.
pub const OUTCOME_COLUMNS: [&str; 8] = [
    "distance_km",
    "fuel_mass_g",
    "fuel_economy_km_per_l",
    "fuel_consumption_l_per_100km",
    "fuel_economy_mpg",
    "trace_rms_error_kmh",
    "epa_violation_s",
    "wall_time_s",
];

/// The table as CSV: `cycle`, the varied parameters (every name any variation sets, in order of
/// first appearance; empty where a variation leaves it), then [`OUTCOME_COLUMNS`]. Numbers are
/// written in their shortest exact form, so they read back bit for bit.
pub fn table_csv(variations: &[Variation], outcomes: &[Outcome]) -> String {
    let names = parameter_names(variations);
    let mut out = String::from("cycle");
    for name in names.iter().chain(&OUTCOME_COLUMNS) {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for (v, o) in variations.iter().zip(outcomes) {
        out.push_str(&v.cycle);
        for name in &names {
            out.push(',');
            if let Some((_, value)) = v.parameters.iter().find(|(n, _)| n == name) {
                out.push_str(value);
            }
        }
        for value in outcome_values(o) {
            let _ = write!(out, ",{value}");
        }
        out.push('\n');
    }
    out
}

/// The names of the table's parameter columns: every name any variation sets, in order of first
/// appearance.
fn parameter_names(variations: &[Variation]) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for v in variations {
        for (name, _) in &v.parameters {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
    }
    names
}

/// The outcome columns' values, in the order of [`OUTCOME_COLUMNS`].
fn outcome_values(o: &Outcome) -> [f64; 8] {
    [
        o.distance_km,
        o.fuel_mass_g,
        o.fuel_economy_km_per_l,
        o.fuel_consumption_l_per_100km,
        o.fuel_economy_mpg,
        o.rms_error_kmh,
        o.epa_violation_s,
        o.wall_time_s,
    ]
}

/// The table as a Parquet file: the columns of [`table_csv`], `cycle` and the parameters as
/// UTF-8 strings (a parameter a variation leaves is null), the outcomes as doubles, in one row
/// group, uncompressed.
pub fn write_parquet(path: &Path, variations: &[Variation], outcomes: &[Outcome]) -> Result<()> {
    use std::sync::Arc;

    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let rows = variations.len().min(outcomes.len());
    let names = parameter_names(variations);
    let text_column = |name: &str, repetition: Repetition| {
        Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
            .with_repetition(repetition)
            .with_logical_type(Some(LogicalType::String))
            .build()
            .map(Arc::new)
    };
    let mut fields = vec![text_column("cycle", Repetition::REQUIRED)?];
    for name in &names {
        fields.push(text_column(name, Repetition::OPTIONAL)?);
    }
    for name in OUTCOME_COLUMNS {
        fields.push(Arc::new(
            Type::primitive_type_builder(name, Physical::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()?,
        ));
    }
    let schema = Arc::new(
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()?,
    );
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let properties = Arc::new(WriterProperties::builder().build());
    let mut writer = SerializedFileWriter::new(file, schema, properties)?;
    let mut group = writer.next_row_group()?;
    let missing = || anyhow::anyhow!("{}: fewer columns than the schema", path.display());
    // Columns in the schema's order: cycle, the parameters, the outcomes.
    let cycles: Vec<ByteArray> = variations[..rows]
        .iter()
        .map(|v| ByteArray::from(v.cycle.as_str()))
        .collect();
    let mut column = group.next_column()?.ok_or_else(missing)?;
    column
        .typed::<ByteArrayType>()
        .write_batch(&cycles, None, None)?;
    column.close()?;
    for name in &names {
        let mut values = Vec::new();
        let mut present = Vec::with_capacity(rows);
        for v in &variations[..rows] {
            match v.parameters.iter().find(|(n, _)| n == name) {
                Some((_, value)) => {
                    values.push(ByteArray::from(value.as_str()));
                    present.push(1);
                }
                None => present.push(0),
            }
        }
        let mut column = group.next_column()?.ok_or_else(missing)?;
        column
            .typed::<ByteArrayType>()
            .write_batch(&values, Some(&present), None)?;
        column.close()?;
    }
    for k in 0..OUTCOME_COLUMNS.len() {
        let values: Vec<f64> = outcomes[..rows]
            .iter()
            .map(|o| outcome_values(o)[k])
            .collect();
        let mut column = group.next_column()?.ok_or_else(missing)?;
        column
            .typed::<DoubleType>()
            .write_batch(&values, None, None)?;
        column.close()?;
    }
    group.close()?;
    writer
        .close()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// The format of the sweep's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// sweep.csv
    Csv,
    /// sweep.parquet
    Parquet,
}

/// `vehsim sweep`: the arguments.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// One axis of a grid, `component.variable=value,value,...` (repeatable; every combination
    /// is run), e.g. `--grid powertrain.vehicle.mass=1300,1500,1700`.
    #[arg(long = "grid", value_name = "COMPONENT.VARIABLE=V,V,...")]
    pub grid: Vec<String>,
    /// A CSV file with one variation per row: a header of `component.variable` names and
    /// optionally a `cycle` column (instead of --grid).
    #[arg(long, value_name = "FILE", conflicts_with = "grid")]
    pub list: Option<PathBuf>,
    /// Bundled cycles or cycle files, comma-separated; each variation runs over each (rows
    /// of a list with a `cycle` column run over theirs).
    #[arg(long, value_name = "NAME|PATH[,...]", default_value = "udds")]
    pub cycle: String,
    /// Communication step, s.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_STEP_S)]
    pub step: f64,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Output folder: sweep.csv (or sweep.parquet) is written there.
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    pub out: PathBuf,
    /// The table's format: CSV, or Parquet (strings and doubles, uncompressed).
    #[arg(long, value_enum, default_value = "csv")]
    pub format: TableFormat,
    /// Folder with powertrain.fmu and driver.fmu to use instead of the embedded ones.
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Worker threads to use: one per core unless asked otherwise.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `vehsim sweep`.
pub fn execute(args: &SweepArgs) -> Result<()> {
    let cycle_names: Vec<String> = args.cycle.split(',').map(|c| c.trim().to_owned()).collect();
    if cycle_names.iter().any(String::is_empty) {
        bail!("--cycle `{}`: an empty name in the list", args.cycle);
    }
    let variations = match &args.list {
        Some(path) => list(path, &cycle_names)?,
        None => {
            let axes = args
                .grid
                .iter()
                .map(|a| parse_grid_axis(a))
                .collect::<Result<Vec<_>>>()?;
            if axes.is_empty() {
                bail!("nothing to sweep: give --grid component.variable=v,v,... or --list FILE");
            }
            grid(&axes, &cycle_names)?
        }
    };
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut setups = Vec::with_capacity(variations.len());
    for v in &variations {
        let cycle = match cycles.iter().find(|c| c.name == v.cycle) {
            Some(c) => c.clone(),
            None => {
                let c = Cycle::load(&v.cycle)?;
                cycles.push(c.clone());
                c
            }
        };
        setups.push(setup(v, cycle, args.step));
    }
    for s in &setups {
        s.experiment()?;
    }
    let fmus = CarFmus::load(&FmuSource {
        directory: args.fmu_dir.clone(),
        ..FmuSource::default()
    })?;
    // Refuse unknown names and bad values (with the closest name) before any worker starts.
    if let Some(first) = setups.first() {
        car::build(&fmus, first).context("variation 1")?;
    }
    let threads = args.jobs.unwrap_or_else(default_threads).max(1);
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(setups.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}",
        ) {
            bar.set_style(style);
        }
        bar
    });
    let clock = std::time::Instant::now();
    let outcomes = run_all(&fmus, &setups, threads, &|done| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
        }
    })?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let wall_s = clock.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let table = match args.format {
        TableFormat::Csv => {
            let table = args.out.join("sweep.csv");
            std::fs::write(&table, table_csv(&variations, &outcomes))
                .with_context(|| format!("cannot write {}", table.display()))?;
            table
        }
        TableFormat::Parquet => {
            let table = args.out.join("sweep.parquet");
            write_parquet(&table, &variations, &outcomes)?;
            table
        }
    };
    if !args.quiet {
        outln!(
            "vehsim sweep: {} runs on {} threads in {:.2} s ({:.1} runs/s); wrote {}",
            outcomes.len(),
            threads.min(outcomes.len()),
            wall_s,
            outcomes.len() as f64 / wall_s,
            table.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_is_every_combination_for_each_cycle() {
        let axes = [
            parse_grid_axis("powertrain.vehicle.mass=1300,1500").unwrap(),
            parse_grid_axis("powertrain.vehicle.dragCoefficient=0.28, 0.33").unwrap(),
        ];
        let runs = grid(&axes, &["udds".into(), "hwfet".into()]).unwrap();
        assert_eq!(runs.len(), 8);
        assert_eq!(runs[0].cycle, "udds");
        assert_eq!(runs[4].cycle, "hwfet");
        assert_eq!(
            runs[1].parameters,
            [
                ("powertrain.vehicle.mass".to_owned(), "1300".to_owned()),
                (
                    "powertrain.vehicle.dragCoefficient".to_owned(),
                    "0.33".to_owned()
                )
            ]
        );
    }

    #[test]
    fn bad_grids_are_refused_naming_the_fault() {
        for (bad, why) in [
            (
                "powertrain.vehicle.mass",
                "expected component.variable=value",
            ),
            ("mass=1,2", "not a component.variable name"),
            ("powertrain.vehicle.mass=1,,2", "an empty value"),
        ] {
            let e = parse_grid_axis(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
        }
        let twice = [
            parse_grid_axis("a.b=1").unwrap(),
            parse_grid_axis("a.b=2").unwrap(),
        ];
        let e = grid(&twice, &["udds".into()]).unwrap_err().to_string();
        assert!(e.contains("given twice"), "{e}");
    }

    /// The Parquet table reads back, with the same crate, to the same strings, nulls and
    /// doubles bit for bit.
    #[test]
    fn the_parquet_table_reads_back_exactly() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        use parquet::record::Field;

        let variations = vec![
            Variation {
                cycle: "udds".into(),
                parameters: vec![("powertrain.vehicle.mass".into(), "1300".into())],
            },
            Variation {
                cycle: "hwfet".into(),
                parameters: vec![("driver.tcu.shiftSpeedScale".into(), "0.8".into())],
            },
        ];
        let outcome = |x: f64| Outcome {
            distance_km: 11.989 + x,
            fuel_mass_g: 0.1 + 0.2 + x,
            fuel_economy_km_per_l: 10.940_5 + x,
            fuel_consumption_l_per_100km: 9.14,
            fuel_economy_mpg: 25.73,
            rms_error_kmh: 1e-300,
            epa_violation_s: -0.0,
            wall_time_s: 0.123_456_789_012_345_67,
        };
        let outcomes = vec![outcome(0.0), outcome(1.0 / 3.0)];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.parquet");
        write_parquet(&path, &variations, &outcomes).unwrap();

        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let rows: Vec<Vec<(String, Field)>> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|row| {
                row.unwrap()
                    .get_column_iter()
                    .map(|(name, field)| (name.clone(), field.clone()))
                    .collect()
            })
            .collect();
        assert_eq!(rows.len(), 2);
        let names: Vec<&str> = rows[0].iter().map(|(n, _)| n.as_str()).collect();
        let mut expected = vec![
            "cycle",
            "powertrain.vehicle.mass",
            "driver.tcu.shiftSpeedScale",
        ];
        expected.extend(OUTCOME_COLUMNS);
        assert_eq!(names, expected);
        for (row, (variation, outcome)) in rows.iter().zip(variations.iter().zip(&outcomes)) {
            assert_eq!(row[0].1, Field::Str(variation.cycle.clone()));
            for (name, field) in &row[1..3] {
                match variation.parameters.iter().find(|(n, _)| n == name) {
                    Some((_, value)) => assert_eq!(*field, Field::Str(value.clone())),
                    None => assert_eq!(*field, Field::Null),
                }
            }
            for ((name, field), value) in row[3..].iter().zip(outcome_values(outcome)) {
                let Field::Double(read) = field else {
                    panic!("{name}: {field:?}")
                };
                assert_eq!(read.to_bits(), value.to_bits(), "{name}");
            }
        }
    }

    #[test]
    fn a_list_runs_each_row_over_its_cycle_or_every_cycle() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("list.csv");
        std::fs::write(
            &path,
            "powertrain.vehicle.mass,cycle\n1300,udds\n\n1700,hwfet\n",
        )
        .unwrap();
        let runs = list(&path, &["ignored".into()]).unwrap();
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[1].cycle, "hwfet");
        assert_eq!(runs[1].parameters[0].1, "1700");
        std::fs::write(&path, "powertrain.vehicle.mass\n1300\n").unwrap();
        let runs = list(&path, &["udds".into(), "hwfet".into()]).unwrap();
        assert_eq!(runs.len(), 2);
        std::fs::write(&path, "powertrain.vehicle.mass,x.y\n1300\n").unwrap();
        let e = list(&path, &["udds".into()]).unwrap_err().to_string();
        assert!(e.contains(":2: 1 fields, the header has 2"), "{e}");
        std::fs::write(&path, "mass\n1300\n").unwrap();
        let e = list(&path, &["udds".into()]).unwrap_err().to_string();
        assert!(e.contains("column `mass`"), "{e}");
    }
}
