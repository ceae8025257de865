//! `write_outputs`: aggregates the runs and writes table1.json, summary.json, the CSVs,
//! the figures and report.md. Every file is written atomically and independently: a
//! failing figure or CSV is recorded and the rest is still written.

use super::aggregate::summarize_group;
use super::figures::{self, EnvelopeFigure, EnvelopeLine, Figure, ResponseFigure, ResponsePanel};
use super::report;
use super::{FaultCase, GroupSummary, JobKey, Mode, RunMetrics, RunResult, StudyConfig, Table1};
use crate::files::{write_atomic, write_atomic_with};
use beam::BeamParams;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Per-run metrics as listed in summary.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    #[serde(flatten)]
    pub key: JobKey,
    #[serde(flatten)]
    pub metrics: RunMetrics,
}

/// A job that produced no result, with its error message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailedJob {
    #[serde(flatten)]
    pub key: JobKey,
    pub error: String,
}

/// A file `write_outputs` attempted, relative to the output directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputFile {
    pub file: String,
    /// Why it was not written; None when written.
    pub error: Option<String>,
}

/// Everything `write_outputs` computed and wrote (also summary.json).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub config: StudyConfig,
    pub plants: Vec<BeamParams>,
    pub jobs: usize,
    pub succeeded: usize,
    pub failed_jobs: Vec<FailedJob>,
    pub table1: Table1,
    pub groups: Vec<GroupSummary>,
    pub runs: Vec<RunRecord>,
    /// Smallest and largest communication step over all runs.
    pub step_min: Option<f64>,
    pub step_max: Option<f64>,
    pub warnings: Vec<String>,
    pub outputs: Vec<OutputFile>,
}

impl Summary {
    pub fn group(&self, mode: Mode, case: FaultCase) -> Option<&GroupSummary> {
        self.groups
            .iter()
            .find(|g| g.mode == mode && g.case == case)
    }

    /// Files that could not be written, with the reason.
    pub fn output_errors(&self) -> Vec<String> {
        self.outputs
            .iter()
            .filter_map(|o| o.error.as_ref().map(|e| format!("{}: {e}", o.file)))
            .collect()
    }
}

type Groups<'a> = BTreeMap<(Mode, FaultCase), Vec<(usize, &'a RunResult)>>;

/// Aggregates `results` and writes into `out_dir` (created if needed):
/// - `table1.json`: `{"passive": {"fixed": {"norm1", "norm2"}, "varying": ..}, "scheduling": .., "fault_free": ..}`
///   (null where a design/case has no successful run);
/// - `summary.json`: the returned [`Summary`];
/// - `envelopes.csv`: t and the |u| envelope of every design/case at `envelope_interval`;
/// - `runs_<mode>_<case>.csv`: t, then y of every successful plant, then u, every
///   `envelope_interval` (a multiple of `trace_interval`, whose finer samples feed the figures);
/// - figures `fig7_responses_fixed`, `fig8_zoom_fixed`, `fig9_envelope_fixed`,
///   `fig10_responses_varying`, `fig10_zoom_varying`, `fig11_envelope_varying` (.svg, .png);
/// - `report.md`, ending with `extra_sections`.
///
/// Returns Err when the config is invalid, the directory cannot be created, or one of
/// table1.json, summary.json, report.md could not be written; a failed CSV or figure
/// is only listed in [`Summary::outputs`] and the report.
pub fn write_outputs(
    out_dir: &Path,
    cfg: &StudyConfig,
    plants: &[BeamParams],
    results: &[(JobKey, Result<RunResult, String>)],
    extra_sections: &[String],
) -> Result<Summary, String> {
    prepare(out_dir, cfg)?;
    let mut summary = aggregate(cfg, plants, results);
    let groups = collect_groups(results, &mut Vec::new());
    let mut outputs: Vec<OutputFile> = Vec::new();
    write_data(out_dir, cfg, &mut summary, &groups, &mut outputs);
    let figure_list = write_figures(out_dir, cfg, &groups, &mut outputs);
    summary.outputs = outputs;
    write_summary_and_report(out_dir, cfg, &mut summary, &figure_list, extra_sections);
    let core: Vec<String> = summary
        .outputs
        .iter()
        .filter(|o| {
            matches!(
                o.file.as_str(),
                "table1.json" | "summary.json" | "report.md"
            )
        })
        .filter_map(|o| o.error.as_ref().map(|e| format!("{}: {e}", o.file)))
        .collect();
    if core.is_empty() {
        Ok(summary)
    } else {
        Err(format!(
            "study outputs in {} not written: {}",
            out_dir.display(),
            core.join("; ")
        ))
    }
}

