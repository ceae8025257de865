//! An SSD as XML text.

use std::fmt::Write as _;

use super::model::{
    ComponentDef, ConnectionDef, ConnectorType, HarnessExperiment, ParamValue, ParameterDef,
    SsdDef, UnitDef, BASE_UNITS,
};
use super::{ANNOTATION_TYPE, FMU_MIME, NS_HARNESS, NS_SSC, NS_SSD, NS_SSV};
use model_description::xml::format_double;

fn esc(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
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
            ParamValue::Real(x) => format!("<ssv:Real value=\"{}\"/>", format_double(*x)),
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
        write_component(&mut out, c);
    }
    let _ = writeln!(out, "    </ssd:Elements>");
    if !ssd.connections.is_empty() {
        write_connections(&mut out, &ssd.connections);
    }
    let _ = writeln!(out, "  </ssd:System>");
    if !ssd.units.is_empty() {
        write_units(&mut out, &ssd.units);
    }
    if ssd.start_time.is_some() || ssd.stop_time.is_some() || ssd.harness.is_some() {
        write_default_experiment(&mut out, ssd);
    }
    let _ = writeln!(out, "</ssd:SystemStructureDescription>");
    out
}

/// `<ssd:Component>` with its connectors and parameters.
fn write_component(out: &mut String, c: &ComponentDef) {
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
        write_parameters(out, "        ", &c.name, &c.parameters);
    }
    let _ = writeln!(out, "      </ssd:Component>");
}

/// `<ssd:Connections>`.
fn write_connections(out: &mut String, connections: &[ConnectionDef]) {
    let _ = writeln!(out, "    <ssd:Connections>");
    for c in connections {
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

/// `<ssd:Units>`: each unit with the exponents that are not 0.
fn write_units(out: &mut String, units: &[UnitDef]) {
    let _ = writeln!(out, "  <ssd:Units>");
    for u in units {
        let mut attrs = String::new();
        for (n, e) in BASE_UNITS.iter().zip(u.exponents) {
            if e != 0 {
                let _ = write!(attrs, " {n}=\"{e}\"");
            }
        }
        if u.factor != 1.0 {
            let _ = write!(attrs, " factor=\"{}\"", format_double(u.factor));
        }
        if u.offset != 0.0 {
            let _ = write!(attrs, " offset=\"{}\"", format_double(u.offset));
        }
        let _ = writeln!(
            out,
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
            esc(&u.name)
        );
    }
    let _ = writeln!(out, "  </ssd:Units>");
}

/// `<ssd:DefaultExperiment>`, with the harness annotation if there is one.
fn write_default_experiment(out: &mut String, ssd: &SsdDef) {
    let mut attrs = String::new();
    if let Some(t) = ssd.start_time {
        let _ = write!(attrs, " startTime=\"{}\"", format_double(t));
    }
    if let Some(t) = ssd.stop_time {
        let _ = write!(attrs, " stopTime=\"{}\"", format_double(t));
    }
    match &ssd.harness {
        None => {
            let _ = writeln!(out, "  <ssd:DefaultExperiment{attrs}/>");
        }
        Some(h) => {
            let _ = writeln!(out, "  <ssd:DefaultExperiment{attrs}>");
            let _ = writeln!(out, "    <ssd:Annotations>");
            let _ = writeln!(out, "      <ssc:Annotation type=\"{ANNOTATION_TYPE}\">");
            write_harness_experiment(out, h);
            let _ = writeln!(out, "      </ssc:Annotation>");
            let _ = writeln!(out, "    </ssd:Annotations>");
            let _ = writeln!(out, "  </ssd:DefaultExperiment>");
        }
    }
}

/// The annotation's `<h:Experiment>`.
fn write_harness_experiment(out: &mut String, h: &HarnessExperiment) {
    let mut a = String::new();
    if let Some(s) = h.step {
        let _ = write!(a, " stepSize=\"{}\"", format_double(s));
    }
    if let Some(o) = h.ordering {
        let _ = write!(a, " ordering=\"{}\"", o.name());
    }
    if let Some(i) = h.output_interval {
        let _ = write!(a, " outputInterval=\"{}\"", format_double(i));
    }
    if let Some(t) = h.tolerance {
        let _ = write!(a, " tolerance=\"{}\"", format_double(t));
    }
    if h.variable_step {
        let _ = write!(a, " variableStep=\"true\"");
    }
    let _ = writeln!(out, "        <h:Experiment xmlns:h=\"{NS_HARNESS}\"{a}>");
    for (from, step) in &h.step_schedule {
        let _ = writeln!(
            out,
            "          <h:StepChange from=\"{}\" stepSize=\"{}\"/>",
            format_double(*from),
            format_double(*step)
        );
    }
    for r in &h.record {
        let _ = writeln!(out, "          <h:Record variable=\"{}\"/>", esc(r));
    }
    let _ = writeln!(out, "        </h:Experiment>");
}
