//! `cargo xtask ...`: the project's build, packaging and test entry points.
//!
//! - `fmu`: builds the release cdylibs and packs `target/fmu/<Model>.fmu` (FMI 2.0)
//!   and `target/fmi3/<Model>.fmu` (FMI 3.0) around the stripped binary, keeping
//!   the one with debug information as `target/fmu-debug/<Model>.so`.
//! - `test`: installs what the tests need, packs the FMUs, runs every Rust and
//!   Python test.
//! - `reproduce`: packs the FMUs and runs the paper's study (`harness reproduce`).
//! - `bench`: packs the FMUs and prints the speed figures; `--instructions`, the
//!   instructions per coupled step counted by callgrind, per function.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod instructions;

use clap::{Parser, Subcommand};
use fmu_pack::Packer;

#[derive(Parser)]
#[command(about = "Build, package and test the project")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Install the system packages the build and tests need (as root), or name them.
    Setup,
    /// Build the release cdylibs and write the FMI 2.0 FMUs to target/fmu/ and the FMI 3.0 ones to target/fmi3/.
    Fmu,
    /// Run every test of the project, Rust and Python (installs what is missing).
    Test,
    /// Build the FMUs and run the paper's study; extra arguments go to `harness reproduce`.
    Reproduce {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Build the FMUs and print the speed benchmarks.
    Bench {
        /// Instead, count the instructions of a coupled step with callgrind
        /// (machine-independent), with the functions they go to.
        #[arg(long)]
        instructions: bool,
    },
}

/// One FMU of the project: its crate, model identifier and description writer.
struct FmuCrate {
    package: &'static str,
    lib: &'static str,
    model_identifier: &'static str,
    description_bin: &'static str,
}

const FMUS: [FmuCrate; 2] = [
    FmuCrate {
        package: "fmu-plant",
        lib: "libfmu_plant.so",
        model_identifier: "PiezoBeam",
        description_bin: "piezo-beam-description",
    },
    FmuCrate {
        package: "fmu-controller",
        lib: "libfmu_controller.so",
        model_identifier: "SchedulingQFT",
        description_bin: "scheduling-qft-description",
    },
];

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned())
}

fn run(cmd: &mut Command) -> Result<()> {
    let shown = format!("{cmd:?}");
    eprintln!("+ {shown}");
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("cannot start {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed with {status}"))
    }
}

