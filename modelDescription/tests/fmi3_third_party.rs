//! FMI 3.0 descriptions laid out like published ones (a feedthrough of every
//! type, a state-space model with structural parameters, clocks, a bouncing
//! ball): they read with every attribute in place and pass the checks.

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

use model_description::fmi3::*;

fn read(name: &str) -> ModelDescription {
    let path = format!("{}/tests/fixtures/fmi3/{name}", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    ModelDescription::from_xml_bytes(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn kind<'a>(md: &'a ModelDescription, name: &str) -> &'a VariableKind {
    &md.variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .kind
}

#[test]
fn every_type_with_its_values_kept_exactly() {
    let md = read("feedthrough.xml");
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.model_name, "Passthrough");
    assert_eq!(
        md.instantiation_token,
        "{3f1e2d4c-5b6a-4978-8a9b-0c1d2e3f4a5b}"
    );
    assert_eq!(md.generation_tool.as_deref(), Some("hand-written"));
    let cs = md.co_simulation.as_ref().unwrap_or_else(|| panic!("CS"));
    assert!(cs.interface.can_get_and_set_fmu_state && cs.interface.can_serialize_fmu_state);
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.provides_intermediate_update && cs.can_return_early_after_intermediate_update);
    assert!(cs.has_event_mode && !cs.might_return_early_from_do_step);
    assert_eq!(cs.fixed_internal_step_size, Some(0.125));
    let me = md.model_exchange.as_ref().unwrap_or_else(|| panic!("ME"));
    assert!(me.interface.can_serialize_fmu_state && !me.needs_completed_integrator_step);
    assert_eq!(md.log_categories.len(), 2);
    assert_eq!(md.model_variables.len(), 37);

    let float32 = |name| match kind(&md, name) {
        VariableKind::Float32(v) => v.start.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(float32("Float32_continuous_input"), [0.1f32]);
    assert_eq!(float32("Float32_discrete_input"), [f32::MAX]);
    match kind(&md, "Float64_continuous_input") {
        VariableKind::Float64(v) => {
            assert_eq!(v.start, [0.1]);
            assert_eq!(
                (v.attributes.min, v.attributes.max, v.attributes.nominal),
                (Some(-1.0), Some(1.0), Some(0.5))
            );
        }
        other => panic!("{other:?}"),
    }
    match kind(&md, "Float64_tunable_parameter") {
        VariableKind::Float64(v) => assert_eq!(v.start, [f64::NEG_INFINITY]),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.variable("Float64_continuous_input")
            .map(|v| v.aliases.clone()),
        Some(vec![Alias {
            name: "Float64_alias".into(),
            description: Some("the same input".into()),
            display_unit: None,
        }])
    );
    match kind(&md, "Int8_input") {
        VariableKind::Int8(v) => assert_eq!(v.start, [i8::MIN]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "UInt8_input") {
        VariableKind::UInt8(v) => assert_eq!(v.start, [u8::MAX]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Int16_input") {
        VariableKind::Int16(v) => assert_eq!(v.start, [i16::MIN]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "UInt16_input") {
        VariableKind::UInt16(v) => assert_eq!(v.start, [u16::MAX]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Int32_input") {
        VariableKind::Int32(v) => {
            assert_eq!(v.start, [i32::MIN]);
            assert_eq!(
                (v.attributes.min, v.attributes.max),
                (Some(i32::MIN), Some(i32::MAX))
            );
        }
        other => panic!("{other:?}"),
    }
    match kind(&md, "UInt32_input") {
        VariableKind::UInt32(v) => assert_eq!(v.start, [u32::MAX]),
        other => panic!("{other:?}"),
    }
    // 2^53 + 1 has no f64: it must stay an integer.
    match kind(&md, "Int64_input") {
        VariableKind::Int64(v) => assert_eq!(v.start, [9_007_199_254_740_993]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "UInt64_input") {
        VariableKind::UInt64(v) => assert_eq!(v.start, [u64::MAX]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Boolean_input") {
        VariableKind::Boolean(v) => assert_eq!(v.start, [true]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "String_parameter") {
        VariableKind::String(v) => assert_eq!(v.start, ["Set me!"]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Binary_input") {
        VariableKind::Binary(v) => assert_eq!(v.start, [b"foo".to_vec()]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Binary_output") {
        VariableKind::Binary(v) => {
            assert_eq!(v.attributes.mime_type.as_deref(), Some("text/plain"));
            assert!(v.start.is_empty());
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.type_definition("Blob").map(|t| &t.kind),
        Some(&TypeKind::Binary(BinaryAttributes {
            mime_type: Some("application/octet-stream".into()),
            max_size: Some(16),
        }))
    );
    match md.type_definition("Option").map(|t| &t.kind) {
        Some(TypeKind::Enumeration { items, .. }) => {
            let values: Vec<i64> = items.iter().map(|i| i.value).collect();
            assert_eq!(values, [1, 2, i64::MIN]);
            assert_eq!(items[0].description.as_deref(), Some("the first choice"));
        }
        other => panic!("{other:?}"),
    }
    match kind(&md, "Enumeration_input") {
        VariableKind::Enumeration(v) => assert_eq!(v.start, [1]),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.variable("Enumeration_input")
            .and_then(|v| v.declared_type.as_deref()),
        Some("Option")
    );

    // Arrays: start values a list, String starts one element each.
    let vector = md
        .variable("Float64_vector")
        .unwrap_or_else(|| panic!("vector"));
    assert_eq!(vector.dimensions, [Dimension::Fixed(3)]);
    match &vector.kind {
        VariableKind::Float64(v) => assert_eq!(v.start, [1.0, 2.5, -3.0]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "Boolean_matrix") {
        VariableKind::Boolean(v) => assert_eq!(v.start, [true, false, true, false]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "String_vector") {
        VariableKind::String(v) => assert_eq!(v.start, ["a", "b c"]),
        other => panic!("{other:?}"),
    }

    // Variability defaults by type.
    let variability = |name| md.variable(name).map(Variable::effective_variability);
    assert_eq!(
        variability("Float32_continuous_input"),
        Some(Variability::Continuous)
    );
    assert_eq!(variability("Int8_input"), Some(Variability::Discrete));

    let ms = &md.model_structure;
    assert_eq!(ms.outputs.len(), 15);
    assert_eq!(
        ms.outputs[1],
        Unknown {
            value_reference: 4,
            dependencies: Some(vec![3]),
            dependencies_kind: Some(vec![DependencyKind::Dependent]),
        }
    );
    assert_eq!(ms.initial_unknowns[0].dependencies, Some(Vec::new()));
}

#[test]
fn arrays_sized_by_structural_parameters() {
    let md = read("state_space.xml");
    let m = md.variable("m").unwrap_or_else(|| panic!("m"));
    assert_eq!(m.causality, Causality::StructuralParameter);
    match &m.kind {
        VariableKind::UInt64(v) => {
            assert_eq!(v.start, [2]);
            assert_eq!((v.attributes.min, v.attributes.max), (Some(0), Some(5)));
        }
        other => panic!("{other:?}"),
    }
    let a = md.variable("A").unwrap_or_else(|| panic!("A"));
    assert_eq!(
        a.dimensions,
        [Dimension::Parameter(2), Dimension::Parameter(2)]
    );
    match &a.kind {
        VariableKind::Float64(v) => assert_eq!(v.start, [0.0, 1.0, -2.0, -0.5]),
        other => panic!("{other:?}"),
    }
    match kind(&md, "der(x)") {
        VariableKind::Float64(v) => assert_eq!(v.derivative, Some(10)),
        other => panic!("{other:?}"),
    }
    let me = md.model_exchange.as_ref().unwrap_or_else(|| panic!("ME"));
    assert!(me.interface.provides_directional_derivatives && me.needs_completed_integrator_step);
    let cs = md.co_simulation.as_ref().unwrap_or_else(|| panic!("CS"));
    assert_eq!(cs.max_output_derivative_order, 1);
    assert_eq!(cs.recommended_intermediate_input_smoothness, -1);
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    let ms = &md.model_structure;
    assert_eq!(ms.continuous_state_derivatives[0].value_reference, 11);
    assert_eq!(
        ms.continuous_state_derivatives[0].dependencies,
        Some(vec![4, 5, 8, 10])
    );
    assert_eq!(ms.initial_unknowns.len(), 2);
}

#[test]
fn clocks_and_clocked_variables() {
    let md = read("clocks.xml");
    assert!(md
        .scheduled_execution
        .as_ref()
        .is_some_and(|s| s.interface.can_be_instantiated_only_once_per_process));
    let cs = md.co_simulation.as_ref().unwrap_or_else(|| panic!("CS"));
    assert!(cs.has_event_mode && cs.might_return_early_from_do_step);
    assert!(cs.provides_evaluate_discrete_states);
    assert_eq!(
        md.type_definition("Tick").map(|t| &t.kind),
        Some(&TypeKind::Clock(ClockAttributes {
            interval_variability: Some(IntervalVariability::Constant),
            interval_decimal: Some(0.5),
            priority: Some(1),
            ..Default::default()
        }))
    );
    assert_eq!(
        kind(&md, "tick"),
        &VariableKind::Clock(ClockAttributes::default())
    );
    assert_eq!(
        kind(&md, "fast"),
        &VariableKind::Clock(ClockAttributes {
            can_be_deactivated: true,
            priority: Some(0),
            interval_variability: Some(IntervalVariability::Fixed),
            resolution: Some(1000),
            interval_counter: Some(1),
            shift_counter: Some(0),
            ..Default::default()
        })
    );
    assert_eq!(
        kind(&md, "alarm"),
        &VariableKind::Clock(ClockAttributes {
            priority: Some(2),
            interval_variability: Some(IntervalVariability::Triggered),
            supports_fraction: true,
            shift_decimal: Some(0.25),
            ..Default::default()
        })
    );
    let count = md.variable("count").unwrap_or_else(|| panic!("count"));
    assert_eq!(count.clocks, Some(vec![1]));
    assert_eq!(count.previous, Some(5));
    let total = md.variable("total").unwrap_or_else(|| panic!("total"));
    assert_eq!(total.clocks, Some(vec![1, 2]));
    assert!(total.intermediate_update);
    assert_eq!(md.model_structure.clocked_states[0].value_reference, 4);
    assert_eq!(
        md.model_structure.outputs[2].dependencies_kind,
        Some(vec![DependencyKind::Discrete])
    );
    assert_eq!(
        md.default_experiment.as_ref().and_then(|d| d.step_size),
        Some(0.5)
    );
}

#[test]
fn units_declared_types_and_event_indicators() {
    let md = read("bouncing_ball.xml");
    assert_eq!(md.author.as_deref(), Some("nobody"));
    assert_eq!(md.version.as_deref(), Some("3"));
    assert_eq!(md.unit_definitions.len(), 5);
    let celsius = md
        .unit("°C")
        .unwrap_or_else(|| panic!("°C, read as ISO-8859-1"));
    assert_eq!(
        celsius.base_unit,
        Some(BaseUnit {
            k: 1,
            offset: 273.15,
            ..Default::default()
        })
    );
    assert_eq!(
        md.unit("s/m").map(|u| u.display_units.clone()),
        Some(vec![DisplayUnit {
            name: "m/s".into(),
            inverse: true,
            ..Default::default()
        }])
    );
    assert_eq!(
        md.type_definition("Velocity").map(|t| &t.kind),
        Some(&TypeKind::Float64(FloatAttributes {
            quantity: Some("Velocity".into()),
            unit: Some("m/s".into()),
            ..Default::default()
        }))
    );
    match kind(&md, "v") {
        VariableKind::Float64(v) => assert!(v.reinit),
        other => panic!("{other:?}"),
    }
    let h = md.variable("h").unwrap_or_else(|| panic!("h"));
    assert_eq!(h.initial, Some(Initial::Exact));
    match &h.kind {
        VariableKind::Float64(v) => assert_eq!(v.attributes.display_unit.as_deref(), Some("cm")),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.variable("v_min")
            .map(|v| (v.causality, v.effective_variability())),
        Some((Causality::Local, Variability::Constant))
    );
    assert_eq!(
        md.model_structure.event_indicators,
        [Unknown {
            value_reference: 1,
            dependencies: Some(vec![1]),
            dependencies_kind: None,
        }]
    );
    assert_eq!(md.model_structure.continuous_state_derivatives.len(), 2);
    assert_eq!(
        md.variable_by_vr(4).map(|v| v.name.as_str()),
        Some("der(v)")
    );
}
