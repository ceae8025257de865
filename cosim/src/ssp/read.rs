//! An SSD's XML as data, with the position of every element for messages.

use std::path::PathBuf;

use super::model::{
    ComponentDef, ConnectionDef, ConnectorDef, ConnectorType, HarnessExperiment, Kind, ParamValue,
    ParameterDef, SsdDef, UnitDef, BASE_UNITS,
};
use super::{ANNOTATION_TYPE, FMU_MIME, NS_HARNESS, NS_SSC, NS_SSD, NS_SSV, PARAMETER_SET_MIME};
use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::master::Ordering;
use model_description::xml::{self, line_column, parse_boolean, parse_double, Element};

/// Where a text came from, for messages with line and column.
pub(super) struct Source<'a> {
    pub label: String,
    pub text: &'a str,
}

impl Source<'_> {
    /// An error at byte offset `pos` of the text.
    pub fn err(&self, pos: usize, message: impl Into<String>) -> Error {
        let (line, column) = line_column(self.text, pos);
        Error::Scenario {
            path: PathBuf::from(&self.label),
            line,
            column,
            message: message.into(),
        }
    }

    /// The attribute `key` of `node`, which must be there.
    pub fn required<'n>(&self, node: &'n Element, key: &str) -> Result<&'n str> {
        node.attr(key).ok_or_else(|| {
            self.err(
                node.pos,
                format!("<{}> has no {key} attribute", prefixed(node)),
            )
        })
    }

    /// The xs:double attribute `key` of `node`, if there is one.
    pub fn double(&self, node: &Element, key: &str) -> Result<Option<f64>> {
        match node.attr(key) {
            None => Ok(None),
            Some(text) => parse_double(text).map(Some).ok_or_else(|| {
                self.err(
                    node.pos,
                    format!("<{}> {key}=\"{text}\" is not a number", prefixed(node)),
                )
            }),
        }
    }

    /// The text's element tree.
    pub fn tree(&self) -> Result<Element> {
        xml::parse_namespaced(self.text).map_err(|e| self.err(e.pos, e.kind.to_string()))
    }
}

/// An element's name with the prefix this crate writes for its namespace.
fn prefixed(node: &Element) -> String {
    let prefix = match node.namespace.as_deref() {
        Some(NS_SSD) => "ssd:",
        Some(NS_SSC) => "ssc:",
        Some(NS_SSV) => "ssv:",
        _ => "",
    };
    format!("{prefix}{}", node.name)
}

fn parse_parameter_set(set: &Element, src: &Source<'_>, prefix: &str) -> Result<Vec<ParameterDef>> {
    if !set.is(NS_SSV, "ParameterSet") {
        return Err(src.err(
            set.pos,
            format!("expected <ssv:ParameterSet>, found <{}>", prefixed(set)),
        ));
    }
    let mut out = Vec::new();
    let Some(params) = set.child_in(NS_SSV, "Parameters") else {
        return Ok(out);
    };
    for p in params.children_in(NS_SSV, "Parameter") {
        let full = src.required(p, "name")?;
        let Some(name) = full.strip_prefix(prefix) else {
            return Err(src.err(
                p.pos,
                format!("parameter '{full}' does not start with the binding's prefix '{prefix}'"),
            ));
        };
        let Some(v) = p
            .children
            .iter()
            .find(|c| c.namespace.as_deref() == Some(NS_SSV))
        else {
            return Err(src.err(p.pos, format!("parameter '{full}' has no value element")));
        };
        let text = src.required(v, "value")?;
        let bad = |what: &str| {
            src.err(
                v.pos,
                format!("parameter '{full}': value \"{text}\" is not {what}"),
            )
        };
        let value = match v.name.as_str() {
            "Real" => ParamValue::Real(parse_double(text).ok_or_else(|| bad("a number"))?),
            "Integer" => {
                ParamValue::Integer(text.trim().parse().map_err(|_| bad("a 32-bit integer"))?)
            }
            "Boolean" => ParamValue::Boolean(
                parse_boolean(text).ok_or_else(|| bad("a Boolean (true, false, 1 or 0)"))?,
            ),
            "String" => ParamValue::String(text.to_owned()),
            "Enumeration" => ParamValue::Enumeration(text.to_owned()),
            other => {
                return Err(src.err(
                    v.pos,
                    format!("parameter '{full}': {other} values are not supported"),
                ))
            }
        };
        out.push(ParameterDef {
            name: name.to_owned(),
            value,
            pos: p.pos,
        });
    }
    Ok(out)
}

