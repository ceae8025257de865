//! The harness on the project's own FMUs (target/fmu, built by `cargo xtask fmu`).
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use cosim::fmi::{BaseType, Causality};
use cosim::scenario::{run_scenario, Scenario};
use harness::paper::{self, StudyOptions};
use harness::study::{FaultCase, JobKey, Mode, StudyConfig};
use support::*;

#[test]
fn the_fmus_expose_what_the_study_sets_and_reads() {
    let f = fmus();
    for name in [
        "k",
        "w1",
        "w2",
        "w3",
        "z1",
        "z2",
        "z3",
        "disturbance_amplitude",
        "disturbance_time",
        "fault_start",
        "fault_end",
        "ka_start",
        "ka_end",
        "ks_start",
        "ks_end",
    ] {
        let v = f
            .plant
            .variable(name)
            .unwrap_or_else(|| panic!("plant lacks {name}"));
        assert_eq!(
            (v.base, v.causality),
            (BaseType::Real, Causality::Parameter),
            "{name}"
        );
    }
    assert_eq!(
        f.plant.variable("fault_mode").unwrap().base,
        BaseType::Enumeration
    );
    for name in ["y", "ym"] {
        assert_eq!(f.plant.variable(name).unwrap().causality, Causality::Output);
    }
    assert_eq!(f.plant.variable("u").unwrap().causality, Causality::Input);
    assert_eq!(
        f.controller.variable("mode").unwrap().base,
        BaseType::Enumeration
    );
    assert_eq!(
        f.controller.variable("fault_detected").unwrap().base,
        BaseType::Boolean
    );
    assert_eq!(
        f.controller.variable("ym").unwrap().causality,
        Causality::Input
    );
    assert_eq!(
        f.controller.variable("u").unwrap().causality,
        Causality::Output
    );
}

/// One nominal plant per design, case (i): the figures docs/reading.md#tolerance gives
/// (32 plants, worst case) bound the nominal plant's: settling within 2 s of the
/// disturbance for every design, detection right after the fault onset and no
/// false alarm for the scheduling design, a larger peak after the fault for the
/// fault-free design than for the scheduled one.
#[test]
fn one_nominal_run_per_design_behaves_as_the_paper_says() {
    let f = fmus();
    let opts = StudyOptions {
        progress: false,
        ..StudyOptions::default()
    };
    let nominal = beam::BeamSet::paper().nominal();
    let run = |mode| {
        paper::run_job(
            &f,
            JobKey {
                mode,
                case: FaultCase::Fixed,
                plant: 0,
                detector: Default::default(),
            },
            &nominal,
            &opts,
        )
        .unwrap()
    };
    let free = run(Mode::FaultFree);
    let passive = run(Mode::Passive);
    let sched = run(Mode::Scheduling);
    for (name, r) in [
        ("fault_free", &free),
        ("passive", &passive),
        ("scheduling", &sched),
    ] {
        assert!(r.complete && r.first_non_finite.is_none(), "{name}: {r:?}");
        assert_eq!(r.steps, 100_001, "{name}");
        let settle = r.settle_after_disturbance.unwrap_or(f64::INFINITY);
        assert!(
            settle < 2.0,
            "{name}: settles after the disturbance in {settle} s"
        );
        assert!(
            r.peak_y_after_disturbance >= 0.09 && r.peak_y_after_disturbance <= 0.1 + 1e-9,
            "{name}: {}",
            r.peak_y_after_disturbance
        );
    }
    let detected = sched
        .detection_time
        .expect("the scheduling design detects the fault");
    assert!((5.0..5.2).contains(&detected), "detection at {detected}");
    assert!(!sched.false_detection);
    let settle = sched.settle_after_fault.unwrap_or(f64::INFINITY);
    assert!(
        settle < 2.0,
        "scheduling settles after the fault in {settle} s"
    );
    assert!(
        free.peak_y_after_fault > sched.peak_y_after_fault,
        "fault-free peak {} vs scheduling {}",
        free.peak_y_after_fault,
        sched.peak_y_after_fault
    );
}

