//! Co-simulation speed through the real FMU binaries: time per coupled macro step
//! (plant + controller, set/doStep/get on each, Gauss-Seidel) on one core, the
//! whole default study's wall time, and the process's peak resident memory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use beam::BeamSet;

use crate::paper::{self, JobProbes, PaperFmus, StudyOptions};
use crate::stats::median;
use crate::study::{FaultCase, Mode, RunAccumulator};
use cosim::error::{Error, Result};
use cosim::master::{Ordering, System, SystemSpec, Value};

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchFigures {
    /// Median over repeats of the time of one coupled macro step, the connected
    /// outputs read (ns).
    pub macro_step_ns_median: f64,
    pub macro_step_ns_min: f64,
    /// The same with the study's probes (`plant.y`, `controller.fault_detected`)
    /// read every step too: the loop the fmpy figure runs (ns).
    pub probed_step_ns_median: f64,
    /// The probes fed to the study's per-step accumulator, as a study job runs (ns).
    pub study_step_ns_median: f64,
    /// Median time to instantiate and initialize the plant and the controller
    /// (ms): a study job pays it once.
    pub init_ms_median: f64,
    pub repeats: usize,
    pub steps_per_repeat: u64,
    /// End of the timed runs (s): the study's stop time unless limited.
    pub stop_time: f64,
    /// The parameters set on the plant beyond the study's, as read back from
    /// the instance after initialization.
    pub plant_params: ParamValues,
    /// The same for the controller.
    pub controller_params: ParamValues,
    /// Wall time of the whole default study, outputs included (s).
    pub study_wall_seconds: Option<f64>,
    pub study_jobs: Option<usize>,
    pub study_coupled_steps: Option<u64>,
    pub study_threads: Option<usize>,
    /// VmHWM of this process (MiB).
    pub peak_rss_mib: Option<f64>,
    /// fmpy driving the same two FMUs with the same loop in Python, if asked for.
    pub fmpy: Option<FmpyFigures>,
    /// The coupled macro step of another setting (another FMU folder, other
    /// controller parameters), alternated run by run with this one, if asked for.
    pub compared: Option<ComparedFigures>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct ComparedFigures {
    /// The folder of the other setting's FMUs.
    pub fmus: PathBuf,
    /// Its controller parameters beyond the study's, read back after initialization.
    pub controller_params: ParamValues,
    /// Median macro step of the other setting (ns).
    pub macro_step_ns_median: f64,
    /// Median macro step of the bench's own setting in the same alternated runs (ns).
    pub reference_ns_median: f64,
    /// The first over the second.
    pub ratio: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct FmpyFigures {
    pub steps: u64,
    pub ns_per_step: f64,
    /// fmpy's time per step over the harness's on the same loop
    /// ([`BenchFigures::probed_step_ns_median`]).
    pub ratio: f64,
    /// Largest |difference| of y and u between fmpy and the harness after `steps`.
    pub max_abs_difference: f64,
}

/// The same system and call sequence as a study job, driven by fmpy's FMU2Slave.
const FMPY_SCRIPT: &str = r#"
import json, sys, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
spec = json.loads(sys.argv[1])
inst = {}
for name, path, values in spec["instances"]:
    md = read_model_description(path)
    vrs = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.instantiate()
    f.setupExperiment(startTime=0.0, stopTime=spec["stop"])
    for var, value in values:
        vr, ty = vrs[var]
        if ty == "Real":
            f.setReal([vr], [float(value)])
        else:
            f.setInteger([vr], [int(value)])
    inst[name] = (f, vrs)
for f, _ in inst.values():
    f.enterInitializationMode()
for f, _ in inst.values():
    f.exitInitializationMode()
plant, pv = inst["plant"]
ctrl, cv = inst["controller"]
P_U, P_OUT = [pv["u"][0]], [pv["ym"][0], pv["y"][0]]
C_YM, C_U, C_FD = [cv["ym"][0]], [cv["u"][0]], [cv["fault_detected"][0]]
ym, y = plant.getReal(P_OUT)
u = ctrl.getReal(C_U)[0]
fd = ctrl.getBoolean(C_FD)[0]
n, h = spec["steps"], spec["step"]
start = time.perf_counter()
for k in range(n):
    t = k * h
    plant.setReal(P_U, [u])
    plant.doStep(t, h)
    ym, y = plant.getReal(P_OUT)
    ctrl.setReal(C_YM, [ym])
    ctrl.doStep(t, h)
    u = ctrl.getReal(C_U)[0]
    fd = ctrl.getBoolean(C_FD)[0]
elapsed = time.perf_counter() - start
print(json.dumps({"ns_per_step": elapsed * 1e9 / n, "y": y, "u": u}))
"#;

/// Runs [`FMPY_SCRIPT`] with `python` for `steps` steps (at most the run) of
/// `setting` and compares its final y
/// and u with the harness's after the same steps.
pub fn fmpy_figures(
    python: &Path,
    fmus_dir: &Path,
    setting: &Setting,
    steps: u64,
    harness_ns: f64,
) -> Result<FmpyFigures> {
    let cfg = &setting.config();
    let h = StudyOptions::default().step;
    let steps = steps.min(paper::step_count(cfg.stop_time, h)?);
    let spec = benchmark_loop(setting, cfg);
    let json_value = |v: &cosim::master::Value| match v {
        cosim::master::Value::Real(x) => serde_json::json!(x),
        cosim::master::Value::Integer(i) => serde_json::json!(i),
        cosim::master::Value::Boolean(b) => serde_json::json!(i32::from(*b)),
        cosim::master::Value::String(s) => serde_json::json!(s),
    };
    let instances: Vec<serde_json::Value> = spec
        .instances
        .iter()
        .zip([paper::PLANT_FMU, paper::CONTROLLER_FMU])
        .map(|(i, file)| {
            let values: Vec<serde_json::Value> = i
                .start_values
                .iter()
                .map(|(n, v)| serde_json::json!([n, json_value(v)]))
                .collect();
            serde_json::json!([i.name, fmus_dir.join(file).to_string_lossy(), values])
        })
        .collect();
    let arg = serde_json::json!({"instances": instances, "stop": cfg.stop_time, "steps": steps, "step": h});
    let output = std::process::Command::new(python)
        .arg("-c")
        .arg(FMPY_SCRIPT)
        .arg(arg.to_string())
        .output()
        .map_err(|e| Error::io(python, "cannot run the Python interpreter", e))?;
    if !output.status.success() {
        return Err(Error::config(
            format!("fmpy comparison ({})", python.display()),
            String::from_utf8_lossy(&output.stderr).trim().to_owned(),
        ));
    }
    let reply: serde_json::Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| Error::config("fmpy comparison", format!("unreadable reply: {e}")))?;
    let field = |name: &str| {
        reply[name]
            .as_f64()
            .ok_or_else(|| Error::config("fmpy comparison", format!("reply lacks '{name}'")))
    };
    let (ns, y_py, u_py) = (field("ns_per_step")?, field("y")?, field("u")?);

    let mut system = System::instantiate(&spec, 0.0, Some(cfg.stop_time), None)?;
    system.initialize()?;
    let p = JobProbes::of(&system)?;
    for k in 0..steps {
        system.step(k as f64 * h, h)?;
    }
    let diff = (system.real(p.y) - y_py)
        .abs()
        .max((system.real(p.u) - u_py).abs());
    Ok(FmpyFigures {
        steps,
        ns_per_step: ns,
        ratio: ns / harness_ns,
        max_abs_difference: diff,
    })
}

/// Peak resident set size (VmHWM from /proc/self/status), in MiB.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib / 1024.0)
}