/// The parameters of an element's `<ssd:ParameterBindings>`; `read` returns a file of
/// the package (for `source` references).
fn parse_bindings(
    element: &Element,
    src: &Source<'_>,
    read: &mut dyn FnMut(&str) -> Result<String>,
) -> Result<Vec<ParameterDef>> {
    let mut out = Vec::new();
    let Some(bindings) = element.child_in(NS_SSD, "ParameterBindings") else {
        return Ok(out);
    };
    for b in bindings.children_in(NS_SSD, "ParameterBinding") {
        if let Some(t) = b.attr("type") {
            if t != PARAMETER_SET_MIME {
                return Err(src.err(b.pos, format!("parameter binding of type '{t}' is not supported (only {PARAMETER_SET_MIME})")));
            }
        }
        if b.child_in(NS_SSD, "ParameterMapping").is_some() {
            return Err(src.err(
                b.pos,
                "parameter mappings are not supported: name the FMU variables directly",
            ));
        }
        let prefix = b.attr("prefix").unwrap_or("");
        match b.attr("source") {
            Some(file) => {
                let text = read(file)?;
                let inner = Source {
                    label: format!("{file}, bound in {}", src.label),
                    text: &text,
                };
                let root = inner.tree()?;
                out.extend(
                    parse_parameter_set(&root, &inner, prefix)?
                        .into_iter()
                        .map(|mut p| {
                            p.pos = b.pos;
                            p
                        }),
                );
            }
            None => {
                if let Some(values) = b.child_in(NS_SSD, "ParameterValues") {
                    for set in &values.children {
                        out.extend(parse_parameter_set(set, src, prefix)?);
                    }
                }
            }
        }
    }
    Ok(out)
}

fn parse_connectors(element: &Element, src: &Source<'_>) -> Result<Vec<ConnectorDef>> {
    let mut out = Vec::new();
    let Some(list) = element.child_in(NS_SSD, "Connectors") else {
        return Ok(out);
    };
    for c in list.children_in(NS_SSD, "Connector") {
        let name = src.required(c, "name")?.to_owned();
        let kind = match src.required(c, "kind")? {
            "input" => Kind::Input,
            "output" => Kind::Output,
            "parameter" => Kind::Parameter,
            other => {
                return Err(src.err(
                    c.pos,
                    format!("connector '{name}': kind '{other}' is not supported (input, output or parameter)"),
                ))
            }
        };
        let ty = c
            .children
            .iter()
            .find(|t| t.namespace.as_deref() == Some(NS_SSC))
            .map(|t| match t.name.as_str() {
                "Real" => Ok(Some(ConnectorType::Real {
                    unit: t.attr("unit").map(str::to_owned),
                })),
                "Integer" => Ok(Some(ConnectorType::Integer)),
                "Boolean" => Ok(Some(ConnectorType::Boolean)),
                "String" => Ok(Some(ConnectorType::String)),
                "Enumeration" => Ok(None),
                other => Err(src.err(
                    t.pos,
                    format!("connector '{name}': type {other} is not supported"),
                )),
            })
            .transpose()?
            .flatten();
        out.push(ConnectorDef {
            name,
            kind,
            ty,
            pos: c.pos,
        });
    }
    Ok(out)
}

