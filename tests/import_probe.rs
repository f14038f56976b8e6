//! The importer against a crafted C FMU (`tests/fixtures/import/probe.c`), compiled here with
//! the system C compiler (`$CC`, else `cc`). The probe records the calls it receives and returns
//! whatever status it is asked for, which shows what our own FMUs cannot: formatted and long log
//! messages, Fatal, missing functions, a wrong version, and exactly what Drop calls.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, c_char};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use tempfile::TempDir;
use vehsim::fmi::{Fmu, ImportError, Instance, Status, ValueType};

/// Counts this thread's allocations while `COUNTING` is set, to check the stepping paths.
struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_allocation() {
    let _ = COUNTING.try_with(|counting| {
        if counting.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        unsafe { System.dealloc(pointer, layout) }
    }
    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        count_allocation();
        unsafe { System.realloc(pointer, layout, size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/import");

// Value references of probe.xml.
const U: u32 = 1;
const Y: u32 = 2;
const GAIN: u32 = 3;
const MODE: u32 = 0;
const STEPS: u32 = 1;

/// An unpacked probe FMU in a folder whose name needs percent-encoding in a URI.
struct Probe {
    _dir: TempDir,
    folder: PathBuf,
}

/// Compile the probe with `defines` (`NAME` or `NAME=value`) and lay it out as an FMU folder
/// with `description` as its modelDescription.xml.
fn probe_with(defines: &[&str], description: &str) -> Probe {
    let dir = TempDir::new().unwrap();
    let folder = dir.path().join("probe fmu #1");
    fs::create_dir_all(folder.join("binaries/linux64")).unwrap();
    fs::create_dir_all(folder.join("resources")).unwrap();
    fs::write(folder.join("modelDescription.xml"), description).unwrap();
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let output = Command::new(&compiler)
        .args(["-shared", "-fPIC", "-o"])
        .arg(folder.join("binaries/linux64/probe.so"))
        .arg(Path::new(FIXTURES).join("probe.c"))
        .args(defines.iter().map(|d| format!("-D{d}")))
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run the C compiler `{compiler}` to build the probe FMU: {e}")
        });
    assert!(
        output.status.success(),
        "compiling probe.c failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    Probe { _dir: dir, folder }
}

fn description() -> String {
    fs::read_to_string(Path::new(FIXTURES).join("probe.xml")).unwrap()
}

fn probe() -> Probe {
    probe_with(&[], &description())
}

/// The calls the probe binary of `fmu` has received, `;`-separated.
fn events(fmu: &Fmu) -> String {
    // dlopen of the same path returns the already loaded library.
    let library = unsafe { libloading::Library::new(fmu.binary_path()) }.unwrap();
    let probe_events =
        unsafe { library.get::<unsafe extern "C" fn() -> *const c_char>(b"probe_events") }.unwrap();
    unsafe { CStr::from_ptr(probe_events()) }
        .to_string_lossy()
        .into_owned()
}

fn initialized(fmu: &Fmu, name: &str) -> Instance {
    let mut instance = fmu.instantiate(name, false).unwrap();
    instance.setup_experiment(0.0, Some(10.0), None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    instance
}

fn zip_folder(folder: &Path) -> Vec<u8> {
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default();
    for relative in ["modelDescription.xml", "binaries/linux64/probe.so"] {
        writer.start_file(relative, options).unwrap();
        writer
            .write_all(&fs::read(folder.join(relative)).unwrap())
            .unwrap();
    }
    writer.add_directory("resources/", options).unwrap();
    writer.finish().unwrap().into_inner()
}

#[test]
fn every_type_is_read_and_written_and_the_step_integrates() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let md = fmu.description();
    assert_eq!(
        md.value_references(&["u", "y", "gain"], ValueType::Real)
            .unwrap(),
        [U, Y, GAIN]
    );
    let mut instance = fmu.instantiate("probe", false).unwrap();
    assert_eq!(instance.name(), "probe");
    instance.setup_experiment(0.0, None, Some(1e-6)).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.set_real(&[GAIN], &[3.0]).unwrap();
    instance.exit_initialization_mode().unwrap();

    instance.set_real(&[U], &[0.5]).unwrap();
    let h = 0.25;
    for n in 0..8 {
        instance.do_step(f64::from(n) * h, h).unwrap();
    }
    let mut reals = [0.0; 4];
    instance.get_real(&[0, U, Y, GAIN], &mut reals).unwrap();
    // y' = gain * u over 2 s.
    assert_eq!(reals, [2.0, 0.5, 3.0 * 0.5 * 2.0, 3.0]);
    let mut integers = [0; 2];
    instance.get_integer(&[MODE, STEPS], &mut integers).unwrap();
    assert_eq!(integers, [0, 8]);

    instance.set_boolean(&[0], &[true]).unwrap();
    let mut flag = [false];
    instance.get_boolean(&[0], &mut flag).unwrap();
    assert_eq!(flag, [true]);
    instance.set_string(&[0], &["wheel 100% ok"]).unwrap();
    assert_eq!(instance.get_string(&[0]).unwrap(), ["wheel 100% ok"]);
    assert_eq!(instance.last_successful_time().unwrap(), 2.0);

    // The resource location is the percent-encoded file:/// URI; setup passed what it was given.
    let resources = fmu.resource_uri();
    assert!(
        resources.starts_with("file:///") && resources.ends_with("/probe%20fmu%20%231/resources/"),
        "{resources}"
    );
    let log = events(&fmu);
    assert!(
        log.starts_with(&format!("instantiate probe type=1 visible=0 resources={resources};setup start=0 stop=no tolerance=yes;")),
        "{log}"
    );
}

#[test]
fn archive_bytes_and_file_open_like_the_folder_and_clean_up() {
    let probe = probe();
    let bytes = zip_folder(&probe.folder);
    let archive_path = probe.folder.with_file_name("probe.fmu");
    fs::write(&archive_path, &bytes).unwrap();
    for fmu in [
        Fmu::from_archive_bytes("embedded probe.fmu", &bytes).unwrap(),
        Fmu::open(&archive_path).unwrap(),
    ] {
        let root = fmu.root().to_path_buf();
        assert!(root.join("resources").is_dir());
        let mut instance = initialized(&fmu, "probe");
        instance.set_real(&[U], &[1.0]).unwrap();
        instance.do_step(0.0, 1.0).unwrap();
        let mut y = [0.0];
        instance.get_real(&[Y], &mut y).unwrap();
        assert_eq!(y, [2.0]);
        // The instance keeps the files alive after the Fmu is gone.
        drop(fmu);
        assert!(root.exists());
        drop(instance);
        assert!(
            !root.exists(),
            "the unpacked archive must be removed with the last user"
        );
    }
    assert!(
        probe.folder.join("modelDescription.xml").exists(),
        "an unpacked folder is never removed"
    );
}

#[test]
fn an_error_carries_the_message_the_fmu_logged() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "plant");
    let error = instance.set_real(&[U], &[11.0]).unwrap_err();
    assert_eq!(error.instance, "plant");
    assert_eq!(error.function, "fmi2SetReal");
    assert_eq!(error.status, Status::Error);
    assert_eq!(
        error.message,
        "fmi2SetReal: u = 11 is outside its range [-10, 10]"
    );
    assert_eq!(
        error.to_string(),
        "plant: fmi2SetReal returned Error: fmi2SetReal: u = 11 is outside its range [-10, 10]"
    );
    // The message was taken: a later error does not repeat it.
    let error = instance.get_real(&[99], &mut [0.0]).unwrap_err();
    assert_eq!(
        error.message,
        "fmi2GetReal: no Real variable has value reference 99"
    );
}

#[test]
fn long_formatted_messages_arrive_whole() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    instance.do_step(0.0, 0.5).unwrap();
    instance.set_integer(&[MODE], &[2]).unwrap();
    let error = instance.do_step(0.5, 0.5).unwrap_err();
    assert_eq!(error.status, Status::Discard);
    let expected = format!(
        "step 1 at t=0.5 returns status 2 as asked; {}; 100% done",
        "x".repeat(1500)
    );
    assert_eq!(error.message, expected);
    // Discard leaves the instance usable.
    let mut steps = [0];
    instance.get_integer(&[STEPS], &mut steps).unwrap();
    assert_eq!(steps, [1]);
}

