//! Fuzzing the readers of untrusted text (a bounded proptest run; failures are kept in
//! `tests/fuzz_corpus/regressions/fuzz_inputs.txt` and replayed first): the model-description
//! parser, the cycle CSV reader, the vehicle file readers (TOML and JSON) and the system file
//! reader and builder. Inputs are seeds from `tests/fuzz_corpus/<target>/` and the project's own
//! files, mutated byte by byte and token by token, and for the vehicle also field by field. The
//! readers may accept or refuse; they never panic, a refusal says what and where, and whatever they
//! accept holds up: unique names and a usable co-simulation element, a strictly increasing finite
//! cycle whose time grid and statistics can be computed, a vehicle whose components build and give
//! finite torques and fuel rates over their whole range.

use std::fs;
use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use vehicle::data::VehicleData;
use vehicle::engine::Engine;
use vehicle::torque_converter::TorqueConverter;
use vehicle::transmission::Transmission;
use vehsim::cosim::car::CarSetup;
use vehsim::cycle::Cycle;
use vehsim::fmi::{Causality, ModelDescription, Variability};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The seed files of `tests/fuzz_corpus/<target>/`, and `extra` files of the project.
fn seeds(target: &str, extra: &[&str]) -> Vec<String> {
    let dir = Path::new(ROOT).join("tests/fuzz_corpus").join(target);
    let mut paths: Vec<_> = fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    paths.extend(extra.iter().map(|p| Path::new(ROOT).join(p)));
    let texts: Vec<String> = paths
        .iter()
        .map(|p| fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .collect();
    assert!(texts.len() >= 2, "{target}: too few seeds");
    texts
}

/// One edit of a text.
#[derive(Clone, Debug)]
enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Token { at: usize, token: usize },
    Replace { at: usize, len: usize, token: usize },
    Duplicate { at: usize, len: usize },
    Truncate { at: usize },
}

/// What breaks readers: numbers at the edges, markup and separators, odd characters.
const TOKENS: [&str; 32] = [
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-1e999",
    "-0",
    "0",
    "-1",
    "4294967296",
    "99999999999999999999",
    "1e-320",
    "0x1F",
    "",
    "\"",
    "'",
    "<",
    ">",
    "/>",
    "&amp;",
    "&#0;",
    "=",
    ",",
    "\n",
    "\r\n",
    "\u{feff}",
    "\u{0}",
    "é",
    "[",
    "]]",
    "{",
    "..",
];

fn edit() -> impl Strategy<Value = Edit> {
    let at = any::<usize>();
    prop_oneof![
        1 => (at, 1..64usize).prop_map(|(at, len)| Edit::Delete { at, len }),
        1 => (at, prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        3 => (at, 0..TOKENS.len()).prop_map(|(at, token)| Edit::Token { at, token }),
        3 => (at, 1..12usize, 0..TOKENS.len())
            .prop_map(|(at, len, token)| Edit::Replace { at, len, token }),
        1 => (at, 1..256usize).prop_map(|(at, len)| Edit::Duplicate { at, len }),
        1 => at.prop_map(|at| Edit::Truncate { at }),
    ]
}

fn apply(seed: &str, edits: &[Edit]) -> String {
    let mut bytes = seed.as_bytes().to_vec();
    for edit in edits {
        let n = bytes.len();
        let place = |at: usize| if n == 0 { 0 } else { at % (n + 1) };
        match edit {
            Edit::Delete { at, len } => {
                let start = place(*at);
                bytes.drain(start..(start + len).min(n));
            }
            Edit::Insert { at, bytes: new } => {
                let at = place(*at);
                bytes.splice(at..at, new.iter().copied());
            }
            Edit::Token { at, token } => {
                let at = place(*at);
                bytes.splice(at..at, TOKENS[*token].bytes());
            }
            Edit::Replace { at, len, token } => {
                let start = place(*at);
                bytes.splice(start..(start + len).min(n), TOKENS[*token].bytes());
            }
            Edit::Duplicate { at, len } => {
                let start = place(*at);
                let copy = bytes[start..(start + len).min(n)].to_vec();
                bytes.splice(start..start, copy);
            }
            Edit::Truncate { at } => bytes.truncate(place(*at)),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A seed (by index) and the edits to make to it.
fn mutated(seed_count: usize) -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (0..seed_count, prop::collection::vec(edit(), 0..6))
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/fuzz_corpus/regressions/fuzz_inputs.txt",
        ))),
        ..Config::default()
    }
}

// --- model descriptions --------------------------------------------------------------------