/// The attributes the reader takes on each element of the harness annotation; any
/// other attribute is refused, so this list is the format.
pub const ANNOTATION_ATTRIBUTES: &[(&str, &[&str])] = &[
    (
        "Experiment",
        &[
            "stepSize",
            "ordering",
            "outputInterval",
            "tolerance",
            "variableStep",
        ],
    ),
    ("StepChange", &["from", "stepSize"]),
    ("Record", &["variable"]),
];

/// Refuses an attribute of an annotation element that [`ANNOTATION_ATTRIBUTES`] does
/// not list for it.
fn check_annotation_attributes(node: &Element, src: &Source<'_>) -> Result<()> {
    let known = ANNOTATION_ATTRIBUTES
        .iter()
        .find(|(element, _)| *element == node.name)
        .map_or(&[][..], |(_, attrs)| *attrs);
    match node
        .attributes
        .iter()
        .find(|a| !known.contains(&a.name.as_str()))
    {
        None => Ok(()),
        Some(a) => Err(src.err(
            a.pos,
            format!(
                "unknown attribute {} of <h:{}> (known: {})",
                a.name,
                node.name,
                known.join(", ")
            ),
        )),
    }
}

fn parse_harness_annotation(node: &Element, src: &Source<'_>) -> Result<HarnessExperiment> {
    let Some(e) = node
        .children
        .iter()
        .find(|c| c.is(NS_HARNESS, "Experiment"))
    else {
        return Err(src.err(
            node.pos,
            format!(
                "annotation {ANNOTATION_TYPE} holds no <h:Experiment> of namespace {NS_HARNESS}"
            ),
        ));
    };
    check_annotation_attributes(e, src)?;
    let ordering = match e.attr("ordering") {
        None => None,
        Some(o) => Some(o.parse::<Ordering>().map_err(|m| src.err(e.pos, m))?),
    };
    let variable_step = match e.attr("variableStep") {
        None => false,
        Some(other) => parse_boolean(other)
            .ok_or_else(|| src.err(e.pos, format!("variableStep=\"{other}\" is not a Boolean")))?,
    };
    let mut h = HarnessExperiment {
        step: src.double(e, "stepSize")?,
        ordering,
        output_interval: src.double(e, "outputInterval")?,
        tolerance: src.double(e, "tolerance")?,
        variable_step,
        step_schedule: Vec::new(),
        record: Vec::new(),
    };
    for c in &e.children {
        if c.namespace.as_deref() == Some(NS_HARNESS) {
            check_annotation_attributes(c, src)?;
        }
        if c.is(NS_HARNESS, "StepChange") {
            let from = src
                .double(c, "from")?
                .ok_or_else(|| src.err(c.pos, "<h:StepChange> has no from attribute"))?;
            let step = src
                .double(c, "stepSize")?
                .ok_or_else(|| src.err(c.pos, "<h:StepChange> has no stepSize attribute"))?;
            h.step_schedule.push((from, step));
        } else if c.is(NS_HARNESS, "Record") {
            h.record.push(src.required(c, "variable")?.to_owned());
        } else {
            return Err(src.err(
                c.pos,
                format!("unknown element <{}> in <h:Experiment>", c.name),
            ));
        }
    }
    // Without a stepSize the step is the first FMU's, checked when the package is loaded.
    let given_steps = Experiment {
        step: h.step.or(h.output_interval).unwrap_or(1.0),
        step_schedule: h.step_schedule.clone(),
        output_interval: h.output_interval,
        ..Experiment::default()
    };
    if let Some((interval, step)) = given_steps.uneven_output_interval() {
        return Err(src.err(
            e.pos,
            format!("<h:Experiment> outputInterval=\"{interval}\" is not a whole number of communication steps of {step}"),
        ));
    }
    Ok(h)
}

