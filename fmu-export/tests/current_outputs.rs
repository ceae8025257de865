//! Outputs a model keeps current itself (`Model::output_is_current`) are read
//! without `update_outputs`; the others are computed at their first read after
//! a step that deferred them or an input that changed, whichever path serves
//! the call.

#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::cell::Cell;

use fmu_export::abi::{STATUS_ERROR, STATUS_OK};
use fmu_export::testing::Driver;
use fmu_export::{
    Causality, Context, DefaultExperiment, Kind, Model, ModelInfo, Values, Var, Variability,
};

thread_local! {
    /// `update_outputs` calls on this thread (each test drives its model on its own).
    static UPDATES: Cell<usize> = const { Cell::new(0) };
}

fn updates() -> usize {
    UPDATES.with(Cell::get)
}

const U: u32 = 0;
const STATE: u32 = 1;
const FEED: u32 = 2;
const FLAG: u32 = 3;

/// `x <- x + h u`; `state = x` (no feedthrough, written at the step),
/// `feed = x + u` and `flag = u > 0` (feedthrough, deferred).
#[derive(Clone)]
struct Split {
    x: f64,
}

const fn real(name: &'static str, vr: u32, causality: Causality) -> Var {
    Var {
        name,
        vr,
        causality,
        variability: Variability::Continuous,
        kind: Kind::Real {
            start: 0.0,
            unit: None,
            min: None,
            max: None,
            nominal: None,
        },
        description: "",
    }
}

static VARS: [Var; 4] = [
    real("u", U, Causality::Input),
    real("state", STATE, Causality::Output),
    real("feed", FEED, Causality::Output),
    Var {
        name: "flag",
        vr: FLAG,
        causality: Causality::Output,
        variability: Variability::Discrete,
        kind: Kind::Boolean { start: false },
        description: "",
    },
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Split",
    model_identifier: "Split",
    description: "one output without feedthrough, two with",
    author: "",
    version: "1",
    variables: &VARS,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        tolerance: 1e-6,
        step_size: 0.1,
    },
    can_handle_variable_communication_step_size: true,
};

impl Split {
    fn write_feedthrough(&self, values: &mut Values) {
        values.set(FEED, self.x + values.real(U));
        values.set_boolean(FLAG, values.real(U) > 0.0);
    }
}

impl Model for Split {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    const DEFERS_STEP_OUTPUTS: bool = true;
    fn new() -> Self {
        Split { x: 0.0 }
    }
    fn initialize(&mut self, values: &mut Values, _ctx: &Context) -> Result<(), String> {
        values.set(STATE, self.x);
        self.write_feedthrough(values);
        Ok(())
    }
    fn do_step(&mut self, values: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        self.x += h * values.real(U);
        values.set(STATE, self.x);
        Ok(())
    }
    fn update_outputs(&mut self, values: &mut Values, _time: f64) {
        UPDATES.with(|n| n.set(n.get() + 1));
        self.write_feedthrough(values);
    }
    fn output_is_current(&self, vr: u32) -> bool {
        vr == STATE
    }
    fn save_state(&self) -> Vec<f64> {
        vec![self.x]
    }
    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        self.x = *state.first().ok_or("empty state")?;
        Ok(())
    }
}

#[test]
fn current_outputs_skip_the_update_and_the_others_get_it_once() {
    let mut d = Driver::<Split>::instantiate("split", true).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert_eq!(d.set_real(U, 2.0), STATUS_OK);
    assert_eq!(d.do_step(0.0, 0.5), STATUS_OK);
    let before = updates();
    // The state output alone: as the step wrote it, no update.
    assert_eq!(d.get_real(STATE).unwrap(), 1.0);
    assert_eq!(d.get_reals(&[STATE, STATE]).unwrap(), [1.0, 1.0]);
    assert_eq!(updates(), before);
    // A feedthrough output: one update, then up to date.
    assert_eq!(d.get_real(FEED).unwrap(), 3.0);
    assert!(d.get_boolean(FLAG).unwrap());
    assert_eq!(updates(), before + 1);
    // A new input: the state is still current, the feedthrough outputs follow
    // the input at their next read, together with the state in one call.
    assert_eq!(d.set_real(U, -1.0), STATUS_OK);
    assert_eq!(d.get_real(STATE).unwrap(), 1.0);
    assert_eq!(updates(), before + 1);
    assert_eq!(d.get_reals(&[STATE, FEED]).unwrap(), [1.0, 0.0]);
    assert!(!d.get_boolean(FLAG).unwrap());
    assert_eq!(updates(), before + 2);
    // The checked path (calls it refuses) keeps the same rule: a current
    // output needs no update, anything else (an unknown reference too) does.
    assert_eq!(d.set_real(U, 4.0), STATUS_OK);
    assert_eq!(d.get_boolean(STATE).err(), Some(STATUS_ERROR));
    assert_eq!(updates(), before + 2, "a refused read of a current output");
    assert_eq!(d.get_reals(&[STATE, 99]).err(), Some(STATUS_ERROR));
    assert_eq!(updates(), before + 3);
    assert_eq!(d.get_real(FEED).unwrap(), 5.0);
    assert_eq!(updates(), before + 3);
}

#[test]
fn a_restored_state_reads_as_the_original() {
    let mut d = Driver::<Split>::instantiate("split-state", true).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert_eq!(d.set_real(U, 2.0), STATUS_OK);
    assert_eq!(d.do_step(0.0, 0.5), STATUS_OK);
    let saved = d.get_state().unwrap();
    let original = d.get_reals(&[STATE, FEED]).unwrap();
    assert_eq!(d.set_real(U, 7.0), STATUS_OK);
    assert_eq!(d.do_step(0.5, 0.5), STATUS_OK);
    assert_eq!(d.set_state(saved), STATUS_OK);
    assert_eq!(d.get_reals(&[STATE, FEED]).unwrap(), original);
    assert_eq!(d.free_state(saved), STATUS_OK);
}
