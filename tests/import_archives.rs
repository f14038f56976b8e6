//! Crafted `.fmu` archives, made here with the zip crate, refused by `Fmu::open` and
//! `Fmu::from_archive_bytes` with a message that names the archive and the problem. (The
//! entry-level checks — path escapes, links, sizes, counts, duplicates — are unit tests of
//! `vehsim::fmi::archive`.)

use std::fs;
use std::io::{Cursor, Write};
use std::path::Path;

use tempfile::TempDir;
use vehsim::fmi::{Fmu, ImportError};

const DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{00000000-0000-0000-0000-000000000000}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#;

fn archive(files: &[(&str, &[u8])]) -> Vec<u8> {
    let mut writer = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, contents) in files {
        writer
            .start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        writer.write_all(contents).unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn refusal(bytes: &[u8]) -> String {
    match Fmu::from_archive_bytes("crafted.fmu", bytes) {
        Ok(fmu) => panic!("opened {fmu:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_model_description_is_refused_listing_the_root() {
    let bytes = archive(&[
        ("binaries/linux64/m.so", b""),
        ("documentation/index.html", b""),
    ]);
    assert_eq!(
        refusal(&bytes),
        "crafted.fmu/modelDescription.xml: is missing (the FMU's root holds binaries, documentation)"
    );
}

#[test]
fn missing_platform_binary_is_refused_listing_what_there_is() {
    let bytes = archive(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        ("binaries/win64/m.dll", b"MZ"),
        ("binaries/darwin64/m.dylib", b""),
    ]);
    assert_eq!(
        refusal(&bytes),
        "crafted.fmu: has no binary for this platform: binaries/linux64/m.so is missing \
         (binaries/ holds darwin64/m.dylib, win64/m.dll)"
    );
    let bytes = archive(&[("modelDescription.xml", DESCRIPTION.as_bytes())]);
    assert!(refusal(&bytes).ends_with("(the FMU has no binaries/ folder)"));
    // Source-only FMUs are not compiled here.
    let bytes = archive(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        ("sources/m.c", b""),
    ]);
    assert!(refusal(&bytes).contains("binaries/linux64/m.so is missing"));
}

#[test]
fn a_binary_that_is_not_a_library_is_refused() {
    let bytes = archive(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        ("binaries/linux64/m.so", b"not an ELF file"),
    ]);
    let text = refusal(&bytes);
    assert!(
        text.starts_with("crafted.fmu: binaries/linux64/m.so cannot be loaded: "),
        "{text}"
    );
}

#[test]
fn model_exchange_only_fmu_is_refused() {
    let model_exchange = DESCRIPTION.replace("<CoSimulation", "<ModelExchange");
    let bytes = archive(&[("modelDescription.xml", model_exchange.as_bytes())]);
    assert_eq!(
        refusal(&bytes),
        "crafted.fmu/modelDescription.xml: describes a Model Exchange FMU only; \
         co-simulation needs a <CoSimulation> element"
    );
}

#[test]
fn an_escaping_entry_is_refused_and_nothing_is_written_outside() {
    let escape_name = format!("vehsim-import-test-escape-{}", std::process::id());
    let entry = format!("../{escape_name}");
    let bytes = archive(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        (&entry, b"evil"),
    ]);
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("evil.fmu");
    fs::write(&path, &bytes).unwrap();
    let error = Fmu::open(&path).unwrap_err();
    match &error {
        ImportError::Archive {
            archive,
            entry: Some(refused),
            problem,
        } => {
            assert_eq!(archive, &path.display().to_string());
            assert_eq!(refused, &entry);
            assert!(problem.contains("`..` component"), "{problem}");
        }
        other => panic!("unexpected error {other}"),
    }
    // Where the entry would have landed, next to the unpack folder.
    assert!(!std::env::temp_dir().join(&escape_name).exists());
    assert_eq!(
        fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the archive itself is there"
    );
}

#[test]
fn unreadable_inputs_are_named() {
    let error = Fmu::open(Path::new("no/such/model.fmu"))
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("no/such/model.fmu: cannot be opened: "),
        "{error}"
    );
    let error = refusal(b"PK but not really a zip");
    assert_eq!(
        error,
        "crafted.fmu: is not a zip archive (no end-of-central-directory record)"
    );
}
