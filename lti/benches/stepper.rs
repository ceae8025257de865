//! Time per `SisoStepper::step` for the paper's plant (order 4) and controller (order 5).
//! Run: `cargo bench -p lti --bench stepper`.

use lti::{Factored, Quadratic, SisoStepper};
use std::hint::black_box;
use std::time::Instant;

fn q(w: f64, zeta: f64) -> Quadratic {
    Quadratic { w, zeta }
}

fn measure(name: &str, f: &Factored) -> Result<(), lti::LtiError> {
    let st = SisoStepper::new(&f.realize()?.discretize(1e-4)?)?;
    let mut x = vec![0.0; st.order()];
    let steps = 2_000_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t0 = Instant::now();
        let mut acc = 0.0;
        for k in 0..steps {
            let u = if k % 1000 < 500 { 1.0 } else { -1.0 };
            acc += st.output(black_box(&x), u);
            st.step(black_box(&mut x), u);
        }
        black_box(acc);
        best = best.min(t0.elapsed().as_secs_f64() / steps as f64);
    }
    println!(
        "{name}: order {}, {:.2} ns per output+step (best of 5)",
        st.order(),
        best * 1e9
    );
    Ok(())
}

fn main() -> Result<(), lti::LtiError> {
    let plant = Factored::new(0.5)
        .with_complex_zero(q(75.75, 0.0545))
        .with_complex_pole(q(33.0, 0.037))
        .with_complex_pole(q(122.15, 0.1));
    let controller = Factored::new(13.5)
        .with_s_power(-1)
        .with_complex_zero(q(27.89, 0.1992))
        .with_complex_zero(q(233.5, 0.189))
        .with_complex_pole(q(188.0, 0.3126))
        .with_complex_pole(q(3490.0, 0.6715));
    measure("plant P(s)", &plant)?;
    measure("controller G(s)", &controller)?;
    Ok(())
}