/// Steps of the fmpy comparison (2 s of simulated time: Python needs some
/// microseconds per step).
const FMPY_STEPS: u64 = 20_000;

/// The median; NaN (null in the JSON) when nothing was timed (`--repeats 0`).
fn median_or_nan(values: &[f64]) -> f64 {
    median(values).unwrap_or(f64::NAN)
}

/// What a timed loop reads after each step, besides stepping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reads {
    /// The connected outputs only (`plant.ym`, `controller.u`): the coupled
    /// macro step itself.
    Connections,
    /// Also the study's probes `plant.y` and `controller.fault_detected`, as the
    /// fmpy loop does.
    Probes,
    /// The probes fed to the study's per-step accumulator, as a study job runs.
    Accumulator,
}

/// What a timed loop runs: the FMUs, the parameters set beyond the study's
/// (later ones replace earlier ones of the same name), and the end of the run.
#[derive(Clone, Debug)]
pub struct Setting {
    pub fmus: PaperFmus,
    pub plant: Vec<(String, Value)>,
    pub controller: Vec<(String, Value)>,
    /// None: the study's stop time.
    pub stop_time: Option<f64>,
}

impl Setting {
    /// The study's own loop through `fmus`.
    pub fn study(fmus: PaperFmus) -> Setting {
        Setting {
            fmus,
            plant: Vec::new(),
            controller: Vec::new(),
            stop_time: None,
        }
    }

    /// The study's configuration, ending at this setting's stop time.
    fn config(&self) -> crate::study::StudyConfig {
        let mut cfg = StudyOptions::default().config;
        if let Some(stop) = self.stop_time {
            cfg.stop_time = stop;
        }
        cfg
    }
}