/// Writes the scheduling design's runs with the model-bank detector (`bank`)
/// into `out_dir`: `table1_bank.json` and `summary_bank.json`, in the formats of
/// table1.json and summary.json, and returns the report section that sets them
/// beside the envelope detector's runs (`envelope`, those of Table 1).
pub fn write_bank_outputs(
    out_dir: &Path,
    cfg: &StudyConfig,
    plants: &[BeamParams],
    bank: &[(JobKey, Result<RunResult, String>)],
    envelope: &[(JobKey, Result<RunResult, String>)],
) -> Result<String, String> {
    prepare(out_dir, cfg)?;
    let mut summary = aggregate(cfg, plants, bank);
    let written = |file: &str, bytes: Result<Vec<u8>, String>| {
        bytes
            .and_then(|b| write_atomic(&out_dir.join(file), &b))
            .map_err(|e| format!("{file}: {e}"))
    };
    written("table1_bank.json", json_bytes(&summary.table1))?;
    summary.outputs = ["table1_bank.json", "summary_bank.json"]
        .map(|file| OutputFile {
            file: file.to_owned(),
            error: None,
        })
        .to_vec();
    written("summary_bank.json", json_bytes(&summary))?;
    Ok(report::bank_section(
        cfg,
        &summary,
        &aggregate(cfg, plants, envelope),
    ))
}

/// Checks the config and creates the output directory.
fn prepare(out_dir: &Path, cfg: &StudyConfig) -> Result<(), String> {
    cfg.validate()?;
    std::fs::create_dir_all(out_dir).map_err(|e| {
        format!(
            "{}: cannot create the output directory: {e}",
            out_dir.display()
        )
    })
}

/// Lists a file `write_outputs` attempted.
fn record(outputs: &mut Vec<OutputFile>, file: &str, outcome: Result<(), String>) {
    outputs.push(OutputFile {
        file: file.to_string(),
        error: outcome.err(),
    });
}

/// table1.json, a first summary.json, envelopes.csv and the runs_*.csv.
fn write_data(
    out_dir: &Path,
    cfg: &StudyConfig,
    summary: &mut Summary,
    groups: &Groups<'_>,
    outputs: &mut Vec<OutputFile>,
) {
    record(
        outputs,
        "table1.json",
        json_bytes(&summary.table1).and_then(|b| write_atomic(&out_dir.join("table1.json"), &b)),
    );
    // Written now so the numbers survive whatever happens to the figures; rewritten at
    // the end with the list of outputs.
    record(
        outputs,
        "summary.json",
        json_bytes(&*summary).and_then(|b| write_atomic(&out_dir.join("summary.json"), &b)),
    );
    record(
        outputs,
        "envelopes.csv",
        write_envelopes(&out_dir.join("envelopes.csv"), cfg, &summary.groups),
    );
    if cfg.trace_len() == 0 {
        summary
            .warnings
            .push("trace_interval is 0: no traces, so no runs_*.csv and no figures".into());
        return;
    }
    for (&(mode, case), runs) in groups {
        let name = format!("runs_{}_{}.csv", mode.name(), case.name());
        record(
            outputs,
            &name,
            write_runs_csv(&out_dir.join(&name), cfg, runs),
        );
    }
}

