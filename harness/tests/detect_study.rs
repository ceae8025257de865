//! `harness detect-study` on the project's own FMUs (target/fmu, built by
//! `cargo xtask fmu`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use beam::BeamSet;
use cosim::master::WarmSystem;
use harness::detect_study::{
    self, boundary_plants, plan, run_job, run_jobs, Delays, DetectOptions, FaultSpec, Group, Job,
    Loop, Setting, FLOORS,
};
use support::{fmus, fmus_dir};

fn job(loop_kind: Loop, fault: Option<FaultSpec>, sigma: f64, stop: f64, plant: usize) -> Job {
    Job {
        index: 0,
        group: Group::Onset,
        plant: BeamSet::paper().sample(77, plant + 1)[plant],
        fault,
        noise_sigma: sigma,
        noise_seed: 4242,
        stop,
        loop_kind,
    }
}

/// The sweep's post-hoc detection for a floor must equal the FMU's own latched
/// `fault_detected` in scheduling mode at that floor: before the first detection
/// both runs are the same G loop, and the comparison is the FMU's.
#[test]
fn sweep_floors_match_the_fmus_own_verdict() {
    let fmus = fmus();
    let cases = [
        // A fault during the disturbance transient: y_max decides.
        (Some(FaultSpec::new(0.8, 0.5, 0.45, false)), 0.0, 1.8, 0),
        // A ramp after the transient: the floor decides.
        (Some(FaultSpec::new(2.0, 0.7, 0.9, true)), 0.0, 2.6, 1),
        // Noise, no fault: false alarms at the low floors.
        (None, 1e-4, 3.0, 2),
    ];
    let floors = [1e-4, 4e-4, 8e-4, 2e-3];
    let mut compared = 0;
    let mut detections = 0;
    // Unfiltered and filtered: the sweep reads the residual the FMU compares.
    let settings = [
        Setting {
            filter: 0.0,
            ..detect_study::DEFAULT_SETTING
        },
        detect_study::DEFAULT_SETTING,
    ];
    for (setting, (fault, sigma, stop, plant)) in settings
        .iter()
        .flat_map(|&s| cases.iter().map(move |&c| (s, c)))
    {
        let mut warm = WarmSystem::new();
        let sweep = run_job(
            &fmus,
            &mut warm,
            &job(Loop::Sweep { setting }, fault, sigma, stop, plant),
            1e-4,
        )
        .unwrap();
        for &floor in &floors {
            let i = FLOORS.iter().position(|&f| f == floor).unwrap();
            let verdict = run_job(
                &fmus,
                &mut warm,
                &job(
                    Loop::Scheduling { floor, setting },
                    fault,
                    sigma,
                    stop,
                    plant,
                ),
                1e-4,
            )
            .unwrap();
            assert_eq!(
                sweep.first_by_floor[i], verdict.detection_time,
                "floor {floor}, fault {fault:?}, noise {sigma}, {setting}"
            );
            compared += 1;
            detections += usize::from(verdict.detection_time.is_some());
        }
    }
    // The comparison must have seen detections, else it proves nothing.
    assert!(
        detections >= 12,
        "only {detections} of {compared} runs detected"
    );
    assert!(
        detections < compared,
        "every run detected: the cases do not discriminate"
    );
}

