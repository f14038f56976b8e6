//! The vehicle library through the `vehsim` binary and both embedded FMUs: the reference car
//! named or not gives the same run bit for bit, `vehsim vehicles` lists the library, a library
//! name reaches both FMUs, and the new vehicle figures (accessory load, engine size, rotating
//! inertia) move the fuel as they physically must.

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

/// Runs `vehsim run --cycle CYCLE` with `extra` into `dir/name`; the summary.
fn run(dir: &Path, name: &str, cycle: &str, extra: &[&str]) -> serde_json::Value {
    let out_dir = dir.join(name);
    let mut args = vec!["run", "--cycle", cycle, "--quiet", "--no-plots"];
    args.extend(["--out", out_dir.to_str().unwrap()]);
    args.extend(extra);
    let out = vehsim(&args);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap()
}

fn fuel_g(summary: &serde_json::Value) -> f64 {
    summary["fuel_mass_g"].as_f64().unwrap()
}

/// The reference vehicle stays the default: naming it (`--vehicle reference`) or giving its
/// file runs the same car, every recorded value bit for bit, over the whole UDDS.
#[test]
fn the_reference_vehicle_named_or_not_gives_the_same_run_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/vehicle/data/reference_vehicle.toml");
    let default = run(dir.path(), "default", "udds", &[]);
    let named = run(dir.path(), "named", "udds", &["--vehicle", "reference"]);
    let from_file = run(
        dir.path(),
        "file",
        "udds",
        &["--vehicle", file.to_str().unwrap()],
    );
    let csv = |name: &str| std::fs::read(dir.path().join(name).join("result.csv")).unwrap();
    assert_eq!(csv("default"), csv("named"), "--vehicle reference");
    assert_eq!(
        csv("default"),
        csv("file"),
        "--vehicle reference_vehicle.toml"
    );
    for summary in [&named, &from_file] {
        assert_eq!(fuel_g(summary).to_bits(), fuel_g(&default).to_bits());
    }
    assert_eq!(named["vehicle"], "reference");
}

