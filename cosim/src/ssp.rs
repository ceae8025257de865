//! SSP 1.0 (System Structure and Parameterization): a system as a `.ssp` archive that
//! other tools read, and back.
//!
//! [`export_ssp`] writes a [`Scenario`] (one run) as
//! - `SystemStructure.ssd`: one system whose components are the instances, in
//!   stepping order, with the connectors the system uses (connected or recorded),
//!   their start values as inline parameter sets, the connections, and the default
//!   experiment;
//! - `resources/<model>.fmu`: each FMU once.
//!
//! SSP 1.0 has no place for a communication step or a master algorithm, so they ride
//! in an annotation of the default experiment (type [`ANNOTATION_TYPE`]), with the
//! recorded variables:
//!
//! ```xml
//! <ssc:Annotation type="org.fault-tolerant-vibration-control.harness">
//!   <h:Experiment xmlns:h="urn:fault-tolerant-vibration-control:harness:1"
//!                 stepSize="0.0001" ordering="gauss-seidel" outputInterval="0.001">
//!     <h:StepChange from="5.0" stepSize="1e-5"/>
//!     <h:Record variable="plant.y"/>
//!   </h:Experiment>
//! </ssc:Annotation>
//! ```
//!
//! [`load_ssp`] reads such a file, or any SSP 1.0 file within what the master can run:
//! one system of FMU components (`.fmu` archives inside the package), connections
//! between component connectors without transformations, parameter sets inline or as
//! `.ssv` files in the package (no parameter mappings). Without the annotation the
//! step is the first FMU's default step (else 1e-4 s), the ordering Gauss-Seidel in
//! element order, and every output connector is recorded. Where SSP would silently
//! ignore a parameter naming no variable, this reader refuses it, as the scenario
//! reader does.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::name::ResolveResult;
use quick_xml::{NsReader, XmlVersion};

use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::fmi::{BaseType, Causality, Fmu, InstanceOptions, VarInfo, WireType};
use crate::master::{split_name, InstanceSpec, Ordering, SystemSpec, Value};
use crate::scenario::{line_column, Scenario};

/// Namespaces of SSP 1.0.
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Type of the annotation carrying the step, master and recorded variables.
pub const ANNOTATION_TYPE: &str = "org.fault-tolerant-vibration-control.harness";
/// Namespace of that annotation's content.
pub const NS_HARNESS: &str = "urn:fault-tolerant-vibration-control:harness:1";
/// The SSD inside every package.
pub const SSD_FILE: &str = "SystemStructure.ssd";
const FMU_MIME: &str = "application/x-fmu-sharedlibrary";
const PARAMETER_SET_MIME: &str = "application/x-ssp-parameter-set";

// ---------------------------------------------------------------------------
// The description, independent of FMUs

/// A parameter value as SSP types it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
    /// The item's name.
    Enumeration(String),
}

impl ParamValue {
    fn into_value(self) -> Value {
        match self {
            ParamValue::Real(x) => Value::Real(x),
            ParamValue::Integer(i) => Value::Integer(i),
            ParamValue::Boolean(b) => Value::Boolean(b),
            ParamValue::String(s) | ParamValue::Enumeration(s) => Value::String(s),
        }
    }
}

/// Connector kinds the master uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Input,
    Output,
    Parameter,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Parameter => "parameter",
        }
    }
}

/// The type element of a connector (`None`: taken from the FMU).
#[derive(Clone, Debug, PartialEq)]
pub enum ConnectorType {
    Real { unit: Option<String> },
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConnectorDef {
    pub name: String,
    pub kind: Kind,
    pub ty: Option<ConnectorType>,
    /// Byte offset of the element in the SSD (0 when written).
    pub pos: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParameterDef {
    pub name: String,
    pub value: ParamValue,
    pub pos: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ComponentDef {
    pub name: String,
    /// Path of the `.fmu` inside the package.
    pub source: String,
    pub connectors: Vec<ConnectorDef>,
    pub parameters: Vec<ParameterDef>,
    pub pos: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConnectionDef {
    pub start: (String, String),
    pub end: (String, String),
    pub pos: usize,
}

/// A unit and its SI base-unit exponents (kg, m, s, A, K, mol, cd, rad), factor, offset.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitDef {
    pub name: String,
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

/// What the harness annotation says about the experiment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HarnessExperiment {
    pub step: Option<f64>,
    pub ordering: Option<Ordering>,
    pub output_interval: Option<f64>,
    pub tolerance: Option<f64>,
    pub variable_step: bool,
    pub step_schedule: Vec<(f64, f64)>,
    pub record: Vec<String>,
}

/// The one system of an SSD.
#[derive(Clone, Debug, PartialEq)]
pub struct SsdDef {
    pub name: String,
    pub system_name: String,
    pub description: Option<String>,
    pub components: Vec<ComponentDef>,
    pub connections: Vec<ConnectionDef>,
    /// Parameters bound at the system level, named `component.variable`; they take
    /// precedence over the components' own bindings.
    pub system_parameters: Vec<ParameterDef>,
    pub units: Vec<UnitDef>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub harness: Option<HarnessExperiment>,
}

/// An xs:double as text: shortest round-trip form, `INF`, `-INF`, `NaN`.
fn xs_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_owned()
    } else if x == f64::INFINITY {
        "INF".to_owned()
    } else if x == f64::NEG_INFINITY {
        "-INF".to_owned()
    } else {
        format!("{x:?}")
    }
}

fn parse_xs_double(text: &str) -> Option<f64> {
    let t = text.trim();
    match t {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ if t.chars().all(|c| c.is_ascii_digit() || "+-.eE".contains(c)) => t.parse().ok(),
        _ => None,
    }
}

fn esc(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
}

fn ordering_name(o: Ordering) -> &'static str {
    match o {
        Ordering::GaussSeidel => "gauss-seidel",
        Ordering::Jacobi => "jacobi",
    }
}

