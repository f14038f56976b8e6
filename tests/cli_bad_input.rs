//! Bad command-line input that `cli_run.rs` does not already cover: empty and unreadable
//! files, NaN or repeated times, non-finite steps, bad stop times and output intervals,
//! non-finite and empty parameter values, bad vehicle files, and `info` on what is not an FMU.
//! Each is one line on stderr, `error: …`, naming what was wrong, and exit code 1; nothing is
//! written and no temporary file is left.

mod crafted;

use crafted::{Workspace, one_line_error};

/// `vehsim args…` fails with one line containing `expected`, writing nothing.
fn refused(workspace: &Workspace, args: &[&str], expected: &str) {
    let before = workspace.contents();
    let line = one_line_error(&workspace.vehsim(args), &format!("{args:?}"));
    assert!(line.contains(expected), "{args:?}: {line}");
    assert_eq!(
        workspace.contents(),
        before,
        "{args:?}: something was written"
    );
    assert!(
        workspace.leftovers().is_empty(),
        "{args:?}: temporary files left"
    );
}

#[test]
fn bad_cycle_files_are_one_line_errors() {
    let w = Workspace::new();
    w.file("empty.csv", b"");
    w.file("blank.csv", b"\n  \n\n");
    w.file("header-only.csv", b"time_s,speed_mps\n0,0\n");
    w.file("nan-time.csv", b"time_s,speed_mps\n0,0\nNaN,1\n2,0\n");
    w.file("inf-time.csv", b"time_s,speed_mps\n0,0\ninf,1\n");
    w.file("same-time.csv", b"time_s,speed_mps\n0,0\n1,1\n1,2\n");
    w.file("negative.csv", b"time_s,speed_mps\n0,0\n1,-1\n");
    w.file(
        "percent-grade.csv",
        b"time_s,speed_mps,grade\n0,0,0\n1,1,5\n",
    );
    w.file("binary.csv", &[0xff, 0xfe, 0x00, 0x01]);
    std::fs::create_dir(w.path("folder.csv")).unwrap();
    for (file, expected) in [
        (
            "empty.csv",
            "empty.csv: empty file (expected a header `time_s,speed_mps[,grade]`)",
        ),
        ("blank.csv", "blank.csv: empty file"),
        (
            "header-only.csv",
            "header-only.csv: 1 data row(s), a cycle needs at least 2",
        ),
        (
            "nan-time.csv",
            "nan-time.csv:3: time_s is NaN, not a finite number",
        ),
        (
            "inf-time.csv",
            "inf-time.csv:3: time_s is inf, not a finite number",
        ),
        (
            "same-time.csv",
            "same-time.csv:4: time 1 s is not after the previous row's 1 s",
        ),
        ("negative.csv", "negative.csv:3: negative speed -1 m/s"),
        (
            "percent-grade.csv",
            "percent-grade.csv:3: grade 5 is steeper than 45°",
        ),
        ("binary.csv", "cannot read cycle file binary.csv"),
        ("folder.csv", "cannot read cycle file folder.csv"),
    ] {
        refused(&w, &["run", "--cycle", file], expected);
        refused(&w, &["energy", "--cycle", file], expected);
    }
}

#[test]
fn unknown_cycle_names_list_or_suggest_the_bundled_ones() {
    let w = Workspace::new();
    refused(
        &w,
        &["run", "--cycle", "HWFET2"],
        "unknown cycle `HWFET2` (did you mean `hwfet`?) (bundled cycles: udds, hwfet",
    );
    refused(
        &w,
        &["run", "--cycle", "xyzzy"],
        "unknown cycle `xyzzy` (bundled cycles: udds, hwfet, ftp75, us06, nedc, wltc3b, wltc3a)",
    );
}

#[test]
fn bad_time_grids_are_one_line_errors() {
    let w = Workspace::new();
    for (option, value, expected) in [
        (
            "--step",
            "NaN",
            "the step must be a positive number of seconds, got NaN",
        ),
        (
            "--step",
            "inf",
            "the step must be a positive number of seconds, got inf",
        ),
        (
            "--step",
            "-inf",
            "the step must be a positive number of seconds, got -inf",
        ),
        (
            "--stop",
            "-5",
            "the stop time -5 s must be after the start time 0 s",
        ),
        (
            "--stop",
            "0",
            "the stop time 0 s must be after the start time 0 s",
        ),
        (
            "--output-interval",
            "0",
            "the output interval 0 s is not a whole number of 0.01 s steps",
        ),
        ("--output-interval", "-1", "the output interval -1 s"),
    ] {
        refused(&w, &["run", "--cycle", "udds", option, value], expected);
    }
}

#[test]
fn bad_parameter_values_are_one_line_errors() {
    let w = Workspace::new();
    for (param, expected) in [
        (
            "powertrain.vehicle.mass=NaN",
            "bad value for `powertrain.vehicle.mass` (Real): NaN is not a finite number",
        ),
        (
            "powertrain.vehicle.mass=inf",
            "bad value for `powertrain.vehicle.mass` (Real)",
        ),
        (
            "powertrain.vehicle.mass=",
            "bad value for `powertrain.vehicle.mass` (Real): `` is not a number",
        ),
        (
            "powertrain.transmission.gearCommand=1.5",
            "bad value for `powertrain.transmission.gearCommand` (Integer)",
        ),
        (
            "powertrain.engine.fuelCutoff=maybe",
            "bad value for `powertrain.engine.fuelCutoff` (Boolean)",
        ),
        (
            "=5",
            "bad parameter `=5`: expected component.variable=value",
        ),
        ("powertrain.=5", "unknown variable `powertrain.`"),
    ] {
        refused(&w, &["run", "--cycle", "udds", "--param", param], expected);
    }
}

#[test]
fn bad_vehicle_files_are_one_line_errors_before_any_fmu_runs() {
    let w = Workspace::new();
    w.file("empty.toml", b"");
    w.file("broken.toml", b"name = \"x\"\n[body\nmass_kg = 1\n");
    w.file("car.txt", b"name = \"x\"\n");
    w.file("negative.json", br#"{"name": "x"}"#);
    for (file, expected) in [
        (
            "empty.toml",
            "vehicle file empty.toml: field `(top level)`: missing field `name`",
        ),
        ("broken.toml", "vehicle file broken.toml: "),
        (
            "car.txt",
            "vehicle file car.txt: unknown format, expected a .toml or .json file",
        ),
        ("negative.json", "vehicle file negative.json: "),
        ("missing.toml", "cannot read vehicle file missing.toml"),
    ] {
        refused(&w, &["run", "--cycle", "udds", "--vehicle", file], expected);
    }
}

#[test]
fn info_on_what_is_not_an_fmu_is_a_one_line_error() {
    let w = Workspace::new();
    w.file("empty.fmu", b"");
    w.file("text.fmu", b"not a zip archive at all");
    std::fs::create_dir(w.path("folder")).unwrap();
    for (file, expected) in [
        ("empty.fmu", "empty.fmu: is not a zip archive"),
        ("text.fmu", "text.fmu: is not a zip archive"),
        (
            "folder",
            "folder/modelDescription.xml: is missing (the FMU is empty)",
        ),
        ("powertrian", "no FMU at `powertrian`"),
    ] {
        refused(&w, &["info", file], expected);
    }
}