/// The figures (none without traces), each as listed in the report.
fn write_figures(
    out_dir: &Path,
    cfg: &StudyConfig,
    groups: &Groups<'_>,
    outputs: &mut Vec<OutputFile>,
) -> Vec<report::FigureEntry> {
    let mut figure_list = Vec::new();
    if cfg.trace_len() == 0 {
        return figure_list;
    }
    for (stem, caption, fig) in figure_specs(cfg, groups) {
        let outcomes = figures::render(&out_dir.join(stem), cfg, &fig);
        let mut errors = Vec::new();
        for (path, outcome) in outcomes {
            let file = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Err(e) = &outcome {
                errors.push(format!("{file}: {e}"));
            }
            record(outputs, &file, outcome);
        }
        figure_list.push(report::FigureEntry {
            stem: stem.to_string(),
            caption,
            errors,
        });
    }
    figure_list
}

/// summary.json again, now with the list of outputs, then report.md.
fn write_summary_and_report(
    out_dir: &Path,
    cfg: &StudyConfig,
    summary: &mut Summary,
    figure_list: &[report::FigureEntry],
    extra_sections: &[String],
) {
    let summary_outcome =
        json_bytes(&*summary).and_then(|b| write_atomic(&out_dir.join("summary.json"), &b));
    if let Some(o) = summary
        .outputs
        .iter_mut()
        .find(|o| o.file == "summary.json")
    {
        if o.error.is_none() {
            o.error = summary_outcome.err();
        }
    }
    let text = report::render(cfg, summary, figure_list, extra_sections);
    let report_outcome = write_atomic(&out_dir.join("report.md"), text.as_bytes());
    summary.outputs.push(OutputFile {
        file: "report.md".into(),
        error: report_outcome.err(),
    });
}

fn json_bytes<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    let mut b = serde_json::to_vec_pretty(value).map_err(|e| format!("JSON encoding: {e}"))?;
    b.push(b'\n');
    Ok(b)
}

/// Successful runs by (design, case), sorted by plant; the first result of a repeated
/// key wins.
fn collect_groups<'a>(
    results: &'a [(JobKey, Result<RunResult, String>)],
    warnings: &mut Vec<String>,
) -> Groups<'a> {
    let mut seen = std::collections::HashSet::new();
    let mut groups: Groups<'a> = BTreeMap::new();
    for (key, result) in results {
        if !seen.insert(*key) {
            warnings.push(format!(
                "job {} / {} / plant {} appears more than once; the first result is used",
                key.mode.name(),
                key.case.name(),
                key.plant
            ));
            continue;
        }
        let entry = groups.entry((key.mode, key.case)).or_default();
        if let Ok(r) = result {
            entry.push((key.plant, r));
        }
    }
    for runs in groups.values_mut() {
        runs.sort_by_key(|(p, _)| *p);
    }
    groups
}