/// A fault-free run does not alarm; the paper's fault (ka = ks = 0.5) after the
/// transient is caught within a few steps, the loop settles after the switch, and
/// the scheduling loop spends less control than passive Gf on the same plant.
#[test]
fn verdict_runs_detect_settle_and_save_effort() {
    let fmus = fmus();
    let mut warm = WarmSystem::new();
    let sched = Loop::Scheduling {
        floor: detect_study::DEFAULT_FLOOR,
        setting: detect_study::DEFAULT_SETTING,
    };
    let clean = run_job(&fmus, &mut warm, &job(sched, None, 0.0, 2.0, 3), 1e-4).unwrap();
    assert_eq!(clean.detection_time, None);
    assert!(
        clean.max_ratio < 1.0 && clean.max_ratio > 0.5,
        "{}",
        clean.max_ratio
    );

    let fault = Some(FaultSpec::new(3.0, 0.5, 0.5, false));
    let s = run_job(&fmus, &mut warm, &job(sched, fault, 0.0, 6.0, 3), 1e-4).unwrap();
    let p = run_job(
        &fmus,
        &mut warm,
        &job(Loop::Passive, fault, 0.0, 6.0, 3),
        1e-4,
    )
    .unwrap();
    let td = s.detection_time.expect("the fault is detected");
    assert!((3.0..3.01).contains(&td), "detected at {td}");
    let last = s
        .last_outside_band
        .expect("the fault moves y out of the band");
    assert!(
        last > td && last - td < 2.0 && s.inside_at_end,
        "last exit {last}"
    );
    assert!(s.u_norm2 < p.u_norm2, "{} vs {}", s.u_norm2, p.u_norm2);
    // Before the fault, passive runs Gf (gain 83 against 13.5): more effort.
    assert!(p.u_norm2 > 0.0 && s.u_norm2 > 0.5 * p.u_norm2);
}

#[test]
fn boundary_plants_lie_on_faces_of_the_set() {
    let iv = BeamSet::paper().intervals();
    let plants = boundary_plants(5, 200);
    assert_eq!(plants.len(), 200);
    let mut moved = [0usize; 7];
    for p in &plants {
        let a = p.to_array();
        let mut on_bound = 0;
        for (i, (x, int)) in a.iter().zip(iv.iter()).enumerate() {
            assert!(int.lo <= *x && *x <= int.hi, "{x} outside {int:?}");
            if *x == int.lo || *x == int.hi {
                on_bound += 1;
                moved[i] += 1;
            }
        }
        assert!(on_bound >= 1, "{a:?} is not on the boundary");
    }
    // Every parameter is moved to a bound in some plants, not in all.
    assert!(moved.iter().all(|&m| m > 50 && m < 150), "{moved:?}");
}

#[test]
fn plan_has_the_requested_sizes_and_independent_plants() {
    let o = DetectOptions::default();
    let jobs = plan(&o);
    let count = |g: Group| jobs.iter().filter(|j| j.group == g).count();
    assert_eq!(count(Group::FaultFreeInterior), 9000);
    assert_eq!(count(Group::FaultFreeBoundary), 1000);
    assert_eq!(count(Group::PairedFixed), 2 * o.paired_runs);
    assert!(jobs.iter().enumerate().all(|(i, j)| j.index == i));
    // None of the interior plants is one of the envelope's random plants (seed 1).
    let envelope = BeamSet::paper().sample(detect_study::ENVELOPE_SEED, 128);
    assert!(jobs
        .iter()
        .filter(|j| j.group == Group::FaultFreeInterior)
        .all(|j| !envelope.contains(&j.plant)));
    // Faults of the settled runs are inside their ranges.
    for j in jobs.iter().filter(|j| j.group == Group::PairedRamp) {
        let f = j.fault.unwrap();
        assert!(f.ramp && (0.4..=0.6).contains(&f.ka) && (0.4..=0.6).contains(&f.ks));
    }
}

