//! Descriptions shaped like published ones (the Reference-FMUs set and tool exports):
//! they must read, with every attribute in place, and pass the standard checks.

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

use model_description::*;

fn fixture(name: &str) -> String {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

fn read(name: &str) -> ModelDescription {
    ModelDescription::from_xml(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn real(v: &ScalarVariable) -> &RealVar {
    match &v.kind {
        VariableKind::Real(r) => r,
        other => panic!("{} is {other:?}, expected Real", v.name),
    }
}

fn strict_messages(md: &ModelDescription) -> Vec<String> {
    md.problems(Strictness::Strict)
        .into_iter()
        .map(|e| e.to_string())
        .collect()
}

#[test]
fn ball_with_units_types_and_derivatives() {
    let md = read("ball.xml");
    assert_eq!(md.model_name, "Ball");
    assert_eq!(md.guid, "{5d2c7a1e-0b7f-4e52-9a0e-3f1c2b8d6a01}");
    assert_eq!(md.number_of_event_indicators, Some(1));
    let me = md.model_exchange.as_ref().expect("ModelExchange");
    assert!(me.can_not_use_memory_management_functions);
    assert_eq!(me.source_files, vec!["ball.c".to_owned()]);
    let cs = md.co_simulation.as_ref().expect("CoSimulation");
    assert_eq!(cs.model_identifier, "Ball");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.can_get_and_set_fmu_state);

    assert_eq!(md.unit_definitions.len(), 3);
    let accel = md.unit("m/s2").expect("unit m/s2");
    assert_eq!(
        accel.base_unit,
        Some(BaseUnit {
            m: 1,
            s: -2,
            ..Default::default()
        })
    );
    assert_eq!(md.type_definitions.len(), 3);
    assert_eq!(
        md.simple_type("Speed").map(|t| &t.kind),
        Some(&SimpleTypeKind::Real {
            quantity: Some("Velocity".into()),
            unit: Some("m/s".into()),
            display_unit: None,
            relative_quantity: None,
            min: None,
            max: None,
            nominal: None,
            unbounded: None,
        })
    );
    assert_eq!(md.log_categories.len(), 2);
    assert_eq!(
        md.default_experiment,
        Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(4.0),
            tolerance: None,
            step_size: Some(2e-3),
        })
    );

    assert_eq!(md.model_variables.len(), 5);
    let speed = md.variable("speed").expect("speed");
    assert_eq!(md.variable_index("speed"), Some(2));
    assert_eq!(speed.causality, Causality::Output);
    assert_eq!(speed.initial, Some(Initial::Exact));
    let r = real(speed);
    assert_eq!(r.derivative, Some(1));
    assert_eq!(r.reinit, Some(true));
    assert_eq!(r.declared_type.as_deref(), Some("Speed"));
    let e = real(md.variable("restitution").expect("restitution"));
    assert_eq!((e.min, e.max, e.start), (Some(0.5), Some(1.0), Some(0.8)));
    let rest = md.variable("rest_speed").expect("rest_speed");
    assert_eq!(rest.causality, Causality::Local);
    assert_eq!(rest.variability, Variability::Constant);
    assert_eq!(rest.effective_initial(), Some(Initial::Exact));

    let ms = &md.model_structure;
    assert_eq!(ms.outputs, vec![Unknown::new(1), Unknown::new(2)]);
    assert_eq!(ms.derivatives, vec![Unknown::new(2), Unknown::new(3)]);
    assert_eq!(ms.initial_unknowns.len(), 2);

    // fmpy's validate_fmu rejects this shape for the same single reason.
    let strict = strict_messages(&md);
    assert_eq!(strict.len(), 1, "{strict:?}");
    assert!(
        strict[0].starts_with("ModelStructure/InitialUnknowns: does not list the expected variables: expected {} but found {2 \"speed\", 3 \"gravity\"}"),
        "{}",
        strict[0]
    );
}

#[test]
fn decay_with_empty_and_kinded_dependencies() {
    let md = read("decay.xml");
    assert_eq!(md.model_variables.len(), 3);
    let ms = &md.model_structure;
    assert_eq!(ms.outputs[0].dependencies, Some(vec![]));
    assert_eq!(ms.outputs[0].dependencies_kind, None);
    assert_eq!(ms.derivatives[0].dependencies, Some(vec![1]));
    assert_eq!(
        ms.derivatives[0].dependencies_kind,
        Some(vec![DependencyKind::Fixed])
    );
    assert_eq!(
        ms.initial_unknowns[0].dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Dependent])
    );
    assert_eq!(
        md.co_simulation.as_ref().map(|c| c.source_files.len()),
        Some(2)
    );
    assert_eq!(md.validate_strict(), Ok(()));
}

