//! The one renderer of the application's figures: a [`Plot`] drawn with plotters
//! into `<stem>.svg` and `<stem>.png`. Text uses plotters' `ttf` feature with the
//! family [`FONT`], resolved through fontconfig (DejaVu Sans from fonts-dejavu-core).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::files::{write_atomic, write_atomic_via_path};

/// Font family of every figure.
pub(crate) const FONT: &str = "sans-serif";

/// A figure that draws itself on any plotters backend.
pub(crate) trait Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `<stem>.svg` and `<stem>.png` of `size` pixels and returns each file's
/// outcome: each is written atomically and on its own, so one failing (even by a
/// panic inside the plotting library) neither stops the other nor leaves a
/// half-written file.
pub(crate) fn render(
    stem: &Path,
    size: (u32, u32),
    plot: &impl Plot,
) -> Vec<(PathBuf, Result<(), String>)> {
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let svg_outcome = guarded(|| {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            plot.draw(&root)?;
            root.present().map_err(|e| format!("SVG: {e}"))?;
        }
        write_atomic(&svg, text.as_bytes())
    });
    // Guarded inside: the backend writes its file when dropped during a panic, and
    // the temporary file is removed only when the rendering returns an error.
    let png_outcome = write_atomic_via_path(&png, |tmp| {
        guarded(|| {
            let root = BitMapBackend::new(tmp, size).into_drawing_area();
            plot.draw(&root)?;
            root.present().map_err(|e| format!("PNG: {e}"))
        })
    });
    vec![(svg, svg_outcome), (png, png_outcome)]
}

/// Runs `f`, turning a panic into an error message.
fn guarded(f: impl FnOnce() -> Result<(), String>) -> Result<(), String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!("plotting panicked: {msg}"))
        }
    }
}

/// A plotters error as the message the renderer returns.
pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Smallest and largest finite value; `None` when there is none.
pub(crate) fn finite_extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Panics;

    impl Plot for Panics {
        fn draw<DB: DrawingBackend>(&self, _: &DrawingArea<DB, Shift>) -> Result<(), String> {
            panic!("inside the plotting library")
        }
    }

    #[test]
    fn a_panicking_figure_is_an_error_per_file_and_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let outcomes = render(&dir.path().join("fig"), (100, 100), &Panics);
        assert_eq!(outcomes.len(), 2);
        for (path, outcome) in outcomes {
            let e = outcome.unwrap_err();
            assert!(e.contains("plotting panicked"), "{e}");
            assert!(!path.exists());
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn extent_ignores_non_finite_values() {
        let v = [f64::NAN, 2.0, -1.0, f64::INFINITY];
        assert_eq!(finite_extent(v.into_iter()), Some((-1.0, 2.0)));
        assert_eq!(finite_extent([f64::NAN].into_iter()), None);
    }
}
