//! What the `qft` commands print: one formatter per part of an analysis.

use lti::db;
use qft::analysis::CaseAnalysis;
use qft::design::GainSet;
use qft::shaping::Shaped;
use qft::switching::Switching;
use std::fmt::Write as _;

pub(super) fn gains_text(set: &GainSet) -> String {
    if set.0.is_empty() {
        return "none".into();
    }
    set.0
        .iter()
        .map(|&(lo, hi)| {
            if hi.is_finite() {
                format!("[{lo:.4}, {hi:.4}]")
            } else {
                format!("[{lo:.4}, inf)")
            }
        })
        .collect::<Vec<_>>()
        .join(" u ")
}

/// A number with at most six decimals and no trailing zeros (`0.16`, not
/// `0.16000000000000003`).
pub(super) fn short(x: f64) -> String {
    let t = format!("{x:.6}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    t.to_string()
}

/// The product of a case's fault gains, as the loop sees it.
pub(super) fn fault_gain_text(c: &CaseAnalysis) -> String {
    let (lo, hi) = (c.loop_gain.lo, c.loop_gain.hi);
    if lo == 1.0 && hi == 1.0 {
        "no fault gain".into()
    } else {
        format!("fault-gain range [{}, {}]", short(lo), short(hi))
    }
}

/// A robust-stability cap; infinite when robust stability forbids no gain up to `min_gain`.
pub(super) fn cap_text(cap: Option<f64>) -> String {
    match cap {
        Some(g) if g.is_finite() => format!("{g:.4}"),
        Some(_) => "no limit (robust stability forbids no gain up to the smallest gain)".into(),
        None => "none: robust stability allows no gain up to the smallest gain".into(),
    }
}

/// Says plainly when the allowed gains lie only above the robust-stability cap, in the
/// high-gain region where `|L|` stays above every bound at the frequencies checked.
pub(super) fn high_gain_text(
    t: &mut String,
    allowed: &GainSet,
    usable: &GainSet,
    cap: Option<f64>,
    on: &str,
) {
    if allowed.is_empty() || !usable.is_empty() {
        return;
    }
    let _ = writeln!(
        t,
        "  no gain in a usable range {on}: only the high-gain region {} is left, above the \
         largest gain robust stability allows ({}), where |L| stays above every \
         robust-stability bound at the frequencies checked",
        gains_text(allowed),
        cap.map_or("none".into(), |g| format!("{g:.4}"))
    );
}

pub(super) fn design_text(c: &CaseAnalysis) -> String {
    let d = &c.design;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "== design, case {} ({} template plants, {})",
        c.case,
        c.template_plants,
        fault_gain_text(c)
    );
    let _ = writeln!(t, "  {:>8}  allowed gains", "w rad/s");
    for f in &d.per_frequency {
        let _ = writeln!(t, "  {:>8}  {}", f.w, gains_text(&f.allowed));
    }
    let _ = writeln!(
        t,
        "  allowed at every design frequency: {}",
        gains_text(&d.allowed)
    );
    match d.min_gain {
        Some(g) => {
            let _ = writeln!(
                t,
                "  smallest gain meeting all bounds: {g:.4} (nominal loop {})",
                match d.nominally_stable {
                    Some(true) => "stable",
                    Some(false) => "unstable",
                    None => "stability unknown",
                }
            );
        }
        None => {
            let _ = writeln!(t, "  no gain of this structure meets every bound");
        }
    }
    if d.min_gain.is_some() {
        let _ = writeln!(
            t,
            "  largest gain allowed by robust stability (design frequencies): {}",
            cap_text(d.max_gain_robust_stability)
        );
        let (allowed, usable) = (&d.allowed, d.usable());
        let cap = d.max_gain_robust_stability;
        high_gain_text(&mut t, allowed, &usable, cap, "at the design frequencies");
    }
    let _ = writeln!(
        t,
        "  on the dense grid ({} frequencies): allowed {}; robust stability caps the gain at {}",
        d.dense_points,
        gains_text(&d.dense_allowed),
        cap_text(d.dense_max_gain_robust_stability)
    );
    if d.min_gain.is_some() {
        let (allowed, usable) = (&d.dense_allowed, d.dense_usable());
        let cap = d.dense_max_gain_robust_stability;
        high_gain_text(&mut t, allowed, &usable, cap, "on the dense grid");
    }
    t.push('\n');
    t
}

