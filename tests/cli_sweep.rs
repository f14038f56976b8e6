//! `vehsim sweep`: its table against single `vehsim run`s of the same variations (the fuel bit
//! for bit), a list with a cycle column, and the bad inputs refused before anything runs.

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn vehsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vehsim"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("vehsim runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The rows of sweep.csv as (field name → text) maps, in order.
fn table(dir: &Path) -> Vec<Vec<(String, String)>> {
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(fields.iter().map(|f| f.to_string()))
                .collect()
        })
        .collect()
}

fn field<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    &row.iter().find(|(n, _)| n == name).unwrap().1
}

/// The summary of a single `vehsim run` of `cycle` with `params`.
/// `vehsim run` at the fast setting, a sweep's default: a 0.1 s step, one solver step per
/// communication step.
fn single_run(cycle: &str, params: &[&str], out: &Path) -> serde_json::Value {
    let mut args = vec![
        "run",
        "--cycle",
        cycle,
        "--step",
        "0.1",
        "--param",
        "powertrain.solver.step=0.1",
        "--no-plots",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ];
    for p in params {
        args.extend(["--param", p]);
    }
    let run = vehsim(&args);
    assert!(run.status.success(), "{}", text(&run.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_grid_gives_the_figures_of_single_runs_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let sweep = vehsim(&[
        "sweep",
        "--grid",
        "powertrain.vehicle.mass=1300,1700",
        "--grid",
        "powertrain.vehicle.dragCoefficient=0.3",
        "--cycle",
        "us06,hwfet",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = text(&sweep.stdout);
    assert!(sweep.status.success(), "{}", text(&sweep.stderr));
    assert!(stdout.contains("4 runs on 2 threads"), "{stdout}");
    let rows = table(&out);
    assert_eq!(rows.len(), 4);
    let header: Vec<&str> = rows[0].iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        header[..4],
        [
            "cycle",
            "powertrain.vehicle.mass",
            "powertrain.vehicle.dragCoefficient",
            "distance_km"
        ]
    );
    // In the grid's order, whatever order the workers finished in.
    let order: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (field(r, "cycle"), field(r, "powertrain.vehicle.mass")))
        .collect();
    assert_eq!(
        order,
        [
            ("us06", "1300"),
            ("us06", "1700"),
            ("hwfet", "1300"),
            ("hwfet", "1700")
        ]
    );
    for (row, cycle, mass) in [(&rows[1], "us06", "1700"), (&rows[2], "hwfet", "1300")] {
        let mass_param = format!("powertrain.vehicle.mass={mass}");
        let params = [
            mass_param.as_str(),
            "powertrain.vehicle.dragCoefficient=0.3",
        ];
        let summary = single_run(cycle, &params, &dir.path().join(format!("{cycle}-{mass}")));
        for (column, key) in [
            ("fuel_mass_g", "fuel_mass_g"),
            ("distance_km", "distance_km"),
            ("fuel_economy_km_per_l", "fuel_economy_km_per_l"),
        ] {
            let swept: f64 = field(row, column).parse().unwrap();
            let single = summary[key].as_f64().unwrap();
            assert_eq!(
                swept.to_bits(),
                single.to_bits(),
                "{cycle} {mass} kg {column}: sweep {swept}, run {single}"
            );
        }
        let rms: f64 = field(row, "trace_rms_error_kmh").parse().unwrap();
        assert_eq!(rms, summary["trace"]["rms_error_kmh"].as_f64().unwrap());
    }
    // Physics: the heavier car burns more on both cycles.
    let fuel = |r: &[(String, String)]| field(r, "fuel_mass_g").parse::<f64>().unwrap();
    assert!(fuel(&rows[1]) > fuel(&rows[0]) * 1.03, "{rows:?}");
    assert!(fuel(&rows[3]) > fuel(&rows[2]) * 1.01, "{rows:?}");
}

#[test]
fn a_list_runs_each_row_over_its_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("variations.csv");
    std::fs::write(
        &list,
        "cycle,powertrain.differential.ratio\nus06,3.2\nus06,4.2\n",
    )
    .unwrap();
    let out = dir.path().join("sweep");
    let sweep = vehsim(&[
        "sweep",
        "--list",
        list.to_str().unwrap(),
        "--jobs",
        "1",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(sweep.status.success(), "{}", text(&sweep.stderr));
    assert!(sweep.stdout.is_empty(), "quiet: {}", text(&sweep.stdout));
    let rows = table(&out);
    assert_eq!(rows.len(), 2);
    assert_eq!(field(&rows[1], "powertrain.differential.ratio"), "4.2");
    let a: f64 = field(&rows[0], "fuel_mass_g").parse().unwrap();
    let b: f64 = field(&rows[1], "fuel_mass_g").parse().unwrap();
    assert_ne!(a, b, "the final drive changes the fuel");
}

/// The command fails with one line on stderr containing `expected`, and writes no table.
fn refused(args: &[&str], expected: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let mut all = args.to_vec();
    all.extend(["--out", out.to_str().unwrap()]);
    let run = vehsim(&all);
    let stderr = text(&run.stderr);
    assert!(!run.status.success(), "{args:?} succeeded");
    assert_eq!(stderr.lines().count(), 1, "{args:?}:\n{stderr}");
    assert!(stderr.contains(expected), "{args:?}: {stderr}");
    assert!(!out.join("sweep.csv").exists(), "{args:?} wrote a table");
}

#[test]
fn bad_sweeps_are_refused_before_anything_runs() {
    refused(
        &["sweep", "--grid", "powertrain.vehicle.mass"],
        "expected component.variable=value,value,...",
    );
    refused(
        &["sweep", "--grid", "powertrain.vehicle.mass=1300,,1500"],
        "an empty value",
    );
    refused(
        &["sweep", "--grid", "powertrain.vehicle.mas=1300,1500"],
        "did you mean `powertrain.vehicle.mass`?",
    );
    refused(
        &["sweep", "--grid", "powertrain.vehicle.mass=heavy"],
        "powertrain.vehicle.mass",
    );
    refused(
        &[
            "sweep",
            "--grid",
            "powertrain.vehicle.mass=1300",
            "--cycle",
            "udd",
        ],
        "udds",
    );
    refused(&["sweep"], "nothing to sweep");
}

/// A sweep worker's instances, reset between runs, give what new instances give, bit for bit:
/// a run after one with other parameters (and after a failed one) is the run of its own.
#[test]
fn reused_instances_give_the_results_of_new_ones() {
    use vehsim::car::{self, CarFmus, CarSetup, FmuSource, Instances};
    let fmus = CarFmus::load(&FmuSource::default()).unwrap();
    let cycle = vehsim::cycles::Cycle::bundled("us06").unwrap();
    let mut plain = CarSetup::new(cycle.clone());
    plain.stop_s = Some(120.0);
    let mut heavy = plain.clone();
    heavy.parameters = vec![
        ("powertrain.vehicle.mass".into(), "2100".into()),
        ("driver.tcu.shiftSpeedScale".into(), "0.8".into()),
    ];
    let fresh = car::run(&fmus, &plain).unwrap().recording;
    let instances = Instances::new();
    let first = car::run_reusing(&fmus, &heavy, &instances)
        .unwrap()
        .recording;
    assert_eq!(instances.len(), 2, "both instances kept after the run");
    assert_ne!(first, fresh, "the parameters change the run");
    let again = car::run_reusing(&fmus, &plain, &instances)
        .unwrap()
        .recording;
    assert_eq!(instances.len(), 2);
    assert_eq!(
        again, fresh,
        "a reset instance keeps nothing of the last run"
    );
    // A run that fails (a bad value, refused at initialization) frees them; the next makes new
    // ones.
    let mut bad = plain.clone();
    bad.parameters = vec![("powertrain.vehicle.mass".into(), "-5".into())];
    assert!(car::run_reusing(&fmus, &bad, &instances).is_err());
    assert!(instances.is_empty());
    let after = car::run_reusing(&fmus, &plain, &instances)
        .unwrap()
        .recording;
    assert_eq!(after, fresh);
}

/// `--format parquet` writes sweep.parquet with the figures of sweep.csv, bit for bit.
#[test]
fn the_parquet_table_holds_the_figures_of_the_csv_table() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    let dir = tempfile::tempdir().unwrap();
    let (csv_dir, parquet_dir) = (dir.path().join("csv"), dir.path().join("parquet"));
    for (format, out) in [("csv", &csv_dir), ("parquet", &parquet_dir)] {
        let sweep = vehsim(&[
            "sweep",
            "--grid",
            "powertrain.vehicle.mass=1300,1700",
            "--cycle",
            "us06",
            "--format",
            format,
            "-q",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(sweep.status.success(), "{}", text(&sweep.stderr));
    }
    assert!(!parquet_dir.join("sweep.csv").exists());
    let csv_rows = table(&csv_dir);
    let file = std::fs::File::open(parquet_dir.join("sweep.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let rows: Vec<_> = reader
        .get_row_iter(None)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(rows.len(), csv_rows.len());
    for (row, csv_row) in rows.iter().zip(&csv_rows) {
        let columns: Vec<_> = row.get_column_iter().collect();
        let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
        let csv_names: Vec<&str> = csv_row.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, csv_names);
        for ((name, field), (_, csv_text)) in columns.iter().zip(csv_row) {
            match field {
                Field::Str(s) => assert_eq!(s, csv_text, "{name}"),
                Field::Double(v) if *name == "wall_time_s" => assert!(*v > 0.0),
                Field::Double(v) => {
                    let csv_value: f64 = csv_text.parse().unwrap();
                    assert_eq!(v.to_bits(), csv_value.to_bits(), "{name}");
                }
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}

/// The fields of a CSV line, quoted fields (with doubled quotes) as one.
fn csv_fields(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if field.is_empty() => quoted = true,
            (',', false) => fields.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    fields.push(field);
    fields
}

/// sweep.csv's rows as (column → text) maps, quoted fields read whole.
fn quoted_table(path: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = csv_fields(lines.next().unwrap());
    lines
        .map(|l| {
            let fields = csv_fields(l);
            assert_eq!(fields.len(), header.len(), "{l}");
            header.iter().cloned().zip(fields).collect()
        })
        .collect()
}

/// A grid with one bad point: every other point has its row, the bad one its status and
/// error, and the sweep exits non-zero saying how many failed.
#[test]
fn a_bad_point_fails_alone_with_its_status_and_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let sweep = vehsim(&[
        "sweep",
        "--grid",
        "powertrain.vehicle.mass=1300,-3,1500",
        "--cycle",
        "hwfet",
        "--jobs",
        "2",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&sweep.stderr);
    assert_eq!(sweep.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("1 of 3 variations failed"), "{stderr}");
    assert!(stderr.contains("variation 2"), "{stderr}");
    let rows = quoted_table(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 3);
    let statuses: Vec<&str> = rows.iter().map(|r| field(r, "status")).collect();
    assert_eq!(statuses, ["ok", "failed", "ok"]);
    assert!(
        field(&rows[1], "error").contains("vehicle.mass"),
        "{rows:?}"
    );
    assert_eq!(field(&rows[1], "fuel_mass_g"), "");
    assert_eq!(field(&rows[0], "error"), "");
    let fuel = |r: &[(String, String)]| field(r, "fuel_mass_g").parse::<f64>().unwrap();
    assert!(fuel(&rows[2]) > fuel(&rows[0]), "{rows:?}");
}

/// Data rows in a sweep table (complete lines after the header).
fn rows_written(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

fn wait_for_rows(path: &Path, rows: usize, child: &mut std::process::Child) {
    let start = std::time::Instant::now();
    while rows_written(path) < rows {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        assert!(
            start.elapsed() < std::time::Duration::from_secs(120),
            "no rows"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A sweep killed (SIGKILL) and then interrupted (SIGINT) keeps the rows it finished; `--resume`
/// runs the rest: the full table, each variation once, in order, with the figures of an
/// uninterrupted sweep bit for bit.
#[test]
fn a_killed_sweep_resumes_to_the_full_table() {
    let dir = tempfile::tempdir().unwrap();
    let masses: Vec<String> = (0..10).map(|k| (1200 + 50 * k).to_string()).collect();
    let grid = format!("powertrain.vehicle.mass={}", masses.join(","));
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep", "--grid", &grid, "--cycle", "hwfet", "--jobs", "1", "-q", "--out",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .chain([out.to_str().unwrap().to_owned()])
        .collect()
    };
    let reference_out = dir.path().join("reference");
    let reference = vehsim(
        &args(&reference_out)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(reference.status.success(), "{}", text(&reference.stderr));
    let reference = quoted_table(&reference_out.join("sweep.csv"));

    let out = dir.path().join("stopped");
    let table_path = out.join("sweep.csv");
    let spawn = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_vehsim"))
            .args(args(&out))
            .args(extra)
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut killed = spawn(&[]);
    wait_for_rows(&table_path, 2, &mut killed);
    killed.kill().unwrap();
    killed.wait().unwrap();
    let kept = rows_written(&table_path);
    assert!((2..10).contains(&kept), "{kept} rows");

    let mut interrupted = spawn(&["--resume"]);
    wait_for_rows(&table_path, kept + 2, &mut interrupted);
    unsafe { libc::kill(interrupted.id() as i32, libc::SIGINT) };
    let output = interrupted.wait_with_output().unwrap();
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted by SIGINT") && stderr.contains("--resume"),
        "{stderr}"
    );
    let after_interrupt = rows_written(&table_path);
    assert!(after_interrupt >= kept + 2, "{after_interrupt} rows");

    let finish = spawn(&["--resume"]).wait_with_output().unwrap();
    assert!(finish.status.success(), "{}", text(&finish.stderr));
    let resumed = quoted_table(&table_path);
    assert_eq!(resumed.len(), reference.len());
    for (row, expected) in resumed.iter().zip(&reference) {
        for ((name, value), (_, expected_value)) in row.iter().zip(expected) {
            if name != "wall_time_s" {
                assert_eq!(value, expected_value, "{name}");
            }
        }
    }
    let again = vehsim(
        &[
            &args(&out).iter().map(String::as_str).collect::<Vec<_>>()[..],
            &["--resume"],
        ]
        .concat(),
    );
    assert!(again.status.success(), "{}", text(&again.stderr));
    assert_eq!(
        quoted_table(&table_path).len(),
        reference.len(),
        "rows doubled"
    );
}

/// An FMU that declares canBeInstantiatedOnlyOncePerProcess (and refuses a second instance)
/// runs a `--jobs 2` sweep on one worker.
#[test]
fn an_fmu_instantiable_once_per_process_sweeps_on_one_worker() {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");
    let description = std::fs::read_to_string(format!("{fixtures}/faults/plant.xml"))
        .unwrap()
        .replace(
            "<CoSimulation modelIdentifier=\"plant\"/>",
            "<CoSimulation modelIdentifier=\"plant\" canBeInstantiatedOnlyOncePerProcess=\"true\"/>",
        );
    let library = dir.path().join("plant.so");
    let compiled = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args(["-shared", "-fPIC", "-DONCE_PER_PROCESS", "-o"])
        .arg(&library)
        .arg(format!("{fixtures}/faults/plant.c"))
        .output()
        .unwrap();
    assert!(compiled.status.success(), "{}", text(&compiled.stderr));
    let fmus = dir.path().join("fmus");
    std::fs::create_dir(&fmus).unwrap();
    let mut archive =
        zip::ZipWriter::new(std::fs::File::create(fmus.join("powertrain.fmu")).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    archive.start_file("modelDescription.xml", options).unwrap();
    std::io::Write::write_all(&mut archive, description.as_bytes()).unwrap();
    archive
        .start_file("binaries/linux64/plant.so", options)
        .unwrap();
    std::io::Write::write_all(&mut archive, &std::fs::read(&library).unwrap()).unwrap();
    archive.finish().unwrap();
    std::fs::write(fmus.join("driver.fmu"), vehsim::car::EMBEDDED_DRIVER_FMU).unwrap();
    let out = dir.path().join("sweep");
    let sweep = vehsim(&[
        "sweep",
        "--grid",
        "powertrain.fault.time=100,200,300,400",
        "--cycle",
        "hwfet",
        "--jobs",
        "2",
        "--fmu-dir",
        fmus.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&sweep.stderr);
    assert!(sweep.status.success(), "{stderr}");
    assert!(
        stderr.contains("can be instantiated only once per process"),
        "{stderr}"
    );
    assert!(
        text(&sweep.stdout).contains("4 runs on 1 threads"),
        "{}",
        text(&sweep.stdout)
    );
    let rows = quoted_table(&out.join("sweep.csv"));
    assert!(rows.iter().all(|r| field(r, "status") == "ok"), "{rows:?}");
}
