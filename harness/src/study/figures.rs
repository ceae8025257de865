//! Figures 7 to 11 (responses of all plants per design; control envelopes), drawn
//! by [`crate::plot`].

use super::{Mode, StudyConfig};
use crate::plot::{self, err, finite_extent, Plot, FONT};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
/// Points kept per trace and pixel column pair; about the plot width, so lines look
/// the same as at full resolution (each bucket keeps its minimum and maximum).
const BUCKETS: usize = 600;
pub(crate) const Y_LABEL: &str = "tip displacement y (paper's unit)";
pub(crate) const U_LABEL: &str = "control voltage u (V)";

/// Colours of the paper's figures: magenta G, red Gf, green scheduling.
fn mode_color(mode: Mode) -> RGBColor {
    match mode {
        Mode::FaultFree => RGBColor(200, 0, 200),
        Mode::Passive => RGBColor(220, 0, 0),
        Mode::Scheduling => RGBColor(0, 150, 0),
    }
}

/// Traces of one design in a response figure.
pub(crate) struct ResponsePanel<'a> {
    pub mode: Mode,
    pub traces: Vec<&'a [f32]>,
}

/// Responses of every plant, one panel per design (figures 7, 8, 10).
pub(crate) struct ResponseFigure<'a> {
    pub title: String,
    pub x_range: (f64, f64),
    pub panels: Vec<ResponsePanel<'a>>,
}

/// Minimum and maximum over plants of u(t) for one design.
pub(crate) struct EnvelopeLine {
    pub mode: Mode,
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

/// Control envelopes (figures 9, 11).
pub(crate) struct EnvelopeFigure {
    pub title: String,
    pub lines: Vec<EnvelopeLine>,
}

pub(crate) enum Figure<'a> {
    Responses(ResponseFigure<'a>),
    Envelope(EnvelopeFigure),
}

/// Writes `<stem>.svg` and `<stem>.png`; each file's outcome separately.
pub(crate) fn render(
    stem: &Path,
    cfg: &StudyConfig,
    fig: &Figure<'_>,
) -> Vec<(PathBuf, Result<(), String>)> {
    let size = match fig {
        Figure::Responses(r) => (1100, 330 * r.panels.len().max(1) as u32 + 50),
        Figure::Envelope(_) => (1100, 900),
    };
    plot::render(stem, size, &StudyPlot { cfg, fig })
}

/// A figure with the settings it is drawn against.
struct StudyPlot<'a> {
    cfg: &'a StudyConfig,
    fig: &'a Figure<'a>,
}

impl Plot for StudyPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        match self.fig {
            Figure::Responses(r) => draw_responses(root, self.cfg, r),
            Figure::Envelope(e) => draw_envelope(root, self.cfg, e),
        }
    }
}