fn output(cmd: &mut Command) -> Result<Vec<u8>> {
    let shown = format!("{cmd:?}");
    let out = cmd
        .current_dir(root())
        .output()
        .map_err(|e| format!("cannot start {shown}: {e}"))?;
    if out.status.success() {
        Ok(out.stdout)
    } else {
        Err(format!(
            "{shown} failed with {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// System packages the build and tests need, with a file that shows each is there.
const SYSTEM_PACKAGES: [(&str, &str); 6] = [
    ("libclang-dev", "libclang.so, for fmi-sys's bindgen"),
    ("binutils", "strip, for the FMUs' lean binaries"),
    (
        "python3-venv",
        "the Python virtual environment of the fmpy tests",
    ),
    (
        "libfontconfig-dev",
        "font lookup for the figures' text (plotters)",
    ),
    ("fonts-dejavu-core", "the font of the figures"),
    (
        "valgrind",
        "callgrind, for the instruction counts of `cargo xtask bench --instructions`",
    ),
];

fn package_installed(name: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", name])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
        .unwrap_or(false)
}

/// Installs missing system packages when running as root, else names the command.
fn ensure_system_packages() -> Result<()> {
    if Command::new("dpkg-query")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("note: not a Debian system; make sure libclang, python3 venv and a TrueType font are installed");
        return Ok(());
    }
    let missing: Vec<&str> = SYSTEM_PACKAGES
        .iter()
        .filter(|(p, _)| !package_installed(p))
        .map(|(p, _)| *p)
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let is_root = output(Command::new("id").arg("-u"))
        .map(|o| String::from_utf8_lossy(&o).trim() == "0")
        .unwrap_or(false);
    let install = format!("apt-get install -y {}", missing.join(" "));
    if !is_root {
        return Err(format!(
            "missing system packages: {}; install them with: sudo apt-get update && sudo {install}",
            missing.join(", ")
        ));
    }
    run(Command::new("apt-get").args(["update", "-qq"]))?;
    run(Command::new("apt-get")
        .args(["install", "-y", "-qq"])
        .args(&missing)
        .env("DEBIAN_FRONTEND", "noninteractive"))
}

/// The two archives of each model, FMI 2.0 and FMI 3.0: folder, binary platform folder
/// and the description binary's argument.
struct Flavour {
    dir: &'static str,
    platform: &'static str,
    description_args: &'static [&'static str],
}

const FLAVOURS: [Flavour; 2] = [
    Flavour {
        dir: "target/fmu",
        platform: "linux64",
        description_args: &[],
    },
    Flavour {
        dir: "target/fmi3",
        platform: "x86_64-linux",
        description_args: &["--fmi3"],
    },
];

/// Writes the `.fmu` of `f` to `file`: its description, its binary, and the crate's
/// `documentation/` and `resources/` folders.
fn pack(
    file: fs::File,
    f: &FmuCrate,
    flavour: &Flavour,
    xml: &[u8],
    binary: &[u8],
) -> fmu_pack::Result<()> {
    let mut fmu = Packer::new(file);
    fmu.add_file("modelDescription.xml", xml)?;
    fmu.add_file(
        &format!("binaries/{}/{}.so", flavour.platform, f.model_identifier),
        binary,
    )?;
    let crate_dir = root().join(f.package);
    fmu.add_tree(&crate_dir.join("documentation"), "documentation")?;
    fmu.add_tree(&crate_dir.join("resources"), "resources")?;
    fmu.finish()?;
    Ok(())
}

/// The release binary of `f` without its debug information and symbol table
/// (the dynamic symbols an importer looks up stay); the binary as built, with
/// its debug information, is kept as `target/fmu-debug/<Model>.so`.
fn lean_binary(f: &FmuCrate) -> Result<Vec<u8>> {
    let lib = root().join("target/release").join(f.lib);
    let debug_dir = root().join("target/fmu-debug");
    fs::create_dir_all(&debug_dir).map_err(|e| format!("{}: {e}", debug_dir.display()))?;
    let debug = debug_dir.join(format!("{}.so", f.model_identifier));
    fs::copy(&lib, &debug).map_err(|e| format!("{} -> {}: {e}", lib.display(), debug.display()))?;
    let stripped = debug_dir.join(format!("{}.stripped.so", f.model_identifier));
    run(Command::new("strip")
        .arg("--strip-all")
        .arg("-o")
        .arg(&stripped)
        .arg(&debug))?;
    let binary = fs::read(&stripped).map_err(|e| format!("{}: {e}", stripped.display()))?;
    fs::remove_file(&stripped).map_err(|e| format!("{}: {e}", stripped.display()))?;
    Ok(binary)
}

/// Builds the cdylibs and writes each `.fmu`, FMI 2.0 and FMI 3.0.
fn build_fmus() -> Result<Vec<PathBuf>> {
    let mut build = Command::new(cargo());
    build.args(["build", "--release"]);
    for f in &FMUS {
        build.args(["-p", f.package]);
    }
    run(&mut build)?;
    let release = root().join("target/release");
    let mut written = Vec::new();
    for f in &FMUS {
        let binary = lean_binary(f)?;
        for flavour in &FLAVOURS {
            let out_dir = root().join(flavour.dir);
            fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
            let xml = output(
                Command::new(release.join(f.description_bin)).args(flavour.description_args),
            )?;
            let path = out_dir.join(format!("{}.fmu", f.model_identifier));
            let tmp = path.with_extension("fmu.partial");
            let file = fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
            pack(file, f, flavour, &xml, &binary).map_err(|e| format!("{}: {e}", tmp.display()))?;
            fs::rename(&tmp, &path).map_err(|e| format!("{}: {e}", path.display()))?;
            eprintln!("wrote {}", path.display());
            written.push(path);
        }
    }
    Ok(written)
}

/// The Python virtual environment of the fmpy tests, created on first use from
/// the pinned requirements.
fn python_env() -> Result<PathBuf> {
    let venv = root().join("target/venv");
    let python = venv.join("bin/python");
    let requirements = root().join("tests/python/requirements.txt");
    let stamp = venv.join(".requirements");
    let wanted = fs::read_to_string(&requirements)
        .map_err(|e| format!("{}: {e}", requirements.display()))?;
    if fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) && python.exists() {
        return Ok(python);
    }
    run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    run(Command::new(&python).args(["-m", "pip", "install", "-q", "--upgrade", "pip"]))?;
    run(Command::new(&python)
        .args(["-m", "pip", "install", "-q", "-r"])
        .arg(&requirements))?;
    fs::write(&stamp, wanted).map_err(|e| format!("{}: {e}", stamp.display()))?;
    Ok(python)
}

fn test() -> Result<()> {
    ensure_system_packages()?;
    build_fmus()?;
    let python = python_env()?;
    run(Command::new(cargo()).args(["build", "--release", "-p", "harness"]))?;
    run(Command::new(cargo())
        .args(["test", "--workspace", "--profile", "test-release"])
        .env("FMPY_PYTHON", &python))?;
    run(Command::new(&python)
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("HARNESS", root().join("target/release/harness")))
}

fn reproduce(args: &[String]) -> Result<()> {
    ensure_system_packages()?;
    build_fmus()?;
    run(Command::new(cargo())
        .args(["run", "--release", "-p", "harness", "--", "reproduce"])
        .args(args))
}

fn bench(instructions: bool) -> Result<()> {
    ensure_system_packages()?;
    build_fmus()?;
    if instructions {
        run(Command::new(cargo()).args(["build", "--release", "-p", "harness"]))?;
        return instructions::bench();
    }
    run(Command::new(cargo()).args(["bench", "--workspace"]))?;
    run(Command::new(cargo()).args(["run", "--release", "-p", "harness", "--", "bench"]))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Setup => ensure_system_packages(),
        Cmd::Fmu => build_fmus().map(|_| ()),
        Cmd::Test => test(),
        Cmd::Reproduce { args } => reproduce(&args),
        Cmd::Bench { instructions } => bench(instructions),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
