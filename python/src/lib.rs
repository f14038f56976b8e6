//! `vehsim._native`: the vehsim library's runs and sweeps for the Python package (`vehsim`,
//! beside this crate, wraps them into results and DataFrames). One car per process, its FMUs
//! (embedded in the library) unpacked once and its FMU instances kept from one run to the next
//! (reset between runs); every run releases the GIL.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use vehsim::api::{self, Car, Cycle, Error, Point, RunOptions};

create_exception!(vehsim, VehsimError, PyException, "An error of vehsim.");
create_exception!(
    vehsim,
    CycleError,
    VehsimError,
    "An unknown or unreadable cycle."
);
create_exception!(vehsim, FmuError, VehsimError, "The FMUs cannot be loaded.");
create_exception!(
    vehsim,
    SetupError,
    VehsimError,
    "Refused before the run: a bad step, name, value or vehicle file."
);
create_exception!(
    vehsim,
    RunError,
    VehsimError,
    "The co-simulation failed part way."
);

fn raised(e: Error) -> PyErr {
    match e {
        Error::Cycle(m) => CycleError::new_err(m),
        Error::Fmu(m) => FmuError::new_err(m),
        Error::Setup(m) => SetupError::new_err(m),
        Error::Run(m) => RunError::new_err(m),
    }
}

/// The process's car, made on first use.
static CAR: Mutex<Option<Arc<Car>>> = Mutex::new(None);

fn car() -> Result<Arc<Car>, Error> {
    let mut car = CAR
        .lock()
        .map_err(|_| Error::Fmu("the car's lock is poisoned".into()))?;
    if let Some(car) = car.as_ref() {
        return Ok(car.clone());
    }
    let made = Arc::new(Car::embedded()?);
    *car = Some(made.clone());
    Ok(made)
}

/// A column of numbers as little-endian f64 bytes (numpy.frombuffer reads them back exactly).
fn column_bytes<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    PyBytes::new(py, &bytes)
}

/// One run: (summary as JSON text, column names with `time` first, each column's bytes).
#[pyfunction]
#[pyo3(signature = (cycle, params, vehicle=None, step=api::DEFAULT_STEP_S, stop=None, output_interval=None, record=None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    cycle: &str,
    params: Vec<(String, String)>,
    vehicle: Option<std::path::PathBuf>,
    step: f64,
    stop: Option<f64>,
    output_interval: Option<f64>,
    record: Option<Vec<String>>,
) -> PyResult<(String, Vec<String>, Vec<Bound<'py, PyBytes>>)> {
    let cycle = cycle.to_owned();
    let result = py
        .detach(move || -> Result<api::RunResult, Error> {
            let car = car()?;
            let cycle = Cycle::load(&cycle)?;
            let mut options = RunOptions::new().step_s(step);
            options.stop_s = stop;
            options.output_interval_s = output_interval;
            options.vehicle_file = vehicle;
            options.parameters = params;
            options.record = record;
            car.run(&cycle, &options)
        })
        .map_err(raised)?;
    let summary = result.summary_json().to_string();
    let series = result.series();
    let mut names = vec!["time".to_owned()];
    names.extend(series.names.iter().cloned());
    let mut columns = vec![column_bytes(py, &series.time)];
    columns.extend(series.columns.iter().map(|c| column_bytes(py, c)));
    Ok((summary, names, columns))
}

/// The bundled cycles: name, description and statistics.
#[pyfunction]
fn cycles(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    let mut out = Vec::new();
    for bundled in api::bundled_cycles() {
        let s = Cycle::bundled(bundled.name).map_err(raised)?.statistics();
        let row = PyDict::new(py);
        row.set_item("name", bundled.name)?;
        row.set_item("description", bundled.description)?;
        row.set_item("duration_s", s.duration_s)?;
        row.set_item("distance_m", s.distance_m)?;
        row.set_item("max_speed_mps", s.max_speed_mps)?;
        row.set_item("mean_speed_mps", s.mean_speed_mps)?;
        row.set_item("stops", s.stops)?;
        row.set_item("idle_fraction", s.idle_fraction)?;
        out.push(row);
    }
    Ok(out)
}

/// The vehicle library, the reference first: name, description and figures.
#[pyfunction]
fn vehicles(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    let mut out = Vec::new();
    for car in api::vehicles().map_err(raised)? {
        let row = PyDict::new(py);
        row.set_item("name", car.name)?;
        row.set_item("description", car.description)?;
        row.set_item("mass_kg", car.mass_kg)?;
        row.set_item("rated_power_w", car.rated_power_w)?;
        row.set_item("road_load_50_km_h_n", car.road_load_50_km_h_n)?;
        row.set_item("road_load_100_km_h_n", car.road_load_100_km_h_n)?;
        row.set_item("label_city_mpg", car.label_city_mpg.unwrap_or(f64::NAN))?;
        row.set_item(
            "label_highway_mpg",
            car.label_highway_mpg.unwrap_or(f64::NAN),
        )?;
        out.push(row);
    }
    Ok(out)
}

