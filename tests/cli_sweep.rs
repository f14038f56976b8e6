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
fn single_run(cycle: &str, params: &[&str], out: &Path) -> serde_json::Value {
    let mut args = vec![
        "run",
        "--cycle",
        cycle,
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
    use vehsim::cosim::car::{self, CarFmus, CarSetup, FmuSource, Instances};
    let fmus = CarFmus::load(&FmuSource::default()).unwrap();
    let cycle = vehsim::cycle::Cycle::bundled("us06").unwrap();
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