#[test]
fn oscillator_with_two_states() {
    let md = read("oscillator.xml");
    assert_eq!(md.model_name, "Relaxation oscillator");
    assert_eq!(md.model_variables.len(), 5);
    assert_eq!(
        real(md.variable("der(q)").expect("der(q)")).derivative,
        Some(3)
    );
    assert_eq!(md.model_structure.derivatives.len(), 2);
    assert_eq!(
        md.model_structure.initial_unknowns[1].dependencies,
        Some(vec![1, 3, 5])
    );
    assert_eq!(md.validate_strict(), Ok(()));
}

#[test]
fn counter_integer_output_without_variability() {
    let md = read("counter.xml");
    let count = &md.model_variables[0];
    assert_eq!(
        count.kind,
        VariableKind::Integer(IntegerVar {
            start: Some(1),
            ..Default::default()
        })
    );
    // No variability attribute means "continuous", which fmpy rejects for an Integer.
    assert_eq!(count.variability, Variability::Continuous);
    let strict = strict_messages(&md);
    assert_eq!(
        strict,
        vec!["ScalarVariable \"count\": is of type Integer and must not have variability=\"continuous\" (the default; write variability=\"discrete\")".to_owned()]
    );
}

#[test]
fn file_reader_output_with_start_and_default_initial() {
    let md = read("file_reader.xml");
    let value = &md.model_variables[0];
    assert_eq!(value.initial, None);
    assert_eq!(value.effective_initial(), Some(Initial::Calculated));
    assert_eq!(real(value).start, Some(0.0));
    // fmpy reports exactly these two problems for this shape.
    let strict = strict_messages(&md);
    assert_eq!(strict.len(), 2, "{strict:?}");
    assert!(strict[0].contains("has a start value"), "{}", strict[0]);
    assert!(
        strict[1].contains("expected {1 \"value\"} but found {}"),
        "{}",
        strict[1]
    );
}

#[test]
fn passthrough_with_all_types_and_enumerations() {
    let md = read("passthrough.xml");
    assert_eq!(md.model_variables.len(), 13);
    assert_eq!(md.type_definitions.len(), 4);
    let mode = md.simple_type("Mode").expect("Mode");
    assert_eq!(mode.description.as_deref(), Some("Operating mode"));
    match &mode.kind {
        SimpleTypeKind::Enumeration { quantity, items } => {
            assert_eq!(quantity, &None);
            assert_eq!(items.len(), 3);
            assert_eq!(
                items[0],
                EnumerationItem {
                    name: "off".into(),
                    value: 1,
                    description: Some("switched off".into())
                }
            );
            assert_eq!(items[1].description, None);
        }
        other => panic!("Mode is {other:?}"),
    }
    assert_eq!(
        md.simple_type("Percent").map(|t| &t.kind),
        Some(&SimpleTypeKind::Integer {
            quantity: Some("Ratio".into()),
            min: Some(0),
            max: Some(100)
        })
    );
    assert_eq!(
        md.simple_type("Flag").map(|t| &t.kind),
        Some(&SimpleTypeKind::Boolean)
    );
    assert_eq!(
        md.simple_type("Label").map(|t| &t.kind),
        Some(&SimpleTypeKind::String)
    );

    let kinds: Vec<&str> = md
        .model_variables
        .iter()
        .map(|v| v.kind.type_name())
        .collect();
    assert_eq!(
        kinds,
        [
            "Real",
            "Real",
            "Real",
            "Real",
            "Real",
            "Real",
            "Integer",
            "Integer",
            "Boolean",
            "Boolean",
            "String",
            "Enumeration",
            "Enumeration"
        ]
    );
    let input = md.variable("continuous_real_in").expect("input");
    assert_eq!(input.description.as_deref(), Some(""));
    assert_eq!(input.variability, Variability::Continuous);
    assert_eq!(
        md.variable("string_parameter").map(|v| &v.kind),
        Some(&VariableKind::String(StringVar {
            declared_type: Some("Label".into()),
            start: Some("Hello & \"welcome\" <here>".into()),
        }))
    );
    assert_eq!(
        md.variable("boolean_in").map(|v| &v.kind),
        Some(&VariableKind::Boolean(BooleanVar {
            declared_type: Some("Flag".into()),
            start: Some(false),
        }))
    );
    assert_eq!(
        md.variable("enumeration_out").map(|v| &v.kind),
        Some(&VariableKind::Enumeration(EnumerationVar {
            declared_type: "Mode".into(),
            quantity: None,
            min: Some(1),
            max: Some(3),
            start: None,
        }))
    );
    assert_eq!(md.model_structure.outputs.len(), 5);
    assert_eq!(md.model_structure.derivatives.len(), 0);
    assert_eq!(
        md.model_structure.initial_unknowns[0].dependencies_kind,
        Some(vec![DependencyKind::Constant; 3])
    );
    assert_eq!(md.validate_strict(), Ok(()));
}

