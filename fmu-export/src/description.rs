//! The modelDescription.xml and GUID of a model, derived from its variable table.

use model_description as md;
use sha2::{Digest, Sha256};

use crate::instance::LOG_CATEGORIES;
use crate::model::{Causality, Kind, Model, Var};

/// Outputs and locals are computed by the model; parameters and inputs have an exact
/// start (the default, so not written).
fn initial(var: &Var) -> Option<md::Initial> {
    match var.causality {
        Causality::Output | Causality::Local | Causality::CalculatedParameter => {
            Some(md::Initial::Calculated)
        }
        Causality::Parameter | Causality::Input | Causality::Independent => None,
    }
}

fn has_start(var: &Var) -> bool {
    matches!(var.causality, Causality::Parameter | Causality::Input)
}

/// `derivative` is the 1-based index of the state whose derivative `var` is.
fn scalar_variable(var: &Var, derivative: Option<u32>) -> md::ScalarVariable {
    let start = has_start(var);
    let kind = match var.kind {
        Kind::Real {
            start: s,
            unit,
            min,
            max,
            nominal,
        } => md::VariableKind::Real(md::RealVar {
            unit: unit.map(str::to_owned),
            min,
            max,
            nominal,
            start: start.then_some(s),
            derivative,
            ..Default::default()
        }),
        Kind::Integer { start: s, min, max } => md::VariableKind::Integer(md::IntegerVar {
            min,
            max,
            start: start.then_some(s),
            ..Default::default()
        }),
        Kind::Boolean { start: s } => md::VariableKind::Boolean(md::BooleanVar {
            start: start.then_some(s),
            ..Default::default()
        }),
        Kind::Enumeration {
            type_name,
            start: s,
            ..
        } => md::VariableKind::Enumeration(md::EnumerationVar {
            declared_type: type_name.to_owned(),
            start: start.then_some(s),
            ..Default::default()
        }),
    };
    md::ScalarVariable {
        name: var.name.to_owned(),
        value_reference: var.vr,
        description: (!var.description.is_empty()).then(|| var.description.to_owned()),
        causality: var.causality,
        variability: var.variability,
        initial: initial(var),
        can_handle_multiple_set_per_time_instant: None,
        kind,
    }
}

/// The units the Real variables name and the enumeration types, each once, in
/// the order the variables first use them.
fn units_and_types(vars: &[Var]) -> (Vec<md::Unit>, Vec<md::SimpleType>) {
    let mut units: Vec<md::Unit> = Vec::new();
    let mut types: Vec<md::SimpleType> = Vec::new();
    for var in vars {
        match var.kind {
            Kind::Real { unit: Some(u), .. } if !units.iter().any(|x| x.name == u) => {
                units.push(md::Unit {
                    name: u.to_owned(),
                    base_unit: None,
                    display_units: Vec::new(),
                });
            }
            Kind::Enumeration {
                type_name, items, ..
            } if !types.iter().any(|t| t.name == type_name) => {
                types.push(md::SimpleType {
                    name: type_name.to_owned(),
                    description: None,
                    kind: md::SimpleTypeKind::Enumeration {
                        quantity: None,
                        items: items
                            .iter()
                            .zip(1..)
                            .map(|((name, description), value)| md::EnumerationItem {
                                name: (*name).to_owned(),
                                value,
                                description: (!description.is_empty())
                                    .then(|| (*description).to_owned()),
                            })
                            .collect(),
                    },
                });
            }
            _ => {}
        }
    }
    (units, types)
}

/// The model structure: outputs (with no dependency where the model has no
/// feedthrough), the state derivatives and the initial unknowns.
fn model_structure<M: Model>(vars: &[Var]) -> md::ModelStructure {
    let index = |v: &Var| v.vr + 1;
    let states = M::CONTINUOUS_STATES;
    let is_state_variable = |v: &Var| states.iter().any(|&(x, dx)| v.vr == x || v.vr == dx);
    let mut derivative_dependencies: Vec<u32> = states
        .iter()
        .map(|&(x, _)| x + 1)
        .chain(M::DERIVATIVE_INPUTS.iter().map(|&u| u + 1))
        .collect();
    derivative_dependencies.sort_unstable();
    let derivatives: Vec<md::Unknown> = states
        .iter()
        .map(|&(_, dx)| md::Unknown {
            index: dx + 1,
            dependencies: Some(derivative_dependencies.clone()),
            dependencies_kind: None,
        })
        .collect();
    let outputs: Vec<md::Unknown> = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| md::Unknown {
            index: index(v),
            dependencies: M::OUTPUTS_WITHOUT_FEEDTHROUGH
                .contains(&v.vr)
                .then(Vec::new),
            dependencies_kind: None,
        })
        .collect();
    let initial_unknowns: Vec<md::Unknown> = vars
        .iter()
        .filter(|v| {
            v.causality == Causality::Output
                || v.causality == Causality::CalculatedParameter
                || is_state_variable(v)
        })
        .map(|v| md::Unknown {
            index: index(v),
            dependencies: None,
            dependencies_kind: None,
        })
        .collect();
    md::ModelStructure {
        outputs,
        derivatives,
        initial_unknowns,
    }
}