fn write_parameters(out: &mut String, indent: &str, set_name: &str, params: &[ParameterDef]) {
    let _ = writeln!(out, "{indent}<ssd:ParameterBindings>");
    let _ = writeln!(out, "{indent}  <ssd:ParameterBinding>");
    let _ = writeln!(out, "{indent}    <ssd:ParameterValues>");
    let _ = writeln!(
        out,
        "{indent}      <ssv:ParameterSet version=\"1.0\" name=\"{}\">",
        esc(set_name)
    );
    let _ = writeln!(out, "{indent}        <ssv:Parameters>");
    for p in params {
        let value = match &p.value {
            ParamValue::Real(x) => format!("<ssv:Real value=\"{}\"/>", xs_double(*x)),
            ParamValue::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
            ParamValue::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
            ParamValue::String(s) => format!("<ssv:String value=\"{}\"/>", esc(s)),
            ParamValue::Enumeration(s) => format!("<ssv:Enumeration value=\"{}\"/>", esc(s)),
        };
        let _ = writeln!(
            out,
            "{indent}          <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>",
            esc(&p.name)
        );
    }
    let _ = writeln!(out, "{indent}        </ssv:Parameters>");
    let _ = writeln!(out, "{indent}      </ssv:ParameterSet>");
    let _ = writeln!(out, "{indent}    </ssd:ParameterValues>");
    let _ = writeln!(out, "{indent}  </ssd:ParameterBinding>");
    let _ = writeln!(out, "{indent}</ssd:ParameterBindings>");
}

/// The SSD's XML.
pub fn write_ssd(ssd: &SsdDef) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        out,
        "<ssd:SystemStructureDescription xmlns:ssc=\"{NS_SSC}\" xmlns:ssd=\"{NS_SSD}\" xmlns:ssv=\"{NS_SSV}\" \
         version=\"1.0\" name=\"{}\" generationTool=\"harness {}\">",
        esc(&ssd.name),
        env!("CARGO_PKG_VERSION")
    );
    let description = ssd
        .description
        .as_ref()
        .map(|d| format!(" description=\"{}\"", esc(d)))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "  <ssd:System name=\"{}\"{description}>",
        esc(&ssd.system_name)
    );
    if !ssd.system_parameters.is_empty() {
        write_parameters(&mut out, "    ", &ssd.system_name, &ssd.system_parameters);
    }
    let _ = writeln!(out, "    <ssd:Elements>");
    for c in &ssd.components {
        let _ = writeln!(
            out,
            "      <ssd:Component name=\"{}\" type=\"{FMU_MIME}\" source=\"{}\" implementation=\"CoSimulation\">",
            esc(&c.name),
            esc(&c.source)
        );
        if !c.connectors.is_empty() {
            let _ = writeln!(out, "        <ssd:Connectors>");
            for k in &c.connectors {
                let ty = match &k.ty {
                    None => String::new(),
                    Some(ConnectorType::Real { unit: Some(u) }) => {
                        format!("<ssc:Real unit=\"{}\"/>", esc(u))
                    }
                    Some(ConnectorType::Real { unit: None }) => "<ssc:Real/>".to_owned(),
                    Some(ConnectorType::Integer) => "<ssc:Integer/>".to_owned(),
                    Some(ConnectorType::Boolean) => "<ssc:Boolean/>".to_owned(),
                    Some(ConnectorType::String) => "<ssc:String/>".to_owned(),
                };
                if ty.is_empty() {
                    let _ = writeln!(
                        out,
                        "          <ssd:Connector name=\"{}\" kind=\"{}\"/>",
                        esc(&k.name),
                        k.kind.name()
                    );
                } else {
                    let _ = writeln!(
                        out,
                        "          <ssd:Connector name=\"{}\" kind=\"{}\">{ty}</ssd:Connector>",
                        esc(&k.name),
                        k.kind.name()
                    );
                }
            }
            let _ = writeln!(out, "        </ssd:Connectors>");
        }
        if !c.parameters.is_empty() {
            write_parameters(&mut out, "        ", &c.name, &c.parameters);
        }
        let _ = writeln!(out, "      </ssd:Component>");
    }
    let _ = writeln!(out, "    </ssd:Elements>");
    if !ssd.connections.is_empty() {
        let _ = writeln!(out, "    <ssd:Connections>");
        for c in &ssd.connections {
            let _ = writeln!(
                out,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
                esc(&c.start.0),
                esc(&c.start.1),
                esc(&c.end.0),
                esc(&c.end.1)
            );
        }
        let _ = writeln!(out, "    </ssd:Connections>");
    }
    let _ = writeln!(out, "  </ssd:System>");
    if !ssd.units.is_empty() {
        let _ = writeln!(out, "  <ssd:Units>");
        for u in &ssd.units {
            let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
            let mut attrs = String::new();
            for (n, e) in names.iter().zip(u.exponents) {
                if e != 0 {
                    let _ = write!(attrs, " {n}=\"{e}\"");
                }
            }
            if u.factor != 1.0 {
                let _ = write!(attrs, " factor=\"{}\"", xs_double(u.factor));
            }
            if u.offset != 0.0 {
                let _ = write!(attrs, " offset=\"{}\"", xs_double(u.offset));
            }
            let _ = writeln!(
                out,
                "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
                esc(&u.name)
            );
        }
        let _ = writeln!(out, "  </ssd:Units>");
    }
    if ssd.start_time.is_some() || ssd.stop_time.is_some() || ssd.harness.is_some() {
        let mut attrs = String::new();
        if let Some(t) = ssd.start_time {
            let _ = write!(attrs, " startTime=\"{}\"", xs_double(t));
        }
        if let Some(t) = ssd.stop_time {
            let _ = write!(attrs, " stopTime=\"{}\"", xs_double(t));
        }
        match &ssd.harness {
            None => {
                let _ = writeln!(out, "  <ssd:DefaultExperiment{attrs}/>");
            }
            Some(h) => {
                let _ = writeln!(out, "  <ssd:DefaultExperiment{attrs}>");
                let _ = writeln!(out, "    <ssd:Annotations>");
                let _ = writeln!(out, "      <ssc:Annotation type=\"{ANNOTATION_TYPE}\">");
                let mut a = String::new();
                if let Some(s) = h.step {
                    let _ = write!(a, " stepSize=\"{}\"", xs_double(s));
                }
                if let Some(o) = h.ordering {
                    let _ = write!(a, " ordering=\"{}\"", ordering_name(o));
                }
                if let Some(i) = h.output_interval {
                    let _ = write!(a, " outputInterval=\"{}\"", xs_double(i));
                }
                if let Some(t) = h.tolerance {
                    let _ = write!(a, " tolerance=\"{}\"", xs_double(t));
                }
                if h.variable_step {
                    let _ = write!(a, " variableStep=\"true\"");
                }
                let _ = writeln!(out, "        <h:Experiment xmlns:h=\"{NS_HARNESS}\"{a}>");
                for (from, step) in &h.step_schedule {
                    let _ = writeln!(
                        out,
                        "          <h:StepChange from=\"{}\" stepSize=\"{}\"/>",
                        xs_double(*from),
                        xs_double(*step)
                    );
                }
                for r in &h.record {
                    let _ = writeln!(out, "          <h:Record variable=\"{}\"/>", esc(r));
                }
                let _ = writeln!(out, "        </h:Experiment>");
                let _ = writeln!(out, "      </ssc:Annotation>");
                let _ = writeln!(out, "    </ssd:Annotations>");
                let _ = writeln!(out, "  </ssd:DefaultExperiment>");
            }
        }
    }
    let _ = writeln!(out, "</ssd:SystemStructureDescription>");
    out
}

