//! The committed `modelDescription/driver.xml` is the variable table's: regenerate it with
//! `VEHSIM_BLESS=1 cargo test -p driver --test model_description` after an intended change.

use std::path::Path;

use driver::Driver;
use fmi2::Model;

fn committed_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/driver.xml")
}

#[test]
fn committed_model_description_matches_the_variable_table() {
    if let Err(problem) = fmi2::description::check_committed(Driver::info(), committed_path()) {
        panic!("{problem}");
    }
}

#[test]
fn variable_table_is_valid() {
    assert_eq!(fmi2::description::validate(Driver::info()), Ok(()));
}

#[test]
fn description_carries_the_guid_of_the_table() {
    let xml = fmi2::description::xml(Driver::info());
    let guid = fmi2::description::guid(Driver::info());
    assert!(xml.contains(&format!("guid=\"{guid}\"")));
    assert!(xml.contains("modelIdentifier=\"driver\""));
    for name in [
        "cycle.speed",
        "cycle.speedAhead",
        "vehicle.speed",
        "engine.speed",
        "driver.acceleratorPedal",
        "driver.brakePedal",
        "engine.torqueCommand",
        "transmission.gearCommand",
        "brake.torqueCommand",
    ] {
        assert!(xml.contains(&format!("name=\"{name}\"")), "{name}");
    }
}
