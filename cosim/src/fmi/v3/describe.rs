//! An FMI 3.0 modelDescription.xml as the importer's [`Description`]: read and
//! checked by `model-description`'s FMI 3.0 reader, then converted here. The
//! master exchanges Float64, Int32, Boolean, String and Enumeration variables;
//! the others (the other numeric types, Binary, Clock and arrays) are listed as
//! not exchanged, so that using one names its type.

use std::collections::HashMap;
use std::path::Path;

use model_description as md;
use model_description::fmi3::{self, VariableKind};

use crate::error::{Error, Result};
use crate::fmi::variable::{
    description_error, BaseType, Causality, Description, NotExchanged, VarInfo,
};

/// Parses and checks an FMI 3.0 Co-Simulation description read from `path`.
pub(crate) fn parse(path: &Path, src: &str) -> Result<Description> {
    let raw = fmi3::ModelDescription::from_xml(src).map_err(|e| description_error(path, e))?;
    let invalid = |element: String, message: String| Error::InvalidDescription {
        path: path.to_path_buf(),
        element,
        message,
    };
    let Some(cs) = raw.co_simulation.as_ref() else {
        if raw.scheduled_execution.is_some() {
            return Err(invalid(
                "fmiModelDescription".to_owned(),
                "the FMU offers Scheduled Execution but no Co-Simulation, which is what the importer runs".to_owned(),
            ));
        }
        return Err(Error::NotCoSimulation {
            path: path.to_path_buf(),
        });
    };
    let mut variables = Vec::new();
    let mut not_exchanged = Vec::new();
    let mut by_name = HashMap::new();
    for v in &raw.model_variables {
        match convert(&raw, v).map_err(|(element, message)| invalid(element, message))? {
            Some(info) => {
                by_name.insert(info.name.clone(), variables.len());
                variables.push(info);
            }
            None => not_exchanged.push(NotExchanged {
                name: v.name.clone(),
                type_name: if v.is_array() {
                    format!("{}[]", v.kind.type_name())
                } else {
                    v.kind.type_name().to_owned()
                },
            }),
        }
    }
    let de = raw.default_experiment.as_ref();
    Ok(Description {
        fmi_version: raw.fmi_version.clone(),
        model_name: raw.model_name.clone(),
        guid: raw.instantiation_token.clone(),
        interfaces: [
            raw.model_exchange.as_ref().map(|_| "ModelExchange"),
            Some("CoSimulation"),
            raw.scheduled_execution
                .as_ref()
                .map(|_| "ScheduledExecution"),
        ]
        .into_iter()
        .flatten()
        .map(str::to_owned)
        .collect(),
        model_identifier: cs.interface.model_identifier.clone(),
        can_handle_variable_step: cs.can_handle_variable_communication_step_size,
        can_get_and_set_state: cs.interface.can_get_and_set_fmu_state,
        can_serialize_state: cs.interface.can_serialize_fmu_state,
        default_start: de.and_then(|d| d.start_time),
        default_stop: de.and_then(|d| d.stop_time),
        default_tolerance: de.and_then(|d| d.tolerance),
        default_step: de.and_then(|d| d.step_size),
        variables,
        by_name,
        not_exchanged,
        units: raw
            .unit_definitions
            .iter()
            .map(|u| md::Unit {
                name: u.name.clone(),
                base_unit: u.base_unit.clone(),
                display_units: Vec::new(),
            })
            .collect(),
    })
}

/// An FMI 3.0 enumeration value as the Int32 the importer exchanges
/// enumerations as; the error is `(element, message)`.
fn enum_value(element: &str, what: &str, value: i64) -> std::result::Result<i32, (String, String)> {
    i32::try_from(value).map_err(|_| {
        (
            element.to_owned(),
            format!("{what} {value} is not an integer of 32 bits (the importer exchanges enumerations as such)"),
        )
    })
}

/// The variable as the importer exchanges it, or `None` for a type or an array
/// it does not exchange; the error is `(element, message)`.
fn convert(
    raw: &fmi3::ModelDescription,
    v: &fmi3::Variable,
) -> std::result::Result<Option<VarInfo>, (String, String)> {
    if v.is_array() {
        return Ok(None);
    }
    let declared = v
        .declared_type
        .as_deref()
        .and_then(|t| raw.type_definition(t));
    let (base, start, unit, items) = match &v.kind {
        VariableKind::Float64(f) => {
            let inherited = match declared.map(|t| &t.kind) {
                Some(fmi3::TypeKind::Float64(t)) => t.unit.clone(),
                _ => None,
            };
            (
                BaseType::Real,
                f.start.first().map(|x| format!("{x:?}")),
                f.attributes.unit.clone().or(inherited),
                Vec::new(),
            )
        }
        VariableKind::Int32(i) => (
            BaseType::Integer,
            i.start.first().map(i32::to_string),
            None,
            Vec::new(),
        ),
        VariableKind::Boolean(b) => (
            BaseType::Boolean,
            b.start.first().map(bool::to_string),
            None,
            Vec::new(),
        ),
        VariableKind::String(s) => (BaseType::String, s.start.first().cloned(), None, Vec::new()),
        VariableKind::Enumeration(e) => {
            let element = format!("Enumeration \"{}\"", v.name);
            let start = match e.start.first() {
                Some(&s) => Some(enum_value(&element, "start", s)?.to_string()),
                None => None,
            };
            let mut items = Vec::new();
            if let Some(fmi3::TypeKind::Enumeration { items: list, .. }) = declared.map(|t| &t.kind)
            {
                for item in list {
                    let what = format!("item \"{}\" has value", item.name);
                    items.push((item.name.clone(), enum_value(&element, &what, item.value)?));
                }
            }
            (BaseType::Enumeration, start, None, items)
        }
        _ => return Ok(None),
    };
    Ok(Some(VarInfo {
        name: v.name.clone(),
        vr: v.value_reference,
        description: v.description.clone(),
        base,
        causality: match v.causality {
            fmi3::Causality::Parameter | fmi3::Causality::StructuralParameter => {
                Causality::Parameter
            }
            fmi3::Causality::CalculatedParameter => Causality::CalculatedParameter,
            fmi3::Causality::Input => Causality::Input,
            fmi3::Causality::Output => Causality::Output,
            fmi3::Causality::Local => Causality::Local,
            fmi3::Causality::Independent => Causality::Independent,
        },
        variability: v.effective_variability(),
        start,
        unit,
        items,
    }))
}
