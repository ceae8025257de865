//! The detection study's outputs: `detect_study.json`, the markdown report
//! `detect_study.md` (one function per section) and the trade-off figure.

use std::fmt::{Result as FmtResult, Write as _};
use std::path::Path;

use super::summary::{fmt_rate, DetectSummary, GroupDetection};
use super::{figures, DetectOptions, DENSE_ENVELOPE, SETTLED_ONSET};
use crate::files::write_atomic;
use cosim::error::{Error, Result};

/// Writes `detect_study.json`, `detect_study.md` and the trade-off figure into
/// `out_dir` (created if needed).
pub fn write_outputs(out_dir: &Path, s: &DetectSummary) -> Result<()> {
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(out_dir, "cannot create the output folder", e))?;
    let write = |name: &str, bytes: &[u8]| -> Result<()> {
        let path = out_dir.join(name);
        write_atomic(&path, bytes).map_err(|message| Error::Output { path, message })
    };
    let json = serde_json::to_string_pretty(s).map_err(|e| Error::Output {
        path: out_dir.join("detect_study.json"),
        message: e.to_string(),
    })?;
    write("detect_study.json", json.as_bytes())?;
    write("detect_study.md", markdown(s).as_bytes())?;
    for (path, r) in figures::trade_off(&out_dir.join("detect_tradeoff"), s) {
        r.map_err(|m| Error::Output { path, message: m })?;
    }
    Ok(())
}

/// Markdown report of the summary.
pub fn markdown(s: &DetectSummary) -> String {
    let mut m = String::new();
    // Writing into a String cannot fail.
    let _ = write_markdown(&mut m, s);
    m
}

fn write_markdown(m: &mut String, s: &DetectSummary) -> FmtResult {
    let o = &s.options;
    write_header(m, s)?;
    write_targets(m, s)?;
    write_fault_free(m, s)?;
    write_paired(m, s)?;
    write_detection_table(
        m,
        &format!("Fault channels and range (G loop, floor {}, onset {SETTLED_ONSET} s, detection within 1 s)", o.floor),
        &s.channels,
    )?;
    write_product_bins(m, s)?;
    write_detection_table(
        m,
        &format!(
            "Onset time (ka, ks in [0.4, 0.6], G loop, floor {}, detection within 1 s)",
            o.floor
        ),
        &s.onsets,
    )?;
    write_estimate_over_time(m, s)?;
    write_estimate_validity(m, s)?;
    write_channel_separation(m, s)?;
    write_cost(m, s)?;
    write_trade_off(m, s)?;
    write_failed(m, s)
}

fn write_header(m: &mut String, s: &DetectSummary) -> FmtResult {
    let o: &DetectOptions = &s.options;
    writeln!(m, "# Fault-detection quality of SchedulingQFT\n")?;
    writeln!(
        m,
        "{} co-simulations of PiezoBeam + SchedulingQFT (Jacobi, h = {} s) in {:.1} s on {} threads; \
         seed {}, verdict floor {} m, {}. Failed jobs: {}.\n",
        s.jobs,
        o.step,
        s.wall_seconds,
        s.threads,
        o.seed,
        o.floor,
        o.setting,
        s.failed.len()
    )
}

fn write_targets(m: &mut String, s: &DetectSummary) -> FmtResult {
    writeln!(
        m,
        "## Targets\n\n| target | measured | met |\n|---|---|---|"
    )?;
    for t in &s.targets {
        writeln!(
            m,
            "| {} | {} | {} |",
            t.name,
            t.measured,
            match t.verdict() {
                "met" => "yes",
                "NOT MET" => "**no**",
                v => v,
            }
        )?;
    }
    Ok(())
}

/// False alarms of the fault-free verdict runs and how close the detector came.
fn write_fault_free(m: &mut String, s: &DetectSummary) -> FmtResult {
    let o = &s.options;
    writeln!(
        m,
        "\n## Fault-free runs (scheduling mode, FMU verdict, 0..{} s)\n\n\
         | plants | runs | false alarms |\n|---|---|---|",
        o.fault_free_horizon
    )?;
    for g in &s.fault_free {
        writeln!(
            m,
            "| {} | {} | {} |",
            g.label,
            g.runs,
            fmt_rate(&g.false_alarms)
        )?;
    }
    writeln!(
        m,
        "\nClosest approach: max residual / threshold = {:.4} at t = {:.4} s (1 would alarm); \
         from 10 ms after the disturbance step on (at the step y and the threshold both equal \
         the step by construction): {:.4} at t = {:.4} s.\n\
         Horizon check on the noise-free 10 s sweep runs (floor 0): max residual / threshold \
         {:.4} before {} s and {:.4} after it: {}.\n",
        s.fault_free_closest,
        s.fault_free_closest_time,
        s.fault_free_closest_late,
        s.fault_free_closest_late_time,
        s.ratio_before_horizon,
        o.fault_free_horizon,
        s.ratio_after_horizon,
        if s.ratio_after_horizon < s.ratio_before_horizon {
            "the shorter horizon of the verdict runs covers where the detector comes closest to alarming"
        } else {
            "**the detector comes closer to alarming after the verdict runs' horizon; lengthen it**"
        }
    )?;
    writeln!(
        m,
        "With {DENSE_ENVELOPE} (the same plants): max residual / threshold {:.4}.\n",
        s.dense_envelope_closest
    )?;
    writeln!(
        m,
        "Largest residual / threshold of the fault-free verdict runs per 0.5 s: {}\n",
        s.fault_free_closest_by_bin
            .iter()
            .take((o.fault_free_horizon / 0.5).ceil() as usize)
            .enumerate()
            .map(|(i, r)| format!("[{}, {}) s: {r:.4}", i as f64 * 0.5, (i + 1) as f64 * 0.5))
            .collect::<Vec<_>>()
            .join("; ")
    )
}

