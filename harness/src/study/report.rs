//! report.md: what was run, Table 1 beside the paper's, settling and detection, the
//! figures, failures, then the sections supplied by other parts of the study.

use super::figures::short as sig;
use super::{paper_table1, FaultCase, Mode, Norms, StudyConfig, Summary};
use beam::BeamParams;
use std::fmt::Write as _;

/// A figure as listed in the report: its file stem, caption and any write errors.
pub(crate) struct FigureEntry {
    pub stem: String,
    pub caption: String,
    pub errors: Vec<String>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "-".into(),
    }
}

fn opt_ms(v: Option<f64>) -> String {
    opt(v.map(|s| s * 1e3), 2)
}

pub(crate) fn render(
    cfg: &StudyConfig,
    s: &Summary,
    figures: &[FigureEntry],
    extra_sections: &[String],
) -> String {
    let mut md = String::new();
    // Writing into a String cannot fail.
    let _ = write_report(&mut md, cfg, s, figures, extra_sections);
    md
}

fn write_report(
    md: &mut String,
    cfg: &StudyConfig,
    s: &Summary,
    figures: &[FigureEntry],
    extra_sections: &[String],
) -> std::fmt::Result {
    writeln!(md, "# Time-domain study (section 5.3)\n")?;
    write_run(md, cfg, s)?;
    write_table1(md, s)?;
    write_settling(md, cfg, s)?;
    write_detection(md, cfg, s)?;
    write_figures(md, figures)?;
    write_problems(md, s)?;
    for section in extra_sections {
        writeln!(md, "\n{}", section.trim_end())?;
    }
    Ok(())
}

fn write_run(md: &mut String, cfg: &StudyConfig, s: &Summary) -> std::fmt::Result {
    writeln!(md, "## What was run\n")?;
    let seed = cfg
        .seed
        .map_or_else(|| "not given".to_string(), |v| v.to_string());
    writeln!(
        md,
        "- Plants: {} drawn from the intervals of Eq. (5), seed {seed}.",
        s.plants.len()
    )?;
    let step = match (s.step_min, s.step_max) {
        (Some(a), Some(b)) if (a - b).abs() <= 1e-6 * b.abs() => format!("{} s", sig(a)),
        (Some(a), Some(b)) => format!("from {} s to {} s", sig(a), sig(b)),
        _ => "unknown (no completed run)".into(),
    };
    writeln!(
        md,
        "- Communication step: {step}; stop time {} s.",
        cfg.stop_time
    )?;
    writeln!(
        md,
        "- Output disturbance: step of {} at {} s. Faults from {} s: {}; {}.",
        cfg.disturbance_amplitude,
        cfg.disturbance_time,
        cfg.fault_time,
        FaultCase::Fixed.label(),
        FaultCase::Varying.label()
    )?;
    let groups: Vec<String> = s
        .groups
        .iter()
        .map(|g| {
            format!(
                "{} / {} ({} ok, {} failed)",
                g.mode.name(),
                g.case.name(),
                g.runs,
                g.failed
            )
        })
        .collect();
    writeln!(md, "- Designs and cases: {}.", groups.join(", "))?;
    writeln!(
        md,
        "- Jobs: {} run, {} succeeded, {} failed.",
        s.jobs,
        s.succeeded,
        s.failed_jobs.len()
    )?;
    writeln!(
        md,
        "- Settling: |y| within {} ({}% of the step) after each event, required within {} s.",
        sig(cfg.band()),
        sig(cfg.settle_band * 100.0),
        cfg.settle_within
    )?;
    if !s.plants.is_empty() {
        writeln!(md, "\nRange of the drawn plants:\n")?;
        writeln!(md, "| parameter | min | max |\n|---|---|---|")?;
        for (i, name) in BeamParams::NAMES.iter().enumerate() {
            let vals = s.plants.iter().map(|p| p.to_array()[i]);
            let lo = vals.clone().fold(f64::INFINITY, f64::min);
            let hi = vals.fold(f64::NEG_INFINITY, f64::max);
            writeln!(md, "| {name} | {lo:.5} | {hi:.5} |")?;
        }
    }
    writeln!(md)
}