// ---------------------------------------------------------------------------
// Reading XML into a small tree with namespaces and positions

#[derive(Clone, Debug)]
struct Node {
    ns: Option<String>,
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
    pos: usize,
}

impl Node {
    fn is(&self, ns: &str, name: &str) -> bool {
        self.ns.as_deref() == Some(ns) && self.name == name
    }

    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn children<'a>(&'a self, ns: &'a str, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.is(ns, name))
    }

    fn child(&self, ns: &str, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.is(ns, name))
    }

    fn prefixed(&self) -> String {
        let prefix = match self.ns.as_deref() {
            Some(NS_SSD) => "ssd:",
            Some(NS_SSC) => "ssc:",
            Some(NS_SSV) => "ssv:",
            _ => "",
        };
        format!("{prefix}{}", self.name)
    }
}

/// Where a text came from, for messages with line and column.
struct Source<'a> {
    label: String,
    text: &'a str,
}

impl Source<'_> {
    fn err(&self, pos: usize, message: impl Into<String>) -> Error {
        let (line, column) = line_column(self.text, pos);
        Error::Scenario {
            path: PathBuf::from(&self.label),
            line,
            column,
            message: message.into(),
        }
    }

    fn required<'n>(&self, node: &'n Node, key: &str) -> Result<&'n str> {
        node.attr(key).ok_or_else(|| {
            self.err(
                node.pos,
                format!("<{}> has no {key} attribute", node.prefixed()),
            )
        })
    }

    fn double(&self, node: &Node, key: &str) -> Result<Option<f64>> {
        match node.attr(key) {
            None => Ok(None),
            Some(text) => parse_xs_double(text).map(Some).ok_or_else(|| {
                self.err(
                    node.pos,
                    format!("<{}> {key}=\"{text}\" is not a number", node.prefixed()),
                )
            }),
        }
    }
}

/// The namespace URI of a resolved name; an undeclared prefix is the error.
fn namespace(ns: ResolveResult<'_>) -> std::result::Result<Option<String>, String> {
    match ns {
        ResolveResult::Bound(n) => Ok(Some(n.as_ref().to_owned())),
        ResolveResult::Unbound => Ok(None),
        ResolveResult::Unknown(prefix) => Err(prefix),
    }
}

fn node_from(
    reader: &NsReader<&[u8]>,
    ns: Option<String>,
    start: &BytesStart<'_>,
    pos: usize,
    src: &Source<'_>,
) -> Result<Node> {
    let name = start.local_name().as_ref().to_owned();
    let mut attrs = Vec::new();
    for attr in start.attributes() {
        let attr = attr.map_err(|e| src.err(pos, format!("in <{name}>: {e}")))?;
        let (_, local) = reader.resolver().resolve_attribute(attr.key);
        let key = local.as_ref().to_owned();
        if attr.key.as_ref().starts_with("xmlns") {
            continue;
        }
        let value = attr
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| src.err(pos, format!("attribute {key} of <{name}>: {e}")))?;
        attrs.push((key, value.into_owned()));
    }
    Ok(Node {
        ns,
        name,
        attrs,
        children: Vec::new(),
        pos,
    })
}