/// Six significant digits, for labels.
pub(crate) fn short(x: f64) -> String {
    format!("{x:.5e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |r| r.to_string())
}

/// Sample times k * dt of a trace that fall in [x0, x1], decimated to at most
/// 2 * BUCKETS points keeping each bucket's extremes in time order; NaN samples dropped.
fn decimate(dt: f64, values: &[f32], x0: f64, x1: f64) -> Vec<(f64, f64)> {
    if values.is_empty() || dt.is_nan() || dt <= 0.0 {
        return Vec::new();
    }
    let last = values.len() - 1;
    let k0 = ((x0 / dt).ceil().max(0.0) as usize).min(last + 1);
    let k1 = ((x1 / dt).floor().max(0.0) as usize).min(last);
    if k0 > k1 {
        return Vec::new();
    }
    let idx: Vec<usize> = (k0..=k1)
        .filter(|&k| values.get(k).is_some_and(|v| v.is_finite()))
        .collect();
    let point = |k: usize| (k as f64 * dt, f64::from(values[k]));
    if idx.len() <= 2 * BUCKETS {
        return idx.into_iter().map(point).collect();
    }
    let per = idx.len().div_ceil(BUCKETS);
    let mut out = Vec::with_capacity(2 * BUCKETS);
    for chunk in idx.chunks(per) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &k in chunk {
            if values[k] < values[lo] {
                lo = k;
            }
            if values[k] > values[hi] {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(point(a));
        if b != a {
            out.push(point(b));
        }
    }
    out
}

/// Padded [lo, hi] containing every value; a fallback when nothing is finite.
fn padded_range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let Some((lo, hi)) = finite_extent(values) else {
        return fallback;
    };
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// A panel's chart: time against a value.
type TimeChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_responses<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cfg: &StudyConfig,
    fig: &ResponseFigure<'_>,
) -> Result<(), String> {
    let (x0, x1) = fig.x_range;
    let dt = cfg.trace_interval;
    let lines: Vec<Vec<Vec<(f64, f64)>>> = fig
        .panels
        .iter()
        .map(|p| p.traces.iter().map(|tr| decimate(dt, tr, x0, x1)).collect())
        .collect();
    let band = cfg.band();
    let tol = tolerance_curve(cfg, x0, x1);
    // One y scale for all panels so the designs compare at a glance; the pointwise
    // curve only widens the range when it is in view at the start of the window.
    let (y0, y1) = padded_range(
        lines
            .iter()
            .flatten()
            .flatten()
            .map(|&(_, y)| y)
            .chain([band, -band]),
        (
            -cfg.disturbance_amplitude.abs(),
            cfg.disturbance_amplitude.abs(),
        ),
    );
    let area = root
        .titled(&fig.title, (FONT, 22))
        .map_err(|e| format!("title: {e}"))?;
    let n = fig.panels.len().max(1);
    for ((panel, panel_lines), sub) in fig.panels.iter().zip(&lines).zip(area.split_evenly((n, 1)))
    {
        let color = mode_color(panel.mode);
        let mut chart = ChartBuilder::on(&sub)
            .caption(
                format!("{} ({} plants)", panel.mode.label(), panel.traces.len()),
                (FONT, 17),
            )
            .margin(8)
            .margin_right(24)
            .x_label_area_size(38)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time t (s)")
            .y_desc(Y_LABEL)
            .axis_desc_style((FONT, 14))
            .label_style((FONT, 12))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(err)?;
        for (i, pts) in panel_lines.iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    color.mix(0.45).stroke_width(1),
                ))
                .map_err(err)?;
            if i == 0 {
                s.label(format!("y, {}", panel.mode.label()))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
        }
        draw_requirements(&mut chart, cfg, &tol, (x0, x1), (y0, y1))?;
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// The legend of a panel, in its upper right corner.
fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut TimeChart<'a, DB>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}

/// The pointwise tolerance over the window, where it is visible: past a few time
/// constants it lies on the zero line (empty then).
fn tolerance_curve(cfg: &StudyConfig, x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let t_start = x0.max(cfg.disturbance_time);
    if !(t_start < x1 && cfg.tolerance(t_start) > cfg.band()) {
        return Vec::new();
    }
    (0..=400)
        .map(|i| {
            let t = t_start + (x1 - t_start) * f64::from(i) / 400.0;
            (t, cfg.tolerance(t))
        })
        .collect()
}

/// What the responses are judged against: the pointwise tolerance, the settle
/// band and the settling deadlines after each event.
fn draw_requirements<DB: DrawingBackend>(
    chart: &mut TimeChart<'_, DB>,
    cfg: &StudyConfig,
    tol: &[(f64, f64)],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    let band = cfg.band();
    if !tol.is_empty() {
        let blue = RGBColor(0, 60, 220);
        chart
            .draw_series(DashedLineSeries::new(
                tol.iter().copied(),
                7,
                5,
                blue.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!(
                "pointwise tolerance {} exp(-{} (t - {}))",
                cfg.disturbance_amplitude.abs(),
                cfg.tolerance_pole,
                cfg.disturbance_time
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
            });
    }
    let grey = RGBColor(90, 90, 90);
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let s = chart
            .draw_series(DashedLineSeries::new(
                [(x0, sign * band), (x1, sign * band)],
                3,
                3,
                grey.stroke_width(1),
            ))
            .map_err(err)?;
        if k == 0 {
            s.label(format!("settle band ±{}", short(band)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(1))
                });
        }
    }
    let deadlines: Vec<f64> = [cfg.disturbance_time, cfg.fault_time]
        .into_iter()
        .map(|t| t + cfg.settle_within)
        .filter(|t| (x0..=x1).contains(t))
        .collect();
    for (k, t) in deadlines.iter().enumerate() {
        let black = BLACK.mix(0.6);
        let s = chart
            .draw_series(DashedLineSeries::new(
                [(*t, y0), (*t, y1)],
                5,
                4,
                black.stroke_width(1),
            ))
            .map_err(err)?;
        if k == 0 {
            s.label(format!("{} s after an event", cfg.settle_within))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], black.stroke_width(1))
                });
        }
    }
    Ok(())
}

