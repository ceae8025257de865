//! The modelDescription tells the truth about every parameter: a value at an edge
//! of its declared range is accepted, or refused only for a joint reason its
//! description states; a value just outside is refused with an error naming it.
//! Driven by the variable table, so a new parameter is covered without an edit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use fmu_controller::{SchedulingQft, VARIABLES};
use fmu_export::testing::range_probes;
use fmu_export::{Causality, Context, LogCategory, Model, Values, Var};

fn quiet(_: LogCategory, _: &str) {}

/// Initializes with `var = x`, the rest at their start values except a coarser
/// envelope grid and no random plants (twenty times cheaper to compute; the
/// ranges do not depend on them).
fn initialize(var: &Var, x: f64, stop_time: Option<f64>) -> Result<(), String> {
    let mut values = Values::start(VARIABLES);
    values.set(fmu_controller::Vr::EnvelopeStep as u32, 1e-2);
    values.set(fmu_controller::Vr::NRandom as u32, 0.0);
    values.set(var.vr, x);
    let ctx = Context {
        resource_dir: None,
        start_time: 0.0,
        stop_time,
        log: &quiet,
    };
    SchedulingQft::new().initialize(&mut values, &ctx)
}

/// The joint reasons a value inside its range may be refused for: a phrase of the
/// error and the phrase the variable's description must then contain.
const JOINT: &[(&str, &str)] = &[
    ("unstable", "stable"),
    ("spectral radius", "stable"),
    ("budget", "budget"),
    ("interval is empty", "jointly limited: at"),
    ("widened", "widened"),
    ("resources folder", "resources folder"),
];

#[test]
fn every_parameter_range_is_declared_and_enforced() {
    let mut checked = 0;
    let mut failures = Vec::new();
    for var in VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let (inside, outside) = range_probes(var);
        for stop_time in [Some(10.0), None] {
            for &x in &inside {
                if let Err(msg) = initialize(var, x, stop_time) {
                    let documented = JOINT.iter().any(|(error, description)| {
                        msg.contains(error) && var.description.contains(description)
                    });
                    if !documented {
                        failures.push(format!(
                            "{} = {x} (inside its declared range) refused for a reason its \
                             description does not state: {msg}",
                            var.name
                        ));
                    }
                }
                checked += 1;
            }
            for &x in &outside {
                match initialize(var, x, stop_time) {
                    Ok(()) => failures.push(format!(
                        "{} = {x} (outside its declared range) accepted",
                        var.name
                    )),
                    Err(msg) if !msg.contains(var.name) => failures.push(format!(
                        "{} = {x}: the error does not name it: {msg}",
                        var.name
                    )),
                    Err(_) => {}
                }
                checked += 1;
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(checked > 100, "{checked}");
}

/// The parameter sets a third-party importer hung on: each returns promptly, the
/// expensive ones refused by the budget naming their parameters, and the loop
/// whose Schur iteration did not converge refused or computed within its bound.
#[test]
fn parameter_sets_that_hung_an_importer_return_promptly() {
    use fmu_controller::Vr;
    let step = (Vr::EnvelopeStep, 9.743405453683465);
    let zeta = (Vr::Pole2Zeta, 4.48891331780734);
    let zero = (Vr::Zero1W, 1.2046491319784085);
    type Case<'a> = (&'a [(Vr, f64)], Option<&'a str>);
    let cases: &[Case] = &[
        (&[step, zeta, zero], Some("")),
        (&[step], Some("budget")),
        (&[(Vr::NRandom, 100_000.0)], Some("n_random = 100000")),
        (&[zero], Some("")),
        (&[zeta, zero], None),
    ];
    for &(overrides, refusal) in cases {
        let mut values = Values::start(VARIABLES);
        for &(vr, x) in overrides {
            values.set(vr as u32, x);
        }
        let ctx = Context {
            resource_dir: None,
            start_time: 0.0,
            stop_time: Some(10.0),
            log: &quiet,
        };
        let started = std::time::Instant::now();
        let outcome = SchedulingQft::new().initialize(&mut values, &ctx);
        // Unoptimized builds are ten times slower than the 1 s of a release build.
        assert!(started.elapsed().as_secs_f64() < 20.0, "{overrides:?}");
        match (refusal, outcome) {
            (Some(needle), Err(msg)) => assert!(msg.contains(needle), "{overrides:?}: {msg}"),
            (Some(_), Ok(())) => panic!("{overrides:?} accepted"),
            (None, _) => {}
        }
    }
}
