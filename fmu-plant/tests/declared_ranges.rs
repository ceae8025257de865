//! Every parameter's declared range is the one the beam enforces: a value at an
//! edge is accepted (or refused for the joint reason its description states), a
//! value just outside is refused naming it. Driven by the variable table.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use fmu_export::testing::range_probes;
use fmu_export::{Causality, Context, LogCategory, Model, Values};
use fmu_plant::{PiezoBeam, VARIABLES};

fn quiet(_: LogCategory, _: &str) {}

#[test]
fn every_parameter_range_is_declared_and_enforced() {
    let mut failures = Vec::new();
    for var in VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let (inside, outside) = range_probes(var);
        let run = |x: f64| {
            let mut values = Values::start(VARIABLES);
            values.set(var.vr, x);
            let ctx = Context {
                resource_dir: None,
                start_time: 0.0,
                stop_time: Some(10.0),
                log: &quiet,
            };
            PiezoBeam::new().initialize(&mut values, &ctx)
        };
        for x in inside {
            if let Err(msg) = run(x) {
                if !(msg.contains("must be after") && var.description.contains("jointly")) {
                    failures.push(format!("{} = {x} (inside) refused: {msg}", var.name));
                }
            }
        }
        for x in outside {
            match run(x) {
                Ok(()) => failures.push(format!("{} = {x} (outside) accepted", var.name)),
                Err(msg) if !msg.contains(var.name) => failures.push(format!(
                    "{} = {x}: the error does not name it: {msg}",
                    var.name
                )),
                Err(_) => {}
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
