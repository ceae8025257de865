//! Figures of the QFT study, drawn by [`crate::plot`].

use super::{closed_loop_db, figure_plants};
use crate::plot::{self, err, finite_extent, Plot, FONT};
use lti::db;
use plotters::coord::Shift;
use plotters::prelude::*;
use qft::analysis::CaseAnalysis;
use qft::design::logspace;
use qft::problem::Problem;
use qft::shaping::Shaped;
use qft::spec::SpecKind;
use qft::switching::Switching;
use std::path::{Path, PathBuf};

/// A labelled curve drawn thick.
type Reference = (String, Vec<(f64, f64)>, RGBColor);
/// A template: frequency, points (phase, dB), nominal (phase, dB).
type TemplatePoints = (f64, Vec<(f64, f64)>, (f64, f64));

/// A log-frequency panel: many thin traces plus labelled reference curves.
struct CurvePanel {
    caption: String,
    y_desc: String,
    traces: Vec<Vec<(f64, f64)>>,
    trace_label: String,
    trace_color: RGBColor,
    refs: Vec<Reference>,
}

struct CurvesFig {
    title: String,
    x_desc: String,
    x_range: (f64, f64),
    panels: Vec<CurvePanel>,
}

/// Bound curves of one design frequency on the Nichols chart.
struct BoundLines {
    w: f64,
    lines: Vec<Vec<(f64, f64)>>,
}

struct NicholsFig {
    title: String,
    bounds: Vec<BoundLines>,
    /// Nominal loop, split where its wrapped phase jumps.
    loop_lines: Vec<Vec<(f64, f64)>>,
    /// Nominal loop at each design frequency.
    markers: Vec<(f64, f64, f64)>,
    /// Template points per design frequency.
    templates: Vec<TemplatePoints>,
    y_range: (f64, f64),
}

enum Fig {
    Curves(CurvesFig),
    Nichols(NicholsFig),
}

/// Writes `<stem>.svg` and `<stem>.png`; the first failure is the error.
fn render(stem: &Path, size: (u32, u32), fig: &Fig) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for (path, outcome) in plot::render(stem, size, fig) {
        outcome.map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path);
    }
    Ok(files)
}

impl Plot for Fig {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        match self {
            Fig::Curves(c) => draw_curves(root, c),
            Fig::Nichols(n) => draw_nichols(root, n),
        }
    }
}