/// Parses an SSD; `read` gives the text of another file of the package (`.ssv`).
pub fn parse_ssd(
    label: &str,
    text: &str,
    read: &mut dyn FnMut(&str) -> Result<String>,
) -> Result<SsdDef> {
    let src = Source {
        label: label.to_owned(),
        text,
    };
    let root = src.tree()?;
    if !root.is(NS_SSD, "SystemStructureDescription") {
        return Err(src.err(
            root.pos,
            format!(
                "the root element is <{}>{}, not <ssd:SystemStructureDescription> of namespace {NS_SSD}",
                root.name,
                root.namespace.as_ref().map(|n| format!(" of namespace {n}")).unwrap_or_default()
            ),
        ));
    }
    let version = src.required(&root, "version")?;
    if !version.starts_with("1.") {
        return Err(src.err(
            root.pos,
            format!("SSD version {version}: only SSP 1.x is supported"),
        ));
    }
    let name = src.required(&root, "name")?.to_owned();
    let mut systems = root.children_in(NS_SSD, "System");
    let system = systems
        .next()
        .ok_or_else(|| src.err(root.pos, "the SSD has no <ssd:System>"))?;
    let system_name = src.required(system, "name")?.to_owned();
    if !parse_connectors(system, &src)?.is_empty() {
        return Err(src.err(system.pos, "connectors on the system itself are not supported: connect the components to each other"));
    }
    let system_parameters = parse_bindings(system, &src, read)?;
    let components = parse_components(system, &src, read)?;
    let connections = parse_connections(system, &src)?;
    let units = parse_units(&root, &src)?;
    let (start_time, stop_time, harness) = parse_default_experiment(&root, &src)?;
    Ok(SsdDef {
        name,
        system_name,
        description: system.attr("description").map(str::to_owned),
        components,
        connections,
        system_parameters,
        units,
        start_time,
        stop_time,
        harness,
    })
}

/// The FMU components of the system's `<ssd:Elements>`; at least one.
fn parse_components(
    system: &Element,
    src: &Source<'_>,
    read: &mut dyn FnMut(&str) -> Result<String>,
) -> Result<Vec<ComponentDef>> {
    let mut components = Vec::new();
    if let Some(elements) = system.child_in(NS_SSD, "Elements") {
        for e in &elements.children {
            if !e.is(NS_SSD, "Component") {
                return Err(src.err(
                    e.pos,
                    format!("<{}> is not supported: the system may hold FMU components only (no nested systems or signal dictionaries)", prefixed(e)),
                ));
            }
            let cname = src.required(e, "name")?.to_owned();
            if let Some(t) = e.attr("type") {
                if t != FMU_MIME {
                    return Err(src.err(e.pos, format!("component '{cname}': type '{t}' is not supported (only FMUs, {FMU_MIME})")));
                }
            }
            if e.attr("implementation") == Some("ModelExchange") {
                return Err(src.err(e.pos, format!("component '{cname}': Model Exchange is not supported; the harness runs Co-Simulation FMUs")));
            }
            let source = src.required(e, "source")?.to_owned();
            components.push(ComponentDef {
                parameters: parse_bindings(e, src, read)?,
                connectors: parse_connectors(e, src)?,
                name: cname,
                source,
                pos: e.pos,
            });
        }
    }
    if components.is_empty() {
        return Err(src.err(system.pos, "the system has no components"));
    }
    Ok(components)
}

/// The system's `<ssd:Connections>`, between component connectors, untransformed.
fn parse_connections(system: &Element, src: &Source<'_>) -> Result<Vec<ConnectionDef>> {
    let mut connections = Vec::new();
    if let Some(list) = system.child_in(NS_SSD, "Connections") {
        for c in list.children_in(NS_SSD, "Connection") {
            let end_of = |e: &str, k: &str| -> Result<(String, String)> {
                let connector = src.required(c, k)?.to_owned();
                let element = c.attr(e).ok_or_else(|| {
                    src.err(c.pos, format!("connection to the system's own connector '{connector}' is not supported: give {e}"))
                })?;
                Ok((element.to_owned(), connector))
            };
            if let Some(t) = c
                .children
                .iter()
                .find(|t| t.namespace.as_deref() == Some(NS_SSC))
            {
                return Err(src.err(t.pos, format!("connection transformation <ssc:{}> is not supported: the harness passes values unchanged", t.name)));
            }
            connections.push(ConnectionDef {
                start: end_of("startElement", "startConnector")?,
                end: end_of("endElement", "endConnector")?,
                pos: c.pos,
            });
        }
    }
    Ok(connections)
}

