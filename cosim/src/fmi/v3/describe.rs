//! An FMI 3.0 modelDescription.xml as the importer's [`Description`], read with the
//! workspace's XML tree. The master exchanges Float64, Int32, Boolean, String and
//! Enumeration variables; the others (the other numeric types, Binary, Clock and
//! arrays) are listed as not exchanged, so that using one names its type.

use std::collections::HashMap;
use std::path::Path;

use model_description::xml::{self, Element};
use model_description::{BaseUnit, Causality, Unit, Variability};

use crate::error::{Error, Result};
use crate::fmi::variable::{BaseType, Description, NotExchanged, VarInfo};

/// The variable elements of FMI 3.0 the importer does not exchange.
const NOT_EXCHANGED: [&str; 11] = [
    "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int64", "UInt32", "UInt64", "Binary", "Clock",
    "String[]",
];

struct Reader<'a> {
    path: &'a Path,
    src: &'a str,
}

impl Reader<'_> {
    fn invalid(&self, element: &Element, message: impl Into<String>) -> Error {
        let (line, column) = xml::line_column(self.src, element.pos);
        Error::InvalidDescription {
            path: self.path.to_path_buf(),
            element: element.name.clone(),
            message: format!("{} (line {line}, column {column})", message.into()),
        }
    }

    fn required<'e>(&self, element: &'e Element, name: &str) -> Result<&'e str> {
        element
            .attr(name)
            .ok_or_else(|| self.invalid(element, format!("attribute '{name}' is missing")))
    }

    fn double(&self, element: &Element, name: &str) -> Result<Option<f64>> {
        match element.attr(name) {
            None => Ok(None),
            Some(text) => xml::parse_double(text)
                .map(Some)
                .ok_or_else(|| self.invalid(element, format!("{name}=\"{text}\" is not a number"))),
        }
    }

    fn flag(&self, element: &Element, name: &str) -> Result<bool> {
        match element.attr(name) {
            None => Ok(false),
            Some(text) => xml::parse_boolean(text).ok_or_else(|| {
                self.invalid(element, format!("{name}=\"{text}\" is not a Boolean"))
            }),
        }
    }
}