fn description_seeds() -> Vec<String> {
    seeds(
        "model_description",
        &[
            "modelDescription/powertrain.xml",
            "modelDescription/driver.xml",
            "tests/fixtures/import/own_shape.xml",
            "tests/fixtures/import/other_tool_shape.xml",
            "tests/fixtures/import/probe.xml",
            "tests/fixtures/faults/plant.xml",
        ],
    )
}

fn check_description(text: &str) -> Result<(), TestCaseError> {
    match ModelDescription::parse(text, "fuzz/modelDescription.xml") {
        Err(e) => {
            let message = e.to_string();
            prop_assert!(
                message.starts_with("fuzz/modelDescription.xml: ") && message.len() > 30,
                "{message}"
            );
        }
        Ok(md) => {
            prop_assert!(md.fmi_version.starts_with("2.0"), "{}", md.fmi_version);
            prop_assert!(!md.guid.trim().is_empty());
            let cs = md
                .co_simulation
                .as_ref()
                .expect("accepted without CoSimulation");
            let id = &cs.model_identifier;
            prop_assert!(
                id.chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                    && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
                "modelIdentifier `{id}`"
            );
            let mut names = std::collections::HashSet::new();
            let mut settable = std::collections::HashSet::new();
            for v in &md.variables {
                prop_assert!(names.insert(v.name.as_str()), "`{}` twice", v.name);
                if matches!(v.causality, Causality::Parameter | Causality::Input)
                    && v.variability != Variability::Constant
                {
                    let key = (v.kind.value_type(), v.value_reference);
                    prop_assert!(settable.insert(key), "settable aliases {key:?}");
                }
                // Every accepted name resolves to itself.
                prop_assert_eq!(md.variable(&v.name).map(|f| &f.name), Some(&v.name));
            }
            // The parse is a function of the text.
            let again = ModelDescription::parse(text, "fuzz/modelDescription.xml").unwrap();
            prop_assert_eq!(again, md);
        }
    }
    Ok(())
}

#[test]
fn every_description_seed_parses() {
    for (k, seed) in description_seeds().iter().enumerate() {
        assert!(
            ModelDescription::parse(seed, "seed").is_ok(),
            "seed {k} is refused: {:?}",
            ModelDescription::parse(seed, "seed").err()
        );
    }
}

proptest! {
    #![proptest_config(config(600))]

    #[test]
    fn the_model_description_parser_accepts_or_refuses_mutated_descriptions(
        (seed, edits) in mutated(10)
    ) {
        thread_local!(static SEEDS: Vec<String> = description_seeds());
        let text = SEEDS.with(|s| apply(&s[seed % s.len()], &edits));
        check_description(&text)?;
    }

    #[test]
    fn the_model_description_parser_survives_arbitrary_text(
        bytes in prop::collection::vec(any::<u8>(), 0..512)
    ) {
        let text = format!(
            "<fmiModelDescription fmiVersion=\"2.0\"{}",
            String::from_utf8_lossy(&bytes)
        );
        check_description(&text)?;
    }
}

// --- drive cycles --------------------------------------------------------------------------

fn cycle_seeds() -> Vec<String> {
    seeds("cycle_csv", &["cycles/nedc.csv"])
}

fn check_cycle(text: &str) -> Result<(), TestCaseError> {
    match Cycle::parse_csv("fuzz", "fuzz.csv", text) {
        Err(e) => {
            let message = format!("{e:#}");
            prop_assert!(message.starts_with("fuzz.csv"), "{message}");
        }
        Ok(cycle) => {
            let t = &cycle.time_s;
            prop_assert!(t.len() >= 2 && t.len() == cycle.speed_mps.len());
            prop_assert!(t.iter().all(|x| x.is_finite()));
            prop_assert!(t.windows(2).all(|w| w[0] < w[1]), "time not increasing");
            prop_assert!(cycle.speed_mps.iter().all(|v| v.is_finite() && *v >= 0.0));
            if let Some(grade) = &cycle.grade {
                prop_assert!(grade.len() == t.len() && grade.iter().all(|g| g.is_finite()));
            }
            let statistics = cycle.statistics();
            prop_assert!(statistics.distance_m >= 0.0 && !statistics.distance_m.is_nan());
            for probe in [
                t[0] - 1.0,
                t[0],
                (t[0] + t[t.len() - 1]) / 2.0,
                t[t.len() - 1] + 1.0,
            ] {
                prop_assert!(cycle.speed_at(probe).is_finite());
                prop_assert!(cycle.grade_at(probe).is_finite());
            }
            // The time grid of a run over it: a whole number of steps, or a clear refusal.
            if let Ok(experiment) = CarSetup::new(cycle.clone()).experiment() {
                let end = experiment.time(experiment.steps());
                prop_assert!(end <= cycle.end_s() + 1e-6 * cycle.end_s().abs().max(1.0));
            }
        }
    }
    Ok(())
}