pub(super) fn worst_text(w: Option<&qft::validate::Worst>) -> String {
    match w {
        Some(w) => format!(
            "{:7.3} dB  ratio {:.4}  at {:9.3} rad/s  loop gain {:.3}  plant {}",
            w.value_db,
            w.ratio,
            w.w,
            w.loop_gain,
            w.params
                .iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        None => "not applicable".into(),
    }
}

pub(super) fn validation_text(c: &CaseAnalysis) -> String {
    let v = &c.validation;
    let mut t = String::new();
    let _ = writeln!(t, "== validation, case {}: {}", c.case, c.controller);
    let _ = writeln!(
        t,
        "  {} plants x {} loop gains; nominal loop outside every bound at the design frequencies: {} (worst margin {:.3} dB at {} rad/s)",
        v.plants,
        v.loop_gains.len(),
        if c.loop_check.passes { "yes" } else { "NO" },
        c.loop_check.worst_margin_db,
        c.loop_check.worst_w
    );
    for s in &v.specs {
        let _ = writeln!(t, "  {}", s.label);
        let _ = writeln!(
            t,
            "    design freqs [{}]: {}",
            if s.passes_design { "pass" } else { "FAIL" },
            worst_text(s.design.as_ref())
        );
        let _ = writeln!(
            t,
            "    dense grid   [{}]: {}",
            if s.passes_dense { "pass" } else { "FAIL" },
            worst_text(s.dense.as_ref())
        );
    }
    let _ = writeln!(
        t,
        "  closed loop stable for every plant: {}",
        match v.all_stable {
            Some(true) => "yes".to_string(),
            Some(false) => format!("NO ({} unstable)", v.unstable.len()),
            None => "unknown (plant not rational)".into(),
        }
    );
    t.push('\n');
    t
}

pub(super) fn bounds_text(c: &CaseAnalysis) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "== bounds, case {} ({} template plants, {} phases)",
        c.case,
        c.template_plants,
        c.bounds.phases_deg.len()
    );
    let _ = writeln!(
        t,
        "  {:>8}  {:>7}  {:>26}  {:>10}  {:>9}",
        "w rad/s", "shape", "at -180 deg: forbidden dB", "L0 dB", "margin dB"
    );
    for (f, lp) in c.bounds.frequencies.iter().zip(&c.loop_check.points) {
        let k = c
            .bounds
            .phases_deg
            .iter()
            .position(|&p| (p + 180.0).abs() < 1e-9);
        let at180 = k
            .and_then(|k| f.combined.get(k))
            .map(|s| {
                if s.0.is_empty() {
                    "none".to_string()
                } else {
                    s.0.iter()
                        .map(|&(lo, hi)| {
                            let l = if lo > 0.0 {
                                format!("{:.2}", db(lo))
                            } else {
                                "-inf".into()
                            };
                            let h = if hi.is_finite() {
                                format!("{:.2}", db(hi))
                            } else {
                                "inf".into()
                            };
                            format!("({l}, {h})")
                        })
                        .collect::<Vec<_>>()
                        .join(" ")
                }
            })
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            t,
            "  {:>8}  {:>7}  {:>26}  {:>10.2}  {:>9.3}",
            f.w,
            format!("{:?}", f.shape).to_lowercase(),
            at180,
            lp.l0_db,
            lp.margin_db
        );
    }
    t.push('\n');
    t
}

pub(super) fn switching_text(s: Option<&Switching>) -> String {
    let mut t = String::new();
    match s {
        Some(s) => {
            let _ = writeln!(t, "== switching condition, Eq. (4)");
            let _ = writeln!(
                t,
                "  max |arg(1+L2) - arg(1+L1) + arg((D+dD)/D)| = {:.3} deg at {:.3} rad/s (loop gains {} -> {}), limit 90 deg: {}",
                s.max_deg,
                s.w,
                s.loop_gain_1,
                s.loop_gain_2,
                if s.holds { "holds" } else { "VIOLATED" }
            );
            let _ = writeln!(
                t,
                "  denominator term at most {:.3e} deg",
                s.denominator_term_max_deg
            );
            let _ = writeln!(
                t,
                "  worst plant: {}",
                s.params
                    .iter()
                    .map(|(n, v)| format!("{n}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        None => {
            let _ = writeln!(
                t,
                "== switching condition: the problem names no [switching] cases"
            );
        }
    }
    t.push('\n');
    t
}

pub(super) fn shape_text(s: &Shaped) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "== automatic loop shaping, case {}", s.case);
    let _ = writeln!(t, "  reference: {}", s.reference);
    let _ = writeln!(
        t,
        "    max |T| {:.3} dB, max |S|/Bd {:.4}",
        s.reference_max_t_db, s.reference_max_s_ratio
    );
    let _ = writeln!(t, "  found:     {}", s.controller);
    let _ = writeln!(
        t,
        "    max |T| {:.3} dB, max |S|/Bd {:.4}, high-frequency gain {:.3} x the reference's; all specifications met on the dense grid: {}",
        s.max_t_db,
        s.max_s_ratio,
        s.hf_gain_ratio,
        if s.meets_all { "yes" } else { "NO" }
    );
    let _ = writeln!(
        t,
        "  {} candidate evaluations in {:.0} ms",
        s.evaluations, s.elapsed_ms
    );
    t.push('\n');
    t
}
