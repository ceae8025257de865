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
    let (base, start, unit, items, min, max) = match &v.kind {
        VariableKind::Float64(f) => {
            let inherited = match declared.map(|t| &t.kind) {
                Some(fmi3::TypeKind::Float64(t)) => (t.unit.clone(), t.min, t.max),
                _ => (None, None, None),
            };
            (
                BaseType::Real,
                f.start.first().map(|x| format!("{x:?}")),
                f.attributes.unit.clone().or(inherited.0),
                Vec::new(),
                f.attributes.min.or(inherited.1),
                f.attributes.max.or(inherited.2),
            )
        }
        VariableKind::Int32(i) => {
            let (tmin, tmax) = match declared.map(|t| &t.kind) {
                Some(fmi3::TypeKind::Int32(t)) => (t.min, t.max),
                _ => (None, None),
            };
            (
                BaseType::Integer,
                i.start.first().map(i32::to_string),
                None,
                Vec::new(),
                i.attributes.min.or(tmin).map(f64::from),
                i.attributes.max.or(tmax).map(f64::from),
            )
        }
        VariableKind::Boolean(b) => (
            BaseType::Boolean,
            b.start.first().map(bool::to_string),
            None,
            Vec::new(),
            None,
            None,
        ),
        VariableKind::String(s) => (
            BaseType::String,
            s.start.first().cloned(),
            None,
            Vec::new(),
            None,
            None,
        ),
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
            // Enumeration bounds beyond 32 bits bound nothing the master sends.
            let (min, max) = (e.min.map(|x| x as f64), e.max.map(|x| x as f64));
            (BaseType::Enumeration, start, None, items, min, max)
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
        min,
        max,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    const FEEDTHROUGH: &str =
        include_str!("../../../../modelDescription/tests/fixtures/fmi3/feedthrough.xml");
    const STATE_SPACE: &str =
        include_str!("../../../../modelDescription/tests/fixtures/fmi3/state_space.xml");
    const CLOCKS: &str =
        include_str!("../../../../modelDescription/tests/fixtures/fmi3/clocks.xml");

    fn describe(xml: &str) -> Result<Description> {
        parse(Path::new("test.fmu"), xml)
    }

    fn error(xml: &str) -> String {
        match describe(xml) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        }
    }

    fn not_exchanged(d: &Description) -> Vec<(&str, &str)> {
        d.not_exchanged
            .iter()
            .map(|n| (n.name.as_str(), n.type_name.as_str()))
            .collect()
    }

    /// The five exchanged types become variables; every other type and every
    /// array is listed by name with its type.
    #[test]
    fn exchanged_and_not_exchanged_types() {
        // The importer's Int32 cannot hold the item at i64::MIN: see below.
        let d = describe(&FEEDTHROUGH.replace("-9223372036854775808", "3")).unwrap();
        assert_eq!(d.fmi_version, "3.0");
        assert_eq!(d.guid, "{3f1e2d4c-5b6a-4978-8a9b-0c1d2e3f4a5b}");
        assert_eq!(d.interfaces, ["ModelExchange", "CoSimulation"]);
        assert_eq!(d.model_identifier, "Passthrough");
        assert!(d.can_handle_variable_step && d.can_get_and_set_state && d.can_serialize_state);
        assert_eq!((d.default_start, d.default_stop), (Some(0.0), Some(2.0)));
        let names: Vec<&str> = d.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time",
                "Float64_fixed_parameter",
                "Float64_tunable_parameter",
                "Float64_continuous_input",
                "Float64_continuous_output",
                "Float64_discrete_input",
                "Float64_discrete_output",
                "Int32_input",
                "Int32_output",
                "Boolean_input",
                "Boolean_output",
                "String_parameter",
                "Enumeration_input",
                "Enumeration_output",
            ]
        );
        for (i, v) in d.variables.iter().enumerate() {
            assert_eq!(d.by_name.get(&v.name), Some(&i));
        }
        let var = |n: &str| &d.variables[d.by_name[n]];
        assert_eq!(
            var("Float64_continuous_input").start.as_deref(),
            Some("0.1")
        );
        assert_eq!(
            var("Float64_tunable_parameter").start.as_deref(),
            Some("-inf")
        );
        assert_eq!(
            var("Float64_fixed_parameter").variability,
            md::Variability::Fixed
        );
        assert_eq!(
            var("Float64_continuous_input").variability,
            md::Variability::Continuous
        );
        assert_eq!(var("Int32_input").start.as_deref(), Some("-2147483648"));
        assert_eq!(var("Int32_input").variability, md::Variability::Discrete);
        assert_eq!(var("Boolean_input").start.as_deref(), Some("true"));
        assert_eq!(var("String_parameter").start.as_deref(), Some("Set me!"));
        let e = var("Enumeration_input");
        assert_eq!(
            (e.base, e.start.as_deref()),
            (BaseType::Enumeration, Some("1"))
        );
        assert_eq!(e.item_name(3), Some("far"));
        assert_eq!(
            not_exchanged(&d),
            [
                ("Float32_continuous_input", "Float32"),
                ("Float32_continuous_output", "Float32"),
                ("Float32_discrete_input", "Float32"),
                ("Float32_discrete_output", "Float32"),
                ("Int8_input", "Int8"),
                ("Int8_output", "Int8"),
                ("UInt8_input", "UInt8"),
                ("UInt8_output", "UInt8"),
                ("Int16_input", "Int16"),
                ("Int16_output", "Int16"),
                ("UInt16_input", "UInt16"),
                ("UInt16_output", "UInt16"),
                ("UInt32_input", "UInt32"),
                ("UInt32_output", "UInt32"),
                ("Int64_input", "Int64"),
                ("Int64_output", "Int64"),
                ("UInt64_input", "UInt64"),
                ("UInt64_output", "UInt64"),
                ("Binary_input", "Binary"),
                ("Binary_output", "Binary"),
                ("Float64_vector", "Float64[]"),
                ("Boolean_matrix", "Boolean[]"),
                ("String_vector", "String[]"),
            ]
        );
    }

    #[test]
    fn an_enumeration_beyond_32_bits_is_refused_where_exchanged() {
        let e = error(FEEDTHROUGH);
        assert!(
            e.contains("Enumeration \"Enumeration_input\"")
                && e.contains(
                    "item \"far\" has value -9223372036854775808 is not an integer of 32 bits"
                ),
            "{e}"
        );
    }

    #[test]
    fn structural_parameters_and_arrays_are_not_exchanged() {
        let d = describe(STATE_SPACE).unwrap();
        assert_eq!(d.variables.len(), 1);
        assert!(!d.can_get_and_set_state && !d.can_serialize_state);
        assert_eq!(
            not_exchanged(&d)[..4],
            [
                ("m", "UInt64"),
                ("n", "UInt64"),
                ("r", "UInt64"),
                ("A", "Float64[]")
            ]
        );
    }

    #[test]
    fn clocks_and_the_interfaces_offered() {
        let d = describe(CLOCKS).unwrap();
        assert_eq!(d.interfaces, ["CoSimulation", "ScheduledExecution"]);
        assert_eq!(
            not_exchanged(&d),
            [
                ("tick", "Clock"),
                ("fast", "Clock"),
                ("alarm", "Clock"),
                ("total", "Int64")
            ]
        );
        let without_cs: String = CLOCKS
            .lines()
            .filter(|l| !l.contains("<CoSimulation"))
            .collect::<Vec<_>>()
            .join("\n");
        let e = error(&without_cs);
        assert!(
            e.contains("Scheduled Execution but no Co-Simulation"),
            "{e}"
        );
        let e = error(&without_cs.replace("ScheduledExecution", "ModelExchange"));
        assert!(e.contains("Model Exchange only"), "{e}");
    }

    /// A Float64's unit is its own, else its declared type's.
    #[test]
    fn units_come_from_the_declared_type() {
        let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
  <CoSimulation modelIdentifier="m" canSerializeFMUState="true"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/><DisplayUnit name="cm" factor="100"/></Unit><Unit name="s"/></UnitDefinitions>
  <TypeDefinitions><Float64Type name="Length" unit="m"/></TypeDefinitions>
  <ModelVariables>
    <Float64 name="x" valueReference="1" declaredType="Length"/>
    <Float64 name="t" valueReference="2" declaredType="Length" unit="s"/>
    <Float64 name="k" valueReference="3" causality="structuralParameter" variability="fixed" start="1"/>
  </ModelVariables>
</fmiModelDescription>"#;
        let d = describe(xml).unwrap();
        let unit = |n: &str| d.variables[d.by_name[n]].unit.as_deref();
        assert_eq!(
            (unit("x"), unit("t"), unit("k")),
            (Some("m"), Some("s"), None)
        );
        assert_eq!(d.variables[2].causality, Causality::Parameter);
        assert!(d.can_serialize_state && !d.can_get_and_set_state);
        assert_eq!(d.units.len(), 2);
        assert_eq!(d.units[0].base_unit.as_ref().map(|b| b.m), Some(1));
        assert!(d.units[0].display_units.is_empty());
    }

    /// What the reader refuses comes with the file, element and position.
    #[test]
    fn reader_errors_name_the_file() {
        let e = error(&STATE_SPACE.replace(r#"start="0 1 -2 -0.5""#, r#"start="0 1 -2""#));
        assert!(
            e.contains("test.fmu")
                && e.contains("Float64 \"A\"")
                && e.contains(
                    "has 3 start values, but its dimensions give 4 elements (line 13, column 86)"
                ),
            "{e}"
        );
        let e = error(&STATE_SPACE.replace("<ModelVariables>", "<ModelVariables"));
        assert!(
            e.contains("test.fmu") && e.contains("line 9, column 14"),
            "{e}"
        );
    }

    #[test]
    fn fmi2_and_fmi3_say_whether_the_state_serializes() {
        let v2 = |serialize: &str| {
            format!(
                r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true" canSerializeFMUstate="{serialize}"/>
  <ModelVariables><ScalarVariable name="x" valueReference="0"><Real/></ScalarVariable></ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
            )
        };
        let d = crate::fmi::parse_description(Path::new("a.fmu"), &v2("true")).unwrap();
        assert!(d.can_get_and_set_state && d.can_serialize_state);
        let d = crate::fmi::parse_description(Path::new("a.fmu"), &v2("false")).unwrap();
        assert!(!d.can_serialize_state);
    }
}