/// A point's row: the outcome's values (in the order of `OUTCOME_COLUMNS`), or the error.
type Row = Result<Vec<f64>, String>;

/// The points' distinct cycles, each read once, and per point the index of its cycle.
fn load_cycles(points: &[Point]) -> Result<(Vec<Cycle>, Vec<usize>), Error> {
    let mut names: Vec<&str> = Vec::new();
    let mut cycles = Vec::new();
    let mut cycle_of = Vec::with_capacity(points.len());
    for point in points {
        let k = match names.iter().position(|name| *name == point.cycle) {
            Some(k) => k,
            None => {
                cycles.push(Cycle::load(&point.cycle)?);
                names.push(&point.cycle);
                names.len() - 1
            }
        };
        cycle_of.push(k);
    }
    Ok((cycles, cycle_of))
}

/// Check the point (cycle, [(name, value)]) against the FMUs without running it: raises the
/// error `vehsim sweep` refuses a sweep with when its first variation has it.
#[pyfunction]
#[pyo3(signature = (cycle, parameters, step=api::SWEEP_STEP_S))]
fn check_point(
    py: Python<'_>,
    cycle: String,
    parameters: Vec<(String, String)>,
    step: f64,
) -> PyResult<()> {
    py.detach(move || -> Result<(), Error> {
        let car = car()?;
        let point = Point { cycle, parameters };
        let cycle = Cycle::load(&point.cycle)?;
        car.check_point(&point, &cycle, step)
            .map_err(|e| Error::Setup(format!("variation 1: {e}")))
    })
    .map_err(raised)
}

/// Run `points` ((cycle, [(name, value)])) at `step` on `threads` threads, with the process's
/// car; per point its row, in order. With `check`, the first point is checked against the FMUs
/// first and a bad name or value raises (as `vehsim sweep` refuses it before any run).
#[pyfunction]
#[pyo3(signature = (points, step=api::SWEEP_STEP_S, threads=1, check=true))]
fn sweep_rows(
    py: Python<'_>,
    points: Vec<(String, Vec<(String, String)>)>,
    step: f64,
    threads: usize,
    check: bool,
) -> PyResult<Vec<(Option<Vec<f64>>, String)>> {
    let rows = py
        .detach(move || -> Result<Vec<Row>, Error> {
            let car = car()?;
            let points: Vec<Point> = points
                .into_iter()
                .map(|(cycle, parameters)| Point { cycle, parameters })
                .collect();
            let (loaded, cycle_of) = load_cycles(&points)?;
            if let (true, Some(first)) = (check, points.first()) {
                car.check_point(first, &loaded[cycle_of[0]], step)
                    .map_err(|e| Error::Setup(format!("variation 1: {e}")))?;
            }
            let next = AtomicUsize::new(0);
            let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; points.len()]);
            std::thread::scope(|scope| {
                for _ in 0..threads.clamp(1, points.len().max(1)) {
                    scope.spawn(|| {
                        loop {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            let Some(point) = points.get(i) else { break };
                            let row = car
                                .run_point_over(point, &loaded[cycle_of[i]], step)
                                .map(|o| o.values().to_vec())
                                .map_err(|e| e.to_string());
                            if let Ok(mut rows) = rows.lock() {
                                rows[i] = Some(row);
                            }
                        }
                    });
                }
            });
            let rows = rows.into_inner().unwrap_or_else(|p| p.into_inner());
            Ok(rows
                .into_iter()
                .map(|r| r.unwrap_or_else(|| Err("not run (a worker thread failed)".into())))
                .collect())
        })
        .map_err(raised)?;
    Ok(rows
        .into_iter()
        .map(|row| match row {
            Ok(values) => (Some(values), String::new()),
            Err(error) => (None, error),
        })
        .collect())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(cycles, m)?)?;
    m.add_function(wrap_pyfunction!(vehicles, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_rows, m)?)?;
    m.add_function(wrap_pyfunction!(check_point, m)?)?;
    m.add("OUTCOME_COLUMNS", api::OUTCOME_COLUMNS.to_vec())?;
    m.add("DEFAULT_STEP_S", api::DEFAULT_STEP_S)?;
    m.add("SWEEP_STEP_S", api::SWEEP_STEP_S)?;
    let py = m.py();
    m.add("VehsimError", py.get_type::<VehsimError>())?;
    m.add("CycleError", py.get_type::<CycleError>())?;
    m.add("FmuError", py.get_type::<FmuError>())?;
    m.add("SetupError", py.get_type::<SetupError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    Ok(())
}