fn write_table1(md: &mut String, s: &Summary) -> std::fmt::Result {
    writeln!(md, "## Table 1: norms of the control envelope\n")?;
    writeln!(
        md,
        "Envelope: max over plants of |u(t)|, sampled at k * {} s, k = 0..={} (both ends; u = 0 before the disturbance, so this equals the 1000 samples 0.01..=10 s). 1-norm: sum of the samples; 2-norm: root of the sum of squares. `table1.json` holds these values, `envelopes.csv` the envelopes.\n",
        s.config.envelope_interval,
        s.config.envelope_len().saturating_sub(1)
    )?;
    writeln!(
        md,
        "| design | case | 1-norm | paper | difference | 2-norm | paper | difference |\n|---|---|---|---|---|---|---|---|"
    )?;
    for mode in [Mode::Passive, Mode::Scheduling, Mode::FaultFree] {
        for case in FaultCase::ALL {
            let here = s.table1.get(mode, case);
            let paper = paper_table1(mode, case);
            if here.is_none() && s.group(mode, case).is_none() {
                continue;
            }
            let diff = |f: fn(Norms) -> f64| match (here, paper) {
                (Some(h), Some(p)) => format!("{:+.2}", f(h) - f(p)),
                _ => "-".into(),
            };
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                mode.name(),
                case.name(),
                opt(here.map(|n| n.norm1), 2),
                opt(paper.map(|n| n.norm1), 2),
                diff(|n| n.norm1),
                opt(here.map(|n| n.norm2), 3),
                opt(paper.map(|n| n.norm2), 2),
                diff(|n| n.norm2),
            )?;
        }
    }
    writeln!(
        md,
        "\nProposed minus passive (the draw-robust comparison; the absolute values depend mostly on the smallest k drawn):\n"
    )?;
    writeln!(
        md,
        "| case | 1-norm here | paper | 2-norm here | paper |\n|---|---|---|---|---|"
    )?;
    for case in FaultCase::ALL {
        let d = |table: &dyn Fn(Mode) -> Option<Norms>, f: fn(Norms) -> f64| match (
            table(Mode::Scheduling),
            table(Mode::Passive),
        ) {
            (Some(a), Some(b)) => Some(f(a) - f(b)),
            _ => None,
        };
        let here = |m: Mode| s.table1.get(m, case);
        let paper = |m: Mode| paper_table1(m, case);
        writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            case.name(),
            opt(d(&here, |n| n.norm1), 2),
            opt(d(&paper, |n| n.norm1), 2),
            opt(d(&here, |n| n.norm2), 3),
            opt(d(&paper, |n| n.norm2), 2),
        )?;
    }
    let without: Vec<String> = s
        .groups
        .iter()
        .filter_map(|g| {
            g.norms_without_last.map(|n| {
                format!(
                    "{} / {}: {:.2} / {:.3}",
                    g.mode.name(),
                    g.case.name(),
                    n.norm1,
                    n.norm2
                )
            })
        })
        .collect();
    if !without.is_empty() {
        writeln!(
            md,
            "\nWithout the sample at t = {} s (the reading 0..{} s exclusive): {}.",
            s.config.stop_time,
            s.config.stop_time,
            without.join("; ")
        )?;
    }
    writeln!(md)
}

fn write_settling(md: &mut String, cfg: &StudyConfig, s: &Summary) -> std::fmt::Result {
    writeln!(md, "## Settling and peaks\n")?;
    writeln!(
        md,
        "Settling time: from the event until |y| stays within {}; worst over plants (plant index), count meeting {} s, count never settling within the window. Peak: max |y| after the event.\n",
        sig(cfg.band()),
        cfg.settle_within
    )?;
    writeln!(
        md,
        "| design | case | runs | after disturbance: worst settle (s) | met | not settled | peak | after fault: worst settle (s) | met | not settled | peak |\n|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for g in &s.groups {
        let ev = |e: &super::EventSummary| {
            let worst = match (e.worst_settle, e.worst_settle_plant) {
                (Some(w), Some(p)) => format!("{w:.3} (p{p})"),
                _ => "-".into(),
            };
            format!(
                "{worst} | {}/{} | {} | {:.4}",
                e.met, g.runs, e.not_settled, e.worst_peak
            )
        };
        writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            g.mode.name(),
            g.case.name(),
            g.runs,
            ev(&g.disturbance),
            ev(&g.fault)
        )?;
    }
    writeln!(
        md,
        "\nPointwise curve {} exp(-{} (t - {})) between the disturbance and the fault, checked at the trace samples (every {} s): the paper's figures draw it; settling is the criterion, as the tail of every design decays slower than the curve.\n",
        cfg.disturbance_amplitude.abs(),
        cfg.tolerance_pole,
        cfg.disturbance_time,
        cfg.trace_interval
    )?;
    writeln!(md, "| design | case | runs violating | earliest violation (s) | max \\|u\\| at full rate (V) |\n|---|---|---|---|---|")?;
    for g in &s.groups {
        writeln!(
            md,
            "| {} | {} | {}/{} | {} | {:.4} |",
            g.mode.name(),
            g.case.name(),
            g.pointwise_violations,
            g.runs,
            opt(g.earliest_pointwise_violation, 3),
            g.max_abs_u
        )?;
    }
    writeln!(md)
}

fn write_detection(md: &mut String, cfg: &StudyConfig, s: &Summary) -> std::fmt::Result {
    writeln!(md, "## Fault detection\n")?;
    writeln!(
        md,
        "The communication point whose decision first raised the controller's `fault_detected`; a detection before {} s is false. Delay counted from the fault onset. Chattering: the flag rose more than once.\n",
        cfg.fault_time
    )?;
    writeln!(
        md,
        "| design | case | detected | false | missed | chattering | delay min (ms) | median (ms) | max (ms) |\n|---|---|---|---|---|---|---|---|---|"
    )?;
    for g in &s.groups {
        let d = &g.detection;
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            g.mode.name(),
            g.case.name(),
            d.detected,
            d.false_detections,
            d.missed,
            d.chattering,
            opt_ms(d.delay_min),
            opt_ms(d.delay_median),
            opt_ms(d.delay_max)
        )?;
    }
    writeln!(md)
}

