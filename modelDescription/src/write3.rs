//! Writing a [`ModelDescription`] as an FMI 3.0 `modelDescription.xml`.
//!
//! The FMI 2.0 types carry everything these descriptions say, so one
//! description yields both versions: Real becomes `Float64`, Integer `Int32`,
//! the GUID the `instantiationToken`, ScalarVariable indices in the model
//! structure and in `derivative` become value references, and the one
//! independent variable FMI 3.0 requires is added when the description has none.

use crate::types::*;
use crate::write::{about, format_list, write_definitions, El, Out};
use crate::Error;

/// The independent variable FMI 3.0 requires (FMI 2.0 leaves it implicit).
pub(crate) fn time_variable(value_reference: u32) -> ScalarVariable {
    ScalarVariable {
        name: "time".to_owned(),
        value_reference,
        description: Some("Simulation time".to_owned()),
        causality: Causality::Independent,
        variability: Variability::Continuous,
        initial: None,
        can_handle_multiple_set_per_time_instant: None,
        kind: VariableKind::Real(RealVar {
            unit: None,
            ..Default::default()
        }),
    }
}

pub(crate) fn write(md: &ModelDescription, time_value_reference: u32) -> Result<String, Error> {
    let mut out = Out::document()?;
    let root = El::new("fmiModelDescription", "fmiModelDescription")
        .attr("fmiVersion", "3.0")?
        .attr("modelName", &md.model_name)?
        .attr("instantiationToken", &md.guid)?;
    out.open(about(root, md)?)?;

    write_interfaces(&mut out, md)?;
    write_definitions(&mut out, md, write_type_definition)?;

    let vr_at = |index: u32| value_reference_at(md, index);
    let time = (!md
        .model_variables
        .iter()
        .any(|v| v.causality == Causality::Independent))
    .then(|| time_variable(time_value_reference));
    out.open(El::new("ModelVariables", "ModelVariables"))?;
    for v in time.iter().chain(&md.model_variables) {
        write_variable(&mut out, v, &vr_at)?;
    }
    out.close("ModelVariables")?;

    write_model_structure(&mut out, md)?;

    out.close("fmiModelDescription")?;
    out.finish()
}

/// The Model Exchange and Co-Simulation elements, with FMI 3.0's names of their flags.
fn write_interfaces(out: &mut Out, md: &ModelDescription) -> Result<(), Error> {
    if let Some(me) = &md.model_exchange {
        out.empty(
            El::new("ModelExchange", "ModelExchange")
                .attr("modelIdentifier", &me.model_identifier)?
                .flag("needsExecutionTool", me.needs_execution_tool)?
                .flag(
                    "canBeInstantiatedOnlyOncePerProcess",
                    me.can_be_instantiated_only_once_per_process,
                )?
                .flag("canGetAndSetFMUState", me.can_get_and_set_fmu_state)?
                .flag("canSerializeFMUState", me.can_serialize_fmu_state)?
                .flag(
                    "providesDirectionalDerivatives",
                    me.provides_directional_derivative,
                )?
                .flag(
                    "needsCompletedIntegratorStep",
                    !me.completed_integrator_step_not_needed,
                )?,
        )?;
    }
    if let Some(cs) = &md.co_simulation {
        out.empty(
            El::new("CoSimulation", "CoSimulation")
                .attr("modelIdentifier", &cs.model_identifier)?
                .flag("needsExecutionTool", cs.needs_execution_tool)?
                .flag(
                    "canBeInstantiatedOnlyOncePerProcess",
                    cs.can_be_instantiated_only_once_per_process,
                )?
                .flag("canGetAndSetFMUState", cs.can_get_and_set_fmu_state)?
                .flag("canSerializeFMUState", cs.can_serialize_fmu_state)?
                .flag(
                    "providesDirectionalDerivatives",
                    cs.provides_directional_derivative,
                )?
                .flag(
                    "canHandleVariableCommunicationStepSize",
                    cs.can_handle_variable_communication_step_size,
                )?
                .non_default(
                    "maxOutputDerivativeOrder",
                    cs.max_output_derivative_order,
                    0,
                )?,
        )?;
    }
    Ok(())
}

