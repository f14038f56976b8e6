//! Batch runs: a grid or a list of parameter variations, each run over one or more cycles, on
//! every core. Each worker thread takes the next variation from an atomic counter and runs the
//! car with its own FMU instances, one set per worker, reset (fmi2Reset) between its runs (the
//! unpacked FMUs are shared); the table of summaries keeps the order of the variations whatever
//! order they finish in.

pub mod shard;

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::car::{self, CarFmus, CarSetup, FmuSource, Instances};
use crate::cosim::Type;
use crate::cosim::fmu::variable_of;
use crate::cycles::Cycle;
use crate::results::analysis::{RunInfo, Summary};
use vehicle::data::VehicleData;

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
/// one variation per row. Without a `cycle` column every row runs over each of `cycles`. Fields
/// are split by the `csv` crate ([`crate::util::files::csv_rows`]): quoted names and values are read
/// like plain ones.
pub fn list(path: &Path, cycles: &[String]) -> Result<Vec<Variation>> {
    let text = crate::util::files::read_regular_text(path, crate::util::files::MAX_TEXT_FILE_BYTES)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let mut rows = crate::util::files::csv_rows(&text)
        .map(|row| row.map_err(|e| anyhow::anyhow!("{}: {e}", path.display())));
    let Some(header) = rows.next() else {
        bail!("{}: empty file", path.display());
    };
    let header = header?;
    let names = header.fields;
    let cycle_column = names.iter().position(|n| n == "cycle");
    for (k, name) in names.iter().enumerate() {
        if Some(k) != cycle_column && !name.contains('.') {
            bail!(
                "{}:{}: column `{}` is neither `cycle` nor a component.variable name",
                path.display(),
                header.line,
                crate::util::text::quote(name)
            );
        }
        if names[..k].contains(name) {
            bail!(
                "{}:{}: column `{}` is given twice",
                path.display(),
                header.line,
                crate::util::text::quote(name)
            );
        }
    }
    let mut variations = Vec::new();
    for row in rows {
        let row = row?;
        let fields = row.fields;
        if fields.len() != names.len() {
            bail!(
                "{}:{}: {} fields, the header has {}",
                path.display(),
                row.line,
                fields.len(),
                names.len()
            );
        }
        let parameters: Vec<(String, String)> = names
            .iter()
            .zip(&fields)
            .enumerate()
            .filter(|(k, _)| Some(*k) != cycle_column)
            .map(|(_, (n, v))| (n.clone(), v.clone()))
            .collect();
        match cycle_column {
            Some(k) => variations.push(Variation {
                cycle: fields[k].clone(),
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

/// The communication step of a sweep unless another is asked for, s: the fast setting
/// ([`car::FAST_STEP_S`]), which meets the accuracy figures of BENCHMARKS.md on the reference
/// car at an eighth of the default step's cost.
pub const SWEEP_STEP_S: f64 = car::FAST_STEP_S;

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
/// (the trace statistics use the same rows as `vehsim run`'s), nothing else; at a step longer
/// than the default, one solver step per communication step ([`CarSetup::coarse_solver`], the
/// fast setting at [`SWEEP_STEP_S`]) unless the variation sets the solver's step itself.
pub fn setup(variation: &Variation, cycle: Cycle, step_s: f64) -> CarSetup {
    let mut setup = CarSetup::new(cycle);
    setup.step_s = step_s;
    setup.parameters = variation.parameters.clone();
    setup.coarse_solver = true;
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
    let mut summary = Summary::new(&finished.recording, &setup.cycle, &info)?;
    // Volume and economy at the density of the car's own fuel, as `vehsim run` counts them.
    if let Some(vehicle) = car::described_vehicle(setup.vehicle_file.as_deref(), &setup.parameters)
    {
        summary.set_fuel_density(
            VehicleData::from_path(&vehicle)?
                .engine
                .fuel_density_kg_per_l,
        );
    }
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
/// called after each run with the number finished. Every variation is run, whatever the others
/// give; the first failure is returned, naming the variation (see [`run_each`] for every
/// outcome).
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
    let todo: Vec<usize> = (0..setups.len()).collect();
    let (results, _) = run_each(
        fmus,
        setups,
        &todo,
        threads,
        instancing,
        &|_, _| Ok(()),
        progress,
    );
    let mut outcomes = Vec::with_capacity(setups.len());
    for (i, result) in results.into_iter().enumerate() {
        match result {
            Some(Ok(outcome)) => outcomes.push(outcome),
            Some(Err(e)) => return Err(e.context(format!("variation {}", i + 1))),
            None => bail!(
                "variation {} was not run (the sweep was interrupted)",
                i + 1
            ),
        }
    }
    Ok(outcomes)
}

/// Run the setups `todo` (indices into `setups`) on `threads` workers; `finished` is called
/// with each variation's index and outcome as it finishes (from the worker, in finishing
/// order; the first error it returns stops the workers from taking more, and is returned),
/// `progress` with the number finished. Per index of `setups`: its outcome, or `None` when it
/// was not run (not in `todo`, or the sweep was stopped by a signal or by `finished`).
pub fn run_each(
    fmus: &CarFmus,
    setups: &[CarSetup],
    todo: &[usize],
    threads: usize,
    instancing: Instancing,
    finished: &(dyn Fn(usize, &Result<Outcome>) -> Result<()> + Sync),
    progress: &(dyn Fn(usize) + Sync),
) -> (Vec<Option<Result<Outcome>>>, Option<anyhow::Error>) {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<Outcome>>>> =
        Mutex::new((0..setups.len()).map(|_| None).collect());
    let stop_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, todo.len().max(1)) {
            scope.spawn(|| {
                let instances = Instances::new();
                while !stop.load(Ordering::Relaxed) && !crate::util::guard::interrupted() {
                    let Some(&i) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        break;
                    };
                    let outcome = run_one(fmus, &setups[i], &instances);
                    if instancing == Instancing::PerRun {
                        instances.clear();
                    }
                    // A run cut short by a signal is not a result: it is run again on --resume.
                    if crate::util::guard::interrupted() {
                        break;
                    }
                    if let Err(e) = finished(i, &outcome) {
                        stop.store(true, Ordering::Relaxed);
                        if let Ok(mut first) = stop_error.lock() {
                            first.get_or_insert(e);
                        }
                        break;
                    }
                    if let Ok(mut results) = results.lock() {
                        results[i] = Some(outcome);
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    let stop_error = stop_error.into_inner().unwrap_or_else(|p| p.into_inner());
    (results, stop_error)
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

/// One row of the table: a variation's outcome, or why it failed.
pub type RowResult = std::result::Result<Outcome, String>;

/// The columns after the outcomes: `ok` or `failed`, and the error of a failed variation.
pub const STATUS_COLUMNS: [&str; 2] = ["status", "error"];

/// The table as CSV: `cycle`, the varied parameters (every name any variation sets, in order of
/// first appearance; empty where a variation leaves it), then [`OUTCOME_COLUMNS`] (empty for a
/// failed variation), then `status` and `error` ([`STATUS_COLUMNS`]). Numbers are written in
/// their shortest exact form, so they read back bit for bit.
pub fn table_csv(variations: &[Variation], rows: &[RowResult]) -> String {
    let names = parameter_names(variations);
    let mut out = csv_header(&names);
    for (v, row) in variations.iter().zip(rows) {
        out.push_str(&csv_row(&names, v, row));
    }
    out
}

/// The header line of the table, with its newline.
fn csv_header(names: &[&str]) -> String {
    let mut out = String::from("cycle");
    for name in names.iter().chain(&OUTCOME_COLUMNS).chain(&STATUS_COLUMNS) {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    out
}

/// One line of the table, with its newline.
fn csv_row(names: &[&str], v: &Variation, row: &RowResult) -> String {
    let mut out = v.cycle.clone();
    for name in names {
        out.push(',');
        if let Some((_, value)) = v.parameters.iter().find(|(n, _)| n == name) {
            out.push_str(value);
        }
    }
    match row {
        Ok(o) => {
            for value in outcome_values(o) {
                let _ = write!(out, ",{value}");
            }
            out.push_str(",ok,");
        }
        Err(error) => {
            out.push_str(&",".repeat(OUTCOME_COLUMNS.len()));
            out.push_str(",failed,");
            out.push_str(&csv_quoted(error));
        }
    }
    out.push('\n');
    out
}

/// `text` as one CSV field: quoted (quotes doubled) when it holds a comma or a quote; line
/// breaks become spaces.
fn csv_quoted(text: &str) -> String {
    let text = text.replace(['\n', '\r'], " ");
    if text.contains([',', '"']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// The fields of a CSV line (quoted fields as [`csv_quoted`] writes them), split by the `csv`
/// crate.
fn csv_fields(line: &str) -> Vec<String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(line.as_bytes());
    let mut record = csv::StringRecord::new();
    match reader.read_record(&mut record) {
        Ok(true) => record.iter().map(str::to_owned).collect(),
        _ => vec![String::new()],
    }
}

/// The rows of a table a killed (or failed) sweep wrote, as far as they are complete and
/// succeeded: per variation, its outcome. Refuses a table of another sweep.
pub fn read_finished(path: &Path, variations: &[Variation]) -> Result<Vec<Option<Outcome>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let names = parameter_names(variations);
    let header = csv_header(&names);
    if !text.starts_with(&header) {
        bail!(
            "cannot resume from {}: its columns are not this sweep's ({})",
            path.display(),
            header.trim_end()
        );
    }
    let mut finished: Vec<Option<Outcome>> = vec![None; variations.len()];
    let mut taken = vec![false; variations.len()];
    // Only whole lines: a line cut by a kill mid-write has no newline yet.
    let body = &text[header.len()..];
    let complete = body.rfind('\n').map_or("", |end| &body[..=end]);
    for (k, line) in complete.lines().enumerate() {
        let line_number = k + 2;
        let fields = csv_fields(line);
        let width = 1 + names.len() + OUTCOME_COLUMNS.len() + STATUS_COLUMNS.len();
        if fields.len() != width {
            bail!(
                "cannot resume from {}:{line_number}: {} fields, the header has {width}",
                path.display(),
                fields.len()
            );
        }
        let matches = |v: &Variation| {
            v.cycle == fields[0]
                && names.iter().enumerate().all(|(j, name)| {
                    let value = v.parameters.iter().find(|(n, _)| n == name);
                    value.map_or("", |(_, value)| value.as_str()) == fields[1 + j]
                })
        };
        let Some(i) = (0..variations.len()).find(|&i| !taken[i] && matches(&variations[i])) else {
            bail!(
                "cannot resume from {}:{line_number}: not a variation of this sweep (or one \
                 listed twice)",
                path.display()
            );
        };
        taken[i] = true;
        if fields[fields.len() - 2] != "ok" {
            continue;
        }
        let values = &fields[1 + names.len()..1 + names.len() + OUTCOME_COLUMNS.len()];
        let mut numbers = [0.0; 8];
        for (number, text) in numbers.iter_mut().zip(values) {
            *number = text.parse().with_context(|| {
                format!(
                    "cannot resume from {}:{line_number}: `{}` is not a number",
                    path.display(),
                    crate::util::text::quote(text)
                )
            })?;
        }
        finished[i] = Some(outcome_from_values(numbers));
    }
    Ok(finished)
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

/// An outcome from its values in the order of [`OUTCOME_COLUMNS`].
fn outcome_from_values(v: [f64; 8]) -> Outcome {
    Outcome {
        distance_km: v[0],
        fuel_mass_g: v[1],
        fuel_economy_km_per_l: v[2],
        fuel_consumption_l_per_100km: v[3],
        fuel_economy_mpg: v[4],
        rms_error_kmh: v[5],
        epa_violation_s: v[6],
        wall_time_s: v[7],
    }
}

/// The outcome columns' values, in the order of [`OUTCOME_COLUMNS`].
pub(crate) fn outcome_values(o: &Outcome) -> [f64; 8] {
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

/// The FMI type of each parameter the variations set (in the order of the table's columns),
/// as the car's FMUs declare it; a name neither FMU has is taken as a String.
pub fn parameter_types(fmus: &CarFmus, variations: &[Variation]) -> Vec<(String, Type)> {
    parameter_names(variations)
        .into_iter()
        .map(|name| {
            let (component, variable) = name.split_once('.').unwrap_or(("", name));
            let fmu = match component {
                "powertrain" => Some(&fmus.powertrain),
                "driver" => Some(&fmus.driver),
                _ => None,
            };
            let ty = fmu
                .and_then(|fmu| {
                    fmu.description()
                        .variables
                        .iter()
                        .find(|v| v.name == variable)
                })
                .map_or(Type::String, |v| variable_of(v).ty);
            (name.to_owned(), ty)
        })
        .collect()
}

/// The table as a Parquet file: the columns of [`table_csv`]; `cycle` as a UTF-8 string; each
/// parameter as its variable's type in `types` (see [`parameter_types`]): a Real a double, an
/// Integer or Enumeration a 64-bit integer, a Boolean a Boolean, a String (or a name not in
/// `types`) a string; null where a variation leaves the parameter, or gives it a value its type
/// does not read (that variation failed, its `error` says why); the outcomes as doubles (null
/// for a failed variation), `status` and `error` as strings; in one row group, uncompressed.
pub fn write_parquet(
    path: &Path,
    variations: &[Variation],
    outcomes: &[RowResult],
    types: &[(String, Type)],
) -> Result<()> {
    use std::sync::Arc;

    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let rows = variations.len().min(outcomes.len());
    let names = parameter_names(variations);
    let type_of = |name: &str| {
        types
            .iter()
            .find(|(n, _)| n == name)
            .map_or(crate::cosim::Type::String, |(_, ty)| *ty)
    };
    let text_column = |name: &str, repetition: Repetition| {
        Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
            .with_repetition(repetition)
            .with_logical_type(Some(LogicalType::String))
            .build()
            .map(Arc::new)
    };
    let mut fields = vec![text_column("cycle", Repetition::REQUIRED)?];
    for name in &names {
        let physical = match type_of(name) {
            crate::cosim::Type::Real => Physical::DOUBLE,
            crate::cosim::Type::Integer | crate::cosim::Type::Enumeration => Physical::INT64,
            crate::cosim::Type::Boolean => Physical::BOOLEAN,
            crate::cosim::Type::String => {
                fields.push(text_column(name, Repetition::OPTIONAL)?);
                continue;
            }
        };
        fields.push(Arc::new(
            Type::primitive_type_builder(name, physical)
                .with_repetition(Repetition::OPTIONAL)
                .build()?,
        ));
    }
    for name in OUTCOME_COLUMNS {
        fields.push(Arc::new(
            Type::primitive_type_builder(name, Physical::DOUBLE)
                .with_repetition(Repetition::OPTIONAL)
                .build()?,
        ));
    }
    for name in STATUS_COLUMNS {
        fields.push(text_column(name, Repetition::REQUIRED)?);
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
        let ty = type_of(name);
        // The parameter's value in each row, if set and of its type.
        let values: Vec<Option<crate::cosim::Value>> = variations[..rows]
            .iter()
            .map(|v| {
                let (_, text) = v.parameters.iter().find(|(n, _)| n == name)?;
                crate::cosim::Value::parse(ty, text).ok()
            })
            .collect();
        let present: Vec<i16> = values.iter().map(|v| i16::from(v.is_some())).collect();
        let mut column = group.next_column()?.ok_or_else(missing)?;
        use crate::cosim::Value as V;
        match ty {
            crate::cosim::Type::Real => {
                let data: Vec<f64> = values
                    .iter()
                    .filter_map(|v| match v {
                        Some(V::Real(x)) => Some(*x),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<DoubleType>()
                    .write_batch(&data, Some(&present), None)?;
            }
            crate::cosim::Type::Integer | crate::cosim::Type::Enumeration => {
                let data: Vec<i64> = values
                    .iter()
                    .filter_map(|v| match v {
                        Some(V::Integer(x)) => Some(i64::from(*x)),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<Int64Type>()
                    .write_batch(&data, Some(&present), None)?;
            }
            crate::cosim::Type::Boolean => {
                let data: Vec<bool> = values
                    .iter()
                    .filter_map(|v| match v {
                        Some(V::Boolean(x)) => Some(*x),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<BoolType>()
                    .write_batch(&data, Some(&present), None)?;
            }
            crate::cosim::Type::String => {
                let data: Vec<ByteArray> = values
                    .iter()
                    .filter_map(|v| match v {
                        Some(V::String(x)) => Some(ByteArray::from(x.as_str())),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&data, Some(&present), None)?;
            }
        }
        column.close()?;
    }
    for k in 0..OUTCOME_COLUMNS.len() {
        let values: Vec<f64> = outcomes[..rows]
            .iter()
            .filter_map(|o| o.as_ref().ok().map(|o| outcome_values(o)[k]))
            .collect();
        let present: Vec<i16> = outcomes[..rows]
            .iter()
            .map(|o| i16::from(o.is_ok()))
            .collect();
        let mut column = group.next_column()?.ok_or_else(missing)?;
        column
            .typed::<DoubleType>()
            .write_batch(&values, Some(&present), None)?;
        column.close()?;
    }
    let status: Vec<ByteArray> = outcomes[..rows]
        .iter()
        .map(|o| ByteArray::from(if o.is_ok() { "ok" } else { "failed" }))
        .collect();
    let errors: Vec<ByteArray> = outcomes[..rows]
        .iter()
        .map(|o| ByteArray::from(o.as_ref().err().map_or("", String::as_str)))
        .collect();
    for values in [status, errors] {
        let mut column = group.next_column()?.ok_or_else(missing)?;
        column
            .typed::<ByteArrayType>()
            .write_batch(&values, None, None)?;
        column.close()?;
    }
    group.close()?;
    writer
        .close()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// The parameter columns of a sweep's Parquet table with the variable types their physical
/// types stand for (see [`write_parquet`]), so that a table read back is written the same way.
pub fn parquet_parameter_types(path: &Path) -> Result<Vec<(String, Type)>> {
    use parquet::basic::Type as Physical;
    use parquet::file::reader::{FileReader, SerializedFileReader};

    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let reader = SerializedFileReader::new(file)
        .with_context(|| format!("{}: not a Parquet file", path.display()))?;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let columns = schema.columns();
    let parameters = columns
        .len()
        .saturating_sub(OUTCOME_COLUMNS.len() + STATUS_COLUMNS.len());
    Ok(columns
        .iter()
        .take(parameters)
        .skip(1)
        .map(|c| {
            let ty = match c.physical_type() {
                Physical::DOUBLE => Type::Real,
                Physical::INT64 => Type::Integer,
                Physical::BOOLEAN => Type::Boolean,
                _ => Type::String,
            };
            (c.name().to_owned(), ty)
        })
        .collect())
}

/// A table [`write_parquet`] wrote, read back: its column names, and per row the variation and
/// its outcome (or error). Parameter values that are not strings are read back as their text.
pub fn read_parquet(path: &Path) -> Result<(Vec<String>, Vec<Variation>, Vec<RowResult>)> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let reader = SerializedFileReader::new(file)
        .with_context(|| format!("{}: not a Parquet file", path.display()))?;
    let columns: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_owned())
        .collect();
    let outcomes_at = columns
        .len()
        .checked_sub(OUTCOME_COLUMNS.len() + STATUS_COLUMNS.len());
    let expected_tail = OUTCOME_COLUMNS.iter().chain(&STATUS_COLUMNS);
    let well_formed = outcomes_at.is_some_and(|at| {
        at >= 1
            && columns[0] == "cycle"
            && columns[at..].iter().zip(expected_tail).all(|(a, b)| a == b)
    });
    let Some(at) = outcomes_at.filter(|_| well_formed) else {
        bail!(
            "{}: not a table of `vehsim sweep` (columns {})",
            path.display(),
            columns.join(",")
        );
    };
    let text = |field: &Field| -> Option<String> {
        match field {
            Field::Null => None,
            Field::Str(s) => Some(s.clone()),
            Field::Double(d) => Some(crate::util::text::number(*d)),
            other => Some(other.to_string()),
        }
    };
    let mut variations = Vec::new();
    let mut rows = Vec::new();
    for (i, row) in reader
        .get_row_iter(None)
        .with_context(|| format!("cannot read {}", path.display()))?
        .enumerate()
    {
        let row =
            row.with_context(|| format!("cannot read row {} of {}", i + 1, path.display()))?;
        let fields: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        let bad = || anyhow::anyhow!("{}: row {} is not a sweep's row", path.display(), i + 1);
        let cycle = text(fields[0]).ok_or_else(bad)?;
        let parameters = (1..at)
            .filter_map(|k| text(fields[k]).map(|v| (columns[k].clone(), v)))
            .collect();
        variations.push(Variation { cycle, parameters });
        let status = text(fields[at + OUTCOME_COLUMNS.len()]).ok_or_else(bad)?;
        let error = text(fields[at + OUTCOME_COLUMNS.len() + 1]).unwrap_or_default();
        rows.push(if status == "ok" {
            let mut numbers = [0.0; 8];
            for (k, number) in numbers.iter_mut().enumerate() {
                let Field::Double(value) = fields[at + k] else {
                    return Err(bad());
                };
                *number = *value;
            }
            Ok(outcome_from_values(numbers))
        } else {
            Err(error)
        });
    }
    Ok((columns, variations, rows))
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
    /// Communication step, s [default: 0.1, the fast setting: one solver step per
    /// communication step, the fuel within 0.5 % of the converged figure on the reference car's
    /// cycles; 0.01 gives `vehsim run`'s converged figures]. Above 0.01 s the plant takes one
    /// solver step per communication step unless `powertrain.solver.step` is varied.
    #[arg(long, value_name = "S", default_value_t = SWEEP_STEP_S, hide_default_value = true)]
    pub step: f64,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Output folder: sweep.csv (or sweep.parquet) is written there.
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    pub out: PathBuf,
    /// The table's format: CSV, or Parquet (each parameter typed as its variable: double,
    /// 64-bit integer, Boolean or string; uncompressed).
    #[arg(long, value_enum, default_value = "csv")]
    pub format: TableFormat,
    /// Folder with powertrain.fmu and driver.fmu to use instead of the embedded ones.
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Go on with a sweep that was stopped (killed, interrupted, or with failed variations):
    /// the variations in its table that succeeded are kept, the others are run.
    #[arg(long)]
    pub resume: bool,
    /// Turn the FMUs' logging on and print their messages of every level.
    #[arg(long)]
    pub fmu_log: bool,
    /// Run only the K-th of N contiguous parts of the list of variations (e.g. one task of a
    /// Slurm job array `--array=1-8`: `--shard $SLURM_ARRAY_TASK_ID/8`); the first parts take
    /// one variation more when N does not divide the list. Writes shard.json beside the table,
    /// for `vehsim sweep merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
}

/// `vehsim sweep SUBCOMMAND`.
#[derive(Debug, clap::Subcommand)]
pub enum SweepCommand {
    /// Join the tables of `vehsim sweep --shard K/N` (1/N … N/N, each once) into the table of
    /// the whole sweep, in the order of the variations.
    Merge(MergeArgs),
}

/// `vehsim sweep merge`: the arguments.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' output folders (or their sweep.csv / sweep.parquet files).
    #[arg(required = true, value_name = "DIR|TABLE")]
    pub shards: Vec<PathBuf>,
    /// Output folder for the merged sweep.csv (or sweep.parquet).
    #[arg(long, value_name = "DIR", default_value = "out/sweep")]
    pub out: PathBuf,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The table of finished rows a sweep appends to as runs finish: sweep.csv itself, or beside
/// sweep.parquet until that is written.
fn journal_path(args: &SweepArgs) -> PathBuf {
    match args.format {
        TableFormat::Csv => args.out.join("sweep.csv"),
        TableFormat::Parquet => args.out.join("sweep.journal.csv"),
    }
}

/// Write `text` to `path` whole: into a temporary file beside it, then renamed over it.
pub(crate) fn write_whole(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let parent = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or_else(|| "table".into(), |n| n.to_string_lossy().into_owned());
    let temporary = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .tempfile_in(parent)
        .with_context(|| format!("cannot write in {}", parent.display()))?;
    write(temporary.path())?;
    temporary
        .persist(path)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {}", path.display(), e.error))?;
    Ok(())
}

/// Worker threads to use: one per core unless asked otherwise.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `vehsim sweep`.
pub fn execute(args: &SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge(merge)) = &args.command {
        let table = crate::sweep::shard::merge(&merge.shards, &merge.out)?;
        if !merge.quiet {
            outln!(
                "vehsim sweep merge: {} shards; wrote {}",
                merge.shards.len(),
                table.display()
            );
        }
        return Ok(());
    }
    let shard = args
        .shard
        .as_deref()
        .map(crate::sweep::shard::Shard::parse)
        .transpose()?;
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
    let total_variations = variations.len();
    let variations = match shard {
        Some(shard) => shard.select(variations)?,
        None => variations,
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
        let mut one = setup(v, cycle, args.step);
        one.fmu_logging = args.fmu_log;
        setups.push(one);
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
    let mut threads = args.jobs.unwrap_or_else(default_threads).max(1);
    // An FMU that may be instantiated only once per process: one worker, whose instances are
    // reset between its runs, so there is never a second instance.
    let once = [&fmus.powertrain, &fmus.driver].into_iter().find(|f| {
        f.description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
    });
    if let Some(fmu) = once.filter(|_| threads > 1) {
        if !args.quiet {
            errln!(
                "note: {} can be instantiated only once per process: the sweep runs on one \
                 worker",
                fmu.label()
            );
        }
        threads = 1;
    }
    let journal = journal_path(args);
    let names = parameter_names(&variations);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    // Written again once the shard's table is whole.
    let shard_file = args.out.join(crate::sweep::shard::SHARD_FILE);
    if shard_file.exists() {
        std::fs::remove_file(&shard_file)
            .with_context(|| format!("cannot remove {}", shard_file.display()))?;
    }
    // What an earlier, stopped sweep finished; the table starts again from those rows.
    let earlier: Vec<Option<Outcome>> = if args.resume && journal.is_file() {
        read_finished(&journal, &variations)?
    } else if args.resume {
        bail!(
            "--resume: no {} to resume from (run the sweep without --resume)",
            journal.display()
        );
    } else {
        vec![None; variations.len()]
    };
    write_whole(&journal, |path| {
        let mut text = csv_header(&names);
        for (v, o) in variations.iter().zip(&earlier) {
            if let Some(o) = o {
                text.push_str(&csv_row(&names, v, &Ok(o.clone())));
            }
        }
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
    })?;
    let appender = Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&journal)
            .with_context(|| format!("cannot open {}", journal.display()))?,
    );
    let todo: Vec<usize> = (0..variations.len())
        .filter(|&i| earlier[i].is_none())
        .collect();
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(todo.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}",
        ) {
            bar.set_style(style);
        }
        bar
    });
    let clock = std::time::Instant::now();
    // Each finished row is appended at once (one write of a whole line), so that a killed
    // sweep keeps what it did.
    let append = |i: usize, outcome: &Result<Outcome>| -> Result<()> {
        use std::io::Write as _;
        let row: RowResult = match outcome {
            Ok(o) => Ok(o.clone()),
            Err(e) => Err(format!("{e:#}")),
        };
        let line = csv_row(&names, &variations[i], &row);
        let mut file = appender
            .lock()
            .map_err(|_| anyhow::anyhow!("a sweep worker panicked"))?;
        file.write_all(line.as_bytes())
            .with_context(|| format!("cannot write {}", journal.display()))
    };
    let (results, journal_error) = run_each(
        &fmus,
        &setups,
        &todo,
        threads,
        Instancing::PerWorker,
        &append,
        &|done| {
            if let Some(bar) = &bar {
                bar.set_position(done as u64);
            }
        },
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    if let Some(e) = journal_error {
        return Err(e);
    }
    let wall_s = clock.elapsed().as_secs_f64();
    let rows: Vec<Option<RowResult>> = results
        .into_iter()
        .zip(earlier)
        .map(|(new, old)| match (new, old) {
            (Some(Ok(o)), _) | (None, Some(o)) => Some(Ok(o)),
            (Some(Err(e)), _) => Some(Err(format!("{e:#}"))),
            (None, None) => None,
        })
        .collect();
    let finished = rows.iter().filter(|r| r.is_some()).count();
    if crate::util::guard::interrupted() || finished < rows.len() {
        bail!(
            "{}: {finished} of {} variations are in {}; `vehsim sweep … --resume` runs the rest",
            crate::util::guard::interruption_message(),
            rows.len(),
            journal.display()
        );
    }
    let rows: Vec<RowResult> = rows.into_iter().flatten().collect();
    // The whole table, in the order of the variations.
    let table = match args.format {
        TableFormat::Csv => {
            write_whole(&journal, |path| {
                std::fs::write(path, table_csv(&variations, &rows))
                    .with_context(|| format!("cannot write {}", path.display()))
            })?;
            journal.clone()
        }
        TableFormat::Parquet => {
            let table = args.out.join("sweep.parquet");
            let types = parameter_types(&fmus, &variations);
            write_whole(&table, |path| {
                write_parquet(path, &variations, &rows, &types)
            })?;
            std::fs::remove_file(&journal)
                .with_context(|| format!("cannot remove {}", journal.display()))?;
            table
        }
    };
    if let Some(shard) = shard {
        let name = table
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into());
        crate::sweep::shard::ShardInfo::new(shard, total_variations, &name).write(&args.out)?;
    }
    let ran = todo.len();
    if !args.quiet {
        outln!(
            "vehsim sweep: {ran} runs on {} threads in {:.2} s ({:.1} runs/s){}; wrote {}",
            threads.min(ran.max(1)),
            wall_s,
            ran as f64 / wall_s,
            if ran < rows.len() {
                format!(", {} kept from the earlier table", rows.len() - ran)
            } else {
                String::new()
            },
            table.display()
        );
    }
    let failed: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].is_err()).collect();
    if let Some(&first) = failed.first() {
        let why = rows[first].as_ref().err().map_or("", String::as_str);
        bail!(
            "{} of {} variations failed, their rows in {} say why (variation {}: {why})",
            failed.len(),
            rows.len(),
            table.display(),
            first + 1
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

    /// The Parquet table reads back, with the same crate, to the same strings, typed
    /// parameters, nulls and doubles bit for bit.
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
        let outcomes: Vec<RowResult> = vec![Ok(outcome(0.0)), Ok(outcome(1.0 / 3.0))];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.parquet");
        // One parameter typed as a Real, the other left as text.
        let types = [("powertrain.vehicle.mass".to_owned(), Type::Real)];
        write_parquet(&path, &variations, &outcomes, &types).unwrap();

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
        expected.extend(STATUS_COLUMNS);
        assert_eq!(names, expected);
        for (row, (variation, outcome)) in rows.iter().zip(variations.iter().zip(&outcomes)) {
            let outcome = outcome.as_ref().unwrap();
            assert_eq!(row[row.len() - 2].1, Field::Str("ok".into()));
            assert_eq!(row[row.len() - 1].1, Field::Str(String::new()));
            assert_eq!(row[0].1, Field::Str(variation.cycle.clone()));
            for (name, field) in &row[1..3] {
                match variation.parameters.iter().find(|(n, _)| n == name) {
                    Some((_, value)) if name == "powertrain.vehicle.mass" => {
                        assert_eq!(*field, Field::Double(value.parse().unwrap()))
                    }
                    Some((_, value)) => assert_eq!(*field, Field::Str(value.clone())),
                    None => assert_eq!(*field, Field::Null),
                }
            }
            for ((name, field), value) in row[3..11].iter().zip(outcome_values(outcome)) {
                let Field::Double(read) = field else {
                    panic!("{name}: {field:?}")
                };
                assert_eq!(read.to_bits(), value.to_bits(), "{name}");
            }
        }
    }

    /// A table of finished and failed rows, some out of order and the last cut mid-line,
    /// reads back to the finished rows of the variations they belong to, bit for bit; a failed
    /// row's error with commas and quotes survives the CSV.
    #[test]
    fn a_stopped_sweeps_table_reads_back_its_finished_rows() {
        let axes = [parse_grid_axis("powertrain.vehicle.mass=1300,1500,1700").unwrap()];
        let variations = grid(&axes, &["udds".into()]).unwrap();
        let names = parameter_names(&variations);
        let outcome = |x: f64| Outcome {
            distance_km: 11.989 + x,
            fuel_mass_g: 0.1 + 0.2,
            fuel_economy_km_per_l: 1.0 / 3.0,
            fuel_consumption_l_per_100km: 9.14,
            fuel_economy_mpg: 1e300,
            rms_error_kmh: 5e-324,
            epa_violation_s: -0.0,
            wall_time_s: 0.25,
        };
        let error = "variation 2: powertrain: `vehicle.mass` = -3, \"must be > 0\"".to_owned();
        let mut text = csv_header(&names);
        text.push_str(&csv_row(&names, &variations[2], &Ok(outcome(2.0))));
        text.push_str(&csv_row(&names, &variations[1], &Err(error.clone())));
        let cut = csv_row(&names, &variations[0], &Ok(outcome(0.0)));
        text.push_str(&cut[..cut.len() / 2]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.csv");
        std::fs::write(&path, &text).unwrap();
        let finished = read_finished(&path, &variations).unwrap();
        assert_eq!(finished, [None, None, Some(outcome(2.0))]);
        let failed_line = text.lines().nth(2).unwrap();
        assert_eq!(csv_fields(failed_line).last().unwrap(), &error);

        let other = grid(
            &[parse_grid_axis("powertrain.vehicle.dragCoefficient=0.3").unwrap()],
            &["udds".into()],
        )
        .unwrap();
        let e = read_finished(&path, &other).unwrap_err().to_string();
        assert!(e.contains("its columns are not this sweep's"), "{e}");
        std::fs::write(
            &path,
            csv_header(&names) + &csv_row(&names, &variations[0], &Ok(outcome(0.0))).repeat(2),
        )
        .unwrap();
        let e = read_finished(&path, &variations).unwrap_err().to_string();
        assert!(e.contains(":3: not a variation of this sweep"), "{e}");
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
