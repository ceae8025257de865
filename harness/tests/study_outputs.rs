//! write_outputs on synthetic results: table1.json shape and values, summary.json,
//! CSVs, figures, the report, and failures that must not stop the other outputs.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used)]

use beam::BeamSet;
use harness::study::{
    write_outputs, FaultCase, JobKey, Mode, RunAccumulator, RunResult, StudyConfig, Summary,
};
use serde_json::Value;
use std::path::Path;

const H: f64 = 1e-3;
const PLANTS: usize = 4;

/// Synthetic closed-loop-like signals that differ by design, case and plant.
fn signal(mode: Mode, case: FaultCase, plant: usize, t: f64) -> (f64, f64, bool) {
    let p = plant as f64;
    let gain = match mode {
        Mode::FaultFree => 1.0,
        Mode::Passive => 1.6,
        Mode::Scheduling => 1.3,
    };
    let fault_gain = match case {
        FaultCase::Fixed => 1.0,
        FaultCase::Varying => 0.9,
    };
    let decay = 2.0 + gain + 0.3 * p;
    let mut y = 0.0;
    let mut u = 0.0;
    if t >= 0.5 {
        let e = (-decay * (t - 0.5)).exp();
        y += 0.1 * e * (20.0 * (t - 0.5)).cos();
        u -= (0.25 + 0.05 * p) * (1.0 - e);
    }
    if t >= 5.0 {
        let e = (-(decay - 1.0) * (t - 5.0)).exp();
        y += 0.06 * fault_gain * e / gain;
        u -= fault_gain * (0.2 + 0.04 * p) * (1.0 - e);
    }
    // The flag at t reports the decision taken at the previous point.
    let decided = t - H + 1e-9;
    let fd = match mode {
        Mode::Scheduling => decided >= 5.0 + 0.001 * (p + 1.0),
        _ => decided >= 5.002,
    };
    (y, u, fd)
}

fn run(cfg: &StudyConfig, mode: Mode, case: FaultCase, plant: usize) -> RunResult {
    let mut acc = RunAccumulator::new(cfg);
    let n = (cfg.stop_time / H).round() as usize;
    for i in 0..=n {
        let t = i as f64 * H;
        let (y, u, fd) = signal(mode, case, plant, t);
        acc.on_step(t, y, u, fd);
    }
    acc.finish()
}

const FAILED_MSG: &str = "PiezoBeam: fmi2DoStep returned fmi2Error at t = 3.2 s";