fn finite_range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let Some((lo, hi)) = finite_extent(values) else {
        return fallback;
    };
    let span = (hi - lo).max(1e-6);
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &CurvesFig,
) -> Result<(), String> {
    let area = root.titled(&fig.title, (FONT, 22)).map_err(err)?;
    let n = fig.panels.len().max(1);
    for (panel, sub) in fig.panels.iter().zip(area.split_evenly((n, 1))) {
        let ys = panel
            .traces
            .iter()
            .flatten()
            .chain(panel.refs.iter().flat_map(|r| r.1.iter()))
            .map(|p| p.1);
        let (y0, y1) = finite_range(ys, (-1.0, 1.0));
        let (x0, x1) = fig.x_range;
        let mut chart = ChartBuilder::on(&sub)
            .caption(&panel.caption, (FONT, 17))
            .margin(8)
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(fig.x_desc.as_str())
            .y_desc(panel.y_desc.as_str())
            .axis_desc_style((FONT, 14))
            .label_style((FONT, 12))
            .draw()
            .map_err(err)?;
        let color = panel.trace_color;
        for (i, tr) in panel.traces.iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(
                    tr.iter().copied().filter(|p| p.1.is_finite()),
                    color.mix(0.35).stroke_width(1),
                ))
                .map_err(err)?;
            if i == 0 {
                s.label(panel.trace_label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        for (label, pts, c) in &panel.refs {
            let c = *c;
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied().filter(|p| p.1.is_finite()),
                    c.stroke_width(3),
                ))
                .map_err(err)?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn draw_nichols<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &NicholsFig,
) -> Result<(), String> {
    let (y0, y1) = fig.y_range;
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, (FONT, 20))
        .margin(10)
        .margin_right(140)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-360.0f64..0.0f64, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("open-loop phase (degrees)")
        .y_desc("open-loop magnitude (dB)")
        .axis_desc_style((FONT, 14))
        .label_style((FONT, 12))
        .x_labels(13)
        .draw()
        .map_err(err)?;
    let inside = |p: &(f64, f64)| p.1 >= y0 && p.1 <= y1;
    let n = fig.bounds.len().max(fig.templates.len()).max(1);
    let color = |i: usize| -> RGBColor {
        let c = Palette99::pick(i * 99 / n);
        let (r, g, b) = c.rgb();
        RGBColor(r, g, b)
    };
    for (i, (w, pts, nominal)) in fig.templates.iter().enumerate() {
        let c = color(i);
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| inside(p))
                    .map(|&p| Circle::new(p, 1, c.filled())),
            )
            .map_err(err)?
            .label(format!("w = {w}"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        if inside(nominal) {
            chart
                .draw_series(std::iter::once(Cross::new(
                    *nominal,
                    5,
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    for (i, b) in fig.bounds.iter().enumerate() {
        let c = color(i);
        for (k, line) in b.lines.iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(
                    line.iter().copied().filter(|p| inside(p)),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            if k == 0 {
                s.label(format!("B({})", b.w)).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
    }
    for (k, line) in fig.loop_lines.iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(
                line.iter().copied().filter(|p| inside(p)),
                BLACK.stroke_width(2),
            ))
            .map_err(err)?;
        if k == 0 {
            s.label("nominal loop L0").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
            });
        }
    }
    for (i, &(w, ph, db)) in fig.markers.iter().enumerate() {
        if db >= y0 && db <= y1 {
            let c = color(i);
            chart
                .draw_series(std::iter::once(Circle::new((ph, db), 5, c.filled())))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{w}"),
                    (ph + 3.0, db + 1.0),
                    (FONT, 11),
                )))
                .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 11))
        .position(SeriesLabelPosition::UpperRight)
        .margin(4)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Bound edges per frequency as polylines: the k-th interval's ends at consecutive
/// phases are joined while the number of intervals stays the same.
fn bound_lines(phases: &[f64], sets: &[qft::bounds::MagSet]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut count = usize::MAX;
    for (ph, set) in phases.iter().zip(sets) {
        let ends: Vec<Option<f64>> = set
            .0
            .iter()
            .flat_map(|&(lo, hi)| [(lo > 0.0).then(|| db(lo)), hi.is_finite().then(|| db(hi))])
            .collect();
        if ends.len() != count {
            out.append(&mut current);
            current = vec![Vec::new(); ends.len()];
            count = ends.len();
        }
        for (k, e) in ends.iter().enumerate() {
            match e {
                Some(db) => current[k].push((*ph, *db)),
                None => {
                    if !current[k].is_empty() {
                        out.push(std::mem::take(&mut current[k]));
                    }
                }
            }
        }
    }
    out.append(&mut current);
    out.retain(|l| !l.is_empty());
    out
}

fn nichols_fig(
    c: &CaseAnalysis,
    with_bounds: bool,
    with_templates: bool,
    title: String,
) -> NicholsFig {
    let phases = &c.bounds.phases_deg;
    let bounds: Vec<BoundLines> = if with_bounds {
        c.bounds
            .frequencies
            .iter()
            .map(|f| BoundLines {
                w: f.w,
                lines: bound_lines(phases, &f.combined),
            })
            .filter(|b| !b.lines.is_empty())
            .collect()
    } else {
        Vec::new()
    };
    let mut loop_lines: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let mut last: Option<f64> = None;
    for (_, p) in &c.nominal_loop {
        if let Some(l) = last {
            if (p.phase_deg - l).abs() > 180.0 {
                loop_lines.push(Vec::new());
            }
        }
        if let Some(line) = loop_lines.last_mut() {
            line.push((p.phase_deg, p.db));
        }
        last = Some(p.phase_deg);
    }
    let markers: Vec<(f64, f64, f64)> = c
        .loop_check
        .points
        .iter()
        .map(|p| (p.w, p.l0_phase_deg, p.l0_db))
        .collect();
    let templates = if with_templates {
        c.templates
            .iter()
            .map(|t| {
                let step = (t.points.len() / 1500).max(1);
                (
                    t.w,
                    t.points
                        .iter()
                        .step_by(step)
                        .map(|p| (p.phase_deg, p.db))
                        .collect(),
                    (t.nominal.phase_deg, t.nominal.db),
                )
            })
            .collect()
    } else {
        Vec::new()
    };
    let ys = if with_templates {
        templates
            .iter()
            .flat_map(|t: &TemplatePoints| t.1.iter().map(|p| p.1))
            .collect::<Vec<_>>()
    } else {
        bounds
            .iter()
            .flat_map(|b| b.lines.iter().flatten().map(|p| p.1))
            .chain(markers.iter().map(|m| m.2))
            .collect()
    };
    let (lo, hi) = finite_range(ys.into_iter(), (-40.0, 60.0));
    NicholsFig {
        title,
        bounds,
        loop_lines: if with_templates {
            Vec::new()
        } else {
            loop_lines
        },
        markers: if with_templates { Vec::new() } else { markers },
        templates,
        y_range: (lo.max(-120.0), hi.min(120.0)),
    }
}

fn stem(out: &Path, name: &str) -> PathBuf {
    out.join(name)
}

/// Templates and bounds with the nominal loop, per case (Figs. 3 and 4).
pub(crate) fn bounds_figures(
    problem: &Problem,
    cases: &[CaseAnalysis],
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    let _ = problem;
    let mut files = Vec::new();
    for c in cases {
        let t = nichols_fig(
            c,
            false,
            true,
            format!("Templates, case {} ({} plants)", c.case, c.template_plants),
        );
        files.extend(render(
            &stem(out, &format!("qft_{}_templates", c.case)),
            (1200, 800),
            &Fig::Nichols(t),
        )?);
        let b = nichols_fig(
            c,
            true,
            false,
            format!(
                "Bounds and nominal loop L0, case {} (G = {:.4})",
                c.case, c.gain
            ),
        );
        files.extend(render(
            &stem(out, &format!("qft_{}_bounds", c.case)),
            (1200, 800),
            &Fig::Nichols(b),
        )?);
    }
    Ok(files)
}

fn db_pairs(ws: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    ws.iter().copied().zip(ys.iter().copied()).collect()
}

/// |S| of all plants against Bd (Fig. 5) and |T| on the dense grid against M.
pub(crate) fn validation_figures(
    problem: &Problem,
    cases: &[CaseAnalysis],
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let colors = [
        RGBColor(200, 0, 200),
        RGBColor(220, 0, 0),
        RGBColor(0, 120, 200),
    ];
    if let Some(spec) = problem
        .specs
        .iter()
        .find(|s| s.kind == SpecKind::OutputDisturbance)
    {
        let top = spec.w_max.unwrap_or(problem.validation.w_max);
        let ws = logspace(problem.validation.w_min, top, 300);
        let bd: Vec<(f64, f64)> = ws.iter().map(|&w| (w, db(spec.weight.at(w)))).collect();
        let mut panels = Vec::new();
        for (i, c) in cases.iter().enumerate() {
            let curves = closed_loop_db(problem, i, SpecKind::OutputDisturbance, &ws)?;
            panels.push(CurvePanel {
                caption: format!(
                    "case {}: G = {:.4} ({} curves)",
                    c.case,
                    c.gain,
                    curves.len()
                ),
                y_desc: "|S| (dB)".into(),
                traces: curves.iter().map(|y| db_pairs(&ws, y)).collect(),
                trace_label: "|1/(1+L)|, plants and loop-gain ends".into(),
                trace_color: colors[i % colors.len()],
                refs: vec![("Bd".into(), bd.clone(), RGBColor(0, 0, 200))],
            });
        }
        files.extend(render(
            &stem(out, "qft_sensitivity"),
            (1100, 380 * panels.len().max(1) as u32 + 60),
            &Fig::Curves(CurvesFig {
                title: "Output disturbance rejection: |S| of all plants against Bd".into(),
                x_desc: "frequency (rad/s)".into(),
                x_range: (problem.validation.w_min, top),
                panels,
            }),
        )?);
    }
    if let Some(spec) = problem
        .specs
        .iter()
        .find(|s| s.kind == SpecKind::RobustStability)
    {
        let ws = logspace(1.0, 1000.0, 1500);
        let m: Vec<(f64, f64)> = ws.iter().map(|&w| (w, db(spec.weight.at(w)))).collect();
        let mut panels = Vec::new();
        for (i, c) in cases.iter().enumerate() {
            let curves = closed_loop_db(problem, i, SpecKind::RobustStability, &ws)?;
            let worst = c
                .validation
                .specs
                .iter()
                .find(|s| {
                    problem
                        .specs
                        .get(s.spec)
                        .is_some_and(|p| p.kind == SpecKind::RobustStability)
                })
                .and_then(|s| s.dense.as_ref())
                .map(|d| format!(", max {:.2} dB at {:.1} rad/s", d.value_db, d.w))
                .unwrap_or_default();
            panels.push(CurvePanel {
                caption: format!("case {}: G = {:.4}{}", c.case, c.gain, worst),
                y_desc: "|T| (dB)".into(),
                traces: curves.iter().map(|y| db_pairs(&ws, y)).collect(),
                trace_label: "|L/(1+L)|, plants and loop-gain ends".into(),
                trace_color: colors[i % colors.len()],
                refs: vec![(spec.weight.describe(), m.clone(), RGBColor(0, 0, 200))],
            });
        }
        files.extend(render(
            &stem(out, "qft_complementary"),
            (1100, 380 * panels.len().max(1) as u32 + 60),
            &Fig::Curves(CurvesFig {
                title: "Robust stability on the dense grid: |T| of all plants against M".into(),
                x_desc: "frequency (rad/s)".into(),
                x_range: (1.0, 1000.0),
                panels,
            }),
        )?);
    }
    Ok(files)
}

/// The switching condition against pi/2 (Fig. 6).
pub(crate) fn switching_figure(s: &Switching, out: &Path) -> Result<Vec<PathBuf>, String> {
    let pts: Vec<(f64, f64)> = s.curve.iter().map(|p| (p.w, p.max_deg)).collect();
    let (x0, x1) = (
        pts.first().map_or(1e-2, |p| p.0),
        pts.last().map_or(1e4, |p| p.0),
    );
    let limit = vec![(x0, 90.0), (x1, 90.0)];
    render(
        &stem(out, "qft_switching"),
        (1100, 520),
        &Fig::Curves(CurvesFig {
            title: format!(
                "Switching condition (4): max {:.2} deg at {:.2} rad/s",
                s.max_deg, s.w
            ),
            x_desc: "frequency (rad/s)".into(),
            x_range: (x0, x1),
            panels: vec![CurvePanel {
                caption: "max over plants and faults of |arg(1+L2) - arg(1+L1) + arg((D+dD)/D)|"
                    .into(),
                y_desc: "degrees".into(),
                traces: vec![pts],
                trace_label: "condition (4)".into(),
                trace_color: RGBColor(0, 150, 0),
                refs: vec![("pi/2".into(), limit, RGBColor(220, 0, 0))],
            }],
        }),
    )
}

/// The shaped controller against the reference: controller magnitude and worst |T|.
pub(crate) fn shaping_figure(
    problem: &Problem,
    s: &Shaped,
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    let case = problem
        .cases
        .iter()
        .position(|c| c.name == s.case)
        .ok_or_else(|| format!("no case {}", s.case))?;
    let reference = problem
        .case_controller(case)
        .ok_or_else(|| format!("no case {}", s.case))?;
    let ws = logspace(problem.validation.w_min, problem.validation.w_max, 800);
    let mag = |c: &lti::Factored| -> Vec<(f64, f64)> {
        ws.iter()
            .map(|&w| (w, db(c.freq_response(w).norm())))
            .collect()
    };
    let (family, set) = figure_plants(problem, case)?;
    let spec = problem
        .specs
        .iter()
        .find(|p| p.kind == SpecKind::RobustStability)
        .cloned();
    let mut t_refs = Vec::new();
    if let Some(spec) = &spec {
        let k = set.loop_gain.hi;
        for (label, c, color) in [
            ("reference", &reference, RGBColor(220, 0, 0)),
            ("shaped", &s.factored, RGBColor(0, 150, 0)),
        ] {
            let curves = qft::validate::curves(&family, &set, spec, c, &ws, k);
            let worst: Vec<(f64, f64)> = ws
                .iter()
                .enumerate()
                .map(|(j, &w)| {
                    let m = curves.iter().map(|cv| cv[j]).fold(0.0f64, f64::max);
                    (w, db(m))
                })
                .collect();
            t_refs.push((format!("max |T|, {label}"), worst, color));
        }
        t_refs.push((
            spec.weight.describe(),
            ws.iter().map(|&w| (w, db(spec.weight.at(w)))).collect(),
            RGBColor(0, 0, 200),
        ));
    }
    render(
        &stem(out, "qft_shaping"),
        (1100, 820),
        &Fig::Curves(CurvesFig {
            title: format!("Automatic loop shaping, case {}", s.case),
            x_desc: "frequency (rad/s)".into(),
            x_range: (problem.validation.w_min, problem.validation.w_max),
            panels: vec![
                CurvePanel {
                    caption: "controller magnitude".into(),
                    y_desc: "|C| (dB)".into(),
                    traces: Vec::new(),
                    trace_label: String::new(),
                    trace_color: BLACK,
                    refs: vec![
                        ("reference".into(), mag(&reference), RGBColor(220, 0, 0)),
                        ("shaped".into(), mag(&s.factored), RGBColor(0, 150, 0)),
                    ],
                },
                CurvePanel {
                    caption: "worst |T| over the plants at the largest loop gain".into(),
                    y_desc: "|T| (dB)".into(),
                    traces: Vec::new(),
                    trace_label: String::new(),
                    trace_color: BLACK,
                    refs: t_refs,
                },
            ],
        }),
    )
}
