//! What the master refuses to load or run, each case a crafted archive given to the `vehsim`
//! binary as `vehsim info FILE.fmu` and `vehsim run --powertrain-fmu FILE.fmu`: the error is one
//! line naming the file and the problem, the exit code is 1, nothing panics, and nothing is
//! written anywhere but the temporary folder, which is empty again afterwards. (The archive
//! checks entry by entry are unit tests of `vehsim::fmi::archive`; `import_archives.rs` and
//! `import_probe.rs` check the same refusals through `Fmu::open`.)

mod crafted;

use crafted::{Workspace, c_fmu, error_line, real_fmu, real_fmu_with_description, unzip, zip};

/// A minimal co-simulation description for archives that are refused before any binary runs.
const DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{00000000-0000-0000-0000-000000000000}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#;

fn entries(list: &[(&str, &[u8])]) -> Vec<(String, Vec<u8>)> {
    list.iter()
        .map(|(name, bytes)| ((*name).to_owned(), bytes.to_vec()))
        .collect()
}

/// Little-endian u32 at `at`.
fn patch_u32(bytes: &mut [u8], at: usize, value: u32) {
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

/// Overwrite the uncompressed size that the local and central headers declare for `name`.
fn declare_uncompressed_size(archive: &mut [u8], name: &str, size: u32) {
    let u16_at =
        |bytes: &[u8], at: usize| usize::from(u16::from_le_bytes([bytes[at], bytes[at + 1]]));
    let mut patched = 0;
    for at in 0..archive.len().saturating_sub(46) {
        // (signature, offset of the size, offset of the name length, offset of the name)
        let layout = match &archive[at..at + 4] {
            b"PK\x03\x04" => (22, 26, 30),
            b"PK\x01\x02" => (24, 28, 46),
            _ => continue,
        };
        let length = u16_at(archive, at + layout.1);
        let start = at + layout.2;
        if archive.get(start..start + length) == Some(name.as_bytes()) {
            patch_u32(archive, at + layout.0, size);
            patched += 1;
        }
    }
    assert_eq!(patched, 2, "{name}: headers not found");
}

/// `info` and `run --powertrain-fmu` both refuse `archive` (written as `file_name`) with an
/// error containing every one of `expected`, and leave nothing behind.
fn refused_by_info_and_run(file_name: &str, archive: &[u8], expected: &[&str]) {
    let workspace = Workspace::new();
    let path = workspace.file(file_name, archive);
    let path_text = path.to_str().unwrap();
    let out = workspace.path("out");
    for args in [
        vec!["info", path_text],
        vec![
            "run",
            "--cycle",
            "udds",
            "--stop",
            "1",
            "--powertrain-fmu",
            path_text,
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let context = format!("{file_name}: vehsim {}", args[0]);
        let line = error_line(&workspace.vehsim(&args), &context);
        assert!(
            line.contains(path_text),
            "{context}: the file is not named: {line}"
        );
        for text in expected {
            assert!(line.contains(text), "{context}: no `{text}` in: {line}");
        }
        assert_eq!(
            workspace.contents(),
            [file_name],
            "{context}: something was written"
        );
        assert_eq!(
            workspace.leftovers(),
            Vec::<String>::new(),
            "{context}: temporary files left"
        );
    }
}

#[test]
fn entries_escaping_the_unpack_folder_are_refused_and_nothing_lands_outside() {
    // The unpack folder is a new folder in the temporary folder, itself in the workspace: `..`
    // once lands in the temporary folder, twice in the workspace.
    for escape in ["../escaped.txt", "../../escaped.txt", "resources/../../x"] {
        let archive = zip(&entries(&[
            ("modelDescription.xml", DESCRIPTION.as_bytes()),
            (escape, b"evil"),
        ]));
        refused_by_info_and_run("escape.fmu", &archive, &[escape, "`..` component"]);
    }
    let workspace = Workspace::new();
    let absolute = workspace.path("absolute.txt");
    let archive = zip(&entries(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        (absolute.to_str().unwrap(), b"evil"),
    ]));
    refused_by_info_and_run("absolute.fmu", &archive, &["absolute"]);
    assert!(!absolute.exists());
}

#[test]
fn symbolic_links_are_refused() {
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default();
    writer.start_file("modelDescription.xml", options).unwrap();
    std::io::Write::write_all(&mut writer, DESCRIPTION.as_bytes()).unwrap();
    writer
        .add_symlink("binaries/linux64/m.so", "/bin/sh", options)
        .unwrap();
    let archive = writer.finish().unwrap().into_inner();
    refused_by_info_and_run("link.fmu", &archive, &["binaries/linux64/m.so", "link"]);
}

#[test]
fn zip_bombs_are_refused() {
    // Declares 3 GiB: refused before anything is extracted.
    let mut declared = zip(&entries(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        ("resources/big.bin", &[0u8; 1000]),
    ]));
    declare_uncompressed_size(&mut declared, "resources/big.bin", 3 << 30);
    refused_by_info_and_run("declared.fmu", &declared, &["limit"]);

    // Declares 1 KiB, inflates to 64 MiB: stopped one byte past what it declared.
    let zeros = vec![0u8; 64 << 20];
    let mut understated = zip(&entries(&[
        ("modelDescription.xml", DESCRIPTION.as_bytes()),
        ("resources/big.bin", &zeros),
    ]));
    assert!(understated.len() < 1 << 20, "not compressed");
    declare_uncompressed_size(&mut understated, "resources/big.bin", 1024);
    refused_by_info_and_run("bomb.fmu", &understated, &["resources/big.bin"]);
}