#[test]
fn tool_export_with_vendor_annotations_and_extra_attributes() {
    let md = read("tool_export.xml");
    assert_eq!(md.model_name, "Plant.Thermal.Heater");
    assert_eq!(md.author.as_deref(), Some("Someone"));
    assert_eq!(md.version.as_deref(), Some("1.2"));
    assert_eq!(md.copyright.as_deref(), Some("Copyright (c) the authors"));
    assert_eq!(md.license.as_deref(), Some("BSD-3-Clause"));
    assert_eq!(
        md.generation_tool.as_deref(),
        Some("ExampleTool Version 2021x, 2021-03-01")
    );
    assert_eq!(
        md.generation_date_and_time.as_deref(),
        Some("2021-05-17T08:11:58Z")
    );
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    assert_eq!(md.number_of_event_indicators, Some(2));

    let me = md.model_exchange.as_ref().expect("ModelExchange");
    assert!(me.completed_integrator_step_not_needed);
    assert!(me.can_get_and_set_fmu_state && me.can_serialize_fmu_state);
    assert!(me.provides_directional_derivative);
    assert!(me.source_files.is_empty());
    let cs = md.co_simulation.as_ref().expect("CoSimulation");
    assert_eq!(
        cs,
        &CoSimulation {
            model_identifier: "Plant_Thermal_Heater".into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
            source_files: vec![],
        }
    );

    assert_eq!(md.unit_definitions.len(), 7);
    let kelvin = md.unit("K").expect("K");
    assert_eq!(kelvin.base_unit.as_ref().map(|b| b.k), Some(1));
    assert_eq!(
        kelvin.display_units,
        vec![DisplayUnit {
            name: "degC".into(),
            factor: 1.0,
            offset: -273.15
        }]
    );
    let power = md.unit("W").expect("W");
    assert_eq!(
        power.base_unit,
        Some(BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            ..Default::default()
        })
    );
    assert_eq!(power.display_units[0].factor, 0.001);
    assert_eq!(
        md.unit("1").map(|u| (&u.base_unit, u.display_units.len())),
        Some((&None, 0))
    );
    assert_eq!(
        md.unit("rad/s")
            .and_then(|u| u.base_unit.as_ref())
            .map(|b| (b.s, b.rad)),
        Some((-1, 1))
    );

    assert_eq!(md.type_definitions.len(), 5);
    assert_eq!(
        md.simple_type("Modelica.SIunits.Temperature")
            .map(|t| &t.kind),
        Some(&SimpleTypeKind::Real {
            quantity: Some("ThermodynamicTemperature".into()),
            unit: Some("K".into()),
            display_unit: Some("degC".into()),
            relative_quantity: None,
            min: Some(0.0),
            max: None,
            nominal: Some(300.0),
            unbounded: Some(false),
        })
    );
    assert!(matches!(
        md.simple_type("Modelica.SIunits.TemperatureDifference")
            .map(|t| &t.kind),
        Some(SimpleTypeKind::Real {
            relative_quantity: Some(true),
            ..
        })
    ));
    assert_eq!(
        md.default_experiment,
        Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(3600.0),
            tolerance: Some(1e-6),
            step_size: Some(1.0),
        })
    );

    // Nine variables: the vendor annotations and the comments add none.
    assert_eq!(md.model_variables.len(), 9);
    let on = md.variable("heater.on").expect("heater.on");
    assert_eq!(on.value_reference, 352_321_536);
    assert_eq!(on.can_handle_multiple_set_per_time_instant, Some(false));
    assert_eq!(on.causality, Causality::Input);
    assert_eq!(on.variability, Variability::Discrete);
    let t = md.variable("T").expect("T");
    let tr = real(t);
    assert_eq!(
        (tr.start, tr.min, tr.max),
        (Some(293.15), Some(200.0), Some(500.0))
    );
    let alias = md.variable("T_C").expect("T_C");
    assert_eq!(alias.value_reference, t.value_reference);
    assert_eq!(real(alias).display_unit.as_deref(), Some("degC"));
    assert_eq!(
        real(md.variable("P").expect("P")).display_unit.as_deref(),
        Some("kW")
    );
    assert_eq!(real(md.variable("C").expect("C")).start, Some(4.2e5));
    assert_eq!(
        md.variable("n").map(|v| &v.kind),
        Some(&VariableKind::Integer(IntegerVar {
            declared_type: None,
            quantity: None,
            min: Some(0),
            max: Some(10),
            start: Some(3),
        }))
    );
    let time = md.variable("time").expect("time");
    assert_eq!(time.causality, Causality::Independent);
    assert_eq!(time.effective_initial(), None);
    assert_eq!(md.variable_index("time"), Some(9));
    assert_eq!(
        md.model_structure.derivatives[0].dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Constant])
    );
    assert_eq!(
        md.model_structure.initial_unknowns[1].dependencies,
        Some(vec![])
    );
    assert_eq!(md.validate_strict(), Ok(()));
}