/// The computed part of the summary (no files).
fn aggregate(
    cfg: &StudyConfig,
    plants: &[BeamParams],
    results: &[(JobKey, Result<RunResult, String>)],
) -> Summary {
    let mut warnings = Vec::new();
    let groups = collect_groups(results, &mut warnings);
    let mut failed_jobs = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut runs = Vec::new();
    let (env_len, trace_len) = (cfg.envelope_len(), cfg.trace_len());
    for (key, result) in results {
        if !seen.insert(*key) {
            continue;
        }
        if key.plant >= plants.len() {
            warnings.push(format!(
                "job {} / {} refers to plant {} but only {} plants were given",
                key.mode.name(),
                key.case.name(),
                key.plant,
                plants.len()
            ));
        }
        match result {
            Ok(r) => {
                let what = format!(
                    "run {} / {} / plant {}",
                    key.mode.name(),
                    key.case.name(),
                    key.plant
                );
                if let Some(t) = r.first_non_finite {
                    warnings.push(format!("{what}: y or u not finite from t = {t} s"));
                }
                if r.u_envelope_samples.len() != env_len || r.y_trace.len() != trace_len {
                    warnings.push(format!(
                        "{what}: {} envelope and {} trace samples, the config gives {env_len} and {trace_len}",
                        r.u_envelope_samples.len(),
                        r.y_trace.len()
                    ));
                } else if !r.complete {
                    warnings.push(format!(
                        "{what}: ended at t = {} s, before stop_time {} s; missing samples are left out",
                        r.last_time, cfg.stop_time
                    ));
                }
                runs.push(RunRecord {
                    key: *key,
                    metrics: r.metrics(),
                });
            }
            Err(e) => failed_jobs.push(FailedJob {
                key: *key,
                error: e.clone(),
            }),
        }
    }
    runs.sort_by_key(|r| r.key);
    failed_jobs.sort_by_key(|f| f.key);

    let mut table1 = Table1::default();
    let mut summaries = Vec::new();
    for (&(mode, case), ok) in &groups {
        let failed = failed_jobs
            .iter()
            .filter(|f| f.key.mode == mode && f.key.case == case)
            .count();
        let g = summarize_group(cfg, mode, case, ok, failed);
        table1.set(mode, case, g.norms);
        summaries.push(g);
    }
    let steps = runs
        .iter()
        .filter(|r| r.metrics.steps >= 2)
        .map(|r| (r.metrics.min_step, r.metrics.max_step));
    let (step_min, step_max) = steps.fold((None, None), |(lo, hi), (a, b)| {
        (
            Some(lo.map_or(a, |l: f64| l.min(a))),
            Some(hi.map_or(b, |h: f64| h.max(b))),
        )
    });
    Summary {
        config: cfg.clone(),
        plants: plants.to_vec(),
        jobs: seen.len(),
        succeeded: runs.len(),
        failed_jobs,
        table1,
        groups: summaries,
        runs,
        step_min,
        step_max,
        warnings,
        outputs: Vec::new(),
    }
}

/// Grid time k * interval printed without the rounding noise of the product.
fn grid_time(k: usize, interval: f64) -> String {
    let t = k as f64 * interval;
    let r = (t * 1e9).round() / 1e9;
    format!("{r}")
}

fn write_envelopes(path: &Path, cfg: &StudyConfig, groups: &[GroupSummary]) -> Result<(), String> {
    write_atomic_with(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let mut header = vec!["t".to_string()];
        header.extend(
            groups
                .iter()
                .map(|g| format!("{}_{}", g.mode.name(), g.case.name())),
        );
        csv.write_record(&header).map_err(|e| e.to_string())?;
        let mut field = String::new();
        for k in 0..cfg.envelope_len() {
            csv.write_field(grid_time(k, cfg.envelope_interval))
                .map_err(|e| e.to_string())?;
            for g in groups {
                field.clear();
                if let Some(v) = g.envelope.get(k).filter(|v| v.is_finite()) {
                    let _ = write!(field, "{v}");
                }
                csv.write_field(&field).map_err(|e| e.to_string())?;
            }
            csv.write_record(None::<&[u8]>).map_err(|e| e.to_string())?;
        }
        csv.flush().map_err(|e| e.to_string())
    })
}

fn write_runs_csv(
    path: &Path,
    cfg: &StudyConfig,
    runs: &[(usize, &RunResult)],
) -> Result<(), String> {
    write_atomic_with(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let mut header = vec!["t".to_string()];
        header.extend(runs.iter().map(|(p, _)| format!("y_p{p}")));
        header.extend(runs.iter().map(|(p, _)| format!("u_p{p}")));
        csv.write_record(&header).map_err(|e| e.to_string())?;
        let mut field = String::new();
        let mut put = |csv: &mut csv::Writer<_>, v: Option<&f32>| -> Result<(), String> {
            field.clear();
            if let Some(v) = v.filter(|v| v.is_finite()) {
                let _ = write!(field, "{v}");
            }
            csv.write_field(&field).map_err(|e| e.to_string())
        };
        // Rows at the envelope interval (0.01 s by default, Table 1's grid), not
        // at the figures' finer trace interval: 768 runs at 2 ms would be ~100 MB.
        let stride = if cfg.trace_interval > 0.0 {
            ((cfg.envelope_interval / cfg.trace_interval).round() as usize).max(1)
        } else {
            1
        };
        for k in (0..cfg.trace_len()).step_by(stride) {
            csv.write_field(grid_time(k, cfg.trace_interval))
                .map_err(|e| e.to_string())?;
            for (_, r) in runs {
                put(&mut csv, r.y_trace.get(k))?;
            }
            for (_, r) in runs {
                put(&mut csv, r.u_trace.get(k))?;
            }
            csv.write_record(None::<&[u8]>).map_err(|e| e.to_string())?;
        }
        csv.flush().map_err(|e| e.to_string())
    })
}