fn synthetic(cfg: &StudyConfig) -> Vec<(JobKey, Result<RunResult, String>)> {
    let mut out = Vec::new();
    for mode in Mode::ALL {
        for case in FaultCase::ALL {
            for plant in 0..PLANTS {
                let key = JobKey {
                    mode,
                    case,
                    plant,
                    detector: Default::default(),
                };
                let result = if mode == Mode::Passive && case == FaultCase::Varying && plant == 2 {
                    Err(FAILED_MSG.to_string())
                } else {
                    Ok(run(cfg, mode, case, plant))
                };
                out.push((key, result));
            }
        }
    }
    out
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Brute-force envelope norms from the signal formulas at k * 0.01 s.
fn brute_norms(mode: Mode, case: FaultCase, plants: &[usize]) -> (f64, f64) {
    let (mut s1, mut s2) = (0.0, 0.0);
    for k in 0..=1000 {
        // The accumulator samples at the point i * H nearest k * 0.01, i = 10 k.
        let t = (10 * k) as f64 * H;
        let m = plants
            .iter()
            .map(|&p| signal(mode, case, p, t).1.abs())
            .fold(0.0, f64::max);
        s1 += m;
        s2 += m * m;
    }
    (s1, s2.sqrt())
}

#[test]
fn outputs_from_synthetic_results() {
    let cfg = StudyConfig {
        seed: Some(2019),
        ..StudyConfig::default()
    };
    let plants = BeamSet::paper().sample(7, PLANTS);
    let results = synthetic(&cfg);
    let dir = tempfile::tempdir().unwrap();
    let extra = vec!["## QFT design\n\nsection from elsewhere\n".to_string()];
    let summary = write_outputs(dir.path(), &cfg, &plants, &results, &extra).unwrap();
    assert!(
        summary.output_errors().is_empty(),
        "{:?}",
        summary.output_errors()
    );
    check_table1(dir.path());
    check_summary(dir.path(), &summary);
    check_csvs(dir.path());
    check_figures(dir.path());
    check_report(dir.path());
    check_no_temporaries(dir.path());
}

/// table1.json: exactly three designs, each exactly fixed/varying, each exactly
/// norm1/norm2, equal to the norms computed by brute force.
fn check_table1(dir: &Path) {
    let t1 = read_json(&dir.join("table1.json"));
    let obj = t1.as_object().unwrap();
    let mut keys: Vec<_> = obj.keys().cloned().collect();
    keys.sort();
    assert_eq!(keys, ["fault_free", "passive", "scheduling"]);
    for (mode_name, cases) in obj {
        let cases = cases.as_object().unwrap();
        let mut ck: Vec<_> = cases.keys().cloned().collect();
        ck.sort();
        assert_eq!(ck, ["fixed", "varying"], "{mode_name}");
        for (case_name, n) in cases {
            let n = n.as_object().unwrap();
            let mut nk: Vec<_> = n.keys().cloned().collect();
            nk.sort();
            assert_eq!(nk, ["norm1", "norm2"]);
            let mode = Mode::from_name(mode_name).unwrap();
            let case = FaultCase::from_name(case_name).unwrap();
            let ok: Vec<usize> = (0..PLANTS)
                .filter(|&p| !(mode == Mode::Passive && case == FaultCase::Varying && p == 2))
                .collect();
            let (b1, b2) = brute_norms(mode, case, &ok);
            let n1 = n["norm1"].as_f64().unwrap();
            let n2 = n["norm2"].as_f64().unwrap();
            assert!(
                (n1 - b1).abs() < 1e-9 * b1,
                "{mode_name}/{case_name}: {n1} vs {b1}"
            );
            assert!(
                (n2 - b2).abs() < 1e-9 * b2,
                "{mode_name}/{case_name}: {n2} vs {b2}"
            );
        }
    }
}

/// summary.json: the failed job with its message, per-run metrics, groups.
fn check_summary(dir: &Path, summary: &Summary) {
    let s = read_json(&dir.join("summary.json"));
    assert_eq!(s["jobs"], 24);
    assert_eq!(s["succeeded"], 23);
    let failed = s["failed_jobs"].as_array().unwrap();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0]["error"], FAILED_MSG);
    assert_eq!(failed[0]["mode"], "passive");
    assert_eq!(failed[0]["case"], "varying");
    assert_eq!(failed[0]["plant"], 2);
    assert_eq!(s["runs"].as_array().unwrap().len(), 23);
    assert_eq!(s["groups"].as_array().unwrap().len(), 6);
    assert_eq!(s["plants"].as_array().unwrap().len(), PLANTS);
    let g = summary.group(Mode::Scheduling, FaultCase::Fixed).unwrap();
    assert_eq!(g.runs, PLANTS);
    assert_eq!(g.detection.detected, PLANTS);
    assert_eq!(g.detection.false_detections, 0);
    // Scheduling detects 1..4 ms after the onset.
    assert!((g.detection.delay_min.unwrap() - 0.001).abs() < 1e-9);
    assert!((g.detection.delay_max.unwrap() - 0.004).abs() < 1e-9);
    assert!((g.detection.delay_median.unwrap() - 0.0025).abs() < 1e-9);
    assert_eq!(g.disturbance.met + g.disturbance.not_settled, PLANTS);
    let gp = summary.group(Mode::Passive, FaultCase::Varying).unwrap();
    assert_eq!((gp.runs, gp.failed), (3, 1));
}

/// envelopes.csv (1001 rows, one column per design/case) and the runs CSVs (t, y
/// per plant, u per plant, at the 0.01 s envelope interval).
fn check_csvs(dir: &Path) {
    let mut rdr = csv::Reader::from_path(dir.join("envelopes.csv")).unwrap();
    assert_eq!(rdr.headers().unwrap().len(), 7);
    assert_eq!(rdr.records().count(), 1001);

    // runs CSV: t, y per plant, u per plant, at the 0.01 s envelope interval.
    let mut rdr = csv::Reader::from_path(dir.join("runs_scheduling_fixed.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "t");
    assert_eq!(header[1], "y_p0");
    assert_eq!(header[PLANTS + 1], "u_p0");
    assert_eq!(header.len(), 1 + 2 * PLANTS);
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1001);
    let row = &rows[200];
    let t: f64 = row[0].parse().unwrap();
    assert!((t - 2.0).abs() < 1e-12);
    let y1: f64 = row[2].parse().unwrap();
    let expect = signal(Mode::Scheduling, FaultCase::Fixed, 1, 2.0).0;
    assert!(
        (y1 - expect).abs() < 1e-7 * expect.abs().max(1e-3),
        "{y1} vs {expect}"
    );
    let rdr = csv::Reader::from_path(dir.join("runs_passive_varying.csv")).unwrap();
    let mut rdr = rdr;
    assert_eq!(
        rdr.headers().unwrap().len(),
        1 + 2 * 3,
        "failed plant left out"
    );
}

/// Figures: SVG and PNG, non-empty and of the right kind.
fn check_figures(dir: &Path) {
    for stem in [
        "fig7_responses_fixed",
        "fig8_zoom_fixed",
        "fig9_envelope_fixed",
        "fig10_responses_varying",
        "fig10_zoom_varying",
        "fig11_envelope_varying",
    ] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert!(png.len() > 10_000, "{stem}.png: {} bytes", png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png signature");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{stem}.svg");
        assert!(svg.contains("time t (s)"), "{stem}.svg axis label");
    }
}