/// Parses and checks an FMI 3.0 Co-Simulation description read from `path`.
pub(crate) fn parse(path: &Path, src: &str) -> Result<Description> {
    let root = xml::parse(src).map_err(|e| Error::Xml {
        path: path.to_path_buf(),
        line: e.line,
        column: e.column,
        message: e.kind.to_string(),
    })?;
    let r = Reader { path, src };
    let fmi_version = r.required(&root, "fmiVersion")?.to_owned();
    let model_name = r.required(&root, "modelName")?.to_owned();
    let guid = r.required(&root, "instantiationToken")?.to_owned();
    let Some(cs) = root.children_named("CoSimulation").next() else {
        if root.children_named("ScheduledExecution").next().is_some() {
            return Err(r.invalid(
                &root,
                "the FMU offers Scheduled Execution but no Co-Simulation, which is what the importer runs",
            ));
        }
        return Err(Error::NotCoSimulation {
            path: path.to_path_buf(),
        });
    };
    let types = type_definitions(&r, &root)?;
    let units = unit_definitions(&r, &root)?;
    let mut variables = Vec::new();
    let mut not_exchanged = Vec::new();
    let mut by_name = HashMap::new();
    let mut by_vr: HashMap<u32, usize> = HashMap::new();
    let model_variables = root.children_named("ModelVariables").next();
    for v in model_variables.iter().flat_map(|m| m.children.iter()) {
        let name = r.required(v, "name")?.to_owned();
        let vr_text = r.required(v, "valueReference")?;
        let vr: u32 = vr_text.parse().map_err(|_| {
            r.invalid(
                v,
                format!("valueReference=\"{vr_text}\" is not an unsigned integer"),
            )
        })?;
        let seen = by_name.contains_key(&name)
            || not_exchanged.iter().any(|n: &NotExchanged| n.name == name);
        if seen {
            return Err(r.invalid(v, format!("variable name '{name}' is used twice")));
        }
        let array = v.children_named("Dimension").next().is_some();
        let kind = v.name.as_str();
        let exchanged = matches!(
            kind,
            "Float64" | "Int32" | "Boolean" | "String" | "Enumeration"
        );
        if array || !exchanged {
            let type_name = if array {
                format!("{kind}[]")
            } else {
                kind.to_owned()
            };
            if !array && !NOT_EXCHANGED.contains(&kind) {
                return Err(r.invalid(v, format!("'{kind}' is not an FMI 3.0 variable type")));
            }
            not_exchanged.push(NotExchanged { name, type_name });
            continue;
        }
        let info = variable(&r, v, name, vr, &types)?;
        if let Some(&first) = by_vr.get(&vr) {
            return Err(r.invalid(
                v,
                format!(
                    "'{}' and '{}' have the same value reference {vr}",
                    variables
                        .get(first)
                        .map_or("", |x: &VarInfo| x.name.as_str()),
                    info.name
                ),
            ));
        }
        by_vr.insert(vr, variables.len());
        by_name.insert(info.name.clone(), variables.len());
        variables.push(info);
    }
    let de = root.children_named("DefaultExperiment").next();
    let default =
        |name: &str| -> Result<Option<f64>> { de.map_or(Ok(None), |d| r.double(d, name)) };
    Ok(Description {
        fmi_version,
        model_name,
        guid,
        interfaces: root
            .children
            .iter()
            .filter(|c| {
                matches!(
                    c.name.as_str(),
                    "ModelExchange" | "CoSimulation" | "ScheduledExecution"
                )
            })
            .map(|c| c.name.clone())
            .collect(),
        model_identifier: r.required(cs, "modelIdentifier")?.to_owned(),
        can_handle_variable_step: r.flag(cs, "canHandleVariableCommunicationStepSize")?,
        can_get_and_set_state: r.flag(cs, "canGetAndSetFMUState")?,
        default_start: default("startTime")?,
        default_stop: default("stopTime")?,
        default_tolerance: default("tolerance")?,
        default_step: default("stepSize")?,
        variables,
        by_name,
        not_exchanged,
        units,
    })
}

/// A declared type: its unit (Float64) or items (Enumeration).
#[derive(Default)]
struct TypeDef {
    unit: Option<String>,
    items: Vec<(String, i32)>,
}

fn type_definitions(r: &Reader<'_>, root: &Element) -> Result<HashMap<String, TypeDef>> {
    let mut types = HashMap::new();
    for t in root
        .children_named("TypeDefinitions")
        .flat_map(|d| d.children.iter())
    {
        let mut def = TypeDef {
            unit: t.attr("unit").map(str::to_owned),
            items: Vec::new(),
        };
        for item in t.children_named("Item") {
            def.items.push((
                r.required(item, "name")?.to_owned(),
                enum_value(r, item, "value")?,
            ));
        }
        types.insert(r.required(t, "name")?.to_owned(), def);
    }
    Ok(types)
}

/// An enumeration value; FMI 3.0 allows Int64, the importer exchanges Int32.
fn enum_value(r: &Reader<'_>, element: &Element, name: &str) -> Result<i32> {
    let text = r.required(element, name)?;
    text.trim().parse::<i32>().map_err(|_| {
        r.invalid(
            element,
            format!("{name}=\"{text}\" is not an integer of 32 bits (the importer exchanges enumerations as such)"),
        )
    })
}

