//! `cargo xtask bench --instructions`: the instructions of one coupled macro step,
//! counted by callgrind, which gives the same figure on a loaded or an idle
//! machine (wall-clock figures on a shared machine do not hold from one run to
//! the next).
//!
//! `harness bench --no-study --repeats 1` runs its three loops of the paper's
//! closed loop (connections, probes, the study's loop) with only
//! `cosim::master::system::System::step` counted (`--toggle-collect`), once
//! through the FMI 2.0 FMUs and once through the FMI 3.0 ones; the FMUs are the
//! project's, unpacked with their binaries as built (debug information kept), so
//! that the table names the functions inside the FMUs too. Then the Monte Carlo
//! scenario `scenarios/fixed_scheduling_mc.toml` with a few runs, whole process,
//! one thread: what a study pays per step beyond the bare step.

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{output, root, Flavour, Result, FLAVOURS, FMUS};

/// What callgrind counts in the bench: the macro step, every call inside it.
const STEP_FUNCTION: &str = "cosim::master::system::System::step";

/// Runs of the Monte Carlo scenario counted whole (its envelope of the
/// worst-case plant is computed once per process: more runs share it).
const MC_RUNS: u64 = 20;

/// Functions shown in the table: those over this share of the step.
const SHOWN_SHARE: f64 = 0.01;

/// Prints the instructions per coupled step; an error if valgrind is missing.
pub fn bench() -> Result<()> {
    if Command::new("valgrind").arg("--version").output().is_err() {
        return Err("valgrind is not installed (cargo xtask setup installs it)".to_owned());
    }
    let work = root().join("target/bench-instructions");
    fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let harness = root().join("target/release/harness");
    let mut per_step = Vec::new();
    for flavour in &FLAVOURS {
        let fmus = unpacked_with_symbols(flavour, &work)?;
        let out = work.join(format!("callgrind.{}.out", label(flavour).replace(' ', "")));
        let report = output(
            Command::new("valgrind")
                .arg("--tool=callgrind")
                .arg(format!("--callgrind-out-file={}", out.display()))
                .arg(format!("--toggle-collect={STEP_FUNCTION}"))
                .arg(&harness)
                .args(["--json", "bench", "--no-study", "--repeats", "1", "--fmus"])
                .arg(&fmus),
        )?;
        let figures: serde_json::Value = serde_json::from_slice(&report)
            .map_err(|e| format!("harness bench --json printed no JSON: {e}"))?;
        let steps = figures["steps_per_repeat"]
            .as_u64()
            .ok_or("harness bench --json gave no steps_per_repeat")?
            * 3;
        let (total, table) = profile(&out)?;
        let step = total as f64 / steps as f64;
        println!(
            "{}: {step:.1} instructions per coupled step ({total} in {steps} steps of {STEP_FUNCTION}, inclusive)",
            label(flavour)
        );
        for (function, ir) in table {
            let share = ir as f64 / total as f64;
            if share >= SHOWN_SHARE {
                println!(
                    "  {:>8.1}  {:>5.1}%  {function}",
                    ir as f64 / steps as f64,
                    100.0 * share
                );
            }
        }
        per_step.push(step);
    }
    if let [fmi2, fmi3] = per_step[..] {
        println!("FMI 3.0 / FMI 2.0: {:.3}", fmi3 / fmi2);
    }
    let (mc_total, mc_steps) = monte_carlo(&work, &harness)?;
    let mc = mc_total as f64 / mc_steps as f64;
    println!(
        "Monte Carlo scenario, {MC_RUNS} runs, one thread, whole process: {mc:.1} instructions per step ({mc_total} in {mc_steps} steps); {:.2}x the bare FMI 2.0 step",
        mc / per_step[0]
    );
    Ok(())
}

fn label(flavour: &Flavour) -> &'static str {
    if flavour.platform == "linux64" {
        "FMI 2.0"
    } else {
        "FMI 3.0"
    }
}

/// The FMUs of `flavour` unpacked under `work`, their binaries replaced by the
/// ones with symbols (target/fmu-debug): the folder to pass as `--fmus`.
fn unpacked_with_symbols(flavour: &Flavour, work: &Path) -> Result<PathBuf> {
    let dir = work.join(label(flavour).replace(' ', ""));
    for f in &FMUS {
        let archive = root()
            .join(flavour.dir)
            .join(format!("{}.fmu", f.model_identifier));
        let folder = dir.join(format!("{}.fmu", f.model_identifier));
        if folder.exists() {
            fs::remove_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
        }
        let file = fs::File::open(&archive).map_err(|e| format!("{}: {e}", archive.display()))?;
        zip::ZipArchive::new(file)
            .and_then(|mut z| z.extract(&folder))
            .map_err(|e| format!("{}: {e}", archive.display()))?;
        let debug = root()
            .join("target/fmu-debug")
            .join(format!("{}.so", f.model_identifier));
        let binary = folder
            .join("binaries")
            .join(flavour.platform)
            .join(format!("{}.so", f.model_identifier));
        fs::copy(&debug, &binary)
            .map_err(|e| format!("{} -> {}: {e}", debug.display(), binary.display()))?;
    }
    Ok(dir)
}