fn parse_tree(src: &Source<'_>) -> Result<Node> {
    let mut reader = NsReader::from_str(src.text);
    let mut stack: Vec<Node> = Vec::new();
    loop {
        let pos = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let (ns, event) = match reader.read_resolved_event() {
            Ok((ns, event)) => (
                namespace(ns)
                    .map_err(|p| src.err(pos, format!("namespace prefix '{p}' is not declared")))?,
                event,
            ),
            Err(e) => {
                let at = usize::try_from(reader.error_position()).unwrap_or(pos);
                return Err(src.err(at, format!("not well-formed XML: {e}")));
            }
        };
        match event {
            Event::Start(start) => {
                let node = node_from(&reader, ns, &start, pos, src)?;
                stack.push(node);
            }
            Event::Empty(start) => {
                let node = node_from(&reader, ns, &start, pos, src)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => return Ok(node),
                }
            }
            Event::End(_) => {
                if let Some(node) = stack.pop() {
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(node),
                        None => return Ok(node),
                    }
                }
            }
            Event::Eof => {
                return Err(src.err(
                    src.text.len(),
                    "no root element, or the root element is not closed",
                ))
            }
            _ => {}
        }
    }
}

// ---------------------------------------------------------------------------
// Reading an SSD

fn parse_parameter_set(set: &Node, src: &Source<'_>, prefix: &str) -> Result<Vec<ParameterDef>> {
    if !set.is(NS_SSV, "ParameterSet") {
        return Err(src.err(
            set.pos,
            format!("expected <ssv:ParameterSet>, found <{}>", set.prefixed()),
        ));
    }
    let mut out = Vec::new();
    let Some(params) = set.child(NS_SSV, "Parameters") else {
        return Ok(out);
    };
    for p in params.children(NS_SSV, "Parameter") {
        let full = src.required(p, "name")?;
        let Some(name) = full.strip_prefix(prefix) else {
            return Err(src.err(
                p.pos,
                format!("parameter '{full}' does not start with the binding's prefix '{prefix}'"),
            ));
        };
        let Some(v) = p.children.iter().find(|c| c.ns.as_deref() == Some(NS_SSV)) else {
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
            "Real" => ParamValue::Real(parse_xs_double(text).ok_or_else(|| bad("a number"))?),
            "Integer" => {
                ParamValue::Integer(text.trim().parse().map_err(|_| bad("a 32-bit integer"))?)
            }
            "Boolean" => ParamValue::Boolean(match text.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("a Boolean (true, false, 1 or 0)")),
            }),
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
    element: &Node,
    src: &Source<'_>,
    read: &mut dyn FnMut(&str) -> Result<String>,
) -> Result<Vec<ParameterDef>> {
    let mut out = Vec::new();
    let Some(bindings) = element.child(NS_SSD, "ParameterBindings") else {
        return Ok(out);
    };
    for b in bindings.children(NS_SSD, "ParameterBinding") {
        if let Some(t) = b.attr("type") {
            if t != PARAMETER_SET_MIME {
                return Err(src.err(b.pos, format!("parameter binding of type '{t}' is not supported (only {PARAMETER_SET_MIME})")));
            }
        }
        if b.child(NS_SSD, "ParameterMapping").is_some() {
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
                let root = parse_tree(&inner)?;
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
                if let Some(values) = b.child(NS_SSD, "ParameterValues") {
                    for set in &values.children {
                        out.extend(parse_parameter_set(set, src, prefix)?);
                    }
                }
            }
        }
    }
    Ok(out)
}

