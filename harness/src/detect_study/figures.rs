//! The trade-off figure: false alarms and detection delay against the floor, one
//! line per noise level, drawn by [`crate::plot`].

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{DetectSummary, Setting, FLOORS, NOISE_LEVELS, SETTINGS};
use crate::plot::{self, err, Plot, FONT};

/// Title, y label, y range top and the plotted quantity of one panel row.
type PanelSpec<'a> = (&'a str, &'a str, f64, &'a dyn Fn(&super::TradeOff) -> f64);
const SIZE: (u32, u32) = (2400, 900);

fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 5] = [
        RGBColor(0, 0, 0),
        RGBColor(0, 110, 200),
        RGBColor(0, 150, 0),
        RGBColor(220, 0, 0),
        RGBColor(200, 0, 200),
    ];
    C[i % C.len()]
}

/// Writes `<stem>.svg` and `<stem>.png`; each file's outcome separately.
pub(super) fn trade_off(stem: &Path, s: &DetectSummary) -> Vec<(PathBuf, Result<(), String>)> {
    plot::render(stem, SIZE, &TradeOffPlot(s))
}

struct TradeOffPlot<'a>(&'a DetectSummary);

impl Plot for TradeOffPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self.0)
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &DetectSummary,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((2, SETTINGS.len()));
    let x_max = FLOORS.iter().copied().fold(0.0, f64::max) * 1e3;
    let series =
        |setting: Setting, sigma: f64, f: &dyn Fn(&super::TradeOff) -> f64| -> Vec<(f64, f64)> {
            s.trade_off
                .iter()
                .filter(|t| t.noise_sigma == sigma && t.setting == setting)
                .map(|t| (t.floor * 1e3, f(t)))
                .filter(|(_, v)| v.is_finite())
                .collect()
        };
    let delay_max = s
        .trade_off
        .iter()
        .map(|t| t.delay.median * 1e3)
        .filter(|v| v.is_finite())
        .fold(1.0f64, f64::max)
        * 1.1;
    let specs: [PanelSpec<'_>; 2] = [
        (
            "false alarms per 10 s fault-free run",
            "false-alarm rate",
            1.05,
            &|t| t.false_alarms.rate,
        ),
        (
            "median detection delay, fault at 3 s",
            "delay (ms)",
            delay_max,
            &|t| t.delay.median * 1e3,
        ),
    ];
    for (k, area) in panels.iter().enumerate() {
        let (row, col) = (k / SETTINGS.len(), k % SETTINGS.len());
        let (title, ylabel, ymax, f) = specs[row];
        let setting = SETTINGS[col];
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{title}, {setting}"), (FONT, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("detector floor (1e-3, y units)")
            .y_desc(ylabel)
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        for (i, &sigma) in NOISE_LEVELS.iter().enumerate() {
            let c = color(i);
            let pts = series(setting, sigma, f);
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(format!("noise sigma {sigma:e}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                .map_err(err)?;
        }
        let floor = s.options.floor * 1e3;
        chart
            .draw_series(LineSeries::new(
                vec![(floor, 0.0), (floor, ymax)],
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(err)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}