/// The description without its GUID (which is a hash of this).
fn description_body<M: Model>() -> md::ModelDescription {
    let info = M::info();
    let vars = info.variables;
    let (units, types) = units_and_types(vars);
    let states = M::CONTINUOUS_STATES;
    let derivative_of = |v: &Var| {
        states
            .iter()
            .find(|&&(_, dx)| dx == v.vr)
            .map(|&(x, _)| x + 1)
    };
    let de = info.default_experiment;
    md::ModelDescription {
        fmi_version: "2.0".to_owned(),
        model_name: info.model_name.to_owned(),
        guid: String::new(),
        description: Some(info.description.to_owned()),
        author: Some(info.author.to_owned()),
        version: Some(info.version.to_owned()),
        copyright: None,
        license: None,
        generation_tool: Some(format!("fmu-export {}", env!("CARGO_PKG_VERSION"))),
        generation_date_and_time: None,
        variable_naming_convention: Some("flat".to_owned()),
        number_of_event_indicators: None,
        model_exchange: (!states.is_empty()).then(|| md::ModelExchange {
            model_identifier: info.model_identifier.to_owned(),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
            source_files: Vec::new(),
        }),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.to_owned(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: info
                .can_handle_variable_communication_step_size,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
            source_files: Vec::new(),
        }),
        unit_definitions: units,
        type_definitions: types,
        log_categories: LOG_CATEGORIES
            .iter()
            .map(|(name, description)| md::Category {
                name: (*name).to_owned(),
                description: Some((*description).to_owned()),
            })
            .collect(),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(de.start_time),
            stop_time: Some(de.stop_time),
            tolerance: Some(de.tolerance),
            step_size: Some(de.step_size),
        }),
        model_variables: vars
            .iter()
            .map(|v| scalar_variable(v, derivative_of(v)))
            .collect(),
        model_structure: model_structure::<M>(vars),
    }
}

/// A SHA-256 of `xml` as `{8-4-4-4-12}` hex.
fn hash_id(xml: &str) -> String {
    let hash = Sha256::digest(xml.as_bytes());
    let hex: String = hash.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The GUID: a SHA-256 of the description (without GUID), as `{8-4-4-4-12}` hex.
/// It changes exactly when the interface changes, and is stable across builds.
pub fn guid<M: Model>() -> String {
    hash_id(&description_body::<M>().to_xml().unwrap_or_default())
}

/// The full modelDescription of `M`, GUID included.
pub fn model_description<M: Model>() -> md::ModelDescription {
    let mut d = description_body::<M>();
    d.guid = guid::<M>();
    d
}

/// The FMI 3.0 description without its token: the same table, with the log
/// categories in FMI 3.0's words.
fn fmi3_body<M: Model>() -> md::ModelDescription {
    let mut d = description_body::<M>();
    for c in &mut d.log_categories {
        c.description = c.description.as_ref().map(|t| t.replace("fmi2", "fmi3"));
    }
    d
}

/// The FMI 3.0 `instantiationToken`: a SHA-256 of the FMI 3.0 description
/// without it, as the GUID is of the FMI 2.0 one.
pub fn instantiation_token<M: Model>() -> String {
    let xml = fmi3_body::<M>()
        .to_fmi3_xml(crate::abi3::time_vr::<M>())
        .unwrap_or_default();
    hash_id(&xml)
}

/// The FMI 3.0 modelDescription.xml of `M`, from the same table as the FMI 2.0 one.
pub fn fmi3_model_description_xml<M: Model>() -> Result<String, md::Error> {
    let mut d = fmi3_body::<M>();
    d.guid = instantiation_token::<M>();
    d.to_fmi3_xml(crate::abi3::time_vr::<M>())
}

/// Checks a variable table: value references equal positions, names unique,
/// no independent variable (time is the communication point, not a slot), starts
/// inside [min, max], enumeration starts valid.
pub fn check_table(vars: &[Var]) -> Result<(), String> {
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Independent {
            return Err(format!(
                "variable \"{}\" is independent, which a table cannot declare",
                v.name
            ));
        }
        if v.vr as usize != i {
            return Err(format!(
                "variable \"{}\" has value reference {} but position {i}",
                v.name, v.vr
            ));
        }
        if vars[..i].iter().any(|w| w.name == v.name) {
            return Err(format!("variable name \"{}\" is declared twice", v.name));
        }
        if let Kind::Real {
            start, min, max, ..
        } = v.kind
        {
            if min.is_some_and(|m| start < m) || max.is_some_and(|m| start > m) {
                return Err(format!("start of \"{}\" is outside [min, max]", v.name));
            }
        }
        if let Kind::Enumeration { items, start, .. } = v.kind {
            if start < 1 || start as usize > items.len() {
                return Err(format!(
                    "start of enumeration \"{}\" is not an item",
                    v.name
                ));
            }
        }
    }
    Ok(())
}

/// Writes the modelDescription.xml of `M` to standard output, FMI 2.0's or,
/// given the argument `--fmi3`, FMI 3.0's: the body of each model crate's
/// description binary, which the packager runs.
pub fn print<M: Model>() -> std::process::ExitCode {
    use std::io::Write;
    let fmi3 = std::env::args().skip(1).any(|a| a == "--fmi3");
    let xml = if fmi3 {
        fmi3_model_description_xml::<M>()
    } else {
        model_description::<M>().to_xml()
    };
    match xml {
        Ok(xml) => match std::io::stdout().write_all(xml.as_bytes()) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("cannot write the description: {e}");
                std::process::ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!(
                "cannot write the description of {}: {e}",
                M::info().model_identifier
            );
            std::process::ExitCode::FAILURE
        }
    }
}