fn parse_connectors(element: &Node, src: &Source<'_>) -> Result<Vec<ConnectorDef>> {
    let mut out = Vec::new();
    let Some(list) = element.child(NS_SSD, "Connectors") else {
        return Ok(out);
    };
    for c in list.children(NS_SSD, "Connector") {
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
            .find(|t| t.ns.as_deref() == Some(NS_SSC))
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

fn parse_harness_annotation(node: &Node, src: &Source<'_>) -> Result<HarnessExperiment> {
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
    let ordering = match e.attr("ordering") {
        None => None,
        Some(o) => Some(o.parse::<Ordering>().map_err(|m| src.err(e.pos, m))?),
    };
    let variable_step = match e.attr("variableStep") {
        None | Some("false") | Some("0") => false,
        Some("true") | Some("1") => true,
        Some(other) => {
            return Err(src.err(e.pos, format!("variableStep=\"{other}\" is not a Boolean")))
        }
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
    let root = parse_tree(&src)?;
    if !root.is(NS_SSD, "SystemStructureDescription") {
        return Err(src.err(
            root.pos,
            format!(
                "the root element is <{}>{}, not <ssd:SystemStructureDescription> of namespace {NS_SSD}",
                root.name,
                root.ns.as_ref().map(|n| format!(" of namespace {n}")).unwrap_or_default()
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
    let mut systems = root.children(NS_SSD, "System");
    let system = systems
        .next()
        .ok_or_else(|| src.err(root.pos, "the SSD has no <ssd:System>"))?;
    let system_name = src.required(system, "name")?.to_owned();
    if !parse_connectors(system, &src)?.is_empty() {
        return Err(src.err(system.pos, "connectors on the system itself are not supported: connect the components to each other"));
    }
    let system_parameters = parse_bindings(system, &src, read)?;

    let mut components = Vec::new();
    if let Some(elements) = system.child(NS_SSD, "Elements") {
        for e in &elements.children {
            if !e.is(NS_SSD, "Component") {
                return Err(src.err(
                    e.pos,
                    format!("<{}> is not supported: the system may hold FMU components only (no nested systems or signal dictionaries)", e.prefixed()),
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
                parameters: parse_bindings(e, &src, read)?,
                connectors: parse_connectors(e, &src)?,
                name: cname,
                source,
                pos: e.pos,
            });
        }
    }
    if components.is_empty() {
        return Err(src.err(system.pos, "the system has no components"));
    }
    let mut connections = Vec::new();
    if let Some(list) = system.child(NS_SSD, "Connections") {
        for c in list.children(NS_SSD, "Connection") {
            let end_of = |e: &str, k: &str| -> Result<(String, String)> {
                let connector = src.required(c, k)?.to_owned();
                let element = c.attr(e).ok_or_else(|| {
                    src.err(c.pos, format!("connection to the system's own connector '{connector}' is not supported: give {e}"))
                })?;
                Ok((element.to_owned(), connector))
            };
            if let Some(t) = c.children.iter().find(|t| t.ns.as_deref() == Some(NS_SSC)) {
                return Err(src.err(t.pos, format!("connection transformation <ssc:{}> is not supported: the harness passes values unchanged", t.name)));
            }
            connections.push(ConnectionDef {
                start: end_of("startElement", "startConnector")?,
                end: end_of("endElement", "endConnector")?,
                pos: c.pos,
            });
        }
    }
    let mut units = Vec::new();
    if let Some(list) = root.child(NS_SSD, "Units") {
        for u in list.children(NS_SSC, "Unit") {
            let base = u
                .child(NS_SSC, "BaseUnit")
                .ok_or_else(|| src.err(u.pos, "<ssc:Unit> has no <ssc:BaseUnit>"))?;
            let mut exponents = [0i32; 8];
            for (slot, key) in exponents
                .iter_mut()
                .zip(["kg", "m", "s", "A", "K", "mol", "cd", "rad"])
            {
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
    let (mut start_time, mut stop_time, mut harness) = (None, None, None);
    if let Some(de) = root.child(NS_SSD, "DefaultExperiment") {
        start_time = src.double(de, "startTime")?;
        stop_time = src.double(de, "stopTime")?;
        if let Some(list) = de.child(NS_SSD, "Annotations") {
            for a in list.children(NS_SSC, "Annotation") {
                if a.attr("type") == Some(ANNOTATION_TYPE) {
                    harness = Some(parse_harness_annotation(a, &src)?);
                }
            }
        }
    }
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

// ---------------------------------------------------------------------------
// Export

/// What [`export_ssp`] wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SspSummary {
    pub path: PathBuf,
    /// `(instance, file in the package)`.
    pub components: Vec<(String, String)>,
    pub connections: usize,
    pub parameters: usize,
}

fn param_value(var: &VarInfo, value: &Value, what: &str) -> Result<ParamValue> {
    let value = value
        .clone()
        .coerce(var)
        .map_err(|m| Error::config(what, m))?;
    Ok(match (var.base, value) {
        (BaseType::Enumeration, Value::Integer(i)) => {
            let item = var.items.iter().find(|(_, v)| *v == i).ok_or_else(|| {
                Error::config(
                    what,
                    format!(
                        "{i} is not a value of enumeration '{}' (items: {})",
                        var.name,
                        items_text(var)
                    ),
                )
            })?;
            ParamValue::Enumeration(item.0.clone())
        }
        (_, Value::Real(x)) => ParamValue::Real(x),
        (_, Value::Integer(i)) => ParamValue::Integer(i),
        (_, Value::Boolean(b)) => ParamValue::Boolean(b),
        (_, Value::String(s)) => ParamValue::String(s),
    })
}

fn items_text(var: &VarInfo) -> String {
    var.items
        .iter()
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn connector_type(var: &VarInfo, with_unit: &dyn Fn(&str) -> bool) -> Option<ConnectorType> {
    match var.base {
        BaseType::Real => Some(ConnectorType::Real {
            unit: var.unit.clone().filter(|u| with_unit(u)),
        }),
        BaseType::Integer => Some(ConnectorType::Integer),
        BaseType::Boolean => Some(ConnectorType::Boolean),
        BaseType::String => Some(ConnectorType::String),
        BaseType::Enumeration => None,
    }
}

/// The unit definitions with base units an FMU declares.
fn fmu_units(fmu: &Fmu) -> Vec<UnitDef> {
    fmu.description()
        .raw
        .unit_definitions
        .iter()
        .filter_map(|u| {
            let b = u.base_unit.as_ref()?;
            Some(UnitDef {
                name: u.name.clone(),
                exponents: [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad],
                factor: b.factor,
                offset: b.offset,
            })
        })
        .collect()
}

/// The archive bytes of an FMU: the file it was opened from, else its unpacked
/// folder zipped.
fn fmu_bytes(fmu: &Fmu) -> Result<Vec<u8>> {
    if fmu.source().is_file() {
        return std::fs::read(fmu.source())
            .map_err(|e| Error::io(fmu.source(), "cannot read the FMU", e));
    }
    let source = fmu.root();
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let mut stack = vec![source.to_path_buf()];
    let mut files = Vec::new();
    while let Some(dir) = stack.pop() {
        let entries = std::fs::read_dir(&dir)
            .map_err(|e| Error::io(&dir, "cannot list the FMU folder", e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&dir, "cannot list the FMU folder", e))?;
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.push(path);
            }
        }
    }
    files.sort();
    for path in files {
        let rel = path.strip_prefix(source).map_err(|_| {
            Error::config(
                source.display().to_string(),
                "a file outside the FMU folder",
            )
        })?;
        let name = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/");
        let data = std::fs::read(&path)
            .map_err(|e| Error::io(&path, "cannot read a file of the FMU", e))?;
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(&data).map_err(zip::result::ZipError::from))
            .map_err(|e| {
                Error::config(source.display().to_string(), format!("zipping {name}: {e}"))
            })?;
    }
    let cursor = zip.finish().map_err(|e| {
        Error::config(
            source.display().to_string(),
            format!("zipping the FMU folder: {e}"),
        )
    })?;
    Ok(cursor.into_inner())
}

/// The SSD of `scenario` and the FMUs to pack, `(file in the package, FMU)`.
pub fn describe(scenario: &Scenario) -> Result<(SsdDef, Vec<(String, Fmu)>)> {
    let context = scenario.path.display().to_string();
    if !scenario.sweep.is_empty() {
        return Err(Error::config(
            &context,
            format!(
                "the scenario sweeps {} ({} runs); an SSP describes one system: remove the [sweep] or set the values as start values",
                scenario.sweep.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", "),
                scenario.run_count()
            ),
        ));
    }
    let spec = &scenario.spec;
    spec.validate()?;

    // One package file per FMU, named after the model.
    let mut files: Vec<(String, Fmu)> = Vec::new();
    let mut file_of: Vec<String> = Vec::new();
    for inst in &spec.instances {
        let existing = files
            .iter()
            .find(|(_, f)| f.source() == inst.fmu.source())
            .map(|(n, _)| n.clone());
        let name = match existing {
            Some(n) => n,
            None => {
                let stem = inst.fmu.model_identifier();
                let mut name = format!("resources/{stem}.fmu");
                let mut k = 2;
                while files.iter().any(|(n, _)| *n == name) {
                    name = format!("resources/{stem}-{k}.fmu");
                    k += 1;
                }
                files.push((name.clone(), inst.fmu.clone()));
                name
            }
        };
        file_of.push(name);
    }

    // Units with base units; one name must mean one unit across the FMUs.
    let mut units: Vec<UnitDef> = Vec::new();
    for (_, fmu) in &files {
        for u in fmu_units(fmu) {
            match units.iter().find(|x| x.name == u.name) {
                Some(x) if *x != u => {
                    return Err(Error::config(
                        &context,
                        format!(
                            "unit '{}' is defined differently by two FMUs (one is {})",
                            u.name,
                            fmu.label()
                        ),
                    ))
                }
                Some(_) => {}
                None => units.push(u),
            }
        }
    }
    let defined = |u: &str| units.iter().any(|x| x.name == u);

    let mut connections = Vec::new();
    for (from, to) in &spec.connections {
        let (fi, fv) = spec.resolve(from, "connection")?;
        let (ti, tv) = spec.resolve(to, "connection")?;
        if fv.unit != tv.unit {
            return Err(Error::config(
                &context,
                format!(
                    "connection {from} -> {to}: the output is in {} but the input in {}; the harness passes values unconverted, so a tool that converts units would run another loop: declare the same unit on both",
                    unit_text(&fv.unit),
                    unit_text(&tv.unit)
                ),
            ));
        }
        connections.push(ConnectionDef {
            start: (spec.instances[fi].name.clone(), fv.name.clone()),
            end: (spec.instances[ti].name.clone(), tv.name.clone()),
            pos: 0,
        });
    }

    let mut components = Vec::new();
    for (inst, source) in spec.instances.iter().zip(&file_of) {
        // Connectors: the variables the system uses (connected or recorded), in
        // the FMU's order. A tool that sets every input connector each step (fmpy
        // does) then leaves the other inputs at their start values.
        let used = |v: &VarInfo| {
            let q = format!("{}.{}", inst.name, v.name);
            spec.connections.iter().any(|(a, b)| *a == q || *b == q) || scenario.record.contains(&q)
        };
        let connectors = inst
            .fmu
            .variables()
            .iter()
            .filter(|v| used(v))
            .filter_map(|v| {
                let kind = match v.causality {
                    Causality::Input => Kind::Input,
                    Causality::Output => Kind::Output,
                    _ => return None,
                };
                Some(ConnectorDef {
                    name: v.name.clone(),
                    kind,
                    ty: connector_type(v, &defined),
                    pos: 0,
                })
            })
            .collect();
        let mut parameters = Vec::new();
        for (name, value) in &inst.start_values {
            let what = format!("{context}: start value {}.{name}", inst.name);
            let var = inst.fmu.lookup(name, &what)?;
            parameters.push(ParameterDef {
                name: var.name.clone(),
                value: param_value(var, value, &what)?,
                pos: 0,
            });
        }
        components.push(ComponentDef {
            name: inst.name.clone(),
            source: source.clone(),
            connectors,
            parameters,
            pos: 0,
        });
    }

    let exp = &scenario.experiment;
    let name = scenario
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "system".to_owned());
    let ssd = SsdDef {
        name: name.clone(),
        system_name: name,
        description: scenario.description.clone(),
        components,
        connections,
        system_parameters: Vec::new(),
        units,
        start_time: Some(exp.start),
        stop_time: Some(exp.stop),
        harness: Some(HarnessExperiment {
            step: Some(exp.step),
            ordering: Some(spec.ordering),
            output_interval: exp.output_interval,
            tolerance: exp.tolerance,
            variable_step: exp.variable_step,
            step_schedule: exp.step_schedule.clone(),
            record: scenario.record.clone(),
        }),
    };
    Ok((ssd, files))
}

fn unit_text(u: &Option<String>) -> String {
    u.as_ref()
        .map_or_else(|| "no unit".to_owned(), |u| format!("'{u}'"))
}

/// Writes `scenario` (one run) to `output` as an SSP 1.0 package.
pub fn export_ssp(scenario: &Scenario, output: &Path) -> Result<SspSummary> {
    let (ssd, files) = describe(scenario)?;
    let xml = write_ssd(&ssd);
    if let Some(parent) = output.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::io(parent, "cannot create the output folder", e))?;
        }
    }
    let partial = output.with_extension("ssp.partial");
    let file = std::fs::File::create(&partial)
        .map_err(|e| Error::io(&partial, "cannot create the SSP", e))?;
    let zip_err = |e: zip::result::ZipError| Error::Output {
        path: output.to_path_buf(),
        message: format!("writing the SSP: {e}"),
    };
    let io_err = |e: std::io::Error| Error::io(output, "cannot write the SSP", e);
    let mut zip = zip::ZipWriter::new(file);
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file(SSD_FILE, deflated).map_err(zip_err)?;
    zip.write_all(xml.as_bytes()).map_err(io_err)?;
    for (name, fmu) in &files {
        let data = fmu_bytes(fmu)?;
        // an .fmu is already compressed
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file(name.as_str(), stored).map_err(zip_err)?;
        zip.write_all(&data).map_err(io_err)?;
    }
    zip.finish().map_err(zip_err)?;
    std::fs::rename(&partial, output)
        .map_err(|e| Error::io(output, "cannot move the SSP into place", e))?;
    Ok(SspSummary {
        path: output.to_path_buf(),
        components: ssd
            .components
            .iter()
            .map(|c| (c.name.clone(), c.source.clone()))
            .collect(),
        connections: ssd.connections.len(),
        parameters: ssd.components.iter().map(|c| c.parameters.len()).sum(),
    })
}

/// `harness run PATH`: an SSP package (by its extension) or a scenario file.
pub fn load_any(path: &Path, fmus: Option<&Path>) -> Result<Scenario> {
    if is_ssp(path) {
        load_ssp(path)
    } else {
        Scenario::load(path, fmus)
    }
}

// ---------------------------------------------------------------------------
// Load

/// Whether `path` names an SSP package (by its extension).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
}

fn read_entry(
    archive: &mut zip::ZipArchive<std::fs::File>,
    path: &Path,
    name: &str,
) -> Result<Vec<u8>> {
    let clean = name.trim_start_matches("./");
    if clean.contains("://") || clean.starts_with('/') || clean.split('/').any(|p| p == "..") {
        return Err(Error::config(
            path.display().to_string(),
            format!("'{name}' is not a relative path inside the package"),
        ));
    }
    let mut entry = archive.by_name(clean).map_err(|_| {
        Error::config(
            path.display().to_string(),
            format!("the package has no file '{clean}'"),
        )
    })?;
    let mut data = Vec::new();
    entry
        .read_to_end(&mut data)
        .map_err(|e| Error::io(path, "cannot read a file of the SSP", e))?;
    Ok(data)
}

fn utf8(path: &Path, name: &str, data: Vec<u8>) -> Result<String> {
    String::from_utf8(data)
        .map_err(|_| Error::config(path.display().to_string(), format!("{name} is not UTF-8")))
}

/// Reads an SSP package into a runnable scenario.
pub fn load_ssp(path: &Path) -> Result<Scenario> {
    let context = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "cannot open the SSP", e))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| Error::NotZip {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let ssd_bytes = read_entry(&mut archive, path, SSD_FILE).map_err(|_| {
        Error::config(
            &context,
            format!("not an SSP: no {SSD_FILE} at the root of the archive"),
        )
    })?;
    let text = utf8(path, SSD_FILE, ssd_bytes)?;
    let label = format!("{context} ({SSD_FILE})");
    let ssd = {
        let mut read = |name: &str| -> Result<String> {
            let data = read_entry(&mut archive, path, name)?;
            utf8(path, name, data)
        };
        parse_ssd(&label, &text, &mut read)?
    };
    let src = Source {
        label: label.clone(),
        text: &text,
    };

    // FMUs: each package file opened once.
    let temp = tempfile::Builder::new()
        .prefix("harness-ssp-")
        .tempdir()
        .map_err(|e| Error::io(path, "cannot create a folder to unpack the SSP into", e))?;
    let mut opened: HashMap<String, Fmu> = HashMap::new();
    let mut instances: Vec<InstanceSpec> = Vec::new();
    for c in &ssd.components {
        if instances.iter().any(|i| i.name == c.name) {
            return Err(src.err(c.pos, format!("component name '{}' is used twice", c.name)));
        }
        if c.name.contains('.') {
            return Err(src.err(c.pos, format!("component name '{}' contains a '.'", c.name)));
        }
        let fmu = match opened.get(&c.source) {
            Some(f) => f.clone(),
            None => {
                let data = read_entry(&mut archive, path, &c.source)
                    .map_err(|e| src.err(c.pos, format!("component '{}': {e}", c.name)))?;
                let file = temp.path().join(format!("{}.fmu", opened.len()));
                std::fs::write(&file, data)
                    .map_err(|e| Error::io(&file, "cannot unpack an FMU of the SSP", e))?;
                let fmu = Fmu::open(&file).map_err(|e| {
                    src.err(c.pos, format!("component '{}' ({}): {e}", c.name, c.source))
                })?;
                opened.insert(c.source.clone(), fmu.clone());
                fmu
            }
        };
        for k in &c.connectors {
            let var = fmu
                .lookup(&k.name, &format!("component '{}' connector", c.name))
                .map_err(|e| src.err(k.pos, e.to_string()))?;
            let expected = match var.causality {
                Causality::Input => Some(Kind::Input),
                Causality::Output => Some(Kind::Output),
                Causality::Parameter => Some(Kind::Parameter),
                _ => None,
            };
            if expected != Some(k.kind) {
                return Err(src.err(
                    k.pos,
                    format!(
                        "connector {}.{} is declared {} but the FMU's variable has causality {:?}",
                        c.name,
                        k.name,
                        k.kind.name(),
                        var.causality
                    ),
                ));
            }
            if let Some(ConnectorType::Real { unit: Some(u) }) = &k.ty {
                if var.unit.as_deref() != Some(u.as_str()) {
                    return Err(src.err(
                        k.pos,
                        format!(
                            "connector {}.{} is in '{u}' but the FMU's variable in {}",
                            c.name,
                            k.name,
                            unit_text(&var.unit)
                        ),
                    ));
                }
            }
        }
        let mut start_values: Vec<(String, Value)> = Vec::new();
        let system_level = ssd.system_parameters.iter().filter_map(|p| {
            let (inst, var) = split_name(&p.name)?;
            (inst == c.name).then(|| ParameterDef {
                name: var.to_owned(),
                ..p.clone()
            })
        });
        for p in c.parameters.iter().cloned().chain(system_level) {
            let what = format!("parameter {}.{}", c.name, p.name);
            let var = fmu
                .lookup(&p.name, &what)
                .map_err(|e| src.err(p.pos, e.to_string()))?;
            if var.variability == crate::fmi::Variability::Constant {
                return Err(src.err(
                    p.pos,
                    format!("{what}: the variable is a constant and cannot be set"),
                ));
            }
            let value = p
                .value
                .clone()
                .into_value()
                .coerce(var)
                .map_err(|m| src.err(p.pos, format!("{what}: {m}")))?;
            start_values.retain(|(n, _)| *n != var.name);
            start_values.push((var.name.clone(), value));
        }
        instances.push(InstanceSpec {
            name: c.name.clone(),
            fmu,
            start_values,
        });
    }
    for p in &ssd.system_parameters {
        let known = split_name(&p.name).is_some_and(|(i, _)| instances.iter().any(|x| x.name == i));
        if !known {
            return Err(src.err(p.pos, format!("system parameter '{}' does not name a component's variable (component.variable)", p.name)));
        }
    }

    let harness = ssd.harness.clone().unwrap_or_default();
    let mut spec = SystemSpec {
        context: context.clone(),
        instances,
        connections: Vec::new(),
        probes: Vec::new(),
        ordering: harness.ordering.unwrap_or_default(),
        options: InstanceOptions::default(),
    };
    for c in &ssd.connections {
        let a = format!("{}.{}", c.start.0, c.start.1);
        let b = format!("{}.{}", c.end.0, c.end.1);
        // start and end do not say which way data flows; the causalities do
        let (_, va) = spec
            .resolve(&a, "connection")
            .map_err(|e| src.err(c.pos, e.to_string()))?;
        let (from, to) = if va.causality == Causality::Output {
            (a, b)
        } else {
            (b, a)
        };
        let check = SystemSpec {
            connections: vec![(from.clone(), to.clone())],
            ..spec.clone()
        };
        check
            .validate()
            .map_err(|e| src.err(c.pos, e.to_string()))?;
        if spec.connections.iter().any(|(_, t)| *t == to) {
            return Err(src.err(c.pos, format!("input '{to}' is connected twice")));
        }
        spec.connections.push((from, to));
    }
    let record: Vec<String> = if harness.record.is_empty() {
        let mut all = Vec::new();
        for (inst, c) in spec.instances.iter().zip(&ssd.components) {
            for k in c.connectors.iter().filter(|k| k.kind == Kind::Output) {
                let wire = inst.fmu.variable(&k.name).map(|v| v.base.wire());
                if wire != Some(WireType::String) {
                    all.push(format!("{}.{}", c.name, k.name));
                }
            }
        }
        all
    } else {
        harness.record.clone()
    };
    spec.probes = record.clone();
    spec.validate()?;

    let first = spec.instances[0].fmu.description();
    let experiment = Experiment {
        start: ssd.start_time.or(first.default_start).unwrap_or(0.0),
        stop: ssd.stop_time.or(first.default_stop).unwrap_or(1.0),
        step: harness.step.or(first.default_step).unwrap_or(1e-4),
        step_schedule: harness.step_schedule.clone(),
        variable_step: harness.variable_step,
        output_interval: harness.output_interval,
        tolerance: harness.tolerance.or(first.default_tolerance),
    };
    let can_vary = spec
        .instances
        .iter()
        .all(|i| i.fmu.description().can_handle_variable_step);
    experiment.segments(can_vary, &context)?;
    drop(temp);
    Ok(Scenario {
        path: path.to_path_buf(),
        description: ssd.description.clone().or(Some(ssd.name.clone())),
        spec,
        experiment,
        record,
        output_file: None,
        sweep: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn xs_doubles_round_trip() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            0.1,
            1e-4,
            123456789.125,
            f64::MAX,
            f64::MIN_POSITIVE,
        ] {
            assert_eq!(parse_xs_double(&xs_double(x)), Some(x), "{x}");
        }
        assert!(parse_xs_double("NaN").is_some_and(f64::is_nan));
        assert_eq!(parse_xs_double("inf"), None);
        assert_eq!(parse_xs_double("1,5"), None);
    }

    fn error_of(xml: &str) -> String {
        parse_ssd("t.ssp (SystemStructure.ssd)", xml, &mut no_files)
            .unwrap_err()
            .to_string()
    }

    const HEAD: &str = r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="n">"#;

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

    #[test]
    fn is_ssp_by_extension() {
        assert!(is_ssp(Path::new("loop.ssp")));
        assert!(is_ssp(Path::new("LOOP.SSP")));
        assert!(!is_ssp(Path::new("loop.toml")));
    }
}
