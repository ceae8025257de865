//! The Monte Carlo runner on FMUs built from C: failing, crashing and hanging jobs
//! are reported with the FMU's messages while every other job completes, the
//! outputs stay readable, and results do not depend on the thread count.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::sync::Arc;
use std::time::Duration;

use cosim::fmi::{Fmu, InstanceOptions};
use cosim::master::{InstanceSpec, Ordering, SystemSpec, Value};
use harness::paper::{jobs, run_jobs, ProbeNames, SpecOf, StudyOptions};
use harness::study::{self, FaultCase, JobKey, Mode, StudyConfig};
use support::*;

fn toy_names() -> ProbeNames {
    ProbeNames {
        y: "plant.y".to_owned(),
        u: "controller.y".to_owned(),
        fault_detected: "controller.positive".to_owned(),
    }
}

/// A lag driven by a constant input, feeding an integrator; `faults(key)` adds
/// start values (e.g. `fail_at_step`) to the plant and the controller.
fn toy_specs(
    fmu: &Fmu,
    faults: impl Fn(&JobKey) -> (Vec<(String, Value)>, Vec<(String, Value)>) + Send + Sync + 'static,
) -> SpecOf {
    let fmu = fmu.clone();
    Arc::new(move |key: &JobKey| {
        let (mut plant_extra, mut ctrl_extra) = faults(key);
        let mut plant = vec![
            ("T".to_owned(), Value::Real(0.05 * (key.plant + 1) as f64)),
            ("u".to_owned(), Value::Real(1.0)),
        ];
        plant.append(&mut plant_extra);
        let mut controller = vec![("kind".to_owned(), Value::Integer(3))];
        controller.append(&mut ctrl_extra);
        SystemSpec {
            context: format!("toy job {key:?}"),
            instances: vec![
                InstanceSpec {
                    name: "plant".to_owned(),
                    fmu: fmu.clone(),
                    start_values: plant,
                },
                InstanceSpec {
                    name: "controller".to_owned(),
                    fmu: fmu.clone(),
                    start_values: controller,
                },
            ],
            connections: vec![("plant.y".to_owned(), "controller.u".to_owned())],
            probes: vec!["controller.y".to_owned(), "controller.positive".to_owned()],
            ordering: Ordering::GaussSeidel,
            options: InstanceOptions::default(),
        }
    })
}

/// Communication step of the toy study: 1,001 steps over the study's 10 s, so a
/// job takes milliseconds even in a debug build on a loaded machine.
const STEP: f64 = 1e-2;

/// The watchdog's limit: thousands of times what a job that does not hang takes,
/// so only the hanging one can reach it.
const JOB_TIMEOUT: Duration = Duration::from_secs(5);

fn options(threads: usize, timeout: Option<Duration>) -> StudyOptions {
    StudyOptions {
        config: StudyConfig::default(),
        step: STEP,
        threads: Some(threads),
        job_timeout: timeout,
        progress: false,
        ..StudyOptions::default()
    }
}

#[test]
fn failing_fatal_and_hanging_jobs_do_not_stop_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let keys = jobs(3, false);
    let fail = JobKey {
        mode: Mode::Passive,
        case: FaultCase::Fixed,
        plant: 1,
        detector: Default::default(),
    };
    let fatal = JobKey {
        mode: Mode::Scheduling,
        case: FaultCase::Varying,
        plant: 2,
        detector: Default::default(),
    };
    let hang = JobKey {
        mode: Mode::FaultFree,
        case: FaultCase::Varying,
        plant: 0,
        detector: Default::default(),
    };
    let specs = toy_specs(&fmu, move |key| {
        let int = |n: &str, v: i32| vec![(n.to_owned(), Value::Integer(v))];
        if *key == fail {
            (Vec::new(), int("fail_at_step", 500))
        } else if *key == fatal {
            (int("fatal_at_step", 200), Vec::new())
        } else if *key == hang {
            (int("hang_at_step", 10), Vec::new())
        } else {
            (Vec::new(), Vec::new())
        }
    });
    let opts = options(2, Some(JOB_TIMEOUT));
    let results = run_jobs(&keys, &opts, &toy_names(), specs).unwrap();
    assert_eq!(results.len(), keys.len());
    for ((key, result), expected) in results.iter().zip(&keys) {
        assert_eq!(key, expected, "results come in job order");
        match result {
            Ok(r) => {
                assert!(
                    *key != fail && *key != fatal && *key != hang,
                    "{key:?} should have failed"
                );
                assert_eq!(r.steps, 1_001, "every step of {key:?} was seen");
                assert!(r.complete);
            }
            Err(e) if *key == fail => {
                assert!(e.contains("injected failure at step 500 (t = 5)"), "{e}");
                assert!(
                    e.contains("fmi2Error") && e.contains("instance 'controller'"),
                    "{e}"
                );
            }
            Err(e) if *key == fatal => {
                assert!(
                    e.contains("fmi2Fatal") && e.contains("injected fatal error at step 200"),
                    "{e}"
                );
            }
            Err(e) if *key == hang => assert!(e.contains("timed out after 5 s"), "{e}"),
            Err(e) => panic!("{key:?} failed: {e}"),
        }
    }

    // The study's outputs are written for the jobs that completed and list the others.
    let plants = beam::BeamSet::paper().sample(1, 3);
    let out = dir.path().join("out");
    let summary = study::write_outputs(&out, &opts.config, &plants, &results, &[]).unwrap();
    assert_eq!(summary.failed_jobs.len(), 3);
    assert_eq!(summary.succeeded, keys.len() - 3);
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table1.json")).unwrap()).unwrap();
    assert!(table["passive"]["fixed"]["norm1"].as_f64().unwrap() > 0.0);
}

#[test]
fn results_are_bitwise_identical_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let keys = jobs(2, false);
    let run = |threads: usize| {
        let specs = toy_specs(&fmu, |_| (Vec::new(), Vec::new()));
        let results = run_jobs(&keys, &options(threads, None), &toy_names(), specs).unwrap();
        serde_json::to_string(
            &results
                .iter()
                .map(|(k, r)| (k, r.as_ref().unwrap()))
                .collect::<Vec<_>>(),
        )
        .unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(2), "repeated runs agree too");
}
