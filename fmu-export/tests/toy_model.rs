//! The export layer on a toy model: state machine, logging categories, panics
//! caught at the boundary, FMU state, the generated description.

// The toy model panics on purpose; test helpers fail by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use fmu_export::abi::{self, STATUS_ERROR, STATUS_FATAL, STATUS_OK};
use fmu_export::testing::Driver;
use fmu_export::{
    Causality, Context, DefaultExperiment, Kind, Model, ModelInfo, Values, Var, Variability,
};

/// x' = -x + u, y = x, integrated exactly; panics on demand.
#[derive(Clone)]
struct Lag {
    x: f64,
}

static VARS: [Var; 4] = [
    Var {
        name: "tau",
        vr: 0,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real {
            start: 1.0,
            unit: Some("s"),
            min: Some(0.0),
            max: None,
            nominal: None,
        },
        description: "time constant",
    },
    Var {
        name: "u",
        vr: 1,
        causality: Causality::Input,
        variability: Variability::Continuous,
        kind: Kind::Real {
            start: 0.0,
            unit: None,
            min: None,
            max: None,
            nominal: None,
        },
        description: "",
    },
    Var {
        name: "y",
        vr: 2,
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real {
            start: 0.0,
            unit: None,
            min: None,
            max: None,
            nominal: None,
        },
        description: "",
    },
    Var {
        name: "explode",
        vr: 3,
        causality: Causality::Input,
        variability: Variability::Discrete,
        kind: Kind::Boolean { start: false },
        description: "panic in the next step",
    },
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Lag",
    model_identifier: "Lag",
    description: "first-order lag",
    author: "",
    version: "1",
    variables: &VARS,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        tolerance: 1e-6,
        step_size: 0.01,
    },
    can_handle_variable_communication_step_size: true,
};

