//! The cost of the paper's coupled step through FMI 2.0 and through FMI 3.0,
//! the same binaries called from Rust with no importer in between: per coupled
//! step (plant: set u, step, get ym; controller: set ym, step, get u), in
//! rounds that alternate the versions so that both see the same machine.
//!
//! `cargo bench -p fmu-conformance --bench call_cost` (after `cargo xtask fmu`).

// A benchmark fails by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use fmu_conformance::{Fmu, LoadedFmu, LoadedFmu3, Stepping};

const STEPS: usize = 100_000;
const ROUNDS: usize = 11;
const H: f64 = 1e-4;

/// Nanoseconds per coupled step over [`STEPS`] steps of a fresh loop, and the
/// last `u` (so that both versions can be compared and nothing is optimized out).
fn coupled<F: Fmu>(plant: &F, controller: &F) -> (f64, f64) {
    let (p_u, p_ym) = (plant.vr("u"), plant.vr("ym"));
    let (c_ym, c_u) = (controller.vr("ym"), controller.vr("u"));
    let mut p = plant.instance(&[]).unwrap();
    let mut c = controller.instance(&[("mode", 3.0)]).unwrap();
    let mut u = c.get(c_u);
    let began = Instant::now();
    for k in 0..STEPS {
        assert_eq!(p.step(k, H, (p_u, u)), 0);
        let ym = p.get(p_ym);
        assert_eq!(c.step(k, H, (c_ym, ym)), 0);
        u = c.get(c_u);
    }
    let ns = began.elapsed().as_secs_f64() * 1e9 / STEPS as f64;
    (ns, u)
}

/// Nanoseconds per read of `output`, and per set of `input` with a step, on a
/// fresh instance of its default parameters.
fn per_call<F: Fmu>(plant: &F, input: &str, output: &str) -> (f64, f64) {
    let (p_u, p_ym) = (plant.vr(input), plant.vr(output));
    let mut p = plant.instance(&[]).unwrap();
    let began = Instant::now();
    let mut acc = 0.0;
    for _ in 0..STEPS {
        acc += p.get(p_ym);
    }
    let get = began.elapsed().as_secs_f64() * 1e9 / STEPS as f64;
    let began = Instant::now();
    for k in 0..STEPS {
        assert_eq!(p.step(k, H, (p_u, acc * 0.0)), 0);
    }
    let step = began.elapsed().as_secs_f64() * 1e9 / STEPS as f64;
    (get, step)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let open = |id: &str| {
        (
            LoadedFmu::open_model(id).unwrap_or_else(|e| panic!("{e}")),
            LoadedFmu3::open_model(id).unwrap_or_else(|e| panic!("{e}")),
        )
    };
    let (plant2, plant3) = open("PiezoBeam");
    let (ctrl2, ctrl3) = open("SchedulingQFT");
    let (mut t2, mut t3) = (Vec::new(), Vec::new());
    let (mut g2, mut g3, mut s2, mut s3) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut cg2, mut cg3, mut cs2, mut cs3) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        let (g, s) = per_call(&plant2, "u", "ym");
        g2.push(g);
        s2.push(s);
        let (g, s) = per_call(&plant3, "u", "ym");
        g3.push(g);
        s3.push(s);
        let (g, s) = per_call(&ctrl2, "ym", "u");
        cg2.push(g);
        cs2.push(s);
        let (g, s) = per_call(&ctrl3, "ym", "u");
        cg3.push(g);
        cs3.push(s);
        // Which version runs first alternates too.
        let ((a, u2), (b, u3)) = if round % 2 == 0 {
            let first = coupled(&plant2, &ctrl2);
            (first, coupled(&plant3, &ctrl3))
        } else {
            let first = coupled(&plant3, &ctrl3);
            (coupled(&plant2, &ctrl2), first)
        };
        assert_eq!(
            u2.to_bits(),
            u3.to_bits(),
            "FMI 2.0 and FMI 3.0 loops differ"
        );
        t2.push(a);
        t3.push(b);
    }
    let (m2, m3) = (median(t2), median(t3));
    for (model, g2, g3, s2, s3) in [
        ("PiezoBeam", g2, g3, s2, s3),
        ("SchedulingQFT", cg2, cg3, cs2, cs3),
    ] {
        println!(
            "{model}, one output read: FMI 2.0 {:.1} ns, FMI 3.0 {:.1} ns; one input set and step: FMI 2.0 {:.1} ns, FMI 3.0 {:.1} ns",
            median(g2),
            median(g3),
            median(s2),
            median(s3)
        );
    }
    println!(
        "coupled step (plant + controller, {STEPS} steps, median of {ROUNDS} alternated rounds): \
         FMI 2.0 {m2:.1} ns, FMI 3.0 {m3:.1} ns ({:+.1}%)",
        (m3 / m2 - 1.0) * 100.0
    );
}
