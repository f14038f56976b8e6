//! Crafted FMUs for the tests of refusals and faults: C test FMUs from `tests/fixtures`
//! compiled here (with `$CC`, else `cc`) and packed as `.fmu` archives, variants of the real
//! FMUs with an edited model description, and the `vehsim` binary run with its temporary
//! folder redirected, so that a test can see what it leaves behind.

#![allow(dead_code)] // Each test binary uses a part of the helpers.

use std::fs;
use std::io::{Cursor, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use tempfile::TempDir;

pub const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

/// A zip archive of `entries` (name, contents); names ending in `/` are folders.
pub fn zip(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut writer = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default();
    for (name, contents) in entries {
        if name.ends_with('/') {
            writer.add_directory(name.as_str(), options).unwrap();
        } else {
            writer.start_file(name.as_str(), options).unwrap();
            writer.write_all(contents).unwrap();
        }
    }
    writer.finish().unwrap().into_inner()
}

/// The entries of a zip archive, in order.
pub fn unzip(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
    (0..archive.len())
        .map(|i| {
            let mut file = archive.by_index(i).unwrap();
            let mut contents = Vec::new();
            file.read_to_end(&mut contents).unwrap();
            (file.name().to_owned(), contents)
        })
        .collect()
}

/// `target/fmu/<name>.fmu` as the build script packaged it.
pub fn real_fmu(name: &str) -> Vec<u8> {
    fs::read(Path::new(env!("VEHSIM_FMU_DIR")).join(format!("{name}.fmu"))).unwrap()
}

/// The real FMU `name` with its modelDescription.xml passed through `edit`.
pub fn real_fmu_with_description(name: &str, edit: impl Fn(&str) -> String) -> Vec<u8> {
    let entries: Vec<(String, Vec<u8>)> = unzip(&real_fmu(name))
        .into_iter()
        .map(|(entry, contents)| {
            if entry == "modelDescription.xml" {
                let edited = edit(std::str::from_utf8(&contents).unwrap());
                assert_ne!(edited.as_bytes(), contents, "the edit changed nothing");
                (entry, edited.into_bytes())
            } else {
                (entry, contents)
            }
        })
        .collect();
    zip(&entries)
}

/// Compile `source` (below `tests/fixtures`) with `defines` into a shared library.
pub fn compile(source: &str, defines: &[&str], output: &Path) {
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let result = Command::new(&compiler)
        .args(["-shared", "-fPIC", "-o"])
        .arg(output)
        .arg(Path::new(FIXTURES).join(source))
        .args(defines.iter().map(|d| format!("-D{d}")))
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{compiler}`: {e}"));
    assert!(
        result.status.success(),
        "compiling {source} failed:\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
}

/// The `.fmu` archive of a C test FMU: `source` compiled as
/// `binaries/linux64/<model_identifier>.so`, with `description` as its modelDescription.xml.
pub fn c_fmu(source: &str, defines: &[&str], model_identifier: &str, description: &str) -> Vec<u8> {
    let dir = TempDir::new().unwrap();
    let library = dir.path().join(format!("{model_identifier}.so"));
    compile(source, defines, &library);
    zip(&[
        (
            "modelDescription.xml".to_owned(),
            description.as_bytes().to_vec(),
        ),
        (
            format!("binaries/linux64/{model_identifier}.so"),
            fs::read(&library).unwrap(),
        ),
        ("resources/".to_owned(), Vec::new()),
    ])
}

/// A folder for one test: `file(name, bytes)` writes into it, `tmp` is the temporary folder
/// given to the `vehsim` runs (which must be empty again when they finish).
pub struct Workspace {
    pub dir: TempDir,
    pub tmp: PathBuf,
}

impl Workspace {
    pub fn new() -> Workspace {
        let dir = TempDir::new().unwrap();
        let tmp = dir.path().join("tmp");
        fs::create_dir(&tmp).unwrap();
        Workspace { dir, tmp }
    }

    pub fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.dir.path().join(name);
        fs::write(&path, bytes).unwrap();
        path
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// `vehsim args…` in this folder, with TMPDIR pointing at `tmp`.
    pub fn vehsim(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_vehsim"))
            .args(args)
            .current_dir(self.dir.path())
            .env("TMPDIR", &self.tmp)
            .stdin(Stdio::null())
            .output()
            .expect("vehsim runs")
    }

    /// What is left in the temporary folder.
    pub fn leftovers(&self) -> Vec<String> {
        fs::read_dir(&self.tmp)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    /// Every path below the workspace (but `tmp`), relative, sorted.
    pub fn contents(&self) -> Vec<String> {
        fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
            for entry in fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                out.push(path.strip_prefix(root).unwrap().display().to_string());
                if path.is_dir() {
                    walk(root, &path, out);
                }
            }
        }
        let mut out = Vec::new();
        walk(self.dir.path(), self.dir.path(), &mut out);
        out.retain(|p| p != "tmp");
        out.sort();
        out
    }
}

/// The command failed with exactly one line on stderr, `error: …`, and no panic; returns it.
pub fn one_line_error(output: &Output, context: &str) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!output.status.success(), "{context}: succeeded");
    assert_eq!(output.status.code(), Some(1), "{context}: {stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{context}: not one line:\n{stderr}"
    );
    assert!(stderr.starts_with("error: "), "{context}: {stderr}");
    assert!(!stderr.contains("panicked"), "{context}: {stderr}");
    stderr.trim_end().to_owned()
}

/// The command failed (exit 1, no panic) and its last stderr line is `error: …`; lines before it
/// may only be messages the FMUs logged (`[Error] powertrain: …`). Returns the error line.
pub fn error_line(output: &Output, context: &str) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "{context}: {stderr}");
    assert!(!stderr.contains("panicked"), "{context}: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    let (last, before) = lines
        .split_last()
        .unwrap_or_else(|| panic!("{context}: no stderr"));
    assert!(last.starts_with("error: "), "{context}: {stderr}");
    for line in before {
        assert!(
            line.starts_with('['),
            "{context}: not an FMU message: {line}"
        );
    }
    (*last).to_owned()
}