#[test]
fn warning_counts_as_success() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    instance.set_integer(&[MODE], &[1]).unwrap();
    instance.do_step(0.0, 0.5).unwrap();
    let mut steps = [0];
    instance.get_integer(&[STEPS], &mut steps).unwrap();
    assert_eq!(steps, [1]);
    // The warning's text is not held over to a later, unrelated error.
    let error = instance.get_real(&[99], &mut [0.0]).unwrap_err();
    assert_eq!(
        error.message,
        "fmi2GetReal: no Real variable has value reference 99"
    );
}

#[test]
fn illegal_calls_are_refused_by_the_fmu_or_here() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = fmu.instantiate("probe", false).unwrap();
    let error = instance.do_step(0.0, 0.1).unwrap_err();
    assert_eq!(
        (error.function, error.status),
        ("fmi2DoStep", Status::Error)
    );
    assert_eq!(error.message, "fmi2DoStep: illegal call sequence");
    let error = instance.set_real(&[Y], &[1.0]).unwrap_err();
    assert_eq!(
        error.message,
        "fmi2SetReal: value reference 2 cannot be set"
    );
    // Mismatched lengths never reach the FMU.
    let error = instance.set_real(&[U, GAIN], &[1.0]).unwrap_err();
    assert_eq!(error.message, "2 value references but 1 values were passed");
    let error = instance.get_integer(&[MODE], &mut [0, 0]).unwrap_err();
    assert_eq!(error.message, "1 value references but 2 values were passed");
    let error = instance.set_string(&[0], &["a\0b"]).unwrap_err();
    assert!(
        error.message.contains("contains a NUL character"),
        "{error}"
    );
}