#[test]
fn byte_order_mark_and_single_quotes_are_accepted() {
    let xml = "\u{feff}<?xml version='1.0'?>\n<fmiModelDescription fmiVersion='2.0' modelName='m' guid='g'>\
               <CoSimulation modelIdentifier='m'/><ModelVariables>\
               <ScalarVariable name='x' valueReference='0' variability='constant' causality='output'><Real start='1'/></ScalarVariable>\
               </ModelVariables><ModelStructure><Outputs><Unknown index='1'/></Outputs></ModelStructure></fmiModelDescription>";
    let md = ModelDescription::from_xml(xml).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(md.model_variables[0].variability, Variability::Constant);
    assert_eq!(md.validate_strict(), Ok(()));
}

#[test]
fn xsd_value_spellings_are_accepted() {
    // xs:boolean allows 1/0, xs:double allows INF, +INF (XML Schema 1.1) and a
    // leading '+', and XML allows whitespace around list items.
    let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
      <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="1" canInterpolateInputs="0"/>
      <ModelVariables>
        <ScalarVariable name="u" valueReference="0" causality="input"><Real start="+1.5E2" max="INF" min="-INF"/></ScalarVariable>
        <ScalarVariable name="y" valueReference="1" causality="output"><Real max="+INF"/></ScalarVariable>
      </ModelVariables>
      <ModelStructure>
        <Outputs><Unknown index="1 " dependencies="  1 " dependenciesKind=" constant"/></Outputs>
      </ModelStructure>
    </fmiModelDescription>"#;
    // Index 1 is the input; the outputs check therefore fails, the values still read.
    let md = ModelDescription::from_xml_unchecked(xml).unwrap_or_else(|e| panic!("{e}"));
    let cs = md.co_simulation.as_ref().expect("CoSimulation");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.can_interpolate_inputs);
    let u = real(&md.model_variables[0]);
    assert_eq!(u.start, Some(150.0));
    assert_eq!(u.max, Some(f64::INFINITY));
    assert_eq!(u.min, Some(f64::NEG_INFINITY));
    assert_eq!(real(&md.model_variables[1]).max, Some(f64::INFINITY));
    assert_eq!(md.model_structure.outputs[0].index, 1);
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![1]));
}

#[test]
fn file_bytes_are_decoded_by_the_declared_encoding() {
    // The Reference-FMUs declare ISO-8859-1; a byte 0xFC is then "ü".
    let latin1: Vec<u8> = fixture("decay.xml")
        .replace("the state", "Zustand f\u{fc}r x")
        .chars()
        .map(|c| u8::try_from(u32::from(c)).unwrap_or(b'?'))
        .collect();
    assert!(latin1.contains(&0xFC));
    let md = ModelDescription::from_xml_bytes(&latin1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        md.model_variables[0].description.as_deref(),
        Some("Zustand f\u{fc}r x")
    );

    // UTF-8, with a byte order mark.
    let mut utf8 = b"\xEF\xBB\xBF".to_vec();
    utf8.extend_from_slice(
        fixture("ball.xml")
            .replace("Height above", "H\u{f6}he \u{fc}ber")
            .as_bytes(),
    );
    let md = ModelDescription::from_xml_bytes(&utf8).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        md.model_variables[0].description.as_deref(),
        Some("H\u{f6}he \u{fc}ber the plate")
    );

    // Latin-1 bytes in a file that declares UTF-8: located.
    let mut bad = fixture("ball.xml").into_bytes();
    let at = bad
        .windows(12)
        .position(|w| w == b"Height above")
        .unwrap_or_else(|| panic!("fixture changed"));
    bad[at] = 0xE4;
    match ModelDescription::from_xml_bytes(&bad) {
        Err(Error::Xml {
            line,
            column,
            message,
        }) => {
            assert_eq!(line, 53);
            assert!(message.contains("invalid UTF-8"), "{message}");
            let text = fixture("ball.xml");
            let line_text = text.lines().nth(52).unwrap_or_default();
            assert_eq!(line_text.find("Height above").map(|c| c + 1), Some(column));
        }
        other => panic!("{other:?}"),
    }
    for (bytes, part) in [
        (&b"\xFF\xFE<\0f\0"[..], "UTF-16"),
        (
            &b"<?xml version=\"1.0\" encoding=\"Shift_JIS\"?><a/>"[..],
            "\"shift_jis\" is not supported",
        ),
    ] {
        match ModelDescription::from_xml_bytes(bytes) {
            Err(Error::Xml { message, .. }) => assert!(message.contains(part), "{message}"),
            other => panic!("{other:?}"),
        }
    }
}