fn write_paired(m: &mut String, s: &DetectSummary) -> FmtResult {
    writeln!(
        m,
        "## Paired runs: scheduling against passive Gf (onset {SETTLED_ONSET} s, ka, ks in [0.4, 0.6])\n\n\
         | shape | pairs | detected | false alarms | delay median / max (s) | tolerance met | worst settle after switch (s) | effort below passive | effort ratio median / worst |\n\
         |---|---|---|---|---|---|---|---|---|"
    )?;
    for p in &s.paired {
        writeln!(
            m,
            "| {} | {} | {} | {} | {:.4} / {:.4} | {} | {:.3} | {} | {:.4} / {:.4} |",
            p.shape,
            p.pairs,
            fmt_rate(&p.detected),
            fmt_rate(&p.false_alarms),
            p.delay.median,
            p.delay.max,
            fmt_rate(&p.tolerance_met),
            p.worst_settle_after_switch,
            fmt_rate(&p.effort_below_passive),
            p.median_effort_ratio,
            p.worst_effort_ratio
        )?;
    }
    Ok(())
}

/// A titled table of detection per group: misses, early alarms, delays.
fn write_detection_table(m: &mut String, title: &str, rows: &[GroupDetection]) -> FmtResult {
    writeln!(
        m,
        "\n## {title}\n\n| runs | n | missed | early alarms | delay min / median / p95 / max (s) |\n|---|---|---|---|---|"
    )?;
    for g in rows {
        writeln!(
            m,
            "| {} | {} | {} | {} | {:.4} / {:.4} / {:.4} / {:.4} |",
            g.label,
            g.runs,
            fmt_rate(&g.missed),
            fmt_rate(&g.false_alarms),
            g.delay.min,
            g.delay.median,
            g.delay.p95,
            g.delay.max
        )?;
    }
    Ok(())
}

/// The model bank's loop-gain estimate at the times after the detection.
fn write_estimate_over_time(m: &mut String, s: &DetectSummary) -> FmtResult {
    let Some(first) = s.estimate_over_time.first() else {
        return Ok(());
    };
    writeln!(
        m,
        "\n## Loop-gain estimate after the detection (model bank)\n\n\
         Runs within 10% of the true ka*ks (fixed faults, ka*ks in [0.16, 0.64], detected at or \
         after the onset, running long enough past the detection; no valid estimate counts as \
         outside), and the median relative error of the valid estimates.\n"
    )?;
    let head: String = first
        .at
        .iter()
        .map(|a| format!(" {} s after |", a.after))
        .collect();
    writeln!(m, "| runs |{head}\n|---|{}", "---|".repeat(first.at.len()))?;
    for row in &s.estimate_over_time {
        let cells: String = row
            .at
            .iter()
            .map(|a| {
                format!(
                    " {} (median {:.3}) |",
                    fmt_rate(&a.within_10_percent),
                    a.error.median
                )
            })
            .collect();
        writeln!(m, "| {} |{cells}", row.label)?;
    }
    Ok(())
}

/// The model bank's valid estimates against the current ka ks.
fn write_estimate_validity(m: &mut String, s: &DetectSummary) -> FmtResult {
    if s.estimate_validity.is_empty() {
        return Ok(());
    }
    writeln!(
        m,
        "\n## Whether a valid estimate is right (model bank)\n\n\
         Every point after the detection where `loop_gain_valid` is set, against the plant's \
         `ka ks` at that point (runs with a fault, detected at or after its onset). Ramp runs: \
         10 s, scheduling mode, the FMU deciding; the paper's ramp ka = ks from 0.6 at 5 s to \
         0.5 at 6 s, and ramps from ka, ks in [0.6, 0.9] to [0.3, 0.6] over 0.5 to 2 s.\n\n\
         | runs | detected | ever valid | points after detection | valid points within 10% | worst error | runs valid and > 25% off |\n\
         |---|---|---|---|---|---|---|"
    )?;
    for r in &s.estimate_validity {
        writeln!(
            m,
            "| {} | {} | {} | {} | {} | {:.3} | {} |",
            r.label,
            r.runs,
            r.valid_runs,
            r.points,
            fmt_rate(&r.within),
            r.worst_error,
            r.wrong_runs
        )?;
    }
    Ok(())
}