fn unit_definitions(r: &Reader<'_>, root: &Element) -> Result<Vec<Unit>> {
    let mut units = Vec::new();
    for u in root
        .children_named("UnitDefinitions")
        .flat_map(|d| d.children_named("Unit"))
    {
        let base_unit = match u.children_named("BaseUnit").next() {
            None => None,
            Some(b) => {
                let exponent = |name: &str| -> Result<i32> {
                    b.attr(name).map_or(Ok(0), |t| {
                        t.trim()
                            .parse()
                            .map_err(|_| r.invalid(b, format!("{name}=\"{t}\" is not an integer")))
                    })
                };
                Some(BaseUnit {
                    kg: exponent("kg")?,
                    m: exponent("m")?,
                    s: exponent("s")?,
                    a: exponent("A")?,
                    k: exponent("K")?,
                    mol: exponent("mol")?,
                    cd: exponent("cd")?,
                    rad: exponent("rad")?,
                    factor: r.double(b, "factor")?.unwrap_or(1.0),
                    offset: r.double(b, "offset")?.unwrap_or(0.0),
                })
            }
        };
        units.push(Unit {
            name: r.required(u, "name")?.to_owned(),
            base_unit,
            display_units: Vec::new(),
        });
    }
    Ok(units)
}

fn causality(r: &Reader<'_>, v: &Element) -> Result<Causality> {
    Ok(match v.attr("causality").unwrap_or("local") {
        "parameter" | "structuralParameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        other => {
            return Err(r.invalid(
                v,
                format!("causality=\"{other}\" is not an FMI 3.0 causality"),
            ))
        }
    })
}

fn variability(r: &Reader<'_>, v: &Element) -> Result<Variability> {
    let default = if v.name == "Float64" {
        "continuous"
    } else {
        "discrete"
    };
    Ok(match v.attr("variability").unwrap_or(default) {
        "constant" => Variability::Constant,
        "fixed" => Variability::Fixed,
        "tunable" => Variability::Tunable,
        "discrete" => Variability::Discrete,
        "continuous" => Variability::Continuous,
        other => {
            return Err(r.invalid(
                v,
                format!("variability=\"{other}\" is not an FMI 3.0 variability"),
            ))
        }
    })
}

fn variable(
    r: &Reader<'_>,
    v: &Element,
    name: String,
    vr: u32,
    types: &HashMap<String, TypeDef>,
) -> Result<VarInfo> {
    let declared = match v.attr("declaredType") {
        None => None,
        Some(t) => Some(types.get(t).ok_or_else(|| {
            r.invalid(
                v,
                format!("declaredType=\"{t}\" is not defined in TypeDefinitions"),
            )
        })?),
    };
    let start_attr = v.attr("start").map(str::to_owned);
    let (base, start, unit, items) = match v.name.as_str() {
        "Float64" => {
            let start = r.double(v, "start")?.map(|x| format!("{x:?}"));
            let unit = v
                .attr("unit")
                .map(str::to_owned)
                .or_else(|| declared.and_then(|d| d.unit.clone()));
            (BaseType::Real, start, unit, Vec::new())
        }
        "Int32" => (BaseType::Integer, start_attr, None, Vec::new()),
        "Boolean" => {
            let start = match v.attr("start") {
                None => None,
                Some(t) => Some(
                    xml::parse_boolean(t)
                        .ok_or_else(|| r.invalid(v, format!("start=\"{t}\" is not a Boolean")))?
                        .to_string(),
                ),
            };
            (BaseType::Boolean, start, None, Vec::new())
        }
        "String" => {
            let start = v
                .children_named("Start")
                .next()
                .and_then(|s| s.attr("value"))
                .map(str::to_owned);
            (BaseType::String, start, None, Vec::new())
        }
        _ => {
            let Some(declared) = declared else {
                return Err(r.invalid(v, "an Enumeration needs a declaredType"));
            };
            let start = match v.attr("start") {
                None => None,
                Some(_) => Some(enum_value(r, v, "start")?.to_string()),
            };
            (BaseType::Enumeration, start, None, declared.items.clone())
        }
    };
    Ok(VarInfo {
        name,
        vr,
        description: v.attr("description").map(str::to_owned),
        base,
        causality: causality(r, v)?,
        variability: variability(r, v)?,
        start,
        unit,
        items,
    })
}
