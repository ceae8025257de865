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
/// largest first, from `callgrind_annotate` (a function's code inlined from
/// several files, which it lists once a file, summed).
fn profile(out: &Path) -> Result<(u64, Vec<(String, u64)>)> {
    let text = output(
        Command::new("callgrind_annotate")
            .args(["--threshold=100", "--auto=no"])
            .arg(out),
    )?;
    let text = String::from_utf8_lossy(&text);
    let mut total = None;
    let mut table: Vec<(String, String, u64)> = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        let Some((count, rest)) = line.split_once(' ') else {
            continue;
        };
        let Ok(ir) = count.replace(',', "").parse::<u64>() else {
            continue;
        };
        if rest.contains("PROGRAM TOTALS") {
            total = Some(ir);
        } else if let Some((_, function)) = rest.split_once(")  ") {
            let (function, object) = tidy(function);
            match table.iter_mut().find(|(f, _, _)| *f == function) {
                Some((_, known, sum)) => {
                    *sum += ir;
                    if known.is_empty() {
                        *known = object;
                    }
                }
                None => table.push((function, object, ir)),
            }
        }
    }
    table.sort_by_key(|&(_, _, ir)| std::cmp::Reverse(ir));
    let table = table
        .into_iter()
        .map(|(function, object, ir)| match object.is_empty() {
            true => (function, ir),
            false => (format!("{function} ({object})"), ir),
        })
        .collect();
    let total = total.ok_or_else(|| format!("{}: no PROGRAM TOTALS", out.display()))?;
    Ok((total, table))
}

/// `file:function [object]` as the function and the object's file name.
fn tidy(entry: &str) -> (String, String) {
    let (place, object) = match entry.rsplit_once(" [") {
        Some((p, o)) => (p, o.trim_end_matches(']')),
        None => (entry, ""),
    };
    let function = place.split_once(':').map_or(place, |(_, f)| f);
    let object = Path::new(object)
        .file_name()
        .map(|o| o.to_string_lossy().into_owned())
        .unwrap_or_default();
    (function.to_owned(), object)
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