/// The value reference of the variable at FMI 2.0 `index` (1-based), which FMI 3.0's
/// model structure names variables by.
fn value_reference_at(md: &ModelDescription, index: u32) -> Result<u32, Error> {
    md.variable_at(index)
        .map(|v| v.value_reference)
        .ok_or_else(|| {
            Error::invalid(
                "ModelStructure",
                format!("index {index} refers to no variable"),
            )
        })
}

/// `ModelStructure`: outputs, state derivatives and initial unknowns by value reference.
fn write_model_structure(out: &mut Out, md: &ModelDescription) -> Result<(), Error> {
    let ms = &md.model_structure;
    let any =
        !(ms.outputs.is_empty() && ms.derivatives.is_empty() && ms.initial_unknowns.is_empty());
    let vr_at = |index: u32| value_reference_at(md, index);
    out.element(El::new("ModelStructure", "ModelStructure"), any, |out| {
        for (name, list) in [
            ("Output", &ms.outputs),
            ("ContinuousStateDerivative", &ms.derivatives),
            ("InitialUnknown", &ms.initial_unknowns),
        ] {
            for (i, u) in list.iter().enumerate() {
                let ctx = format!("ModelStructure/{name}[{}]", i + 1);
                let deps = match &u.dependencies {
                    Some(d) => Some(d.iter().map(|&i| vr_at(i)).collect::<Result<Vec<_>, _>>()?),
                    None => None,
                };
                out.empty(
                    El::new(name, ctx)
                        .attr("valueReference", &vr_at(u.index)?.to_string())?
                        .opt(
                            "dependencies",
                            deps.as_ref()
                                .map(|d| format_list(d, u32::to_string))
                                .as_deref(),
                        )?
                        .opt(
                            "dependenciesKind",
                            u.dependencies_kind
                                .as_ref()
                                .map(|d| format_list(d, |k| k.as_str().to_owned()))
                                .as_deref(),
                        )?,
                )?;
            }
        }
        Ok(())
    })
}

fn write_type_definition(out: &mut Out, t: &SimpleType) -> Result<(), Error> {
    let ctx = format!("TypeDefinitions \"{}\"", t.name);
    let common = |element: &'static str| {
        El::new(element, ctx.clone())
            .attr("name", &t.name)?
            .opt("description", t.description.as_deref())
    };
    match &t.kind {
        SimpleTypeKind::Real {
            quantity,
            unit,
            display_unit,
            relative_quantity,
            min,
            max,
            nominal,
            unbounded,
        } => out.empty(
            common("Float64Type")?
                .opt("quantity", quantity.as_deref())?
                .opt("unit", unit.as_deref())?
                .opt("displayUnit", display_unit.as_deref())?
                .opt_display("relativeQuantity", *relative_quantity)?
                .opt_f64("min", *min)?
                .opt_f64("max", *max)?
                .opt_f64("nominal", *nominal)?
                .opt_display("unbounded", *unbounded)?,
        ),
        SimpleTypeKind::Integer { quantity, min, max } => out.empty(
            common("Int32Type")?
                .opt("quantity", quantity.as_deref())?
                .opt_display("min", *min)?
                .opt_display("max", *max)?,
        ),
        SimpleTypeKind::Boolean => out.empty(common("BooleanType")?),
        SimpleTypeKind::String => out.empty(common("StringType")?),
        SimpleTypeKind::Enumeration { quantity, items } => {
            let el = common("EnumerationType")?.opt("quantity", quantity.as_deref())?;
            out.element(el, !items.is_empty(), |out| {
                for item in items {
                    out.empty(
                        El::new("Item", format!("{ctx}/Item \"{}\"", item.name))
                            .attr("name", &item.name)?
                            .attr("value", &item.value.to_string())?
                            .opt("description", item.description.as_deref())?,
                    )?;
                }
                Ok(())
            })
        }
    }
}