#[test]
fn drop_terminates_an_initialized_instance_then_frees_it() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    drop(fmu.instantiate("a", false).unwrap());
    let mut stepping = initialized(&fmu, "b");
    stepping.do_step(0.0, 0.1).unwrap();
    drop(stepping);
    let mut terminated = initialized(&fmu, "c");
    terminated.terminate().unwrap();
    drop(terminated);
    let calls: Vec<String> = events(&fmu)
        .split(';')
        .filter(|e| matches!(*e, "terminate" | "free") || e.starts_with("instantiate"))
        .map(|e| e.split(' ').take(2).collect::<Vec<_>>().join(" "))
        .collect();
    assert_eq!(
        calls,
        [
            "instantiate a",
            "free",
            "instantiate b",
            "terminate",
            "free",
            "instantiate c",
            "terminate",
            "free"
        ]
    );
}

#[test]
fn after_fatal_nothing_is_called_any_more() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut other = initialized(&fmu, "other");
    let mut instance = initialized(&fmu, "doomed");
    instance.set_integer(&[MODE], &[4]).unwrap();
    let error = instance.do_step(0.0, 0.1).unwrap_err();
    assert_eq!(error.status, Status::Fatal);
    assert!(
        error
            .message
            .starts_with("step 0 at t=0 returns status 4 as asked"),
        "{error}"
    );
    let before = events(&fmu);

    let error = instance.get_real(&[Y], &mut [0.0]).unwrap_err();
    assert!(error.message.contains("returned Fatal"), "{error}");
    // Fatal concerns every instance of the FMU.
    let error = other.do_step(0.0, 0.1).unwrap_err();
    assert!(error.message.contains("returned Fatal"), "{error}");
    match fmu.instantiate("late", false) {
        Err(ImportError::Instantiate { message, .. }) => {
            assert!(message.contains("returned Fatal"), "{message}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("instantiated after Fatal"),
    }
    drop(instance);
    drop(other);
    assert_eq!(
        events(&fmu),
        before,
        "no call may reach the FMU after Fatal, not even fmi2FreeInstance"
    );
}

#[test]
fn fmu_state_restores_and_serializes_exactly() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    let read = |instance: &mut Instance| {
        let mut reals = [0.0; 2];
        let mut steps = [0];
        instance.get_real(&[0, Y], &mut reals).unwrap();
        instance.get_integer(&[STEPS], &mut steps).unwrap();
        (reals, steps)
    };
    instance.set_real(&[U], &[1.5]).unwrap();
    instance.do_step(0.0, 0.1).unwrap();
    let saved = instance.get_fmu_state().unwrap();
    let at_save = read(&mut instance);
    let bytes = instance.serialize_fmu_state(&saved).unwrap();

    instance.set_real(&[U], &[-4.0]).unwrap();
    instance.do_step(0.1, 0.1).unwrap();
    assert_ne!(read(&mut instance), at_save);
    instance.set_fmu_state(&saved).unwrap();
    assert_eq!(read(&mut instance), at_save);

    instance.do_step(0.1, 0.1).unwrap();
    let restored = instance.deserialize_fmu_state(&bytes).unwrap();
    instance.set_fmu_state(&restored).unwrap();
    assert_eq!(read(&mut instance), at_save);

    // A state belongs to its instance.
    let mut other = initialized(&fmu, "other");
    let error = other.set_fmu_state(&saved).unwrap_err();
    assert_eq!(error.message, "the FMU state was saved by another instance");
    instance.free_fmu_state(saved).unwrap();
    instance.free_fmu_state(restored).unwrap();
    assert_eq!(events(&fmu).matches("free state").count(), 2);
}