#[test]
fn bad_options_name_the_option() {
    let cases: [(DetectOptions, &str); 5] = [
        (
            DetectOptions {
                seed: detect_study::ENVELOPE_SEED,
                ..DetectOptions::quick()
            },
            "--seed",
        ),
        (
            DetectOptions {
                floor: -1.0,
                ..DetectOptions::quick()
            },
            "--floor",
        ),
        (
            DetectOptions {
                setting: Setting {
                    margin: 0.0,
                    ..detect_study::DEFAULT_SETTING
                },
                ..DetectOptions::quick()
            },
            "--margin",
        ),
        (
            DetectOptions {
                setting: Setting {
                    filter: -1e-3,
                    ..detect_study::DEFAULT_SETTING
                },
                ..DetectOptions::quick()
            },
            "--filter",
        ),
        (
            DetectOptions {
                fault_free_horizon: 0.2,
                ..DetectOptions::quick()
            },
            "--fault-free-horizon",
        ),
    ];
    for (o, name) in cases {
        let e = o.validate().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}

#[test]
fn delay_quantiles_and_jobs_in_order() {
    let d = Delays::of(vec![5.0, 1.0, f64::NAN, 3.0, 2.0, 4.0]);
    assert_eq!((d.n, d.min, d.median, d.max), (5, 1.0, 3.0, 5.0));
    assert!(Delays::of(Vec::new()).median.is_nan());
    // Results come back in job order whatever the threads.
    let fmus = fmus();
    let jobs: Vec<Job> = (0..4)
        .map(|i| Job {
            index: i,
            ..job(
                Loop::Sweep {
                    setting: detect_study::DEFAULT_SETTING,
                },
                None,
                1e-4,
                0.6,
                i,
            )
        })
        .collect();
    let one = run_jobs(&fmus, &jobs, 1e-4, 1).unwrap();
    let two = run_jobs(&fmus, &jobs, 1e-4, 2).unwrap();
    for (a, b) in one.iter().zip(&two) {
        let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
        assert_eq!(a.first_by_floor, b.first_by_floor);
        assert_eq!(a.u_norm2.to_bits(), b.u_norm2.to_bits());
    }
}

#[test]
fn quick_study_writes_json_markdown_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let s = detect_study::reproduce(&fmus_dir(), dir.path(), &DetectOptions::quick(), 0).unwrap();
    assert!(s.failed.is_empty(), "{:?}", s.failed);
    assert_eq!(s.targets.len(), 6);
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("detect_study.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["jobs"].as_u64(), Some(s.jobs as u64));
    let md = std::fs::read_to_string(dir.path().join("detect_study.md")).unwrap();
    assert!(md.contains("## Targets") && md.contains("Trade-off"));
    for f in ["detect_tradeoff.svg", "detect_tradeoff.png"] {
        assert!(
            std::fs::metadata(dir.path().join(f)).unwrap().len() > 1000,
            "{f}"
        );
    }
}

#[test]
fn zero_event_upper_bound_is_the_exact_one() {
    use harness::detect_study::{upper_bound_95, Rate};
    // 0 of n: 1 - 0.05^(1/n), about 3 / n.
    let r = Rate {
        count: 0,
        of: 1000,
        rate: 0.0,
    };
    let b = upper_bound_95(&r);
    assert!((b - 0.002_991).abs() < 1e-6, "{b}");
    assert!((0.05f64 - (1.0 - b).powi(1000)).abs() < 1e-12);
}

/// The study's recommended detector is what the controller FMU ships with, so a
/// user who drops the FMU in gets the measured behaviour.
#[test]
fn study_defaults_are_the_controller_fmus_defaults() {
    let fmus = fmus();
    let md = fmus.controller.description();
    let start = |name: &str| {
        let v = &md.variables[md.by_name[name]];
        v.start.as_deref().and_then(|s| s.parse::<f64>().ok())
    };
    let s = detect_study::DEFAULT_SETTING;
    assert_eq!(start("margin"), Some(s.margin));
    assert_eq!(start("residual_filter"), Some(s.filter));
    assert_eq!(start("threshold_floor"), Some(detect_study::DEFAULT_FLOOR));
    assert_eq!(start("envelope_window"), Some(s.window));
    assert_eq!(start("n_random"), Some(f64::from(s.random_plants)));
}

/// With the model bank the study adds its own runs after every other job (so
/// the jobs of the other settings keep their indices and draws): the extra
/// onset, the faces and noise 1e-4 at every onset, and single-channel faults.
#[test]
fn the_bank_study_adds_its_runs_after_the_others() {
    let envelope = DetectOptions::quick();
    let mut bank = DetectOptions::quick();
    bank.setting = detect_study::BANK;
    let (a, b) = (plan(&envelope), plan(&bank));
    assert!(b.len() > a.len());
    let count = |g: Group| b.iter().filter(|j| j.group == g).count();
    let onsets = detect_study::BANK_ONSETS.len();
    assert_eq!(count(Group::OnsetFaces), onsets * bank.onset_runs);
    assert_eq!(count(Group::OnsetNoisy), onsets * bank.onset_runs);
    assert_eq!(
        count(Group::Channel),
        2 * detect_study::CHANNEL_ONSETS.len() * bank.channel_runs
    );
    // The paper's ramp and one per ramp onset, noise-free and noisy.
    let ramps = (1 + detect_study::RAMP_ONSETS.len()) * 2 * bank.ramp_runs;
    assert_eq!(count(Group::Ramp), ramps);
    assert_eq!(count(Group::RampFaces), ramps);
    assert!(b
        .iter()
        .filter(|j| matches!(j.group, Group::Ramp | Group::RampFaces))
        .all(|j| j.stop == detect_study::RAMP_STOP
            && matches!(j.loop_kind, Loop::Scheduling { .. })
            && j.fault.is_some_and(|f| f.ramp)));
    assert!(b
        .iter()
        .any(|j| j.fault == Some(detect_study::PAPER_RAMP) && j.noise_sigma == 1e-4));
    assert!(b
        .iter()
        .filter(|j| j.group == Group::OnsetNoisy)
        .all(|j| j.noise_sigma == 1e-4 && matches!(j.loop_kind, Loop::Scheduling { .. })));
    assert!(b
        .iter()
        .any(|j| j.group == Group::Onset && j.fault.is_some_and(|f| f.onset == 0.55)));
    // Every run of the envelope study is drawn the same in the bank's.
    let key = |j: &Job| {
        (
            j.group,
            j.plant,
            j.fault,
            j.noise_sigma,
            j.noise_seed,
            j.stop,
        )
    };
    let keys: Vec<_> = b.iter().map(key).collect();
    assert!(a.iter().all(|j| keys.contains(&key(j))));
}

/// The bank study reports the estimate over time, whether the valid
/// estimates are right, the channel separation and the cost; the envelope
/// study none of them.
#[test]
fn quick_bank_study_reports_estimates_channels_and_cost() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = DetectOptions::quick();
    o.setting = detect_study::BANK;
    let s = detect_study::reproduce(&fmus_dir(), dir.path(), &o, 1).unwrap();
    assert!(s.failed.is_empty(), "{:?}", s.failed);
    let every = s.estimate_over_time.last().unwrap();
    assert_eq!(every.at.len(), 4);
    assert!(every.at.iter().all(|a| a.within_10_percent.of > 0));
    assert_eq!(s.channel_separation.len(), 6);
    // A sensor-only fault on the settled loop is not seen at all.
    let settled = s
        .channel_separation
        .iter()
        .find(|c| c.channel == "sensor only" && c.onset == 3.0)
        .unwrap();
    assert_eq!(settled.detection.missed.count, settled.detection.runs);
    // Validity against the current ka ks: the ramp rows, the fixed faults, all.
    let validity = &s.estimate_validity;
    assert_eq!(validity.len(), 10);
    let all = validity.last().unwrap();
    assert!(all.runs > 0 && all.points > 0);
    assert_eq!(
        validity[..8].iter().map(|r| r.runs).sum::<usize>() + validity[8].runs,
        all.runs
    );
    // The quick study's few runs decide neither validity target.
    for name in ["whenever valid", "no run valid"] {
        let t = s.targets.iter().find(|t| t.name.starts_with(name)).unwrap();
        assert_eq!(t.verdict(), "not decided", "{t:?}");
    }
    let cost = s.cost.as_ref().unwrap();
    assert!(cost.full_run.bank_ns > 0.0 && cost.while_deciding.ratio > 1.0);
    assert!(s.targets.iter().any(|t| t.name.contains("macro step")));
    let md = std::fs::read_to_string(dir.path().join("detect_study.md")).unwrap();
    for section in [
        "## Loop-gain estimate after the detection",
        "## Whether a valid estimate is right",
        "## Actuator or sensor",
        "## Cost",
    ] {
        assert!(md.contains(section), "{section}");
    }

    let plain = tempfile::tempdir().unwrap();
    detect_study::reproduce(&fmus_dir(), plain.path(), &DetectOptions::quick(), 1).unwrap();
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(plain.path().join("detect_study.json")).unwrap(),
    )
    .unwrap();
    for key in [
        "estimate_over_time",
        "estimate_validity",
        "channel_separation",
        "cost",
    ] {
        assert!(json.get(key).is_none(), "{key}");
    }
}