impl Model for Lag {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new() -> Self {
        Lag { x: 0.0 }
    }
    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), String> {
        let tau = values.real(0);
        if tau.is_nan() || tau <= 0.0 {
            return Err(format!("parameter tau = {tau} must be > 0"));
        }
        (ctx.log)(fmu_export::LogCategory::Events, "lag ready");
        self.x = 0.0;
        values.set(2, 0.0);
        Ok(())
    }
    fn do_step(&mut self, values: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        if values.boolean(3) {
            panic!("boom");
        }
        let a = (-h / values.real(0)).exp();
        self.x = a * self.x + (1.0 - a) * values.real(1);
        values.set(2, self.x);
        Ok(())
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
fn exact_step_response() {
    let mut d = Driver::<Lag>::instantiate("lag", false).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    d.set_real(1, 2.0);
    for k in 0..100 {
        assert_eq!(d.do_step(k as f64 * 0.01, 0.01), STATUS_OK);
    }
    let y = d.get_real(2).unwrap();
    assert!((y - 2.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
}

#[test]
fn panic_is_caught_and_instance_becomes_fatal() {
    let mut d = Driver::<Lag>::instantiate("lag", false).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert_eq!(d.set_boolean(3, true), STATUS_OK);
    assert_eq!(d.do_step(0.0, 0.01), STATUS_FATAL);
    assert!(d.logged("internal error: boom"), "{:?}", d.messages());
    // Every further call is refused cleanly.
    assert_eq!(d.do_step(0.0, 0.01), STATUS_ERROR);
    assert_eq!(d.get_real(2), Err(STATUS_ERROR));
    assert_eq!(d.reset(), STATUS_ERROR);
    assert!(d.logged("fatal state"));
}

#[test]
fn debug_logging_categories() {
    let mut d = Driver::<Lag>::instantiate("lag", false).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    // logEvents is off when instantiated with loggingOn = false.
    assert!(!d.logged("lag ready"));
    let mut d = Driver::<Lag>::instantiate("lag", true).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert!(d.logged("[logEvents] lag ready"));
    // Errors can be switched off explicitly, and unknown categories are refused.
    let cat = c"logStatusError";
    let cats = [cat.as_ptr()];
    assert_eq!(
        unsafe {
            abi::set_debug_logging::<Lag>("fmi2SetDebugLogging", d.c, false, 1, cats.as_ptr())
        },
        STATUS_OK
    );
    let before = d.messages().len();
    assert_eq!(d.set_real(99, 1.0), STATUS_ERROR);
    assert_eq!(d.messages().len(), before);
    let bad = [c"logNothing".as_ptr()];
    assert_eq!(
        unsafe { abi::set_debug_logging::<Lag>("fmi2SetDebugLogging", d.c, true, 1, bad.as_ptr()) },
        STATUS_ERROR
    );
}

#[test]
fn parameter_error_names_parameter_and_instance_can_retry_after_reset() {
    let mut d = Driver::<Lag>::instantiate("lag", false).unwrap();
    assert_eq!(
        d.initialize_with(|d| {
            d.set_real(0, -2.0);
        }),
        STATUS_ERROR
    );
    assert!(d.logged("tau = -2"));
    assert_eq!(d.reset(), STATUS_OK);
    assert_eq!(d.initialize(), STATUS_OK);
}

#[test]
fn many_instances_are_independent() {
    let mut all: Vec<_> = (0..50)
        .map(|i| {
            let mut d = Driver::<Lag>::instantiate(&format!("lag{i}"), false).unwrap();
            assert_eq!(d.initialize(), STATUS_OK);
            d.set_real(1, i as f64);
            d
        })
        .collect();
    for d in all.iter_mut() {
        for k in 0..10 {
            d.do_step(k as f64 * 0.1, 0.1);
        }
    }
    for (i, d) in all.iter_mut().enumerate() {
        let expected = i as f64 * (1.0 - (-1.0f64).exp());
        assert!((d.get_real(2).unwrap() - expected).abs() < 1e-12);
    }
}

#[test]
fn states_of_other_instances_are_refused() {
    let mut a = Driver::<Lag>::instantiate("a", false).unwrap();
    let mut b = Driver::<Lag>::instantiate("b", false).unwrap();
    a.initialize();
    b.initialize();
    let s = a.get_state().unwrap();
    assert_eq!(b.set_state(s), STATUS_ERROR);
    assert_eq!(b.free_state(s), STATUS_ERROR);
    assert_eq!(a.free_state(s), STATUS_OK);
}

#[test]
fn description_round_trips_and_guid_is_stable() {
    let d = fmu_export::model_description::<Lag>();
    let xml = d.to_xml().unwrap();
    let back = model_description::ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, d);
    d.validate_strict().unwrap();
    assert_eq!(fmu_export::guid::<Lag>(), fmu_export::guid::<Lag>());
    assert_eq!(back.model_structure.outputs.len(), 1);
    assert_eq!(back.model_structure.outputs[0].index, 3);
    fmu_export::description::check_table(&VARS).unwrap();
}

#[test]
fn deserialized_state_with_a_non_finite_input_is_refused() {
    let mut d = Driver::<Lag>::instantiate("lag", true).unwrap();
    d.initialize();
    let marker = 1234.5678f64;
    assert_eq!(d.set_real(1, marker), STATUS_OK);
    let s = d.get_state().unwrap();
    let bytes = d.serialize(s).unwrap();
    assert!(d.deserialize(&bytes).is_ok());
    // postcard stores the f64 as its 8 little-endian bytes: swap them for NaN.
    let pos = bytes
        .windows(8)
        .position(|w| w == marker.to_le_bytes())
        .unwrap();
    let mut bad = bytes.clone();
    bad[pos..pos + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    assert_eq!(d.deserialize(&bad).err(), Some(STATUS_ERROR));
    assert!(d.logged("\"u\" = NaN in the state: an input must be finite"));
}

/// fmi2SetReal and fmi2Get* take a short path for the common call (finite
/// values for Real inputs, up-to-date outputs of the right type); every call it
/// declines must come out as the checked path decides, in every state.
#[test]
fn short_and_checked_paths_agree_in_every_state() {
    let (tau, u, y, explode) = (0, 1, 2, 3);
    let mut d = Driver::<Lag>::instantiate("paths", true).unwrap();
    // Instantiated: inputs and parameters may be set, nothing read.
    assert_eq!(d.set_real(u, 0.5), STATUS_OK);
    assert_eq!(d.set_reals(&[u, tau], &[0.5, 1.0]), STATUS_OK);
    assert_eq!(d.get_real(u).err(), Some(STATUS_ERROR));
    // Initialization mode (inside initialize_with): set and read back.
    let status = d.initialize_with(|d| {
        assert_eq!(d.set_real(u, 1.5), STATUS_OK);
        assert_eq!(d.get_real(u).unwrap(), 1.5);
    });
    assert_eq!(status, STATUS_OK);
    // Stepping: the input is taken, the output read fresh after the step.
    assert_eq!(d.set_real(u, 2.0), STATUS_OK);
    assert_eq!(d.do_step(0.0, 1.0), STATUS_OK);
    assert_eq!(d.get_real(u).unwrap(), 2.0);
    assert!(d.get_real(y).unwrap() > 0.0);
    // Declined calls: what the checked path reports.
    assert_eq!(d.set_real(u, f64::NAN), STATUS_ERROR);
    assert!(d.logged("\"u\" = NaN: an input must be finite"));
    assert_eq!(d.get_real(u).unwrap(), 2.0, "a refused value is not stored");
    assert_eq!(d.set_reals(&[u, tau], &[3.0, 2.0]), STATUS_ERROR);
    assert!(d.logged("cannot set \"tau\": a fixed parameter cannot change after initialization"));
    assert_eq!(
        d.get_real(u).unwrap(),
        3.0,
        "the values before the refused one are stored, as the checked path stores them"
    );
    assert_eq!(d.get_reals(&[y, 99]).err(), Some(STATUS_ERROR));
    assert!(d.logged("unknown value reference 99 for a Real variable"));
    assert_eq!(d.set_reals(&[u, u], &[4.0, f64::INFINITY]), STATUS_ERROR);
    assert!(d.logged("\"u\" = inf: an input must be finite"));
    assert_eq!(d.set_real(y, 1.0), STATUS_ERROR);
    assert!(d.logged("cannot set \"y\": it is an output"));
    assert_eq!(d.set_real(explode, 1.0), STATUS_ERROR);
    assert_eq!(d.set_real(99, 1.0), STATUS_ERROR);
    assert_eq!(d.get_boolean(u).err(), Some(STATUS_ERROR));
    assert_eq!(d.get_real(explode).err(), Some(STATUS_ERROR));
    assert!(!d.get_boolean(explode).unwrap());
    // Terminated: reads only.
    assert_eq!(d.terminate(), STATUS_OK);
    assert_eq!(d.set_real(u, 1.0), STATUS_ERROR);
    assert!(d.get_real(y).is_ok());
}

/// FMI 3.0 on the same model: the description in FMI 3.0's terms, and the
/// `fmi3*` entry points with the same results, the time as the independent
/// variable, out-arguments written and types no variable has refused by name.
#[test]
fn fmi3_description_and_entry_points() {
    use fmu_export::abi3;
    use std::ffi::CString;

    let xml = fmu_export::fmi3_model_description_xml::<Lag>().unwrap();
    let token = fmu_export::instantiation_token::<Lag>();
    assert_ne!(token, fmu_export::guid::<Lag>());
    assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
    assert!(xml.contains(r#"<Float64 name="time" valueReference="4" description="Simulation time" causality="independent" variability="continuous"/>"#), "{xml}");
    assert!(xml.contains(r#"<Float64 name="tau" valueReference="0""#));
    assert!(xml.contains(r#"<Boolean name="explode" valueReference="3""#));
    assert!(xml.contains(r#"<Output valueReference="2"/>"#));

    let token: &'static str = Box::leak(token.into_boxed_str());
    let passed = CString::new(token).unwrap();
    unsafe {
        // a model without continuous states offers no Model Exchange
        assert!(abi3::instantiate::<Lag>(
            true,
            token,
            c"lag".as_ptr(),
            passed.as_ptr(),
            std::ptr::null(),
            false,
            std::ptr::null_mut(),
            None,
        )
        .is_null());
        assert!(abi3::instantiate::<Lag>(
            false,
            token,
            c"lag".as_ptr(),
            c"{wrong}".as_ptr(),
            std::ptr::null(),
            false,
            std::ptr::null_mut(),
            None,
        )
        .is_null());
        let c = abi3::instantiate::<Lag>(
            false,
            token,
            c"lag".as_ptr(),
            passed.as_ptr(),
            std::ptr::null(),
            false,
            std::ptr::null_mut(),
            None,
        );
        assert!(!c.is_null());
        assert_eq!(
            abi3::enter_initialization_mode::<Lag>(c, 0.0, true, 1.0),
            STATUS_OK
        );
        assert_eq!(
            abi::exit_initialization_mode::<Lag>("fmi3ExitInitializationMode", c),
            STATUS_OK
        );
        let u = [1u32];
        assert_eq!(
            abi3::set_float64::<Lag>(c, u.as_ptr(), 1, [2.0].as_ptr(), 1),
            STATUS_OK
        );
        // nValues must equal nValueReferences.
        assert_eq!(
            abi3::set_float64::<Lag>(c, u.as_ptr(), 1, [2.0].as_ptr(), 2),
            STATUS_ERROR
        );
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
        for k in 0..100 {
            let t = k as f64 * 0.01;
            let s = abi3::do_step::<Lag>(
                c,
                t,
                0.01,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            );
            assert_eq!(s, STATUS_OK);
            assert!(!event && !terminate && !early);
            assert_eq!(last, t + 0.01);
        }
        let vrs = [2u32, 4];
        let mut out = [0.0; 2];
        assert_eq!(
            abi3::get_float64::<Lag>(c, vrs.as_ptr(), 2, out.as_mut_ptr(), 2),
            STATUS_OK
        );
        assert!((out[0] - 2.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        assert_eq!(out[1], last);
        let mut b = [true];
        assert_eq!(
            abi3::get_boolean::<Lag>(c, [3u32].as_ptr(), 1, b.as_mut_ptr(), 1),
            STATUS_OK
        );
        assert!(!b[0]);
        assert_eq!(
            abi3::no_variable_of_type::<Lag>(c, "fmi3GetFloat32", "Float32", vrs.as_ptr(), 1),
            STATUS_ERROR
        );
        assert_eq!(
            abi3::no_variable_of_type::<Lag>(c, "fmi3GetFloat32", "Float32", vrs.as_ptr(), 0),
            STATUS_OK
        );
        // Null out-arguments are refused, not written.
        let s = abi3::do_step::<Lag>(
            c,
            1.0,
            0.01,
            std::ptr::null_mut(),
            &mut terminate,
            &mut early,
            &mut last,
        );
        assert_eq!(s, STATUS_ERROR);
        abi::free_instance::<Lag>(c);
    }
}