#[test]
fn study_results_do_not_depend_on_the_thread_count() {
    let f = fmus();
    let run = |threads| {
        let opts = StudyOptions {
            plants: 2,
            threads: Some(threads),
            progress: false,
            ..StudyOptions::default()
        };
        let run = paper::run_study(&f, &opts).unwrap();
        assert_eq!(run.failed, 0);
        serde_json::to_string(
            &run.results
                .iter()
                .map(|(k, r)| (k, r.as_ref().unwrap()))
                .collect::<Vec<_>>(),
        )
        .unwrap()
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn the_six_scenarios_load_and_one_runs() {
    let dir = workspace().join("scenarios");
    let fmus = fmus_dir();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let scn = Scenario::load(&path, Some(&fmus)).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(scn.spec.instances.len(), 2);
            assert_eq!(scn.experiment.step, 1e-4);
            names.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    for case in ["fixed", "varying"] {
        for mode in ["fault_free", "passive", "scheduling"] {
            let name = format!("{case}_{mode}");
            assert!(names.contains(&name), "scenarios/{name}.toml is missing");
        }
    }
    let scn = Scenario::load(&dir.join("varying_scheduling.toml"), Some(&fmus)).unwrap();
    let out = tempfile::tempdir().unwrap();
    let csv_path = out.path().join("varying_scheduling.csv");
    let report = run_scenario(&scn, Some(&csv_path)).unwrap();
    assert!(report.runs[0].error.is_none(), "{:?}", report.runs[0].error);
    let (header, rows) = read_csv(&csv_path);
    assert_eq!(rows.len(), 10_001);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (t, ka, fd, active) = (
        col("time"),
        col("plant.ka"),
        col("controller.fault_detected"),
        col("controller.active_controller"),
    );
    // The ramp: ka = 0.6 at 5 s, 0.55 at 5.5 s, 0.5 from 6 s.
    let at = |time: f64| rows.iter().find(|r| (r[t] - time).abs() < 1e-9).unwrap();
    assert!((at(4.0)[ka] - 1.0).abs() < 1e-12);
    assert!((at(5.5)[ka] - 0.55).abs() < 1e-3, "{}", at(5.5)[ka]);
    assert!((at(7.0)[ka] - 0.5).abs() < 1e-12);
    assert_eq!(at(4.0)[fd], 0.0);
    assert_eq!(at(9.0)[fd], 1.0);
    assert_eq!(at(9.0)[active], 1.0);
}

#[test]
fn reproduce_writes_table1_and_the_report() {
    let out = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = run_cli(&[
        "--json",
        "reproduce",
        "--plants",
        "3",
        "--fmus",
        fmus_dir().to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    // 3 plants x 2 cases x 3 designs, and the scheduling design with the bank detector.
    assert_eq!(report["jobs"], 24);
    assert_eq!(report["failed"], 0);
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("table1.json")).unwrap())
            .unwrap();
    for mode in ["passive", "scheduling", "fault_free"] {
        for case in ["fixed", "varying"] {
            let n1 = table[mode][case]["norm1"].as_f64().unwrap();
            let n2 = table[mode][case]["norm2"].as_f64().unwrap();
            assert!(
                n1 > 100.0 && n2 > 1.0 && n2 < n1,
                "{mode} {case}: {n1} {n2}"
            );
        }
    }
    assert!(out.path().join("report.md").is_file());
}

/// A study interrupted by SIGINT once its first job has finished exits with 130
/// and leaves outputs that agree with each other and cover the jobs that finished.
#[test]
fn interrupted_study_keeps_what_finished() {
    use std::io::{BufRead, BufReader};
    let out = tempfile::tempdir().unwrap();
    let jobs = 3072;
    let mut child = harness()
        // 512 plants x 6 = 3072 jobs on one thread: far from done at the first
        // job's end, however fast the machine is.
        .args([
            "reproduce",
            "--plants",
            "512",
            "--threads",
            "1",
            "--skip-qft",
            "--skip-bank",
        ])
        .arg("--fmus")
        .arg(fmus_dir())
        .arg("--out")
        .arg(out.path())
        .env(harness::progress::PROGRESS_ENV, "lines")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (first_job, finished) = std::sync::mpsc::channel();
    // Reads stderr to its end, so the study never blocks on a full pipe.
    let reader = std::thread::spawn(move || {
        let mut lines = Vec::new();
        for line in BufReader::new(stderr).lines() {
            let line = line.unwrap();
            if line.contains("jobs finished") {
                let _ = first_job.send(());
            }
            lines.push(line);
        }
        lines
    });
    // Only a study that never reports a job runs into this limit.
    if finished
        .recv_timeout(std::time::Duration::from_secs(900))
        .is_err()
    {
        let _ = child.kill();
        panic!("no job-finished line: {:?}", reader.join());
    }
    // SAFETY: signalling our own child process.
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(rc, 0);
    let status = child.wait().unwrap();
    let lines = reader.join().unwrap();
    assert_eq!(status.code(), Some(130), "{}", lines.join("\n"));
    // Every job ends, the interrupted ones too, each reported once and in order.
    let reported: Vec<&String> = lines
        .iter()
        .filter(|l| l.contains("jobs finished"))
        .collect();
    assert_eq!(reported.len(), jobs);
    assert_eq!(
        reported[jobs - 1].as_str(),
        format!("{jobs} of {jobs} jobs finished")
    );

    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.path().join(name)).unwrap()).unwrap()
    };
    let summary = read("summary.json");
    let succeeded = summary["succeeded"].as_u64().unwrap() as usize;
    let failed = summary["failed_jobs"].as_array().unwrap();
    assert!(succeeded > 0 && succeeded < jobs, "{succeeded}");
    assert_eq!(summary["jobs"].as_u64(), Some(jobs as u64));
    assert_eq!(succeeded + failed.len(), jobs);
    assert!(failed
        .iter()
        .all(|f| f["error"].as_str().unwrap().contains("interrupted")));
    assert_eq!(summary["runs"].as_array().unwrap().len(), succeeded);
    assert_eq!(read("table1.json"), summary["table1"]);
    // Each group's time series hold exactly its successful runs (y and u per plant).
    let groups = summary["groups"].as_array().unwrap();
    let runs: u64 = groups.iter().map(|g| g["runs"].as_u64().unwrap()).sum();
    assert_eq!(runs as usize, succeeded);
    for g in groups {
        let name = format!(
            "runs_{}_{}.csv",
            g["mode"].as_str().unwrap(),
            g["case"].as_str().unwrap()
        );
        let text = std::fs::read_to_string(out.path().join(&name)).unwrap();
        let columns = text.lines().next().unwrap().split(',').count() as u64;
        assert_eq!(columns, 1 + 2 * g["runs"].as_u64().unwrap(), "{name}");
    }
    let report = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    let jobs_line = format!(
        "- Jobs: {jobs} run, {succeeded} succeeded, {} failed.",
        failed.len()
    );
    assert!(report.contains(&jobs_line), "{report}");
}