fn draw_envelope<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cfg: &StudyConfig,
    fig: &EnvelopeFigure,
) -> Result<(), String> {
    let dt = cfg.trace_interval;
    let x1 = cfg.stop_time;
    type Points = Vec<(f64, f64)>;
    let series: Vec<(Mode, Points, Points)> = fig
        .lines
        .iter()
        .map(|l| {
            let as_f32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
            (
                l.mode,
                decimate(dt, &as_f32(&l.min), 0.0, x1),
                decimate(dt, &as_f32(&l.max), 0.0, x1),
            )
        })
        .collect();
    let values = |from: f64| {
        series
            .iter()
            .flat_map(|(_, lo, hi)| lo.iter().chain(hi))
            .filter(move |(t, _)| *t >= from)
            .map(|&(_, y)| y)
            .chain([0.0])
    };
    let full = padded_range(values(0.0), (-1.0, 1.0));
    // The levels the norms are made of, without the transient right after the step.
    let settle_from = cfg.disturbance_time + 0.3;
    let detail = padded_range(values(settle_from), full);
    let area = root
        .titled(&fig.title, (FONT, 22))
        .map_err(|e| format!("title: {e}"))?;
    let panels = area.split_evenly((2, 1));
    let specs = [
        (full, "full range".to_string()),
        (
            detail,
            format!("detail: vertical range of the levels from t = {settle_from} s"),
        ),
    ];
    for (sub, ((y0, y1), caption)) in panels.iter().zip(specs) {
        let mut chart = ChartBuilder::on(sub)
            .caption(caption, (FONT, 16))
            .margin(8)
            .margin_right(24)
            .x_label_area_size(38)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time t (s)")
            .y_desc(U_LABEL)
            .axis_desc_style((FONT, 14))
            .label_style((FONT, 12))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(err)?;
        let clip =
            |pts: &Points| -> Points { pts.iter().map(|&(t, y)| (t, y.clamp(y0, y1))).collect() };
        for (mode, lo, hi) in &series {
            let color = mode_color(*mode);
            chart
                .draw_series(LineSeries::new(clip(hi), color.stroke_width(2)))
                .map_err(err)?
                .label(format!("max over plants, {}", mode.label()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(DashedLineSeries::new(clip(lo), 6, 4, color.stroke_width(2)))
                .map_err(err)?
                .label(format!("min over plants, {}", mode.label()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 8, y)], color.stroke_width(2))
                });
        }
        draw_legend(&mut chart)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_window() {
        let dt = 0.001;
        let v: Vec<f32> = (0..10_001)
            .map(|k| {
                if k == 5003 {
                    3.0
                } else {
                    (k as f64 * dt * 7.0).sin() as f32
                }
            })
            .collect();
        let pts = decimate(dt, &v, 2.0, 8.0);
        assert!(pts.len() <= 2 * BUCKETS);
        assert!(pts.first().unwrap().0 >= 2.0 - 1e-12);
        assert!(pts.last().unwrap().0 <= 8.0 + 1e-12);
        assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
        let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(max, f64::from(v[5003]));
        // Short windows are kept whole.
        let pts = decimate(dt, &v, 5.0, 5.5);
        assert_eq!(pts.len(), 501);
        assert!(decimate(dt, &v, 20.0, 30.0).is_empty());
    }
}
