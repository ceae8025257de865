//! Builds small FMUs from C with gcc for the importer's tests, and broken ones.
#![allow(dead_code)]
// Test scaffolding: a failed build step should stop the test with its message.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

use cosim::fmi::{Fmu, InstanceOptions};
use cosim::master::{InstanceSpec, Ordering, SystemSpec, Value};

pub const TOY_GUID: &str = "{toy-guid-0001}";
const TOY_C: &str = include_str!("toy.c");
/// The toy's modelDescription.xml with `@GUID@` for its GUID; tests/python builds
/// its toy FMU from the same file.
const TOY_XML: &str = include_str!("toy.xml");
const GUID_PLACEHOLDER: &str = "@GUID@";
/// The gcc options of toy.c, shared with tests/python.
const TOY_BUILD: &str = include_str!("toy.build");

/// `text` with its one occurrence of `old` replaced by `new`.
fn swap(text: &str, old: &str, new: &str) -> String {
    assert!(text.contains(old), "toy.xml lacks {old:?}");
    text.replacen(old, new, 1)
}

/// The variables of the toy FMU (value references as in toy.c): its
/// `<ModelVariables>` and `<ModelStructure>`.
pub fn toy_variables() -> String {
    let from = TOY_XML
        .find("  <ModelVariables>")
        .expect("toy.xml has ModelVariables");
    let to = TOY_XML
        .find("</fmiModelDescription>")
        .expect("toy.xml is closed");
    TOY_XML[from..to].to_owned()
}

/// A complete modelDescription.xml for the toy FMU.
pub fn toy_description(guid: &str) -> String {
    TOY_XML.replace(GUID_PLACEHOLDER, guid)
}

/// The toy's `<CoSimulation>` element (one line) with another model identifier.
pub fn cs_element(model_identifier: &str) -> String {
    let from = TOY_XML
        .find("  <CoSimulation ")
        .expect("toy.xml has CoSimulation");
    let to = from + TOY_XML[from..].find('\n').expect("line end") + 1;
    swap(
        &TOY_XML[from..to],
        r#"modelIdentifier="Toy""#,
        &format!(r#"modelIdentifier="{model_identifier}""#),
    )
}

/// The toy's description with another FMI version, interface element (the
/// `<CoSimulation>` line) and variables.
pub fn description(version: &str, guid: &str, interface: &str, variables: &str) -> String {
    let xml = swap(
        &toy_description(guid),
        r#"fmiVersion="2.0""#,
        &format!(r#"fmiVersion="{version}""#),
    );
    let xml = swap(&xml, &cs_element("Toy"), interface);
    swap(&xml, &toy_variables(), variables)
}

/// The value of `key = ...` in toy.build, split into arguments.
fn build_args(key: &str) -> Vec<&'static str> {
    TOY_BUILD
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .find_map(|l| {
            let (k, v) = l.split_once('=')?;
            (k.trim() == key).then(|| v.split_whitespace().collect())
        })
        .unwrap_or_else(|| panic!("toy.build lacks {key}"))
}

/// Compiles toy.c into `out` with extra gcc flags.
pub fn compile_toy(out: &Path, flags: &[&str]) -> PathBuf {
    let dir = out.parent().expect("output has a folder");
    std::fs::create_dir_all(dir).expect("create binary folder");
    let src = dir.join("toy.c");
    std::fs::write(&src, TOY_C).expect("write toy.c");
    let status = Command::new("gcc")
        .args(build_args("cflags"))
        .arg("-o")
        .arg(out)
        .arg(&src)
        .args(flags)
        .args(build_args("libs"))
        .status()
        .expect("gcc must be installed to build the test FMUs");
    assert!(status.success(), "gcc failed on toy.c");
    std::fs::remove_file(&src).ok();
    out.to_path_buf()
}

/// An unpacked toy FMU in `dir` (created), with the given description and gcc flags.
pub fn toy_folder(dir: &Path, xml: &str, flags: &[&str]) -> PathBuf {
    std::fs::create_dir_all(dir.join("resources")).expect("create FMU folder");
    std::fs::write(dir.join("modelDescription.xml"), xml).expect("write description");
    compile_toy(&dir.join("binaries/linux64/Toy.so"), flags);
    dir.to_path_buf()
}

/// Zips a folder into `fmu` (entries relative to the folder).
pub fn zip_folder(folder: &Path, fmu: &Path) -> PathBuf {
    let bytes = cosim::fmi::archive::pack_folder(folder).expect("pack the folder");
    std::fs::write(fmu, bytes).expect("write .fmu");
    fmu.to_path_buf()
}

/// A packed, working toy FMU at `dir/Toy.fmu`.
pub fn toy_fmu(dir: &Path) -> PathBuf {
    let folder = toy_folder(&dir.join("toy_unpacked"), &toy_description(TOY_GUID), &[]);
    zip_folder(&folder, &dir.join("Toy.fmu"))
}

/// Reads a CSV into its header and rows of numbers.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut reader = csv::Reader::from_path(path).expect("open CSV");
    let header = reader
        .headers()
        .expect("CSV header")
        .iter()
        .map(str::to_owned)
        .collect();
    let rows = reader
        .records()
        .map(|r| {
            r.expect("CSV row")
                .iter()
                .map(|f| f.parse::<f64>().expect("numeric CSV field"))
                .collect()
        })
        .collect();
    (header, rows)
}