/// Times `repeats` full runs (0..stop at the study's step) of the nominal plant
/// with the scheduling controller and the fixed fault, reading `reads`; the
/// instances are created and initialized outside the timed loop.
pub fn time_macro_steps(
    setting: &Setting,
    repeats: usize,
    reads: Reads,
) -> Result<(Vec<f64>, Vec<f64>, u64)> {
    let cfg = &setting.config();
    let h = StudyOptions::default().step;
    let n = paper::step_count(cfg.stop_time, h)?;
    let mut spec = benchmark_loop(setting, cfg);
    if reads == Reads::Connections {
        spec.probes.clear();
    }
    let mut per_step = Vec::with_capacity(repeats);
    let mut init_ms = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let init_clock = Instant::now();
        let mut system = System::instantiate(&spec, 0.0, Some(cfg.stop_time), None)?;
        system.initialize()?;
        init_ms.push(init_clock.elapsed().as_secs_f64() * 1e3);
        // Every name resolved before the clock starts.
        let u = system.probe(&paper::ProbeNames::default().u)?;
        let probes = match reads {
            Reads::Connections => None,
            Reads::Probes | Reads::Accumulator => Some(JobProbes::of(&system)?),
        };
        let mut acc = RunAccumulator::new(cfg);
        let clock = Instant::now();
        match (reads, probes) {
            (Reads::Probes, Some(p)) => {
                let mut sink = 0.0;
                for k in 0..n {
                    system.step(k as f64 * h, h)?;
                    sink +=
                        system.real(p.y) + f64::from(u8::from(system.boolean(p.fault_detected)));
                }
                std::hint::black_box(sink);
            }
            (Reads::Accumulator, Some(p)) => {
                for k in 0..n {
                    system.step(k as f64 * h, h)?;
                    acc.on_step(
                        (k + 1) as f64 * h,
                        system.real(p.y),
                        system.real(p.u),
                        system.boolean(p.fault_detected),
                    );
                }
            }
            _ => {
                let mut sink = 0.0;
                for k in 0..n {
                    system.step(k as f64 * h, h)?;
                    sink += system.real(u);
                }
                std::hint::black_box(sink);
            }
        }
        let elapsed = clock.elapsed().as_secs_f64();
        std::hint::black_box(acc.finish());
        per_step.push(elapsed * 1e9 / n as f64);
    }
    Ok((per_step, init_ms, n))
}

/// The macro step of `other` against `own`, one run of each in turn, so that
/// the machine's load weighs on both alike.
pub(crate) fn compare_macro_steps(
    own_setting: &Setting,
    other: &Setting,
    other_dir: &Path,
    repeats: usize,
) -> Result<ComparedFigures> {
    let (mut own, mut theirs) = (Vec::new(), Vec::new());
    for _ in 0..repeats.max(1) {
        own.extend(time_macro_steps(own_setting, 1, Reads::Connections)?.0);
        theirs.extend(time_macro_steps(other, 1, Reads::Connections)?.0);
    }
    let (mine, other_ns) = (median_or_nan(&own), median_or_nan(&theirs));
    Ok(ComparedFigures {
        fmus: other_dir.to_path_buf(),
        controller_params: read_back(other)?.1,
        macro_step_ns_median: other_ns,
        reference_ns_median: mine,
        ratio: other_ns / mine,
    })
}

/// Parameters and the values an instance holds.
pub type ParamValues = Vec<(String, f64)>;

/// The parameters `setting` sets beyond the study's, as the plant's and the
/// controller's instances hold them after initialization.
fn read_back(setting: &Setting) -> Result<(ParamValues, ParamValues)> {
    let cfg = setting.config();
    let mut system = System::instantiate(
        &benchmark_loop(setting, &cfg),
        0.0,
        Some(cfg.stop_time),
        None,
    )?;
    system.initialize()?;
    let mut read = |index: usize, fmu: &cosim::fmi::Fmu, names: &[(String, Value)]| {
        let instance = system
            .instances_mut()
            .get_mut(index)
            .ok_or_else(|| Error::config("bench", "the benchmark loop lacks an instance"))?;
        names
            .iter()
            .map(|(name, _)| {
                let var = fmu.lookup(name, "bench")?;
                let value = match var.base {
                    cosim::fmi::BaseType::Real => {
                        let mut x = [0.0];
                        instance.get_real(&[var.vr], &mut x)?;
                        x[0]
                    }
                    cosim::fmi::BaseType::Integer | cosim::fmi::BaseType::Enumeration => {
                        let mut i = [0];
                        instance.get_integer(&[var.vr], &mut i)?;
                        f64::from(i[0])
                    }
                    cosim::fmi::BaseType::Boolean => {
                        let mut b = [0];
                        instance.get_boolean(&[var.vr], &mut b)?;
                        f64::from(u8::from(b[0] != 0))
                    }
                    cosim::fmi::BaseType::String => f64::NAN,
                };
                Ok((name.clone(), value))
            })
            .collect::<Result<Vec<_>>>()
    };
    let plant = read(0, &setting.fmus.plant, &setting.plant)?;
    let controller = read(1, &setting.fmus.controller, &setting.controller)?;
    Ok((plant, controller))
}