/// Whether the model bank's estimates name the faulty channel.
fn write_channel_separation(m: &mut String, s: &DetectSummary) -> FmtResult {
    if s.channel_separation.is_empty() {
        return Ok(());
    }
    writeln!(
        m,
        "\n## Actuator or sensor (model bank)\n\n\
         One faulty channel (ka or ks in [0.4, 0.6], the other 1), G loop, detection within 1 s. \
         0.5 s after the detection the estimates name the channel whose gain moved further from \
         1: ks = sensor_gain_estimate, ka = loop_gain_estimate / sensor_gain_estimate.\n\n\
         | fault | onset (s) | runs | missed | delay median (s) | channel named right | ks estimate median (error) | ka estimate median (error) |\n\
         |---|---|---|---|---|---|---|---|"
    )?;
    for c in &s.channel_separation {
        writeln!(
            m,
            "| {} | {} | {} | {} | {:.4} | {} | {:.3} ({:.3}) | {:.3} ({:.3}) |",
            c.channel,
            c.onset,
            c.detection.runs,
            fmt_rate(&c.detection.missed),
            c.detection.delay.median,
            fmt_rate(&c.named_right),
            c.sensor_gain_median,
            c.sensor_gain_error_median,
            c.actuator_gain_median,
            c.actuator_gain_error_median
        )?;
    }
    Ok(())
}

/// The model bank's coupled macro step against the envelope detector's.
fn write_cost(m: &mut String, s: &DetectSummary) -> FmtResult {
    let Some(c) = &s.cost else {
        return Ok(());
    };
    writeln!(
        m,
        "\n## Cost (model bank)\n\n\
         Coupled macro step (plant + controller through the FMU binaries; centre plant, \
         scheduling, fixed fault), median of {} runs of each detector alternated in one process.\n\n\
         | run | bank (ns) | envelope (ns) | ratio |\n|---|---|---|---|",
        c.repeats
    )?;
    for (what, r) in [
        ("0 to 10 s".to_owned(), &c.full_run),
        (
            format!("0 to {} s (the bank decides)", c.bank_until),
            &c.while_deciding,
        ),
    ] {
        writeln!(
            m,
            "| {what} | {:.1} | {:.1} | {:.2} |",
            r.bank_ns, r.envelope_ns, r.ratio
        )?;
    }
    Ok(())
}

fn write_product_bins(m: &mut String, s: &DetectSummary) -> FmtResult {
    writeln!(
        m,
        "\n### Detection against ka * ks (ka, ks in [0.3, 1])\n\n| ka*ks | detected | delay median / max (s) |\n|---|---|---|"
    )?;
    for b in &s.product_bins {
        writeln!(
            m,
            "| ({}, {}] | {} | {:.4} / {:.4} |",
            b.lo,
            b.hi,
            fmt_rate(&b.detected),
            b.delay.median,
            b.delay.max
        )?;
    }
    Ok(())
}

fn write_trade_off(m: &mut String, s: &DetectSummary) -> FmtResult {
    writeln!(
        m,
        "\n## Trade-off: floor against noise\n\n\
         False alarms: fault-free runs over 0..10 s. Delay and misses: fault at {SETTLED_ONSET} s, \
         ka, ks in [0.4, 0.6], detection within 1 s; early alarms are detections before the onset \
         (3 s of exposure instead of 10 s). Per-run estimate: 1 - (1 - p)^100000 (the decisions of a \
         10 s run) with p the fraction of decisions of the fault-free runs where the comparison \
         held (3 / decisions when none did: an upper bound), i.e. as if exceedances were \
         independent from point to point.\n\n\
         | setting | noise sigma | floor | false alarms | first alarm min / median (s) | per-run estimate | early alarms | missed | delay median / max (s) |\n|---|---|---|---|---|---|---|---|---|"
    )?;
    for t in &s.trade_off {
        writeln!(
            m,
            "| {} | {:e} | {:e} | {} | {:.4} / {:.4} | {:.2e} | {} | {} | {:.4} / {:.4} |",
            t.setting,
            t.noise_sigma,
            t.floor,
            fmt_rate(&t.false_alarms),
            t.alarm_time.min,
            t.alarm_time.median,
            t.per_run_estimate,
            fmt_rate(&t.early_alarms),
            fmt_rate(&t.missed),
            t.delay.median,
            t.delay.max
        )?;
    }
    Ok(())
}

fn write_failed(m: &mut String, s: &DetectSummary) -> FmtResult {
    if s.failed.is_empty() {
        return Ok(());
    }
    writeln!(m, "\n## Failed jobs\n")?;
    for f in &s.failed {
        writeln!(m, "- {f}")?;
    }
    Ok(())
}
