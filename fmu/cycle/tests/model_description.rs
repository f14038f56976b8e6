//! The committed `modelDescription/cycle.xml` is the variable table's: regenerate it with
//! `VEHSIM_BLESS=1 cargo test -p cycle --test model_description` after an intended change.

use std::path::Path;

use cycle::Cycle;
use fmi2::Model;

#[test]
fn committed_model_description_matches_the_variable_table() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/cycle.xml");
    if let Err(problem) = fmi2::description::check_committed(Cycle::info(), committed) {
        panic!("{problem}");
    }
}

#[test]
fn variable_table_is_valid() {
    assert_eq!(fmi2::description::validate(Cycle::info()), Ok(()));
}
