//! The controller's detector outputs, read at every communication point of a
//! Jacobi loop (after the step, before the next `ym` is set), report only
//! decisions the controller made and acts on: with sensor noise near the floor
//! and no fault, a row may not show a detection that later reverts under the
//! latch, nor an `active_controller` that never ran.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use cosim::fmi::InstanceOptions;
use cosim::master::{InstanceSpec, Ordering, SystemSpec, Value, WarmSystem};
use support::fmus;

const H: f64 = 1e-4;
const STOP: f64 = 10.0;
/// The old outputs showed a reverting detection in 18 of these 25 runs.
const SEEDS: i32 = 25;

/// One row per communication point.
#[derive(Default)]
struct Log {
    u: Vec<f64>,
    detected: Vec<bool>,
    active: Vec<f64>,
    detection_time: Vec<f64>,
}

fn run(mode: i32, noise_seed: i32) -> Log {
    let f = fmus();
    let spec = SystemSpec {
        context: format!("mode {mode}, noise seed {noise_seed}"),
        instances: vec![
            InstanceSpec {
                name: "plant".to_owned(),
                fmu: f.plant.clone(),
                start_values: vec![
                    ("fault_mode".to_owned(), Value::Integer(1)),
                    ("noise_sigma".to_owned(), Value::Real(3e-4)),
                    ("noise_seed".to_owned(), Value::Integer(noise_seed)),
                ],
            },
            InstanceSpec {
                name: "controller".to_owned(),
                fmu: f.controller.clone(),
                start_values: vec![("mode".to_owned(), Value::Integer(mode))],
            },
        ],
        connections: vec![
            ("plant.ym".to_owned(), "controller.ym".to_owned()),
            ("controller.u".to_owned(), "plant.u".to_owned()),
        ],
        probes: ["fault_detected", "active_controller", "detection_time"]
            .iter()
            .map(|p| format!("controller.{p}"))
            .collect(),
        ordering: Ordering::Jacobi,
        options: InstanceOptions::default(),
    };
    let mut warm = WarmSystem::new();
    let system = warm.prepare(&spec, 0.0, Some(STOP), None).unwrap();
    let probe = |n: &str| system.probe(&format!("controller.{n}")).unwrap();
    let (u, fd, ac, dt) = (
        probe("u"),
        probe("fault_detected"),
        probe("active_controller"),
        probe("detection_time"),
    );
    let mut log = Log::default();
    let n = (STOP / H).round() as usize;
    for k in 0..=n {
        if k > 0 {
            system.step((k - 1) as f64 * H, H).unwrap();
        }
        log.u.push(system.real(u));
        log.detected.push(system.boolean(fd));
        log.active.push(system.real(ac));
        log.detection_time.push(system.real(dt));
    }
    log
}

#[test]
fn noisy_fault_free_loop_shows_no_decision_the_controller_did_not_make() {
    let mut detecting = 0;
    for seed in 1..=SEEDS {
        let g = run(1, seed);
        let s = run(3, seed);
        assert!(g.active.iter().all(|&a| a == 0.0));
        assert!(
            g.detected.windows(2).all(|w| w[0] <= w[1]),
            "seed {seed}: G's flag reverts"
        );
        // The first row that shows Gf, if any: from there on everything says so,
        // and before it the loop is G's to the bit.
        let first = s.active.iter().position(|&a| a == 1.0);
        let end = first.unwrap_or(s.u.len());
        assert_eq!(s.u[..end], g.u[..end], "seed {seed}");
        assert!(s.detected[..end].iter().all(|&d| !d), "seed {seed}");
        assert!(
            s.detection_time[..end].iter().all(|&t| t == -1.0),
            "seed {seed}"
        );
        if let Some(i) = first {
            detecting += 1;
            // Gf ran over the step that ended at row i (latched from there on).
            assert_ne!(s.u[i], g.u[i], "seed {seed}: active_controller 1, u of G");
            assert!(s.active[i..].iter().all(|&a| a == 1.0), "seed {seed}");
            assert!(s.detected[i..].iter().all(|&d| d), "seed {seed}");
            let t = s.detection_time[i];
            assert!(
                (t - (i - 1) as f64 * H).abs() < 1e-9,
                "seed {seed}: {t} at row {i}"
            );
            assert!(s.detection_time[i..].iter().all(|&x| x == t), "seed {seed}");
        }
    }
    println!("{detecting} of {SEEDS} noisy fault-free runs detect (a false alarm, latched)");
}