fn write_variable(
    out: &mut Out,
    v: &ScalarVariable,
    vr_at: &impl Fn(u32) -> Result<u32, Error>,
) -> Result<(), Error> {
    let ctx = format!("ModelVariables \"{}\"", v.name);
    let element = match &v.kind {
        VariableKind::Real(_) => "Float64",
        VariableKind::Integer(_) => "Int32",
        VariableKind::Boolean(_) => "Boolean",
        VariableKind::String(_) => "String",
        VariableKind::Enumeration(_) => "Enumeration",
    };
    let el = El::new(element, ctx)
        .attr("name", &v.name)?
        .attr("valueReference", &v.value_reference.to_string())?
        .opt("description", v.description.as_deref())?
        .attr("causality", v.causality.as_str())?
        .attr("variability", v.variability.as_str())?
        .opt("initial", v.initial.map(Initial::as_str))?
        .opt_display(
            "canHandleMultipleSetPerTimeInstant",
            v.can_handle_multiple_set_per_time_instant,
        )?;
    match &v.kind {
        VariableKind::Real(r) => {
            let derivative = r.derivative.map(vr_at).transpose()?;
            out.empty(
                el.opt("declaredType", r.declared_type.as_deref())?
                    .opt("quantity", r.quantity.as_deref())?
                    .opt("unit", r.unit.as_deref())?
                    .opt("displayUnit", r.display_unit.as_deref())?
                    .opt_display("relativeQuantity", r.relative_quantity)?
                    .opt_f64("min", r.min)?
                    .opt_f64("max", r.max)?
                    .opt_f64("nominal", r.nominal)?
                    .opt_display("unbounded", r.unbounded)?
                    .opt_f64("start", r.start)?
                    .opt_display("derivative", derivative)?
                    .opt_display("reinit", r.reinit)?,
            )
        }
        VariableKind::Integer(i) => out.empty(
            el.opt("declaredType", i.declared_type.as_deref())?
                .opt("quantity", i.quantity.as_deref())?
                .opt_display("min", i.min)?
                .opt_display("max", i.max)?
                .opt_display("start", i.start)?,
        ),
        VariableKind::Boolean(b) => out.empty(
            el.opt("declaredType", b.declared_type.as_deref())?
                .opt_display("start", b.start)?,
        ),
        VariableKind::String(s) => {
            let el = el.opt("declaredType", s.declared_type.as_deref())?;
            out.element(el, s.start.is_some(), |out| match &s.start {
                Some(start) => out.empty(El::new("Start", "Start").attr("value", start)?),
                None => Ok(()),
            })
        }
        VariableKind::Enumeration(e) => out.empty(
            el.attr("declaredType", &e.declared_type)?
                .opt("quantity", e.quantity.as_deref())?
                .opt_display("min", e.min)?
                .opt_display("max", e.max)?
                .opt_display("start", e.start)?,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Indices in `derivative` and the model structure become value references.
    #[test]
    fn indices_become_value_references() {
        let real = |name: &str, vr: u32, causality, derivative| ScalarVariable {
            name: name.into(),
            value_reference: vr,
            causality,
            kind: VariableKind::Real(RealVar {
                derivative,
                ..Default::default()
            }),
            ..Default::default()
        };
        let md = ModelDescription {
            model_name: "M".into(),
            guid: "{t}".into(),
            model_variables: vec![
                real("x", 10, Causality::Output, None),
                real("der(x)", 20, Causality::Local, Some(1)),
            ],
            model_structure: ModelStructure {
                outputs: vec![Unknown {
                    index: 1,
                    dependencies: Some(vec![1]),
                    dependencies_kind: None,
                }],
                derivatives: vec![Unknown {
                    index: 2,
                    dependencies: Some(vec![]),
                    dependencies_kind: None,
                }],
                initial_unknowns: Vec::new(),
            },
            ..Default::default()
        };
        let xml = write(&md, 0).unwrap();
        assert!(xml.contains(r#"fmiVersion="3.0" modelName="M" instantiationToken="{t}""#));
        assert!(xml.contains(r#"<Float64 name="time" valueReference="0""#));
        assert!(xml.contains(r#"name="der(x)" valueReference="20" causality="local" variability="continuous" derivative="10""#), "{xml}");
        assert!(xml.contains(r#"<Output valueReference="10" dependencies="10"/>"#));
        assert!(xml.contains(r#"<ContinuousStateDerivative valueReference="20" dependencies=""/>"#));
        let bad = ModelDescription {
            model_structure: ModelStructure {
                outputs: vec![Unknown {
                    index: 7,
                    dependencies: None,
                    dependencies_kind: None,
                }],
                ..Default::default()
            },
            ..md
        };
        assert!(write(&bad, 0).is_err());
    }
}
