//! Descriptions built in code, shared by the integration tests.

#![allow(dead_code)]

use model_description::*;

pub fn fixture(name: &str) -> String {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// The fixtures: descriptions shaped like published ones.
pub const FIXTURES: [&str; 7] = [
    "ball.xml",
    "counter.xml",
    "decay.xml",
    "file_reader.xml",
    "oscillator.xml",
    "passthrough.xml",
    "tool_export.xml",
];

pub fn real(start: Option<f64>) -> VariableKind {
    VariableKind::Real(RealVar {
        start,
        ..Default::default()
    })
}

/// A description that uses every field of every type, and is valid.
pub fn everything() -> ModelDescription {
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: "Everything <&> \"quoted\" 'single'".into(),
        guid: "{6f9b1c2d-0000-4000-8000-000000000001}".into(),
        description: Some("line one\nline two\ttabbed, µ and °C".into()),
        author: Some("A. Author".into()),
        version: Some("0.1.0".into()),
        copyright: Some("© the authors".into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("model-description".into()),
        generation_date_and_time: Some("2024-01-02T03:04:05Z".into()),
        variable_naming_convention: Some("structured".into()),
        number_of_event_indicators: Some(3),
        model_exchange: Some(ModelExchange {
            model_identifier: "Everything".into(),
            needs_execution_tool: true,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: true,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
            source_files: vec!["a.c".into(), "sub/b.c".into()],
        }),
        co_simulation: Some(CoSimulation {
            model_identifier: "Everything".into(),
            needs_execution_tool: true,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 2,
            can_run_asynchronuously: true,
            can_be_instantiated_only_once_per_process: true,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
            source_files: vec!["c.c".into()],
        }),
        unit_definitions: vec![
            Unit {
                name: "K".into(),
                base_unit: Some(BaseUnit {
                    k: 1,
                    ..Default::default()
                }),
                display_units: vec![DisplayUnit {
                    name: "degC".into(),
                    factor: 1.0,
                    offset: -273.15,
                }],
            },
            Unit {
                name: "odd".into(),
                base_unit: Some(BaseUnit {
                    kg: 1,
                    m: -2,
                    s: 3,
                    a: -4,
                    k: 5,
                    mol: -6,
                    cd: 7,
                    rad: -8,
                    factor: 0.1,
                    offset: 1e-300,
                }),
                display_units: vec![
                    DisplayUnit {
                        name: "milli-odd".into(),
                        factor: 1000.0,
                        offset: 0.0,
                    },
                    DisplayUnit {
                        name: "shifted".into(),
                        factor: -2.5,
                        offset: 7.0,
                    },
                ],
            },
            Unit {
                name: "1".into(),
                base_unit: None,
                display_units: vec![],
            },
            Unit {
                name: "dimensionless".into(),
                base_unit: Some(BaseUnit::default()),
                display_units: vec![],
            },
        ],
        type_definitions: vec![
            SimpleType {
                name: "Temperature".into(),
                description: Some("absolute".into()),
                kind: SimpleTypeKind::Real {
                    quantity: Some("ThermodynamicTemperature".into()),
                    unit: Some("K".into()),
                    display_unit: Some("degC".into()),
                    relative_quantity: Some(false),
                    min: Some(0.0),
                    max: Some(1e4),
                    nominal: Some(300.0),
                    unbounded: Some(true),
                },
            },
            SimpleType {
                name: "Count".into(),
                description: None,
                kind: SimpleTypeKind::Integer {
                    quantity: Some("Number".into()),
                    min: Some(-5),
                    max: Some(i32::MAX),
                },
            },
            SimpleType {
                name: "Switch".into(),
                description: None,
                kind: SimpleTypeKind::Boolean,
            },
            SimpleType {
                name: "Text".into(),
                description: None,
                kind: SimpleTypeKind::String,
            },
            SimpleType {
                name: "Mode".into(),
                description: Some("how to run".into()),
                kind: SimpleTypeKind::Enumeration {
                    quantity: Some("Mode".into()),
                    items: vec![
                        EnumerationItem {
                            name: "slow".into(),
                            value: -1,
                            description: Some("careful".into()),
                        },
                        EnumerationItem {
                            name: "fast".into(),
                            value: 4,
                            description: None,
                        },
                    ],
                },
            },
        ],
        log_categories: vec![
            Category {
                name: "logEvents".into(),
                description: Some("events".into()),
            },
            Category {
                name: "logAll".into(),
                description: None,
            },
        ],
        default_experiment: Some(DefaultExperiment {
            start_time: Some(-1.5),
            stop_time: Some(10.0),
            tolerance: Some(1e-7),
            step_size: Some(1e-4),
        }),
        model_variables: vec![
            // 1
            ScalarVariable {
                name: "time".into(),
                value_reference: 0,
                description: Some("the independent variable".into()),
                causality: Causality::Independent,
                variability: Variability::Continuous,
                initial: None,
                can_handle_multiple_set_per_time_instant: None,
                kind: real(None),
            },
            // 2
            ScalarVariable {
                name: "T".into(),
                value_reference: 1,
                description: None,
                causality: Causality::Output,
                variability: Variability::Continuous,
                initial: Some(Initial::Exact),
                can_handle_multiple_set_per_time_instant: None,
                kind: VariableKind::Real(RealVar {
                    declared_type: Some("Temperature".into()),
                    quantity: Some("ThermodynamicTemperature".into()),
                    unit: Some("K".into()),
                    display_unit: Some("degC".into()),
                    relative_quantity: Some(false),
                    min: Some(200.0),
                    max: Some(400.0),
                    nominal: Some(300.0),
                    unbounded: Some(false),
                    start: Some(293.15),
                    derivative: None,
                    reinit: Some(true),
                }),
            },
            // 3
            ScalarVariable {
                name: "der(T)".into(),
                value_reference: 2,
                kind: VariableKind::Real(RealVar {
                    derivative: Some(2),
                    ..Default::default()
                }),
                ..Default::default()
            },
            // 4
            ScalarVariable {
                name: "u".into(),
                value_reference: 3,
                causality: Causality::Input,
                can_handle_multiple_set_per_time_instant: Some(false),
                kind: real(Some(-0.0)),
                ..Default::default()
            },
            // 5
            ScalarVariable {
                name: "k".into(),
                value_reference: 4,
                causality: Causality::Parameter,
                variability: Variability::Tunable,
                initial: Some(Initial::Exact),
                kind: VariableKind::Integer(IntegerVar {
                    declared_type: Some("Count".into()),
                    quantity: Some("Number".into()),
                    min: Some(-5),
                    max: Some(10),
                    start: Some(-5),
                }),
                ..Default::default()
            },
            // 6
            ScalarVariable {
                name: "enabled".into(),
                value_reference: 0,
                causality: Causality::Input,
                variability: Variability::Discrete,
                kind: VariableKind::Boolean(BooleanVar {
                    declared_type: Some("Switch".into()),
                    start: Some(true),
                }),
                ..Default::default()
            },
            // 7
            ScalarVariable {
                name: "label".into(),
                value_reference: 0,
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                kind: VariableKind::String(StringVar {
                    declared_type: Some("Text".into()),
                    start: Some("  spaced <text> & \"more\"\n".into()),
                }),
                ..Default::default()
            },
            // 8
            ScalarVariable {
                name: "mode".into(),
                value_reference: 7,
                causality: Causality::Output,
                variability: Variability::Discrete,
                initial: Some(Initial::Approx),
                kind: VariableKind::Enumeration(EnumerationVar {
                    declared_type: "Mode".into(),
                    quantity: Some("Mode".into()),
                    min: Some(-1),
                    max: Some(4),
                    start: Some(4),
                }),
                ..Default::default()
            },
            // 9
            ScalarVariable {
                name: "gain".into(),
                value_reference: 8,
                causality: Causality::CalculatedParameter,
                variability: Variability::Fixed,
                initial: Some(Initial::Calculated),
                kind: real(None),
                ..Default::default()
            },
        ],
        model_structure: ModelStructure {
            outputs: vec![
                Unknown {
                    index: 2,
                    dependencies: Some(vec![]),
                    dependencies_kind: Some(vec![]),
                },
                Unknown {
                    index: 8,
                    dependencies: Some(vec![4, 6]),
                    dependencies_kind: Some(vec![
                        DependencyKind::Discrete,
                        DependencyKind::Dependent,
                    ]),
                },
            ],
            derivatives: vec![Unknown {
                index: 3,
                dependencies: Some(vec![1, 2, 4]),
                dependencies_kind: Some(vec![
                    DependencyKind::Dependent,
                    DependencyKind::Fixed,
                    DependencyKind::Tunable,
                ]),
            }],
            initial_unknowns: vec![
                Unknown::new(3),
                Unknown {
                    index: 8,
                    dependencies: Some(vec![]),
                    dependencies_kind: None,
                },
                Unknown {
                    index: 9,
                    dependencies: Some(vec![5]),
                    dependencies_kind: Some(vec![DependencyKind::Constant]),
                },
            ],
        },
    }
}

/// Smallest Co-Simulation description: one output, nothing else.
pub fn minimal() -> ModelDescription {
    ModelDescription {
        model_name: "Minimal".into(),
        guid: "{m}".into(),
        co_simulation: Some(CoSimulation {
            model_identifier: "Minimal".into(),
            ..Default::default()
        }),
        model_variables: vec![ScalarVariable {
            name: "y".into(),
            value_reference: 0,
            causality: Causality::Output,
            variability: Variability::Constant,
            kind: real(Some(1.0)),
            ..Default::default()
        }],
        model_structure: ModelStructure {
            outputs: vec![Unknown::new(1)],
            ..Default::default()
        },
        ..Default::default()
    }
}
