//! Timing of the paper's bounds and fixed-structure design on one core.
//! Run: `cargo bench -p qft --bench bounds`. Prints min and median of repeated runs.

use beam::{paper, BeamSet};
use qft::bounds::{Bounds, PhaseGrid};
use qft::design::design_gain;
use qft::family::{PlantFamily, TemplateOptions};
use qft::spec::Spec;
use qft::template::Template;
use std::hint::black_box;
use std::time::Instant;

fn time<T>(name: &str, reps: usize, mut f: impl FnMut() -> T) {
    let mut ms: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            black_box(f());
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "{name:<58} min {:8.2} ms   median {:8.2} ms   ({reps} runs)",
        ms[0],
        ms[reps / 2]
    );
}

fn main() -> Result<(), String> {
    let family = PlantFamily::beam(&BeamSet::paper());
    let specs = vec![
        Spec::paper_stability(),
        Spec::paper_disturbance().map_err(|e| e.to_string())?,
    ];
    let opts = TemplateOptions::default();
    let set = family.plant_set(&opts)?;
    let kappas = set.loop_gain_samples(opts.loop_gain_samples, &family);
    let grid = PhaseGrid::default();
    println!(
        "paper problem: {} design frequencies, {} template points, {} phases, {} specifications",
        paper::DESIGN_FREQUENCIES.len(),
        set.len(),
        grid.count,
        specs.len()
    );
    let templates = Template::all(&family, &set, &paper::DESIGN_FREQUENCIES);
    time("templates (17 frequencies)", 20, || {
        Template::all(&family, &set, &paper::DESIGN_FREQUENCIES)
    });
    time(
        "all bounds (17 frequencies x 361 phases, T and S)",
        10,
        || Bounds::compute(&templates, &specs, &grid, &kappas),
    );
    let structure = paper::controller(1.0);
    time(
        "fixed-structure gain design (design frequencies)",
        20,
        || design_gain(&family, &set, &templates, &specs, &kappas, &structure, &[]),
    );
    let dense = qft::design::logspace(1e-2, 1e4, 2000);
    time(
        "gain design plus dense-grid gain check (2000 frequencies)",
        5,
        || {
            design_gain(
                &family, &set, &templates, &specs, &kappas, &structure, &dense,
            )
        },
    );
    Ok(())
}
