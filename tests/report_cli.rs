//! The results commands of the `vehsim` binary, through the real FMUs: `run` writes the figures,
//! the backward model and report.html (or no figures with `--no-plots`), `energy`, `compare`
//! and `report`.

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn vehsim(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_vehsim"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("vehsim runs");
    assert!(
        out.status.success(),
        "vehsim {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `vehsim run` over the first `stop` seconds of a cycle, with the FMUs the build packaged.
fn run(cycle: &str, stop: &str, out: &Path, extra: &[&str]) -> String {
    let out = out.to_str().unwrap();
    let fmu_dir = env!("VEHSIM_FMU_DIR");
    let mut args = vec!["run", "--cycle", cycle, "--stop", stop, "--out", out];
    args.extend(["--fmu-dir", fmu_dir]);
    args.extend(extra);
    String::from_utf8(vehsim(&args).stdout).unwrap()
}

#[test]
fn run_writes_figures_backward_model_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("udds");
    let stdout = run("udds", "200", &out, &[]);
    for name in ["speeds", "engine", "driver", "operating_points", "backward"] {
        for ext in ["svg", "png"] {
            let path = out.join(format!("{name}.{ext}"));
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            assert!(size > 5_000, "{} is {size} bytes", path.display());
        }
    }
    assert!(stdout.contains("report.html"), "{stdout}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg ").count(), 5);
    assert!(html.contains("<td>Cycle</td><td class=\"n\">udds</td>"));

    // The backward model covers the 200 s the run drove, not the whole cycle.
    let backward: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("backward.json")).unwrap()).unwrap();
    assert_eq!(backward["cycle"], "udds");
    assert_eq!(backward["duration_s"], 200.0);
    // The car followed the trace: its distance is the trace's within 1 %.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let run_km = summary["distance_km"].as_f64().unwrap();
    let trace_km = backward["distance_m"].as_f64().unwrap() / 1000.0;
    assert!(
        (run_km / trace_km - 1.0).abs() < 0.01,
        "{run_km} km vs {trace_km} km"
    );
}

#[test]
fn run_without_plots_still_writes_the_backward_model_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hwfet");
    run("hwfet", "60", &out, &["--no-plots", "--quiet"]);
    assert!(out.join("backward.json").is_file() && out.join("backward.csv").is_file());
    let figures = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            let name = e.as_ref().unwrap().file_name();
            let name = name.to_string_lossy();
            name.ends_with(".svg") || name.ends_with(".png")
        })
        .count();
    assert_eq!(figures, 0, "no figures with --no-plots");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!html.contains("<svg") && html.contains("Backward model"));
}

#[test]
fn energy_compare_and_report_commands() {
    let dir = tempfile::tempdir().unwrap();
    let energy_dir = dir.path().join("energy");
    let stdout = String::from_utf8(
        vehsim(&[
            "energy",
            "--cycle",
            "hwfet",
            "--out",
            energy_dir.to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    assert!(
        stdout.contains("Backward model: hwfet (765 s, 16.507 km)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("max traction power (powertrain)        27.64 kW"),
        "{stdout}"
    );
    assert!(energy_dir.join("backward.png").is_file());

    let a = dir.path().join("a");
    let b = dir.path().join("b");
    run("udds", "100", &a, &["--quiet", "--no-plots"]);
    run(
        "udds",
        "100",
        &b,
        &[
            "--quiet",
            "--no-plots",
            "--param",
            "powertrain.vehicle.mass=2000",
        ],
    );
    let cmp = dir.path().join("cmp");
    let args = [
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        cmp.to_str().unwrap(),
    ];
    let stdout = String::from_utf8(vehsim(&args).stdout).unwrap();
    let fuel: Vec<f64> = stdout.lines().find(|l| l.starts_with("Fuel [g]")).unwrap()
        ["Fuel [g]".len()..]
        .split_whitespace()
        .map(|c| c.parse().unwrap())
        .collect();
    assert!(fuel[1] > fuel[0], "the heavier car burns more: {fuel:?}");
    assert!(cmp.join("compare.svg").is_file() && cmp.join("compare.png").is_file());

    // The heavier car's backward model took the --param: ki = 2000 kg.
    let backward: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("backward.json")).unwrap()).unwrap();
    assert_eq!(backward["coefficients"]["ki_kg"], 2000.0);

    std::fs::remove_file(a.join("report.html")).unwrap();
    vehsim(&["report", a.to_str().unwrap()]);
    assert!(a.join("report.html").is_file());
}
