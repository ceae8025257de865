//! What `to_fmi3_xml` writes, the FMI 3.0 reader reads back as the FMI 2.0
//! source says it: the expected FMI 3.0 description is built here, apart from
//! the writer, from the FMI 3.0 standard's names for the same content.

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

mod common;

use common::*;
use model_description::fmi3;
use model_description::*;

/// The value references of the variables, by 1-based FMI 2.0 index.
fn vr(md: &ModelDescription, index: u32) -> u32 {
    md.variable_at(index)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("index {index}"))
}

fn interface(
    model_identifier: &str,
    needs_execution_tool: bool,
    once: bool,
    get_set: bool,
    serialize: bool,
    derivatives: bool,
) -> fmi3::Interface {
    fmi3::Interface {
        model_identifier: model_identifier.to_owned(),
        needs_execution_tool,
        can_be_instantiated_only_once_per_process: once,
        can_get_and_set_fmu_state: get_set,
        can_serialize_fmu_state: serialize,
        provides_directional_derivatives: derivatives,
        provides_adjoint_derivatives: false,
        provides_per_element_dependencies: false,
    }
}

fn causality(c: Causality) -> fmi3::Causality {
    match c {
        Causality::Parameter => fmi3::Causality::Parameter,
        Causality::CalculatedParameter => fmi3::Causality::CalculatedParameter,
        Causality::Input => fmi3::Causality::Input,
        Causality::Output => fmi3::Causality::Output,
        Causality::Local => fmi3::Causality::Local,
        Causality::Independent => fmi3::Causality::Independent,
    }
}

fn type_kind(kind: &SimpleTypeKind) -> fmi3::TypeKind {
    match kind.clone() {
        SimpleTypeKind::Real {
            quantity,
            unit,
            display_unit,
            relative_quantity,
            min,
            max,
            nominal,
            unbounded,
        } => fmi3::TypeKind::Float64(fmi3::FloatAttributes {
            quantity,
            unit,
            display_unit,
            relative_quantity,
            unbounded,
            min,
            max,
            nominal,
        }),
        SimpleTypeKind::Integer { quantity, min, max } => {
            fmi3::TypeKind::Int32(fmi3::IntAttributes { quantity, min, max })
        }
        SimpleTypeKind::Boolean => fmi3::TypeKind::Boolean,
        SimpleTypeKind::String => fmi3::TypeKind::String,
        SimpleTypeKind::Enumeration { quantity, items } => fmi3::TypeKind::Enumeration {
            quantity,
            items: items
                .into_iter()
                .map(|i| fmi3::EnumerationItem {
                    name: i.name,
                    value: i64::from(i.value),
                    description: i.description,
                })
                .collect(),
        },
    }
}

fn variable(md: &ModelDescription, v: &ScalarVariable) -> fmi3::Variable {
    let kind = match v.kind.clone() {
        VariableKind::Real(r) => fmi3::VariableKind::Float64(fmi3::FloatVar {
            attributes: fmi3::FloatAttributes {
                quantity: r.quantity,
                unit: r.unit,
                display_unit: r.display_unit,
                relative_quantity: r.relative_quantity,
                unbounded: r.unbounded,
                min: r.min,
                max: r.max,
                nominal: r.nominal,
            },
            start: r.start.into_iter().collect(),
            derivative: r.derivative.map(|i| vr(md, i)),
            reinit: r.reinit.unwrap_or(false),
        }),
        VariableKind::Integer(i) => fmi3::VariableKind::Int32(fmi3::IntVar {
            attributes: fmi3::IntAttributes {
                quantity: i.quantity,
                min: i.min,
                max: i.max,
            },
            start: i.start.into_iter().collect(),
        }),
        VariableKind::Boolean(b) => fmi3::VariableKind::Boolean(fmi3::Start {
            start: b.start.into_iter().collect(),
        }),
        VariableKind::String(s) => fmi3::VariableKind::String(fmi3::Start {
            start: s.start.into_iter().collect(),
        }),
        VariableKind::Enumeration(e) => fmi3::VariableKind::Enumeration(fmi3::EnumerationVar {
            quantity: e.quantity,
            min: e.min.map(i64::from),
            max: e.max.map(i64::from),
            start: e.start.into_iter().map(i64::from).collect(),
        }),
    };
    fmi3::Variable {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: v.description.clone(),
        causality: causality(v.causality),
        variability: Some(v.variability),
        initial: v.initial,
        can_handle_multiple_set_per_time_instant: v.can_handle_multiple_set_per_time_instant,
        declared_type: v.declared_type().map(str::to_owned),
        kind,
        ..Default::default()
    }
}

fn unknowns(md: &ModelDescription, list: &[Unknown]) -> Vec<fmi3::Unknown> {
    list.iter()
        .map(|u| fmi3::Unknown {
            value_reference: vr(md, u.index),
            dependencies: u
                .dependencies
                .as_ref()
                .map(|d| d.iter().map(|&i| vr(md, i)).collect()),
            dependencies_kind: u.dependencies_kind.clone(),
        })
        .collect()
}