#[test]
fn every_cycle_seed_parses() {
    for (k, seed) in cycle_seeds().iter().enumerate() {
        assert!(
            Cycle::parse_csv("seed", "seed.csv", seed).is_ok(),
            "seed {k}"
        );
    }
}

/// A field of a CSV row: a number of any size, or something that is not one.
fn csv_field() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e3..1e4f64).prop_map(|v| v.to_string()),
        1 => any::<f64>().prop_map(|v| v.to_string()),
        1 => (0..TOKENS.len()).prop_map(|k| TOKENS[k].to_owned()),
        1 => Just(" 1 ".to_owned()),
    ]
}

proptest! {
    #![proptest_config(config(600))]

    #[test]
    fn the_cycle_reader_accepts_or_refuses_mutated_cycles((seed, edits) in mutated(10)) {
        thread_local!(static SEEDS: Vec<String> = cycle_seeds());
        let text = SEEDS.with(|s| apply(&s[seed % s.len()], &edits));
        check_cycle(&text)?;
    }

    #[test]
    fn the_cycle_reader_accepts_or_refuses_generated_rows(
        grade in any::<bool>(),
        rows in prop::collection::vec(prop::collection::vec(csv_field(), 2..4), 0..40)
    ) {
        let mut text = String::from(if grade { "time_s,speed_mps,grade\n" } else { "time_s,speed_mps\n" });
        for row in rows {
            text.push_str(&row.join(","));
            text.push('\n');
        }
        check_cycle(&text)?;
    }
}

// --- vehicle files -------------------------------------------------------------------------

fn vehicle_seeds() -> Vec<String> {
    let mut texts = seeds("vehicle", &["fmu/vehicle/data/reference_vehicle.toml"]);
    // The reference vehicle in JSON, as `vehsim` users write it.
    texts.push(serde_json::to_string_pretty(&VehicleData::reference()).unwrap());
    texts
}

/// An accepted vehicle is one the plant can be built from (or refuses to build, naming the
/// field) and run over its whole range with finite results.
fn check_accepted_vehicle(data: &VehicleData) -> Result<(), TestCaseError> {
    prop_assert!(data.validate().is_ok());
    // Building may still refuse what the file-level validation let through (before the file
    // check bounded every figure to 1e9 in magnitude, this harness found a fuel-map value of
    // 1.8e308 that overflowed the extrapolated zero-torque fuel row): a refusal naming the
    // field, never a panic.
    let (engine, converter) = match (
        Engine::new(&data.engine),
        TorqueConverter::new(&data.torque_converter),
        Transmission::new(&data.transmission),
    ) {
        (Ok(engine), Ok(converter), Ok(_)) => (engine, converter),
        (engine, converter, transmission) => {
            for message in [
                engine.err().map(|e| e.to_string()),
                converter.err().map(|e| e.to_string()),
                transmission.err().map(|e| e.to_string()),
            ]
            .into_iter()
            .flatten()
            {
                prop_assert!(message.contains('.') && message.len() > 10, "{message}");
            }
            return Ok(());
        }
    };
    let top = engine.max_speed_rad_s();
    prop_assert!(top.is_finite() && top > 0.0);
    for k in 0..=20 {
        let speed = top * f64::from(k) / 20.0 * 1.2;
        for torque in [-1e3, -50.0, 0.0, 30.0, 150.0, 1e4] {
            let out = engine.operate(speed, torque);
            prop_assert!(
                out.torque_nm.is_finite() && out.fuel_rate_g_per_s.is_finite(),
                "engine at {speed} rad/s, {torque} N.m: {out:?}"
            );
            prop_assert!(out.fuel_rate_g_per_s >= 0.0, "negative fuel rate {out:?}");
        }
        for turbine in [0.0, speed * 0.5, speed, speed * 1.5] {
            let t = converter.torques(speed, turbine);
            prop_assert!(
                t.pump_torque_nm.is_finite() && t.turbine_torque_nm.is_finite(),
                "converter at {speed}/{turbine} rad/s: {t:?}"
            );
        }
    }
    Ok(())
}

fn check_vehicle_text(text: &str, json: bool) -> Result<(), TestCaseError> {
    let parsed = if json {
        VehicleData::from_json_str(text)
    } else {
        VehicleData::from_toml_str(text)
    };
    match parsed {
        Err(e) => prop_assert!(e.to_string().len() > 10, "{e}"),
        Ok(data) => check_accepted_vehicle(&data)?,
    }
    Ok(())
}