#[test]
fn missing_optional_functions_are_reported_not_fatal() {
    let probe = probe_with(&["PROBE_WITHOUT_STATE"], &description());
    let fmu = Fmu::open(&probe.folder).unwrap();
    let missing = fmu.missing_optional_functions();
    for name in [
        "fmi2GetFMUstate",
        "fmi2SerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2CancelStep",
    ] {
        assert!(missing.contains(&name), "{missing:?}");
    }
    assert!(!missing.contains(&"fmi2GetRealStatus"));
    let mut instance = initialized(&fmu, "probe");
    let error = instance.get_fmu_state().unwrap_err();
    assert_eq!(
        error.message,
        "the FMU's binary does not export fmi2GetFMUstate"
    );
    instance.do_step(0.0, 0.1).unwrap();
}

#[test]
fn undeclared_capabilities_are_not_called() {
    let xml = description().replace(r#"canGetAndSetFMUstate="true""#, "");
    let probe = probe_with(&[], &xml);
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    let error = instance.get_fmu_state().unwrap_err();
    assert_eq!(
        error.message,
        "the model description does not declare canGetAndSetFMUstate=\"true\""
    );
    let error = instance
        .get_directional_derivative(&[Y], &[U], &[1.0], &mut [0.0])
        .unwrap_err();
    assert_eq!(
        error.message,
        "the model description does not declare providesDirectionalDerivative=\"true\""
    );
}

#[test]
fn missing_required_function_is_refused_at_open() {
    let probe = probe_with(&["PROBE_WITHOUT_DO_STEP"], &description());
    let error = Fmu::open(&probe.folder).err().unwrap().to_string();
    assert!(
        error.ends_with(
            ": binaries/linux64/probe.so does not export the required functions fmi2DoStep"
        ),
        "{error}"
    );
}

#[test]
fn wrong_fmi_version_of_the_binary_is_refused() {
    let probe = probe_with(&[r#"PROBE_VERSION="3.0""#], &description());
    let error = Fmu::open(&probe.folder).err().unwrap().to_string();
    assert!(
        error.contains("fmi2GetVersion returns `3.0`, not `2.0`"),
        "{error}"
    );
}

#[test]
fn a_guid_the_binary_does_not_know_fails_instantiation_with_its_message() {
    let xml = description().replace("{probe-0000-0000-0000-000000000001}", "{stale}");
    let probe = probe_with(&[], &xml);
    let fmu = Fmu::open(&probe.folder).unwrap();
    let error = fmu.instantiate("probe", false).err().unwrap();
    assert_eq!(
        error.to_string(),
        "fmi2Instantiate of `probe` failed: GUID {stale} does not match {probe-0000-0000-0000-000000000001}"
    );
}

#[test]
fn stepping_with_get_and_set_does_not_allocate() {
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    let (mut reals, mut integers, mut booleans) = ([0.0; 3], [0; 2], [false]);
    // The first boolean call sizes the conversion buffer.
    instance.set_boolean(&[0], &[true]).unwrap();
    instance.get_boolean(&[0], &mut booleans).unwrap();

    COUNTING.with(|c| c.set(true));
    for n in 0..10_000 {
        instance.set_real(&[U], &[0.5]).unwrap();
        instance.set_integer(&[MODE], &[0]).unwrap();
        instance.set_boolean(&[0], &[n % 2 == 0]).unwrap();
        instance.do_step(f64::from(n) * 0.01, 0.01).unwrap();
        instance.get_real(&[0, U, Y], &mut reals).unwrap();
        instance.get_integer(&[MODE, STEPS], &mut integers).unwrap();
        instance.get_boolean(&[0], &mut booleans).unwrap();
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        ALLOCATIONS.with(Cell::get),
        0,
        "allocations in the stepping paths"
    );
    assert_eq!(integers[1], 10_000);
}

#[test]
fn an_instance_moves_to_another_thread() {
    fn assert_send<T: Send>() {}
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send::<Instance>();
    // An Fmu is shared between threads (Arc) that each run their own instances.
    assert_send_sync::<Fmu>();
    let probe = probe();
    let fmu = Fmu::open(&probe.folder).unwrap();
    let mut instance = initialized(&fmu, "probe");
    instance.set_real(&[U], &[1.0]).unwrap();
    let y = std::thread::spawn(move || {
        instance.do_step(0.0, 1.0).unwrap();
        let mut y = [0.0];
        instance.get_real(&[Y], &mut y).unwrap();
        y[0]
    })
    .join()
    .unwrap();
    assert_eq!(y, 2.0);
}