/// Figure number of the paper for each (kind, case).
fn figure_specs<'a>(
    cfg: &StudyConfig,
    groups: &Groups<'a>,
) -> Vec<(&'static str, String, Figure<'a>)> {
    let mut specs = Vec::new();
    for case in FaultCase::ALL {
        let panels = |groups: &Groups<'a>| -> Vec<ResponsePanel<'a>> {
            Mode::ALL
                .into_iter()
                .filter_map(|mode| {
                    let runs = groups.get(&(mode, case))?;
                    let traces: Vec<&'a [f32]> = runs
                        .iter()
                        .map(|(_, r)| r.y_trace.as_slice())
                        .filter(|t| !t.is_empty())
                        .collect();
                    (!traces.is_empty()).then_some(ResponsePanel { mode, traces })
                })
                .collect()
        };
        if panels(groups).is_empty() {
            continue;
        }
        let (resp, zoom, env, resp_no, env_no) = match case {
            FaultCase::Fixed => (
                "fig7_responses_fixed",
                "fig8_zoom_fixed",
                "fig9_envelope_fixed",
                "7",
                "9",
            ),
            FaultCase::Varying => (
                "fig10_responses_varying",
                "fig10_zoom_varying",
                "fig11_envelope_varying",
                "10",
                "11",
            ),
        };
        let caption = format!("Fig. {resp_no}: responses of all plants, {}", case.label());
        specs.push((
            resp,
            caption.clone(),
            Figure::Responses(ResponseFigure {
                title: caption,
                x_range: (0.0, cfg.stop_time),
                panels: panels(groups),
            }),
        ));
        let z1 = (cfg.fault_time + 1.5).min(cfg.stop_time);
        if z1 > cfg.fault_time {
            let zoom_no = if case == FaultCase::Fixed {
                "8"
            } else {
                "10, zoomed"
            };
            let caption = format!(
                "Fig. {zoom_no}: responses between {} s and {z1} s, {}",
                cfg.fault_time,
                case.label()
            );
            specs.push((
                zoom,
                caption.clone(),
                Figure::Responses(ResponseFigure {
                    title: caption,
                    x_range: (cfg.fault_time, z1),
                    panels: panels(groups),
                }),
            ));
        }
        let lines: Vec<EnvelopeLine> = [Mode::Passive, Mode::Scheduling]
            .into_iter()
            .filter_map(|mode| {
                let runs = groups.get(&(mode, case))?;
                let (min, max) = min_max_over_runs(runs, cfg.trace_len())?;
                Some(EnvelopeLine { mode, min, max })
            })
            .collect();
        if !lines.is_empty() {
            let caption = format!(
                "Fig. {env_no}: control envelope (min and max over plants of u), {}",
                case.label()
            );
            specs.push((
                env,
                caption.clone(),
                Figure::Envelope(EnvelopeFigure {
                    title: caption,
                    lines,
                }),
            ));
        }
    }
    specs
}

/// Min and max over runs of u in each trace bin, from the full-rate extremes (NaN where
/// no run has a value).
fn min_max_over_runs(runs: &[(usize, &RunResult)], len: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    if runs.is_empty() {
        return None;
    }
    let mut lo = vec![f64::NAN; len];
    let mut hi = vec![f64::NAN; len];
    for (_, r) in runs {
        for (l, &u) in lo.iter_mut().zip(&r.u_trace_min) {
            *l = l.min(f64::from(u));
        }
        for (h, &u) in hi.iter_mut().zip(&r.u_trace_max) {
            *h = h.max(f64::from(u));
        }
    }
    Some((lo, hi))
}