/// report.md: Table 1 with the paper's values, the failed job, figures, extra section.
fn check_report(dir: &Path) {
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("Table 1"));
    assert!(md.contains("634.50"), "paper value in the report");
    assert!(md.contains(FAILED_MSG));
    assert!(md.contains("seed 2019"));
    assert!(md.contains("![Fig. 7"));
    assert!(md.contains("(fig9_envelope_fixed.png)"));
    assert!(md.trim_end().ends_with("section from elsewhere"));
    assert!(
        md.contains("Communication step: 0.001 s"),
        "step in the report"
    );
}

/// Nothing temporary left behind.
fn check_no_temporaries(dir: &Path) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with(".tmp"), "left over {name}");
    }
}

#[test]
fn a_failing_figure_does_not_stop_the_other_outputs() {
    let cfg = StudyConfig::default();
    let plants = BeamSet::paper().sample(1, PLANTS);
    let results = synthetic(&cfg);
    let dir = tempfile::tempdir().unwrap();
    // A directory where a PNG should go makes that one rename fail.
    std::fs::create_dir(dir.path().join("fig7_responses_fixed.png")).unwrap();
    std::fs::write(dir.path().join("fig7_responses_fixed.png").join("x"), b"x").unwrap();
    let summary = write_outputs(dir.path(), &cfg, &plants, &results, &[]).unwrap();
    let errors = summary.output_errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].starts_with("fig7_responses_fixed.png"),
        "{errors:?}"
    );
    assert!(dir.path().join("fig7_responses_fixed.svg").is_file());
    assert!(dir.path().join("fig11_envelope_varying.png").is_file());
    assert!(dir.path().join("table1.json").is_file());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("not written: fig7_responses_fixed.png"), "{md}");
    assert!(
        !md.contains("(fig7_responses_fixed.png)"),
        "no link to a missing file"
    );
    let s = read_json(&dir.path().join("summary.json"));
    let outputs = s["outputs"].as_array().unwrap();
    assert!(outputs
        .iter()
        .any(|o| o["file"] == "fig7_responses_fixed.png" && o["error"].is_string()));
}

#[test]
fn missing_designs_give_null_and_all_failed_still_reports() {
    let cfg = StudyConfig::default();
    let plants = BeamSet::paper().sample(3, 2);
    let results: Vec<(JobKey, Result<RunResult, String>)> = vec![
        (
            JobKey {
                mode: Mode::Scheduling,
                case: FaultCase::Fixed,
                plant: 0,
                detector: Default::default(),
            },
            Err("cannot instantiate SchedulingQFT: GUID mismatch".into()),
        ),
        (
            JobKey {
                mode: Mode::Scheduling,
                case: FaultCase::Fixed,
                plant: 1,
                detector: Default::default(),
            },
            Err("timeout".into()),
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    let summary = write_outputs(dir.path(), &cfg, &plants, &results, &[]).unwrap();
    assert_eq!(summary.failed_jobs.len(), 2);
    let t1 = read_json(&dir.path().join("table1.json"));
    assert!(t1["scheduling"]["fixed"].is_null());
    assert!(t1["passive"]["varying"].is_null());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("GUID mismatch") && md.contains("timeout"));
}

#[test]
fn bad_config_and_bad_directory_are_errors() {
    let plants = BeamSet::paper().sample(3, 1);
    let dir = tempfile::tempdir().unwrap();
    let cfg = StudyConfig {
        trace_interval: -1.0,
        ..StudyConfig::default()
    };
    let err = write_outputs(dir.path(), &cfg, &plants, &[], &[]).unwrap_err();
    assert!(err.contains("trace_interval"), "{err}");
    let file = dir.path().join("not_a_dir");
    std::fs::write(&file, b"x").unwrap();
    let err = write_outputs(
        &file.join("out"),
        &StudyConfig::default(),
        &plants,
        &[],
        &[],
    )
    .unwrap_err();
    assert!(err.contains("not_a_dir"), "{err}");
}

#[test]
fn study_config_round_trips_through_toml_and_json() {
    let cfg: StudyConfig = toml::from_str("fault_time = 4.0\nseed = 5\n").unwrap();
    assert_eq!(cfg.fault_time, 4.0);
    assert_eq!(cfg.seed, Some(5));
    assert_eq!(
        cfg.stop_time, 10.0,
        "missing fields take the paper's values"
    );
    let err = toml::from_str::<StudyConfig>("fault_tme = 4.0\n").unwrap_err();
    assert!(err.to_string().contains("fault_tme"), "{err}");
    let back: StudyConfig = serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back.fault_time, 4.0);
}