/// The total of a callgrind profile and its functions' own instructions,
/// largest first, each function named with its object's file name: read from
/// the profile itself, since `callgrind_annotate` names a function's object
/// only now and then, which would add up the two FMUs' `fmi2GetReal` as one.
fn profile(out: &Path) -> Result<(u64, Vec<(String, u64)>)> {
    let text = fs::read_to_string(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let (total, costs) = self_costs(&text);
    let total = total.ok_or_else(|| format!("{}: no totals", out.display()))?;
    let mut table: Vec<(String, u64)> = costs
        .into_iter()
        .map(|((object, function), ir)| match object.is_empty() {
            true => (function, ir),
            false => (format!("{function} ({object})"), ir),
        })
        .collect();
    table.sort_by_key(|&(_, ir)| std::cmp::Reverse(ir));
    Ok((total, table))
}

/// The `totals:` (or `summary:`) line of a callgrind profile and the own
/// instructions of each `(object file name, function)`: the cost lines under
/// each `fn=`, not the inclusive cost that follows a `calls=` line. Names are
/// compressed as `(id) name` on first use and `(id)` after.
fn self_costs(text: &str) -> (Option<u64>, HashMap<(String, String), u64>) {
    let mut names: HashMap<(&str, String), String> = HashMap::new();
    let mut resolve = |kind: &'static str, rest: &str| -> String {
        let rest = rest.trim();
        match rest.strip_prefix('(').and_then(|r| r.split_once(')')) {
            Some((id, tail)) => {
                let tail = tail.trim();
                let key = (kind, id.to_owned());
                if !tail.is_empty() {
                    names.insert(key.clone(), tail.to_owned());
                }
                names.get(&key).cloned().unwrap_or_default()
            }
            None => rest.to_owned(),
        }
    };
    let mut costs: HashMap<(String, String), u64> = HashMap::new();
    let (mut total, mut positions) = (None, 1);
    let (mut object, mut function) = (String::new(), None::<String>);
    let mut after_call = false;
    for line in text.lines() {
        let Some(first) = line.chars().next() else {
            continue;
        };
        if let Some(spec) = line.strip_prefix("positions:") {
            positions = spec.split_whitespace().count();
        } else if let Some(sum) = line
            .strip_prefix("totals:")
            .or(line.strip_prefix("summary:"))
        {
            total = sum.split_whitespace().next().and_then(|t| t.parse().ok());
        } else if let Some(rest) = line.strip_prefix("ob=") {
            let path = resolve("ob", rest);
            object = Path::new(&path)
                .file_name()
                .map(|o| o.to_string_lossy().into_owned())
                .unwrap_or_default();
        } else if let Some(rest) = line.strip_prefix("fn=") {
            function = Some(resolve("fn", rest));
        } else if let Some(rest) = line.strip_prefix("cob=") {
            resolve("ob", rest);
        } else if let Some(rest) = line.strip_prefix("cfn=") {
            resolve("fn", rest);
        } else if line.starts_with("calls=") {
            after_call = true;
        } else if first.is_ascii_digit() || matches!(first, '+' | '-' | '*') {
            if std::mem::take(&mut after_call) {
                continue;
            }
            let ir = line
                .split_whitespace()
                .nth(positions)
                .and_then(|c| c.parse::<u64>().ok());
            if let (Some(ir), Some(f)) = (ir, &function) {
                *costs.entry((object.clone(), f.clone())).or_default() += ir;
            }
        }
    }
    (total, costs)
}

/// Instructions and coupled steps of the Monte Carlo scenario with [`MC_RUNS`]
/// runs, whole process.
fn monte_carlo(work: &Path, harness: &Path) -> Result<(u64, u64)> {
    let source = root().join("scenarios/fixed_scheduling_mc.toml");
    let text = fs::read_to_string(&source).map_err(|e| format!("{}: {e}", source.display()))?;
    let fmus = root().join("target/fmu");
    let scenario: String = text
        .lines()
        .map(|l| {
            if l.starts_with("runs = ") {
                format!("runs = {MC_RUNS}")
            } else {
                l.replace("../target/fmu/", &format!("{}/", fmus.display()))
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = work.join("fixed_scheduling_mc.toml");
    fs::write(&file, scenario).map_err(|e| format!("{}: {e}", file.display()))?;
    let out = work.join("callgrind.mc.out");
    output(
        Command::new("valgrind")
            .arg("--tool=callgrind")
            .arg(format!("--callgrind-out-file={}", out.display()))
            .arg(harness)
            .arg("run")
            .arg(&file)
            .args(["--threads", "1", "--out"])
            .arg(work.join("mc_runs")),
    )?;
    let (total, _) = profile(&out)?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| format!("{}: {e}", source.display()))?;
    let experiment = |key: &str| {
        table
            .get("experiment")
            .and_then(|e| e.get(key))
            .and_then(toml::Value::as_float)
            .ok_or_else(|| format!("{}: [experiment] has no {key}", source.display()))
    };
    let (start, stop, step) = (
        experiment("start")?,
        experiment("stop")?,
        experiment("step")?,
    );
    let steps = MC_RUNS * ((stop - start) / step).round() as u64;
    Ok((total, steps))
}