/// The default study config is what the plant FMU is told.
#[test]
fn plant_values_follow_the_study_config() {
    let cfg = StudyConfig::default();
    let p = beam::BeamSet::paper().nominal();
    let v = paper::plant_values(&p, FaultCase::Varying, &cfg);
    let get = |n: &str| v.iter().find(|(name, _)| name == n).unwrap().1.clone();
    use cosim::master::Value;
    assert_eq!(get("fault_mode"), Value::Integer(3));
    assert_eq!(get("ka_start"), Value::Real(0.6));
    assert_eq!(get("ks_end"), Value::Real(0.5));
    assert_eq!(get("fault_end"), Value::Real(6.0));
    assert_eq!(get("k"), Value::Real(p.k));
}

/// A restored controller snapshot gives bitwise the same run as a fresh
/// initialization, whatever ran before it.
#[test]
fn warm_runs_equal_cold_runs() {
    use cosim::master::WarmSystem;
    let f = fmus();
    let opts = StudyOptions {
        progress: false,
        ..StudyOptions::default()
    };
    let plants = beam::BeamSet::paper().sample(7, 3);
    let names = paper::ProbeNames::default();
    let mut warm = WarmSystem::new();
    for mode in [Mode::Scheduling, Mode::Passive] {
        for p in &plants {
            let spec =
                paper::job_spec(&f, p, mode, FaultCase::Varying, &opts.config, opts.ordering);
            let w =
                paper::run_spec_warm(&mut warm, &spec, &names, &opts.config, opts.step).unwrap();
            let c = paper::run_spec(&spec, &names, &opts.config, opts.step).unwrap();
            assert_eq!(
                serde_json::to_string(&w).unwrap(),
                serde_json::to_string(&c).unwrap(),
                "{mode:?} {p:?}"
            );
        }
    }
}