#[test]
fn bad_or_missing_model_descriptions_are_refused() {
    let binary: &[u8] = b"\x7fELF";
    // (archive name, its entries, what the error says)
    type Case = (&'static str, Vec<(String, Vec<u8>)>, &'static str);
    let cases: [Case; 5] = [
        (
            "missing",
            entries(&[("binaries/linux64/m.so", binary)]),
            "modelDescription.xml: is missing",
        ),
        (
            "malformed",
            entries(&[(
                "modelDescription.xml",
                b"<fmiModelDescription fmiVersion=\"2.0\"><Model",
            )]),
            "modelDescription.xml: is not",
        ),
        (
            "fmi3",
            entries(&[(
                "modelDescription.xml",
                DESCRIPTION
                    .replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")
                    .as_bytes(),
            )]),
            "is for FMI 3.0; only FMI 2.0 is supported",
        ),
        (
            "model-exchange",
            entries(&[(
                "modelDescription.xml",
                DESCRIPTION
                    .replace("<CoSimulation", "<ModelExchange")
                    .as_bytes(),
            )]),
            "describes a Model Exchange FMU only",
        ),
        (
            "no-linux-binary",
            entries(&[
                ("modelDescription.xml", DESCRIPTION.as_bytes()),
                ("binaries/win64/m.dll", b"MZ"),
            ]),
            "has no binary for this platform: binaries/linux64/m.so is missing",
        ),
    ];
    for (name, files, expected) in cases {
        refused_by_info_and_run(&format!("{name}.fmu"), &zip(&files), &[expected]);
    }
}

#[test]
fn a_binary_without_the_required_functions_is_refused() {
    let description =
        std::fs::read_to_string(format!("{}/import/probe.xml", crafted::FIXTURES)).unwrap();
    let archive = c_fmu(
        "import/probe.c",
        &["PROBE_WITHOUT_DO_STEP"],
        "probe",
        &description,
    );
    refused_by_info_and_run(
        "no-do-step.fmu",
        &archive,
        &["binaries/linux64/probe.so does not export the required functions fmi2DoStep"],
    );
}