/// Edge values for one numeric field of the vehicle.
fn field_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(-1.0),
        Just(1e-300),
        Just(1e300),
        Just(f64::MAX),
        -1e4..1e4f64,
    ]
}

/// Every numeric leaf of a TOML value, as a path of keys and indices.
fn number_paths(value: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match value {
        toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path.clone()),
        toml::Value::Table(table) => {
            for (key, child) in table {
                path.push(key.clone());
                number_paths(child, path, out);
                path.pop();
            }
        }
        toml::Value::Array(items) => {
            for (k, child) in items.iter().enumerate() {
                path.push(k.to_string());
                number_paths(child, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn leaf<'a>(value: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
    path.iter().fold(value, |v, key| match v {
        toml::Value::Table(t) => t.get_mut(key).unwrap(),
        toml::Value::Array(a) => &mut a[key.parse::<usize>().unwrap()],
        _ => unreachable!(),
    })
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn the_vehicle_readers_accept_or_refuse_mutated_files(
        (seed, edits) in mutated(10)
    ) {
        thread_local!(static SEEDS: Vec<String> = vehicle_seeds());
        let (text, json) = SEEDS.with(|s| {
            let seed_text = &s[seed % s.len()];
            (apply(seed_text, &edits), seed_text.trim_start().starts_with('{'))
        });
        check_vehicle_text(&text, json)?;
    }

    #[test]
    fn the_vehicle_reader_accepts_or_refuses_edge_values_in_any_field(
        changes in prop::collection::vec((any::<usize>(), field_value()), 1..4),
        shorten in prop::option::of(any::<usize>()),
    ) {
        let mut value = toml::Value::try_from(VehicleData::reference()).unwrap();
        let mut paths = Vec::new();
        number_paths(&value, &mut Vec::new(), &mut paths);
        prop_assert!(paths.len() > 50);
        for (pick, number) in changes {
            *leaf(&mut value, &paths[pick % paths.len()]) = toml::Value::Float(number);
        }
        // Sometimes one table loses its last element (axes and tables out of step).
        if let Some(pick) = shorten {
            let path = &paths[pick % paths.len()];
            if let Some(position) = path.iter().rposition(|k| k.parse::<usize>().is_ok()) {
                if let toml::Value::Array(items) = leaf(&mut value, &path[..position]) {
                    items.pop();
                }
            }
        }
        let text = toml::to_string(&value).unwrap();
        check_vehicle_text(&text, false)?;
    }
}

// --- system files --------------------------------------------------------------------------

fn system_seeds() -> Vec<String> {
    seeds(
        "system_file",
        &["tests/fixtures/systems/pi_controller.toml"],
    )
}

/// A system file is read and built (its FMUs loaded and connected) or refused with a message
/// naming the file; building never panics.
fn check_system(text: &str, build: bool) -> Result<(), TestCaseError> {
    let folder = Path::new(ROOT).join("docs/systems");
    let outcome = if build {
        vehsim::cosim::system_file::build("fuzz.toml", text, &folder, false).map(|_| ())
    } else {
        vehsim::cosim::system_file::parse("fuzz.toml", text).map(|_| ())
    };
    if let Err(error) = outcome {
        let message = format!("{error:#}");
        // A refused text names the file; a refused build says what did not fit.
        prop_assert!(!message.trim().is_empty());
        if !build {
            prop_assert!(message.contains("fuzz.toml"), "{message}");
        }
    }
    Ok(())
}

#[test]
fn every_system_seed_builds() {
    let folder = Path::new(ROOT).join("docs/systems");
    for text in system_seeds().iter().take(2) {
        vehsim::cosim::system_file::build("seed.toml", text, &folder, false)
            .unwrap_or_else(|e| panic!("{e:#}"));
    }
}

proptest! {
    #![proptest_config(config(400))]

    #[test]
    fn the_system_file_reader_accepts_or_refuses_mutated_files((seed, edits) in mutated(3)) {
        thread_local!(static SEEDS: Vec<String> = system_seeds());
        let text = SEEDS.with(|s| apply(&s[seed % s.len()], &edits));
        check_system(&text, false)?;
    }
}

proptest! {
    // Building loads and instantiates the embedded FMUs, so fewer cases.
    #![proptest_config(config(40))]

    #[test]
    fn the_system_file_builder_accepts_or_refuses_mutated_files((seed, edits) in mutated(2)) {
        thread_local!(static SEEDS: Vec<String> = system_seeds());
        let text = SEEDS.with(|s| apply(&s[seed % s.len()], &edits));
        check_system(&text, true)?;
    }
}