/// The FMI 3.0 description of `md`, with `time` at `time_vr` if it has no
/// independent variable.
fn expected(md: &ModelDescription, time_vr: u32) -> fmi3::ModelDescription {
    let time = (!md
        .model_variables
        .iter()
        .any(|v| v.causality == Causality::Independent))
    .then(|| fmi3::Variable {
        name: "time".into(),
        value_reference: time_vr,
        description: Some("Simulation time".into()),
        causality: fmi3::Causality::Independent,
        variability: Some(Variability::Continuous),
        ..Default::default()
    });
    fmi3::ModelDescription {
        fmi_version: "3.0".into(),
        model_name: md.model_name.clone(),
        instantiation_token: md.guid.clone(),
        description: md.description.clone(),
        author: md.author.clone(),
        version: md.version.clone(),
        copyright: md.copyright.clone(),
        license: md.license.clone(),
        generation_tool: md.generation_tool.clone(),
        generation_date_and_time: md.generation_date_and_time.clone(),
        variable_naming_convention: md.variable_naming_convention.clone(),
        model_exchange: md.model_exchange.as_ref().map(|me| fmi3::ModelExchange {
            interface: interface(
                &me.model_identifier,
                me.needs_execution_tool,
                me.can_be_instantiated_only_once_per_process,
                me.can_get_and_set_fmu_state,
                me.can_serialize_fmu_state,
                me.provides_directional_derivative,
            ),
            needs_completed_integrator_step: !me.completed_integrator_step_not_needed,
            provides_evaluate_discrete_states: false,
        }),
        co_simulation: md.co_simulation.as_ref().map(|cs| fmi3::CoSimulation {
            interface: interface(
                &cs.model_identifier,
                cs.needs_execution_tool,
                cs.can_be_instantiated_only_once_per_process,
                cs.can_get_and_set_fmu_state,
                cs.can_serialize_fmu_state,
                cs.provides_directional_derivative,
            ),
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            max_output_derivative_order: cs.max_output_derivative_order,
            ..Default::default()
        }),
        scheduled_execution: None,
        unit_definitions: md
            .unit_definitions
            .iter()
            .map(|u| fmi3::Unit {
                name: u.name.clone(),
                base_unit: u.base_unit.clone(),
                display_units: u
                    .display_units
                    .iter()
                    .map(|d| fmi3::DisplayUnit {
                        name: d.name.clone(),
                        factor: d.factor,
                        offset: d.offset,
                        inverse: false,
                    })
                    .collect(),
            })
            .collect(),
        type_definitions: md
            .type_definitions
            .iter()
            .map(|t| fmi3::TypeDefinition {
                name: t.name.clone(),
                description: t.description.clone(),
                kind: type_kind(&t.kind),
            })
            .collect(),
        log_categories: md.log_categories.clone(),
        default_experiment: md.default_experiment.clone(),
        model_variables: time
            .into_iter()
            .chain(md.model_variables.iter().map(|v| variable(md, v)))
            .collect(),
        model_structure: fmi3::ModelStructure {
            outputs: unknowns(md, &md.model_structure.outputs),
            continuous_state_derivatives: unknowns(md, &md.model_structure.derivatives),
            initial_unknowns: unknowns(md, &md.model_structure.initial_unknowns),
            ..Default::default()
        },
    }
}

/// `md` with a value reference of its own for each variable: FMI 2.0 lets
/// variables of different types, and aliases, share one; FMI 3.0 does not.
fn unique_value_references(md: &ModelDescription) -> ModelDescription {
    let mut md = md.clone();
    for (vr, v) in (100..).zip(&mut md.model_variables) {
        v.value_reference = vr;
    }
    md
}

#[track_caller]
fn round_trips(name: &str, md: &ModelDescription) {
    let md = &unique_value_references(md);
    let time_vr = 1_000_000;
    let xml = md
        .to_fmi3_xml(time_vr)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let back =
        fmi3::ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{name}: {e}\n{xml}"));
    assert_eq!(back, expected(md, time_vr), "{name}\n{xml}");
}

#[test]
fn a_description_with_every_field_reads_back() {
    let md = unique_value_references(&everything());
    round_trips("everything", &md);
    // -0.0 == 0.0 for PartialEq; the sign must survive too.
    let xml = md.to_fmi3_xml(1_000_000).unwrap_or_else(|e| panic!("{e}"));
    let back = fmi3::ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}"));
    let name = &md.model_variables[3].name;
    match back.variable(name).map(|v| &v.kind) {
        Some(fmi3::VariableKind::Float64(f)) => {
            assert!(f
                .start
                .first()
                .is_some_and(|s| *s == 0.0 && s.is_sign_negative()))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_minimal_description_reads_back() {
    round_trips("minimal", &minimal());
}

#[test]
fn third_party_descriptions_read_back() {
    for name in FIXTURES {
        let md =
            ModelDescription::from_xml(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        round_trips(name, &md);
    }
}