#[test]
fn settable_variables_sharing_a_value_reference_are_refused() {
    // The real powertrain with vehicle.dragCoefficient given the reference of vehicle.mass.
    let md = vehsim::fmi::Fmu::from_archive_bytes("powertrain.fmu", &real_fmu("powertrain"))
        .unwrap()
        .description()
        .clone();
    let mass = md.variable("vehicle.mass").unwrap().value_reference;
    let drag = md
        .variable("vehicle.dragCoefficient")
        .unwrap()
        .value_reference;
    let archive = real_fmu_with_description("powertrain", |xml| {
        xml.replace(
            &format!(r#"name="vehicle.dragCoefficient" valueReference="{drag}""#),
            &format!(r#"name="vehicle.dragCoefficient" valueReference="{mass}""#),
        )
    });
    refused_by_info_and_run(
        "aliased.fmu",
        &archive,
        &[&format!(
            "gives value reference {mass} (Real) to both `vehicle.mass` and `vehicle.dragCoefficient`"
        )],
    );
}

/// `vehsim run --powertrain-fmu` refuses `archive` with an error containing `expected`; `info`
/// still lists it (the description itself is fine).
fn refused_by_run_only(file_name: &str, archive: &[u8], expected: &str) {
    let workspace = Workspace::new();
    let path = workspace.file(file_name, archive);
    let info = workspace.vehsim(&["info", path.to_str().unwrap()]);
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
    let out = workspace.path("out");
    let output = workspace.vehsim(&[
        "run",
        "--cycle",
        "udds",
        "--stop",
        "1",
        "--powertrain-fmu",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = error_line(&output, file_name);
    assert!(line.contains(expected), "{file_name}: {line}");
    assert!(
        line.contains(path.to_str().unwrap()),
        "{file_name}: the file is not named: {line}"
    );
    assert_eq!(workspace.contents(), [file_name], "{file_name}");
    assert_eq!(workspace.leftovers(), Vec::<String>::new(), "{file_name}");
}

#[test]
fn a_guid_the_binary_does_not_know_is_refused_by_the_real_fmu() {
    let archive = real_fmu_with_description("powertrain", |xml| {
        let start = xml.find("guid=\"").unwrap() + "guid=\"".len();
        let end = start + xml[start..].find('"').unwrap();
        format!(
            "{}{{00000000-0000-0000-0000-000000000000}}{}",
            &xml[..start],
            &xml[end..]
        )
    });
    refused_by_run_only(
        "stale-guid.fmu",
        &archive,
        "stale-guid.fmu: fmi2Instantiate of `powertrain` failed: ",
    );
    // The FMU's own message says which GUID it expected.
    let workspace = Workspace::new();
    let path = workspace.file("stale-guid.fmu", &archive);
    let output = workspace.vehsim(&[
        "run",
        "--cycle",
        "udds",
        "--powertrain-fmu",
        path.to_str().unwrap(),
    ]);
    let line = error_line(&output, "stale GUID");
    assert!(
        line.contains("{00000000-0000-0000-0000-000000000000}") && line.contains("GUID"),
        "{line}"
    );
}

#[test]
fn connections_between_incompatible_types_or_causalities_are_refused() {
    // The gear command declared Real: the driver's Integer output cannot feed it.
    let archive = real_fmu_with_description("powertrain", |xml| {
        let at = xml.find(r#"name="transmission.gearCommand""#).unwrap();
        let element = at + xml[at..].find("<Integer").unwrap();
        let end = element + xml[element..].find("/>").unwrap() + 2;
        format!("{}<Real start=\"0\"/>{}", &xml[..element], &xml[end..])
    });
    refused_by_run_only(
        "real-gear.fmu",
        &archive,
        "real-gear.fmu do not fit together: cannot connect `driver.transmission.gearCommand` → `powertrain.transmission.gearCommand`: \
         `driver.transmission.gearCommand` is Integer but `powertrain.transmission.gearCommand` is Real",
    );
    // The vehicle speed declared a local: it cannot feed the driver.
    let archive = real_fmu_with_description("powertrain", |xml| {
        let at = xml.find(r#"name="vehicle.speed""#).unwrap();
        let end = at + xml[at..].find('>').unwrap();
        let element = xml[at..end].replace(r#"causality="output""#, r#"causality="local""#);
        format!("{}{element}{}", &xml[..at], &xml[end..])
    });
    refused_by_run_only(
        "local-speed.fmu",
        &archive,
        "local-speed.fmu do not fit together: cannot connect `powertrain.vehicle.speed` → \
         `driver.vehicle.speed`: \
         `powertrain.vehicle.speed` is a local, not an output",
    );
    // The torque command declared an output: the driver cannot set it.
    let archive = real_fmu_with_description("powertrain", |xml| {
        let at = xml.find(r#"name="engine.torqueCommand""#).unwrap();
        let end = at + xml[at..].find('>').unwrap();
        let element = xml[at..end].replace(r#"causality="input""#, r#"causality="output""#);
        format!("{}{element}{}", &xml[..at], &xml[end..])
    });
    refused_by_run_only(
        "output-torque.fmu",
        &archive,
        "the destination must be an input or a tunable parameter",
    );
}

#[test]
fn the_crafted_variants_differ_from_the_real_fmu_only_in_the_description() {
    // Guards the helpers: an unedited copy runs.
    let workspace = Workspace::new();
    let copy = zip(&unzip(&real_fmu("powertrain")));
    let path = workspace.file("copy.fmu", &copy);
    let out = workspace.path("out");
    let output = workspace.vehsim(&[
        "run",
        "--cycle",
        "udds",
        "--stop",
        "1",
        "--powertrain-fmu",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(workspace.leftovers(), Vec::<String>::new());
}