fn write_figures(md: &mut String, figures: &[FigureEntry]) -> std::fmt::Result {
    writeln!(md, "## Figures\n")?;
    if figures.is_empty() {
        writeln!(md, "No figures (no traces recorded).\n")?;
    }
    for f in figures {
        writeln!(md, "### {}\n", f.caption)?;
        let png_failed = f
            .errors
            .iter()
            .any(|e| e.starts_with(&format!("{}.png", f.stem)));
        if !png_failed {
            writeln!(md, "![{}]({}.png)\n", f.caption, f.stem)?;
        }
        if !f
            .errors
            .iter()
            .any(|e| e.starts_with(&format!("{}.svg", f.stem)))
        {
            writeln!(md, "[SVG]({}.svg)\n", f.stem)?;
        }
        for e in &f.errors {
            writeln!(md, "- not written: {e}")?;
        }
        if !f.errors.is_empty() {
            writeln!(md)?;
        }
    }
    Ok(())
}

fn write_problems(md: &mut String, s: &Summary) -> std::fmt::Result {
    let output_errors = s.output_errors();
    if s.failed_jobs.is_empty() && s.warnings.is_empty() && output_errors.is_empty() {
        return Ok(());
    }
    writeln!(md, "## Problems\n")?;
    if !s.failed_jobs.is_empty() {
        writeln!(md, "Failed jobs (left out of every aggregate):\n")?;
        for f in &s.failed_jobs {
            writeln!(
                md,
                "- {} / {} / plant {}: {}",
                f.key.mode.name(),
                f.key.case.name(),
                f.key.plant,
                f.error.replace('\n', " ")
            )?;
        }
        writeln!(md)?;
    }
    if !output_errors.is_empty() {
        writeln!(md, "Files not written:\n")?;
        for e in output_errors {
            writeln!(md, "- {e}")?;
        }
        writeln!(md)?;
    }
    if !s.warnings.is_empty() {
        writeln!(md, "Warnings:\n")?;
        for w in &s.warnings {
            writeln!(md, "- {w}")?;
        }
        writeln!(md)?;
    }
    Ok(())
}

/// The section comparing the scheduling design's runs with the model-bank
/// detector (`bank`) with its runs of Table 1 (`envelope`).
pub(crate) fn bank_section(cfg: &StudyConfig, bank: &Summary, envelope: &Summary) -> String {
    let mut md = String::new();
    // Writing into a String cannot fail.
    let _ = write_bank_section(&mut md, cfg, bank, envelope);
    md
}

fn write_bank_section(
    md: &mut String,
    cfg: &StudyConfig,
    bank: &Summary,
    envelope: &Summary,
) -> std::fmt::Result {
    writeln!(md, "## Scheduling with the model-bank detector\n")?;
    writeln!(
        md,
        "The scheduling design run again for the same plants and fault cases with the controller's `detector = bank` (Eq. (3) and, for `bank_horizon` after the disturbance, the model bank; docs/reading.md#bank). Table 1 above and every other file are the envelope detector's (Eq. (3) alone); `table1_bank.json` and `summary_bank.json` hold the bank runs in the same formats. Delays counted from the fault onset at {} s; a detection before it is false.\n",
        cfg.fault_time
    )?;
    writeln!(
        md,
        "| detector | case | runs | 1-norm | 2-norm | detected | false | missed | delay median (ms) | max (ms) |\n|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for case in FaultCase::ALL {
        for (name, s) in [("envelope", envelope), ("bank", bank)] {
            let Some(g) = s.group(Mode::Scheduling, case) else {
                continue;
            };
            let d = &g.detection;
            writeln!(
                md,
                "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                case.name(),
                g.runs,
                opt(g.norms.map(|n| n.norm1), 2),
                opt(g.norms.map(|n| n.norm2), 3),
                d.detected,
                d.false_detections,
                d.missed,
                opt_ms(d.delay_median),
                opt_ms(d.delay_max)
            )?;
        }
    }
    let same = bank
        .runs
        .iter()
        .filter(|r| {
            envelope.runs.iter().any(|e| {
                (e.key.mode, e.key.case, e.key.plant) == (r.key.mode, r.key.case, r.key.plant)
                    && e.metrics == r.metrics
            })
        })
        .count();
    writeln!(
        md,
        "\n{same} of the {} bank runs have the same metrics as the envelope detector's run of their plant and case (the bank decides only within `bank_horizon` of the disturbance at {} s).",
        bank.runs.len(),
        cfg.disturbance_time
    )?;
    for f in &bank.failed_jobs {
        writeln!(
            md,
            "\nFailed: {} / plant {}: {}",
            f.key.case.name(),
            f.key.plant,
            f.error
        )?;
    }
    writeln!(md)
}