pub const TOY3_TOKEN: &str = "{toy3-token-0001}";
const TOY3_C: &str = include_str!("toy3.c");
/// The FMI 3.0 toy's modelDescription.xml with `@TOKEN@` for its instantiation
/// token; tests/python builds its FMI 3.0 toy from the same file.
const TOY3_XML: &str = include_str!("toy3.xml");

/// The FMI 3.0 headers fmi-sys ships (`fmi-standard3/headers`), found through
/// `cargo metadata`, so the toy is compiled against the headers the importer's
/// bindings come from.
pub fn fmi3_headers() -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--manifest-path"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml"))
        .output()
        .expect("run cargo metadata");
    assert!(out.status.success(), "cargo metadata failed");
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let manifest = metadata["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .find(|p| p["name"] == "fmi-sys")
        .and_then(|p| p["manifest_path"].as_str())
        .expect("fmi-sys is a dependency");
    Path::new(manifest)
        .parent()
        .expect("manifest folder")
        .join("fmi-standard3/headers")
}

/// An unpacked FMI 3.0 toy FMU in `dir` (created) with the given description.
pub fn toy3_folder(dir: &Path, xml: &str) -> PathBuf {
    let binaries = dir.join("binaries/x86_64-linux");
    std::fs::create_dir_all(&binaries).expect("create FMU folder");
    std::fs::create_dir_all(dir.join("resources")).expect("create FMU folder");
    std::fs::write(dir.join("modelDescription.xml"), xml).expect("write description");
    let src = binaries.join("toy3.c");
    std::fs::write(&src, TOY3_C).expect("write toy3.c");
    let include = format!("-I{}", fmi3_headers().display());
    let status = Command::new("gcc")
        .args(build_args("cflags"))
        .arg(include)
        .arg("-o")
        .arg(binaries.join("Toy3.so"))
        .arg(&src)
        .args(build_args("libs"))
        .status()
        .expect("gcc must be installed to build the test FMUs");
    assert!(status.success(), "gcc failed on toy3.c");
    std::fs::remove_file(&src).ok();
    dir.to_path_buf()
}

/// A packed, working FMI 3.0 toy FMU at `dir/Toy3.fmu`.
pub fn toy3_fmu(dir: &Path) -> PathBuf {
    let xml = TOY3_XML.replace("@TOKEN@", TOY3_TOKEN);
    let folder = toy3_folder(&dir.join("toy3_unpacked"), &xml);
    zip_folder(&folder, &dir.join("Toy3.fmu"))
}

/// An instance of `fmu` with start values.
pub fn toy_instance(fmu: &Fmu, name: &str, values: &[(&str, Value)]) -> InstanceSpec {
    InstanceSpec {
        name: name.to_owned(),
        fmu: fmu.clone(),
        start_values: values
            .iter()
            .map(|(n, v)| ((*n).to_owned(), v.clone()))
            .collect(),
    }
}

/// A system of one instance `toy` of `fmu`, reading `probes` every step.
pub fn single(fmu: &Fmu, values: &[(&str, Value)], probes: &[&str]) -> SystemSpec {
    SystemSpec {
        context: "test".to_owned(),
        instances: vec![toy_instance(fmu, "toy", values)],
        connections: Vec::new(),
        probes: probes.iter().map(|p| (*p).to_owned()).collect(),
        ordering: Ordering::GaussSeidel,
        options: InstanceOptions::default(),
    }
}
