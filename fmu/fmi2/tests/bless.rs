//! `VEHSIM_BLESS=1` makes the drift check write the file. Alone in its test binary because it
//! sets an environment variable, which must not race with other tests.

mod common;

use fmi2::description::{check_committed, xml};

#[test]
fn bless_writes_the_file_and_then_the_check_passes() {
    let folder = std::env::temp_dir().join(format!("fmi2-bless-{}", std::process::id()));
    let path = folder.join("nested/lag.xml");
    // SAFETY: the only test of this binary; no other thread reads the environment.
    unsafe { std::env::set_var("VEHSIM_BLESS", "1") };
    let blessed = check_committed(&common::INFO, &path);
    unsafe { std::env::remove_var("VEHSIM_BLESS") };
    blessed.unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), xml(&common::INFO));
    check_committed(&common::INFO, &path).unwrap();
    std::fs::write(&path, "stale").unwrap();
    assert!(check_committed(&common::INFO, &path).is_err());
    std::fs::remove_dir_all(&folder).unwrap();
}