/// The FMI 3.0 build of the same FMUs (`cargo xtask fmu` writes it beside
/// target/fmu): the study through it writes the same files, byte for byte.
#[test]
fn the_fmi3_fmus_give_the_fmi2_study() {
    let fmi3 = fmus_dir().parent().unwrap().join("fmi3");
    let mut written = Vec::new();
    for dir in [fmus_dir(), fmi3] {
        let out = tempfile::tempdir().unwrap();
        let (code, stdout, stderr) = run_cli(&[
            "reproduce",
            "--plants",
            "4",
            "--skip-qft",
            "--fmus",
            dir.to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{}: {stdout}\n{stderr}", dir.display());
        let files: Vec<Vec<u8>> = ["table1.json", "summary.json", "envelopes.csv"]
            .iter()
            .map(|f| std::fs::read(out.path().join(f)).unwrap())
            .collect();
        written.push(files);
    }
    assert!(
        written[0] == written[1],
        "FMI 2.0 and FMI 3.0 studies differ"
    );
}

/// `harness bench --compare` times another FMU folder alternated with --fmus.
#[test]
fn bench_compares_two_fmu_folders() {
    let fmi3 = fmus_dir().parent().unwrap().join("fmi3");
    let (code, stdout, stderr) = run_cli(&[
        "--json",
        "bench",
        "--no-study",
        "--repeats",
        "1",
        "--fmus",
        fmus_dir().to_str().unwrap(),
        "--compare",
        fmi3.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let figures: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let compared = &figures["compared"];
    let ratio = compared["ratio"].as_f64().unwrap();
    let (theirs, mine) = (
        compared["macro_step_ns_median"].as_f64().unwrap(),
        compared["reference_ns_median"].as_f64().unwrap(),
    );
    assert!(theirs > 0.0 && mine > 0.0, "{compared}");
    // The JSON's decimals round-trip each figure to within an ulp or so.
    assert!((ratio - theirs / mine).abs() <= 1e-12 * ratio, "{compared}");
}

#[test]
fn bench_compares_two_controller_settings() {
    let (code, stdout, stderr) = run_cli(&[
        "--json",
        "bench",
        "--no-study",
        "--repeats",
        "1",
        "--stop-time",
        "0.6",
        "--fmus",
        fmus_dir().to_str().unwrap(),
        "--controller-param",
        "bank_horizon=0.3",
        "--compare-controller-param",
        "detector=bank",
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let figures: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(figures["stop_time"], 0.6, "{figures}");
    assert_eq!(figures["steps_per_repeat"], 6000, "{figures}");
    // Read back from the instances: the default detector (envelope = 1) on one
    // side, bank (2) on the other, both with the shared parameter.
    assert_eq!(
        figures["controller_params"],
        serde_json::json!([["bank_horizon", 0.3]]),
        "{figures}"
    );
    let compared = &figures["compared"];
    assert_eq!(
        compared["controller_params"],
        serde_json::json!([["bank_horizon", 0.3], ["detector", 2.0]]),
        "{compared}"
    );
    assert_eq!(compared["fmus"].as_str(), fmus_dir().to_str(), "{compared}");
    let (theirs, mine) = (
        compared["macro_step_ns_median"].as_f64().unwrap(),
        compared["reference_ns_median"].as_f64().unwrap(),
    );
    assert!(theirs > 0.0 && mine > 0.0, "{compared}");
}

#[test]
fn bench_names_an_unknown_controller_parameter() {
    let (code, stdout, stderr) = run_cli(&[
        "bench",
        "--no-study",
        "--repeats",
        "1",
        "--fmus",
        fmus_dir().to_str().unwrap(),
        "--compare-controller-param",
        "detectr=bank",
    ]);
    assert_ne!(code, 0, "{stdout}");
    assert!(stderr.contains("detectr"), "{stderr}");
    assert!(stderr.contains("--compare-controller-param"), "{stderr}");
}

/// `harness bench --skip-bank` times the whole default study without its 256
/// model-bank runs, and counts the study's coupled steps at its own 10 s
/// horizon whatever the timed loop's `--stop-time`.
#[test]
fn bench_times_the_study_without_its_bank_runs() {
    let (code, stdout, stderr) = run_cli(&[
        "--json",
        "bench",
        "--skip-bank",
        "--repeats",
        "1",
        "--stop-time",
        "0.1",
        "--fmus",
        fmus_dir().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let figures: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(figures["study_jobs"].as_u64(), Some(768));
    assert_eq!(figures["study_coupled_steps"].as_u64(), Some(768 * 100_000));
    assert_eq!(figures["steps_per_repeat"].as_u64(), Some(1000));
}

/// A snapshot serialized to bytes and deserialized into another instance of the
/// same FMU continues exactly as the original does, in FMI 2.0 and FMI 3.0; a
/// snapshot is refused by an instance that did not take it.
#[test]
fn fmu_states_serialize_into_another_instance() {
    use cosim::fmi::{Fmu, Instance, InstanceOptions};
    let fmi3 = fmus_dir().parent().unwrap().join("fmi3");
    for dir in [fmus_dir(), fmi3] {
        let fmu = Fmu::open(dir.join(paper::PLANT_FMU)).unwrap();
        let (u, ym) = (
            fmu.variable("u").unwrap().vr,
            fmu.variable("ym").unwrap().vr,
        );
        let started = |name: &str| {
            let mut i = fmu.instantiate(name, InstanceOptions::default()).unwrap();
            i.setup_experiment(None, 0.0, None).unwrap();
            i.enter_initialization_mode().unwrap();
            i.exit_initialization_mode().unwrap();
            i
        };
        let h = 1e-4;
        // A step input, so that the beam's state is far from rest.
        let steps = |i: &mut Instance, from: usize, n: usize| -> Vec<f64> {
            (from..from + n)
                .map(|k| {
                    i.set_real(&[u], &[1.0]).unwrap();
                    i.do_step_at(k as f64 * h, h).unwrap();
                    let mut y = [0.0];
                    i.get_real(&[ym], &mut y).unwrap();
                    y[0]
                })
                .collect()
        };
        let mut a = started("a");
        assert!(a.can_serialize_state(), "{}", dir.display());
        steps(&mut a, 0, 50);
        let snapshot = a.get_fmu_state().unwrap();
        let bytes = a.serialize_fmu_state(&snapshot).unwrap();
        assert!(!bytes.is_empty());
        let after = steps(&mut a, 50, 50);
        assert!(after.iter().any(|&y| y != 0.0));

        let mut b = started("b");
        let foreign = b.set_fmu_state(&snapshot).unwrap_err().to_string();
        assert!(
            foreign.contains("instance 'b'") && foreign.contains("another instance"),
            "{foreign}"
        );
        let restored = b.deserialize_fmu_state(&bytes).unwrap();
        b.set_fmu_state(&restored).unwrap();
        assert_eq!(steps(&mut b, 50, 50), after, "{}", dir.display());
        b.free_fmu_state(restored).unwrap();
        a.free_fmu_state(snapshot).unwrap();
    }
}
