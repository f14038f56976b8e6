//! Both real FMUs under valgrind's memcheck: a small C host (`tests/fixtures/memcheck/host.c`,
//! compiled here with `$CC`, else `cc`) drives two instances through a whole life cycle with
//! FMU state, serialization, refused calls, Reset and Free. memcheck must find no invalid read
//! or write, no use of uninitialised memory and no leak (definite, indirect or possible), and
//! the host must see every status it expects. `scripts/test.sh` installs valgrind; without it
//! this test fails, unless `VEHSIM_SKIP_VALGRIND=1` says to skip it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use vehsim::fmi::{Causality, Fmu, ValueType};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/memcheck");
const VALGRIND_EXIT: i32 = 99;
const TIME_LIMIT: Duration = Duration::from_secs(120);

fn valgrind_available() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn compile_host(dir: &Path) -> PathBuf {
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let host = dir.join("host");
    let output = Command::new(&compiler)
        .args(["-g", "-O1", "-Wall", "-Werror", "-o"])
        .arg(&host)
        .arg(Path::new(FIXTURES).join("host.c"))
        .args(["-ldl", "-lm"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{compiler}`: {e}"));
    assert!(
        output.status.success(),
        "compiling host.c failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    host
}

/// Run `command`, killing it after `limit`.
fn run_bounded(mut command: Command, limit: Duration) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("valgrind starts");
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let output = child.wait_with_output().unwrap();
            panic!(
                "valgrind did not finish within {limit:?}:\n{}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn both_fmus_run_clean_under_memcheck() {
    if !valgrind_available() {
        if std::env::var_os("VEHSIM_SKIP_VALGRIND").is_some_and(|v| v == "1") {
            eprintln!("skipped: valgrind is not installed and VEHSIM_SKIP_VALGRIND=1");
            return;
        }
        panic!(
            "valgrind is not installed (scripts/test.sh installs it; apt-get install valgrind, \
             or set VEHSIM_SKIP_VALGRIND=1 to skip this test)"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let host = compile_host(dir.path());
    for name in ["powertrain", "driver"] {
        let path = Path::new(env!("VEHSIM_FMU_DIR")).join(format!("{name}.fmu"));
        let fmu = Fmu::open(&path).unwrap();
        let md = fmu.description();
        let reals: Vec<String> = md
            .variables
            .iter()
            .filter(|v| v.kind.value_type() == ValueType::Real)
            .map(|v| v.value_reference.to_string())
            .collect();
        let input = md
            .variables
            .iter()
            .find(|v| v.causality == Causality::Input && v.kind.value_type() == ValueType::Real)
            .unwrap()
            .value_reference;
        let step = md
            .default_experiment
            .as_ref()
            .and_then(|e| e.step_size)
            .unwrap_or(0.01);
        let mut command = Command::new("valgrind");
        command
            .args([
                "--tool=memcheck",
                "--leak-check=full",
                "--errors-for-leak-kinds=definite,indirect,possible",
                "--show-leak-kinds=definite,indirect,possible",
                "--track-origins=yes",
                &format!("--error-exitcode={VALGRIND_EXIT}"),
                "--quiet",
            ])
            .arg(&host)
            .arg(fmu.binary_path())
            .arg(&md.guid)
            .arg(fmu.resource_uri())
            .args(["200", &step.to_string(), &reals.join(",")])
            .arg(input.to_string());
        let output = run_bounded(command, TIME_LIMIT);
        let stderr = String::from_utf8_lossy(&output.stderr);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{name} under memcheck (exit {VALGRIND_EXIT} means memcheck found errors):\n{stdout}\n{stderr}"
        );
        assert!(stdout.contains("host: 200 steps, 0 failures"), "{stdout}");
        assert!(
            !stderr.contains("=="),
            "{name}: memcheck reported:\n{stderr}"
        );
        // The refused calls were logged through the C-variadic logger.
        assert!(stderr.contains("fmi2SetReal"), "{name}: {stderr}");
        assert!(stderr.contains("GUID"), "{name}: {stderr}");
    }
}
