//! Measures the initialization cost (the y_max envelope) for the default parameters:
//! `cargo run --release -p fmu-controller --example init_cost [stop_time]`.

use std::time::Instant;

use fmu_controller::{SchedulingQft, VARIABLES};
use fmu_export::{Context, Model, Values};

fn main() -> Result<(), String> {
    let stop = match std::env::args().nth(1) {
        Some(s) => Some(
            s.parse::<f64>()
                .map_err(|e| format!("stop time {s}: {e}"))?,
        ),
        None => None,
    };
    let log = |_: fmu_export::LogCategory, m: &str| println!("{m}");
    let ctx = Context {
        resource_dir: None,
        start_time: 0.0,
        stop_time: stop,
        log: &log,
    };
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut values = Values::start(VARIABLES);
        let mut model = SchedulingQft::new();
        let t = Instant::now();
        model.initialize(&mut values, &ctx)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!("initialize: best of 5 = {:.1} ms", best * 1e3);
    Ok(())
}
