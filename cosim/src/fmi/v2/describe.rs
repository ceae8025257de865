//! An FMI 2.0 modelDescription.xml as the importer's [`Description`]; all of
//! the conversion from the `model-description` types is in this file.

use std::collections::HashMap;
use std::path::Path;

use model_description as md;

use crate::error::{Error, Result};
use crate::fmi::variable::{
    description_error, BaseType, Causality, Description, VarInfo, WireType,
};

/// Parses and checks an FMI 2.0 Co-Simulation description read from `path`.
pub(crate) fn parse(path: &Path, xml: &str) -> Result<Description> {
    let raw = md::ModelDescription::from_xml(xml).map_err(|e| description_error(path, e))?;
    if raw.fmi_version != "2.0" {
        return Err(Error::FmiVersion {
            path: path.to_path_buf(),
            found: raw.fmi_version.clone(),
        });
    }
    let Some(cs) = raw.co_simulation.as_ref() else {
        return Err(Error::NotCoSimulation {
            path: path.to_path_buf(),
        });
    };
    let mut variables = Vec::with_capacity(raw.model_variables.len());
    let mut by_name = HashMap::with_capacity(raw.model_variables.len());
    for v in &raw.model_variables {
        let info = convert(&raw, v);
        if by_name.insert(info.name.clone(), variables.len()).is_some() {
            return Err(Error::InvalidDescription {
                path: path.to_path_buf(),
                element: "ScalarVariable".to_owned(),
                message: format!("variable name '{}' is used twice", info.name),
            });
        }
        variables.push(info);
    }
    check_value_references(path, &variables)?;
    let de = raw.default_experiment.as_ref();
    Ok(Description {
        fmi_version: raw.fmi_version.clone(),
        model_name: raw.model_name.clone(),
        guid: raw.guid.clone(),
        interfaces: [
            raw.model_exchange.as_ref().map(|_| "ModelExchange"),
            Some("CoSimulation"),
        ]
        .into_iter()
        .flatten()
        .map(str::to_owned)
        .collect(),
        model_identifier: cs.model_identifier.clone(),
        can_handle_variable_step: cs.can_handle_variable_communication_step_size,
        can_get_and_set_state: cs.can_get_and_set_fmu_state,
        can_serialize_state: cs.can_serialize_fmu_state,
        default_start: de.and_then(|d| d.start_time),
        default_stop: de.and_then(|d| d.stop_time),
        default_tolerance: de.and_then(|d| d.tolerance),
        default_step: de.and_then(|d| d.step_size),
        variables,
        by_name,
        not_exchanged: Vec::new(),
        units: raw.unit_definitions.clone(),
    })
}

/// Two variables of the same C type may share a value reference only as aliases;
/// an input alias, or two aliases that both carry a start value, make the value
/// ambiguous (FMI 2.0, section 2.2.7).
fn check_value_references(path: &Path, variables: &[VarInfo]) -> Result<()> {
    let mut seen: HashMap<(u32, WireType), usize> = HashMap::new();
    for (i, v) in variables.iter().enumerate() {
        if let Some(&first) = seen.get(&(v.vr, v.base.wire())) {
            let a = &variables[first];
            let input = |x: &VarInfo| x.causality == Causality::Input;
            if input(a) || input(v) || (a.start.is_some() && v.start.is_some()) {
                return Err(Error::InvalidDescription {
                    path: path.to_path_buf(),
                    element: "ScalarVariable".to_owned(),
                    message: format!(
                        "'{}' and '{}' have the same {} value reference {}",
                        a.name,
                        v.name,
                        v.base.name(),
                        v.vr
                    ),
                });
            }
        } else {
            seen.insert((v.vr, v.base.wire()), i);
        }
    }
    Ok(())
}

fn convert(raw: &md::ModelDescription, v: &md::ScalarVariable) -> VarInfo {
    let declared = |name: &Option<String>| name.as_deref().and_then(|t| raw.simple_type(t));
    let (base, start, unit, items, min, max) = match &v.kind {
        md::VariableKind::Real(r) => {
            let (tmin, tmax) = match declared(&r.declared_type).map(|t| &t.kind) {
                Some(md::SimpleTypeKind::Real { min, max, .. }) => (*min, *max),
                _ => (None, None),
            };
            (
                BaseType::Real,
                r.start.map(|s| format!("{s:?}")),
                r.unit.clone(),
                Vec::new(),
                r.min.or(tmin),
                r.max.or(tmax),
            )
        }
        md::VariableKind::Integer(i) => {
            let (tmin, tmax) = match declared(&i.declared_type).map(|t| &t.kind) {
                Some(md::SimpleTypeKind::Integer { min, max, .. }) => (*min, *max),
                _ => (None, None),
            };
            (
                BaseType::Integer,
                i.start.map(|s| s.to_string()),
                None,
                Vec::new(),
                i.min.or(tmin).map(f64::from),
                i.max.or(tmax).map(f64::from),
            )
        }
        md::VariableKind::Boolean(b) => (
            BaseType::Boolean,
            b.start.map(|s| s.to_string()),
            None,
            Vec::new(),
            None,
            None,
        ),
        md::VariableKind::String(s) => (
            BaseType::String,
            s.start.clone(),
            None,
            Vec::new(),
            None,
            None,
        ),
        md::VariableKind::Enumeration(e) => {
            let items: Vec<(String, i32)> = match raw.simple_type(&e.declared_type).map(|t| &t.kind)
            {
                Some(md::SimpleTypeKind::Enumeration { items, .. }) => items
                    .iter()
                    .map(|item| (item.name.clone(), item.value))
                    .collect(),
                _ => Vec::new(),
            };
            (
                BaseType::Enumeration,
                e.start.map(|s| s.to_string()),
                None,
                items,
                e.min.map(f64::from),
                e.max.map(f64::from),
            )
        }
    };
    VarInfo {
        name: v.name.clone(),
        vr: v.value_reference,
        description: v.description.clone(),
        base,
        causality: v.causality,
        variability: v.variability,
        start,
        unit,
        items,
        min,
        max,
    }
}