/// The SSD's `<ssd:Units>`.
fn parse_units(root: &Element, src: &Source<'_>) -> Result<Vec<UnitDef>> {
    let mut units = Vec::new();
    if let Some(list) = root.child_in(NS_SSD, "Units") {
        for u in list.children_in(NS_SSC, "Unit") {
            let base = u
                .child_in(NS_SSC, "BaseUnit")
                .ok_or_else(|| src.err(u.pos, "<ssc:Unit> has no <ssc:BaseUnit>"))?;
            let mut exponents = [0i32; 8];
            for (slot, key) in exponents.iter_mut().zip(BASE_UNITS) {
                if let Some(t) = base.attr(key) {
                    *slot = t.trim().parse().map_err(|_| {
                        src.err(base.pos, format!("{key}=\"{t}\" is not an integer"))
                    })?;
                }
            }
            units.push(UnitDef {
                name: src.required(u, "name")?.to_owned(),
                exponents,
                factor: src.double(base, "factor")?.unwrap_or(1.0),
                offset: src.double(base, "offset")?.unwrap_or(0.0),
            });
        }
    }
    Ok(units)
}

/// Start and stop time of `<ssd:DefaultExperiment>`, and its harness annotation.
fn parse_default_experiment(
    root: &Element,
    src: &Source<'_>,
) -> Result<(Option<f64>, Option<f64>, Option<HarnessExperiment>)> {
    let (mut start_time, mut stop_time, mut harness) = (None, None, None);
    if let Some(de) = root.child_in(NS_SSD, "DefaultExperiment") {
        start_time = src.double(de, "startTime")?;
        stop_time = src.double(de, "stopTime")?;
        if let Some(list) = de.child_in(NS_SSD, "Annotations") {
            for a in list.children_in(NS_SSC, "Annotation") {
                if a.attr("type") == Some(ANNOTATION_TYPE) {
                    harness = Some(parse_harness_annotation(a, src)?);
                }
            }
        }
    }
    Ok((start_time, stop_time, harness))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::master::Ordering;
    use crate::ssp::model::*;
    use crate::ssp::write_ssd;

    fn sample() -> SsdDef {
        SsdDef {
            name: "loop".into(),
            system_name: "loop".into(),
            description: Some("a & b <c>".into()),
            components: vec![
                ComponentDef {
                    name: "plant".into(),
                    source: "resources/PiezoBeam.fmu".into(),
                    connectors: vec![
                        ConnectorDef {
                            name: "u".into(),
                            kind: Kind::Input,
                            ty: Some(ConnectorType::Real {
                                unit: Some("V".into()),
                            }),
                            pos: 0,
                        },
                        ConnectorDef {
                            name: "ym".into(),
                            kind: Kind::Output,
                            ty: Some(ConnectorType::Real { unit: None }),
                            pos: 0,
                        },
                    ],
                    parameters: vec![
                        ParameterDef {
                            name: "k".into(),
                            value: ParamValue::Real(0.1 + 0.2),
                            pos: 0,
                        },
                        ParameterDef {
                            name: "fault_mode".into(),
                            value: ParamValue::Enumeration("ramp".into()),
                            pos: 0,
                        },
                        ParameterDef {
                            name: "noise_seed".into(),
                            value: ParamValue::Integer(-7),
                            pos: 0,
                        },
                        ParameterDef {
                            name: "big".into(),
                            value: ParamValue::Real(f64::INFINITY),
                            pos: 0,
                        },
                    ],
                    pos: 0,
                },
                ComponentDef {
                    name: "controller".into(),
                    source: "resources/SchedulingQFT.fmu".into(),
                    connectors: vec![ConnectorDef {
                        name: "ym".into(),
                        kind: Kind::Input,
                        ty: None,
                        pos: 0,
                    }],
                    parameters: vec![ParameterDef {
                        name: "integrator".into(),
                        value: ParamValue::Boolean(false),
                        pos: 0,
                    }],
                    pos: 0,
                },
            ],
            connections: vec![ConnectionDef {
                start: ("plant".into(), "ym".into()),
                end: ("controller".into(), "ym".into()),
                pos: 0,
            }],
            system_parameters: vec![ParameterDef {
                name: "plant.w1".into(),
                value: ParamValue::Real(31.5),
                pos: 0,
            }],
            units: vec![UnitDef {
                name: "V".into(),
                exponents: [1, 2, -3, -1, 0, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
            }],
            start_time: Some(0.0),
            stop_time: Some(10.0),
            harness: Some(HarnessExperiment {
                step: Some(1e-4),
                ordering: Some(Ordering::Jacobi),
                output_interval: Some(1e-3),
                tolerance: None,
                variable_step: true,
                step_schedule: vec![(5.0, 1e-5)],
                record: vec!["plant.ym".into()],
            }),
        }
    }

    fn strip_positions(mut s: SsdDef) -> SsdDef {
        for c in &mut s.components {
            c.pos = 0;
            c.connectors.iter_mut().for_each(|k| k.pos = 0);
            c.parameters.iter_mut().for_each(|p| p.pos = 0);
        }
        s.connections.iter_mut().for_each(|c| c.pos = 0);
        s.system_parameters.iter_mut().for_each(|p| p.pos = 0);
        s
    }

    fn no_files(name: &str) -> Result<String> {
        Err(Error::config("test", format!("no file {name}")))
    }

    #[test]
    fn written_ssd_reads_back_the_same() {
        let ssd = sample();
        let xml = write_ssd(&ssd);
        let back = parse_ssd("t.ssp", &xml, &mut no_files).unwrap();
        assert_eq!(strip_positions(back), ssd);
        assert!(xml.contains("description=\"a &amp; b &lt;c&gt;\""));
        assert!(xml.contains("<ssv:Real value=\"0.30000000000000004\"/>"));
        assert!(xml.contains("<ssv:Real value=\"INF\"/>"));
    }

    fn error_of(xml: &str) -> String {
        parse_ssd("t.ssp (SystemStructure.ssd)", xml, &mut no_files)
            .unwrap_err()
            .to_string()
    }

    const HEAD: &str = r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="n">"#;

    /// The annotation's attributes are the listed ones; a misspelt one is refused.
    #[test]
    fn unknown_annotation_attributes_are_refused() {
        let xml = write_ssd(&sample());
        for (good, bad) in [
            (" outputInterval=", " outputinterval="),
            ("<h:StepChange from=", "<h:StepChange at="),
        ] {
            assert!(xml.contains(good), "{good}");
            let e = error_of(&xml.replacen(good, bad, 1));
            let attr = bad.trim_matches(|c: char| c == ' ' || c == '=');
            let attr = attr.rsplit(' ').next().unwrap_or(attr);
            assert!(
                e.contains(&format!("unknown attribute {attr} of <h:")),
                "{e}"
            );
        }
    }

    #[test]
    fn unsupported_features_are_named_with_their_position() {
        let nested = format!(
            "{HEAD}\n<ssd:System name=\"s\"><ssd:Elements>\n  <ssd:System name=\"inner\"/></ssd:Elements></ssd:System></ssd:SystemStructureDescription>"
        );
        let e = error_of(&nested);
        assert!(
            e.contains("line 3, column 3") && e.contains("ssd:System") && e.contains("nested"),
            "{e}"
        );

        let transform = format!(
            "{HEAD}<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"a\" source=\"a.fmu\"/></ssd:Elements>\
             <ssd:Connections><ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"a\" endConnector=\"u\">\
             <ssc:LinearTransformation factor=\"2\"/></ssd:Connection></ssd:Connections></ssd:System></ssd:SystemStructureDescription>"
        );
        assert!(error_of(&transform).contains("LinearTransformation"));

        let outside = format!(
            "{HEAD}<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"a\" source=\"a.fmu\"/></ssd:Elements>\
             <ssd:Connections><ssd:Connection startConnector=\"x\" endElement=\"a\" endConnector=\"u\"/></ssd:Connections></ssd:System></ssd:SystemStructureDescription>"
        );
        assert!(error_of(&outside).contains("system's own connector 'x'"));

        let me = format!(
            "{HEAD}<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"a\" source=\"a.fmu\" implementation=\"ModelExchange\"/></ssd:Elements></ssd:System></ssd:SystemStructureDescription>"
        );
        assert!(error_of(&me).contains("Model Exchange"));
    }

    #[test]
    fn bad_values_and_documents_are_refused() {
        let bad_real = format!(
            "{HEAD}<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"a\" source=\"a.fmu\"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>\
             <ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters><ssv:Parameter name=\"k\"><ssv:Real value=\"half\"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>\
             </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System></ssd:SystemStructureDescription>"
        );
        let e = error_of(&bad_real);
        assert!(
            e.contains("parameter 'k'") && e.contains("\"half\" is not a number"),
            "{e}"
        );

        let e = error_of("<fmiModelDescription fmiVersion=\"2.0\"/>");
        assert!(e.contains("not <ssd:SystemStructureDescription>"), "{e}");
        let e = error_of(&format!("{HEAD}<ssd:System name=\"s\">"));
        assert!(e.contains("not closed"), "{e}");
        let e = error_of(
            &format!("{HEAD}</ssd:SystemStructureDescription>")
                .replace("version=\"1.0\"", "version=\"2.0\""),
        );
        assert!(e.contains("version 2.0"), "{e}");
        let e = error_of(&format!(
            "{HEAD}</ssd:SystemStructureDescription>\n<extra/>"
        ));
        assert!(
            e.contains("line 2, column 1") && e.contains("after the end of the root element"),
            "{e}"
        );
        let e = error_of(&format!(
            "{HEAD}\n<ssd:System name=\"s\" q:x=\"1\"/></ssd:SystemStructureDescription>"
        ));
        assert!(
            e.contains("line 2, column 22") && e.contains("prefix 'q' is not declared"),
            "{e}"
        );
    }

    #[test]
    fn parameter_sets_in_files_and_prefixes() {
        let xml = format!(
            "{HEAD}<ssd:System name=\"s\"><ssd:Elements><ssd:Component name=\"a\" source=\"a.fmu\"><ssd:ParameterBindings>\
             <ssd:ParameterBinding source=\"resources/a.ssv\" prefix=\"a.\"/></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System></ssd:SystemStructureDescription>"
        );
        let ssv = r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
            <ssv:Parameters><ssv:Parameter name="a.k"><ssv:Real value="0.25"/></ssv:Parameter>
            <ssv:Parameter name="a.on"><ssv:Boolean value="1"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#;
        let mut read = |name: &str| -> Result<String> {
            assert_eq!(name, "resources/a.ssv");
            Ok(ssv.to_owned())
        };
        let ssd = parse_ssd("t", &xml, &mut read).unwrap();
        let p = &ssd.components[0].parameters;
        assert_eq!(p[0].name, "k");
        assert_eq!(p[0].value, ParamValue::Real(0.25));
        assert_eq!(p[1].value, ParamValue::Boolean(true));

        let unprefixed = ssv.replace("a.on", "on");
        let mut read = |_: &str| -> Result<String> { Ok(unprefixed.clone()) };
        let e = parse_ssd("t", &xml, &mut read).unwrap_err().to_string();
        assert!(
            e.contains("'on' does not start with the binding's prefix 'a.'"),
            "{e}"
        );
    }
}