/// What `harness bench` measures.
#[derive(Clone, Debug)]
pub struct BenchRequest<'a> {
    pub fmus_dir: &'a Path,
    /// The loop timed (its FMUs are those of `fmus_dir`).
    pub setting: Setting,
    pub repeats: usize,
    /// Run the whole default study into a temporary folder.
    pub study: bool,
    /// With `study`: also its model-bank runs (as `harness reproduce` does
    /// unless `--skip-bank`).
    pub study_bank: bool,
    pub threads: Option<usize>,
    pub fmpy_python: Option<&'a Path>,
    /// Another setting whose macro step is timed alternated with `setting`,
    /// with the folder of its FMUs.
    pub compare: Option<(Setting, &'a Path)>,
}

/// All bench figures.
pub fn run_bench(request: &BenchRequest<'_>) -> Result<BenchFigures> {
    let BenchRequest {
        fmus_dir,
        setting,
        repeats,
        study,
        study_bank,
        threads,
        fmpy_python,
        compare,
    } = request;
    let repeats = *repeats;
    let (plant_params, controller_params) = read_back(setting)?;
    let (plain, init_ms, n) = time_macro_steps(setting, repeats, Reads::Connections)?;
    let (probed, _, _) = time_macro_steps(setting, repeats, Reads::Probes)?;
    let (with_acc, _, _) = time_macro_steps(setting, repeats, Reads::Accumulator)?;
    let min = plain.iter().copied().fold(f64::INFINITY, f64::min);
    let mut figures = BenchFigures {
        macro_step_ns_median: median_or_nan(&plain),
        macro_step_ns_min: min,
        probed_step_ns_median: median_or_nan(&probed),
        study_step_ns_median: median_or_nan(&with_acc),
        init_ms_median: median_or_nan(&init_ms),
        repeats: plain.len(),
        steps_per_repeat: n,
        stop_time: setting.config().stop_time,
        plant_params,
        controller_params,
        study_wall_seconds: None,
        study_jobs: None,
        study_coupled_steps: None,
        study_threads: None,
        peak_rss_mib: None,
        fmpy: None,
        compared: None,
    };
    if let Some((other, other_dir)) = compare {
        figures.compared = Some(compare_macro_steps(setting, other, other_dir, repeats)?);
    }
    if let Some(python) = fmpy_python {
        figures.fmpy = Some(fmpy_figures(
            python,
            fmus_dir,
            setting,
            FMPY_STEPS,
            figures.probed_step_ns_median,
        )?);
    }
    if *study {
        let out = tempfile::Builder::new()
            .prefix("harness-bench-")
            .tempdir()
            .map_err(|e| Error::io(PathBuf::from("temporary folder"), "cannot create", e))?;
        let options = StudyOptions {
            threads: *threads,
            progress: false,
            bank: *study_bank,
            ..StudyOptions::default()
        };
        let clock = Instant::now();
        let (run, _) = paper::reproduce(fmus_dir, out.path(), &options, false)?;
        figures.study_wall_seconds = Some(clock.elapsed().as_secs_f64());
        figures.study_jobs = Some(run.jobs);
        // Every job runs the study's whole horizon, whatever the timed loop's.
        let per_job = paper::step_count(options.config.stop_time, options.step)?;
        figures.study_coupled_steps = Some(run.jobs as u64 * per_job);
        figures.study_threads = Some(run.threads);
    }
    figures.peak_rss_mib = peak_rss_mib();
    Ok(figures)
}

/// The loop every speed figure is measured on: the centre plant with the
/// scheduling controller, fixed fault, Gauss-Seidel ordering, and the
/// setting's parameters.
fn benchmark_loop(setting: &Setting, cfg: &crate::study::StudyConfig) -> SystemSpec {
    let mut spec = paper::job_spec(
        &setting.fmus,
        &BeamSet::paper().nominal(),
        Mode::Scheduling,
        FaultCase::Fixed,
        cfg,
        Ordering::GaussSeidel,
    );
    for (instance, given) in spec
        .instances
        .iter_mut()
        .zip([&setting.plant, &setting.controller])
    {
        for (name, value) in given {
            match instance.start_values.iter_mut().find(|(n, _)| n == name) {
                Some(slot) => slot.1 = value.clone(),
                None => instance.start_values.push((name.clone(), value.clone())),
            }
        }
    }
    spec
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_rss_is_read_on_linux() {
        if cfg!(target_os = "linux") {
            let mb = peak_rss_mib().unwrap();
            assert!(mb > 0.1 && mb < 1e6, "{mb}");
        }
    }
}
