//! Every reader of untrusted input, as a function of raw bytes: the bodies of
//! the fuzz targets in `fuzz/` and of the stable tests that replay their seeds
//! and findings. Each returns normally for every input; a panic, a hang or an
//! allocation without bound is the failure a fuzzer reports.
//!
//! The readers: an FMU's `modelDescription.xml`, an FMU archive, an SSP package,
//! a scenario file, a QFT problem file, a transfer-function expression and a
//! serialized FMU state passed to `fmi2DeSerializeFMUstate`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmu_export::testing::Driver;
use fmu_export::Model;
use num_complex::Complex64;

/// A reader under test: its name (the fuzz target's and the seed folder's) and
/// its body. The serialized-state readers are generic over the model, so they
/// are not listed here (each model's FMU symbols must be linked alone).
pub type Reader = (&'static str, fn(&[u8]));

/// The readers that need no FMU model linked in.
pub const READERS: &[Reader] = &[
    ("model_description", model_description),
    ("fmu_archive", fmu_archive),
    ("ssp_package", ssp_package),
    ("scenario_toml", scenario_toml),
    ("qft_problem", qft_problem),
    ("qft_expression", qft_expression),
];

/// The workspace's root folder (seeds, regressions, built FMUs are found from it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

/// A scratch folder for the readers that take a path, made once per process.
fn scratch() -> Option<&'static Path> {
    static DIR: OnceLock<Option<tempfile::TempDir>> = OnceLock::new();
    DIR.get_or_init(|| {
        tempfile::Builder::new()
            .prefix("robustness-")
            .tempdir()
            .ok()
    })
    .as_ref()
    .map(|d| d.path())
}

/// Writes `data` to `name` in the scratch folder.
fn scratch_file(name: &str, data: &[u8]) -> Option<PathBuf> {
    let path = scratch()?.join(name);
    std::fs::write(&path, data).ok()?;
    Some(path)
}

/// A modelDescription.xml, parsed and checked by both versions' readers and as
/// the importer does.
pub fn model_description(data: &[u8]) {
    let Ok(xml) = std::str::from_utf8(data) else {
        return;
    };
    let _ = model_description::ModelDescription::from_xml(xml);
    let _ = model_description::fmi3::ModelDescription::from_xml(xml);
    if let Ok(d) = cosim::fmi::parse_description(Path::new("fuzz.fmu"), xml) {
        // What `harness info` and the master read of every variable.
        for v in &d.variables {
            let _ = d.by_name.get(&v.name);
        }
    }
}

/// An FMU archive: unpacked and its description read, its binary not loaded
/// (the loader of native code is not a reader of data).
pub fn fmu_archive(data: &[u8]) {
    if let Some(path) = scratch_file("fuzz.fmu", data) {
        let _ = cosim::fmi::describe(&path);
    }
}

/// An SSP package, read into a scenario.
pub fn ssp_package(data: &[u8]) {
    if let Some(path) = scratch_file("fuzz.ssp", data) {
        let _ = cosim::ssp::load_ssp(&path);
    }
}

/// The folder of unpacked FMUs that scenario files name (`PiezoBeam.fmu`,
/// `SchedulingQFT.fmu`, ...), from `target/fmu`; unpacked once, so that every
/// run loads the same libraries rather than a fresh copy each.
fn unpacked_fmus() -> Option<&'static Path> {
    static DIR: OnceLock<Option<PathBuf>> = OnceLock::new();
    DIR.get_or_init(|| {
        let packed = std::env::var_os("ROBUSTNESS_FMUS")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace_root().join("target/fmu"));
        let out = scratch()?.join("fmus");
        for entry in std::fs::read_dir(&packed).ok()?.flatten() {
            let name = entry.file_name();
            let Ok(file) = std::fs::File::open(entry.path()) else {
                continue;
            };
            let Ok(mut zip) = zip::ZipArchive::new(file) else {
                continue;
            };
            let _ = zip.extract(out.join(&name));
        }
        Some(out)
    })
    .as_deref()
}

/// A scenario file, read and checked; its runs enumerated as a batch would.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    if let Ok(s) = cosim::scenario::Scenario::parse(path, text, unpacked_fmus()) {
        let n = s.run_count();
        for i in [0, n / 2, n.saturating_sub(1)] {
            if i < n {
                let _ = s.spec_for(i);
                let _ = s.sweep_label(i);
            }
        }
    }
}

/// A QFT problem file, read and checked.
pub fn qft_problem(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = qft::problem::Problem::from_toml(text, "fuzz.toml") {
        for i in 0..p.cases.len().min(4) {
            let _ = p.case_family(i);
            let _ = p.case_controller(i);
        }
    }
}

/// The parameter names an expression may use, as a problem's plant declares them.
const EXPRESSION_PARAMETERS: [&str; 3] = ["k", "w", "z"];

/// A transfer-function expression, parsed, evaluated and expanded into a
/// rational function at one parameter point.
pub fn qft_expression(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let params: Vec<String> = EXPRESSION_PARAMETERS.map(String::from).to_vec();
    if let Ok(e) = qft::expr::Expr::parse(text, &params) {
        let p = [2.0, 30.0, 0.05];
        for s in [Complex64::new(0.0, 1.0), Complex64::new(0.0, 1e4)] {
            let _ = e.eval(&p, s);
        }
        let _ = e.rational(&p);
    }
}

/// A serialized FMU state passed to `fmi2DeSerializeFMUstate` of model `M`: on
/// an initialized instance, then set and stepped as an importer would. True if
/// the state was accepted and the step after it succeeded.
pub fn fmu_state<M: Model>(data: &[u8]) -> bool {
    let Some(mut d) = Driver::<M>::instantiate("fuzz", false) else {
        return false;
    };
    if d.initialize() != fmu_export::abi::STATUS_OK {
        return false;
    }
    let Ok(s) = d.deserialize(data) else {
        return false;
    };
    // The seeds are states at time 0, so a step from 0 follows most of them.
    let stepped = d.set_state(s) == fmu_export::abi::STATUS_OK
        && d.do_step(0.0, 1e-4) == fmu_export::abi::STATUS_OK;
    d.free_state(s);
    stepped
}

/// The serialized state of model `M` initialized with its defaults: the seed
/// the state fuzzers mutate.
pub fn state_seeds<M: Model>() -> Vec<Vec<u8>> {
    let mut seeds = Vec::new();
    let Some(mut d) = Driver::<M>::instantiate("seed", false) else {
        return seeds;
    };
    if d.initialize() != fmu_export::abi::STATUS_OK {
        return seeds;
    }
    if let Ok(s) = d.get_state() {
        if let Ok(bytes) = d.serialize(s) {
            seeds.push(bytes);
        }
        d.free_state(s);
    }
    seeds
}

/// The inputs committed for reader `name`: its seeds (`fuzz/seeds/<name>`) and
/// its minimized findings (`fuzz/regressions/<name>`), as `(file, bytes)`.
pub fn committed_inputs(name: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut inputs = Vec::new();
    for folder in ["fuzz/seeds", "fuzz/regressions"] {
        let dir = workspace_root().join(folder).join(name);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
            if let Ok(bytes) = std::fs::read(&f) {
                inputs.push((f, bytes));
            }
        }
    }
    inputs
}