#[test]
fn vehicles_lists_the_reference_and_the_library() {
    let out = vehsim(&["vehicles"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let names: Vec<&str> = vehicle::library::names().collect();
    assert!(names.len() >= 9, "{names:?}");
    for name in &names {
        assert!(
            stdout.lines().any(|l| l.starts_with(&format!("{name} "))),
            "{name} not listed:\n{stdout}"
        );
    }
    // The reference's figures: 1500 kg, its map's 95.1 kW, road load at 50 km/h
    // 220.7 N rolling + 1/2 1.225 2.0 0.33 (13.89 m/s)^2 = 78.0 N of drag.
    let reference = stdout
        .lines()
        .find(|l| l.starts_with("reference "))
        .unwrap();
    for figure in ["1500", "95.1", "299", "27/36"] {
        let expected = figure != "27/36";
        assert_eq!(
            reference.contains(figure),
            expected,
            "{figure}: {reference}"
        );
    }
    let corolla = stdout
        .lines()
        .find(|l| l.starts_with("toyota-corolla-2016 "))
        .unwrap();
    assert!(
        corolla.contains("27/36") && corolla.contains("98.0"),
        "{corolla}"
    );
}

/// A library name reaches both FMUs (the driver's engine is the scaled one too: a pickup of
/// 280 kW follows US06 within the EPA tolerance), and a bigger car burns more.
#[test]
fn a_library_car_runs_by_name_and_the_pickup_burns_more_than_the_compact() {
    let dir = tempfile::tempdir().unwrap();
    let compact = run(
        dir.path(),
        "corolla",
        "udds",
        &["--vehicle", "toyota-corolla-2016", "--stop", "400"],
    );
    let pickup = run(
        dir.path(),
        "f150",
        "udds",
        &["--vehicle", "ford-f150-2017", "--stop", "400"],
    );
    assert_eq!(compact["vehicle"], "toyota-corolla-2016");
    assert!(
        fuel_g(&pickup) > 1.3 * fuel_g(&compact),
        "{} g vs {} g",
        fuel_g(&pickup),
        fuel_g(&compact)
    );
    let us06 = run(
        dir.path(),
        "f150-us06",
        "us06",
        &["--vehicle", "ford-f150-2017"],
    );
    let outside = us06["trace"]["epa_violation_s"].as_f64().unwrap();
    assert!(outside < 2.0, "{outside} s outside the EPA tolerance");
}

/// The fuel's volume and economy are counted at the car's own fuel density: a library car's
/// 0.746 kg/L (the EPA's gallon of 120.3 MJ at the map's 42.6 kJ/g), the reference's 0.7197.
#[test]
fn fuel_volume_and_economy_are_counted_at_the_cars_own_fuel_density() {
    let dir = tempfile::tempdir().unwrap();
    for (name, vehicle, density) in [
        ("corolla", "toyota-corolla-2016", 0.746),
        ("reference", "reference", 0.7197),
    ] {
        let summary = run(
            dir.path(),
            name,
            "udds",
            &["--vehicle", vehicle, "--stop", "200"],
        );
        let number = |key: &str| summary[key].as_f64().unwrap();
        assert_eq!(number("fuel_density_kg_per_l"), density, "{vehicle}");
        let litres = fuel_g(&summary) / 1000.0 / density;
        assert!(
            (number("fuel_volume_l") - litres).abs() < 1e-12,
            "{vehicle}"
        );
        let mpg = (number("distance_km") / 1.609344) / (litres / 3.785411784);
        assert!((number("fuel_economy_mpg") - mpg).abs() < 1e-9, "{vehicle}");
    }
}

#[test]
fn an_unknown_vehicle_name_is_a_one_line_error_listing_the_library() {
    let out = vehsim(&["run", "--cycle", "udds", "--vehicle", "trabant-601"]);
    assert!(!out.status.success());
    let stderr = text(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("no vehicle named `trabant-601`") && stderr.contains("toyota-corolla-2016"),
        "{stderr}"
    );
}

/// The accessories' power is burnt on top of the drive: 1 kW over the 1369 s of UDDS is
/// 1.37 MJ at the engine, so at a marginal efficiency (the slope of the fuel map's Willans lines)
/// of 20-50 % it costs 2.7-6.8 MJ of fuel, 64-160 g at 42.6 kJ/g. A smaller engine (torque x 0.8) runs at a higher
/// load, nearer its best efficiency, and burns less on UDDS; the rotating inertia of four
/// wheels (4 x 0.8 kg.m2 at 0.35 m: 26 kg) costs fuel on the accelerations.
#[test]
fn accessory_load_engine_size_and_rotating_inertia_move_the_fuel_as_they_must() {
    let dir = tempfile::tempdir().unwrap();
    let base = fuel_g(&run(dir.path(), "base", "udds", &[]));
    let accessories = fuel_g(&run(
        dir.path(),
        "accessories",
        "udds",
        &["--param", "powertrain.engine.accessoryPower=1000"],
    ));
    let extra = accessories - base;
    assert!((64.0..160.0).contains(&extra), "{extra} g for 1 kW");
    let smaller = fuel_g(&run(
        dir.path(),
        "smaller",
        "udds",
        &["--param", "powertrain.engine.torqueScale=0.8"],
    ));
    assert!(
        smaller < base,
        "{smaller} g with a smaller engine, {base} g"
    );
    let inertia = fuel_g(&run(
        dir.path(),
        "inertia",
        "udds",
        &["--param", "powertrain.wheel.rotatingInertia=3.2"],
    ));
    // 26 kg is 1.7 % of the mass: the inertial part of UDDS's fuel grows by about that.
    let more = inertia / base - 1.0;
    assert!((0.002..0.017).contains(&more), "{more}");
}

/// A sweep over a library car named through both FMUs' `vehicle.file` counts its economy at
/// that car's fuel density, as `vehsim run --vehicle` does: the same figures, bit for bit.
#[test]
fn a_sweep_of_a_library_car_counts_its_economy_as_vehsim_run_does() {
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("cars.csv");
    std::fs::write(
        &list,
        "powertrain.vehicle.file,driver.vehicle.file\ntoyota-corolla-2016,toyota-corolla-2016\n",
    )
    .unwrap();
    let out_dir = dir.path().join("sweep");
    let args = [
        "sweep",
        "--list",
        list.to_str().unwrap(),
        "--cycle",
        "hwfet",
        // `vehsim run`'s step (a sweep's default is the fast setting).
        "--step",
        "0.01",
        "--out",
        out_dir.to_str().unwrap(),
    ];
    let out = vehsim(&args);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    let table = std::fs::read_to_string(out_dir.join("sweep.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let figure = |name: &str| -> f64 {
        let column = header.iter().position(|h| *h == name).unwrap();
        row[column].parse().unwrap()
    };
    let summary = run(
        dir.path(),
        "corolla",
        "hwfet",
        &["--vehicle", "toyota-corolla-2016"],
    );
    for name in [
        "fuel_mass_g",
        "fuel_economy_km_per_l",
        "fuel_consumption_l_per_100km",
        "fuel_economy_mpg",
    ] {
        assert_eq!(
            figure(name).to_bits(),
            summary[name].as_f64().unwrap().to_bits(),
            "{name}"
        );
    }
}
