//! An SSD as data, independent of FMUs: what [`write_ssd`](super::write_ssd)
//! writes and [`parse_ssd`](super::parse_ssd) reads.

use crate::master::{Ordering, Value};

/// A parameter value as SSP types it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// `<ssv:Real>`.
    Real(f64),
    /// `<ssv:Integer>`.
    Integer(i32),
    /// `<ssv:Boolean>`.
    Boolean(bool),
    /// `<ssv:String>`.
    String(String),
    /// `<ssv:Enumeration>`: the item's name.
    Enumeration(String),
}

impl ParamValue {
    /// The value to set; an enumeration item goes by its name.
    pub(super) fn into_value(self) -> Value {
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
    /// An input of the component.
    Input,
    /// An output of the component.
    Output,
    /// A parameter of the component.
    Parameter,
}

impl Kind {
    /// The `kind` attribute's value.
    pub(super) fn name(self) -> &'static str {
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
    /// `<ssc:Real>`, with its unit if given.
    Real {
        /// The unit's name, which the SSD's units define.
        unit: Option<String>,
    },
    /// `<ssc:Integer>`.
    Integer,
    /// `<ssc:Boolean>`.
    Boolean,
    /// `<ssc:String>`.
    String,
}

/// A connector of a component: one of its FMU's variables.
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectorDef {
    /// The FMU variable's name.
    pub name: String,
    /// Input, output or parameter.
    pub kind: Kind,
    /// The declared type, if any.
    pub ty: Option<ConnectorType>,
    /// Byte offset of the element in the SSD (0 when written).
    pub pos: usize,
}

/// A parameter bound to a value.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterDef {
    /// The variable's name, without the binding's prefix.
    pub name: String,
    /// The value.
    pub value: ParamValue,
    /// Byte offset of the element in the SSD (0 when written).
    pub pos: usize,
}

/// A component: an instance of an FMU in the package.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentDef {
    /// The instance's name.
    pub name: String,
    /// Path of the `.fmu` inside the package.
    pub source: String,
    /// The variables the system uses.
    pub connectors: Vec<ConnectorDef>,
    /// Start values.
    pub parameters: Vec<ParameterDef>,
    /// Byte offset of the element in the SSD (0 when written).
    pub pos: usize,
}

/// A connection between two components' connectors.
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectionDef {
    /// `(component, connector)` of the start.
    pub start: (String, String),
    /// `(component, connector)` of the end.
    pub end: (String, String),
    /// Byte offset of the element in the SSD (0 when written).
    pub pos: usize,
}

/// The SI base units of [`UnitDef::exponents`], in their order.
pub(super) const BASE_UNITS: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// A unit and its SI base-unit exponents (kg, m, s, A, K, mol, cd, rad), factor, offset.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitDef {
    /// The unit's name.
    pub name: String,
    /// Exponents of the base units, in the order of the list above.
    pub exponents: [i32; 8],
    /// Value in base units = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

/// What the harness annotation says about the experiment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HarnessExperiment {
    /// Communication step.
    pub step: Option<f64>,
    /// Master algorithm.
    pub ordering: Option<Ordering>,
    /// Recording interval.
    pub output_interval: Option<f64>,
    /// Tolerance passed to the FMUs.
    pub tolerance: Option<f64>,
    /// A shorter last step is allowed.
    pub variable_step: bool,
    /// `(from time, step)` changes of the step.
    pub step_schedule: Vec<(f64, f64)>,
    /// Recorded variables, `component.variable`.
    pub record: Vec<String>,
}

/// The one system of an SSD.
#[derive(Clone, Debug, PartialEq)]
pub struct SsdDef {
    /// The SSD's name.
    pub name: String,
    /// The system's name.
    pub system_name: String,
    /// The system's description.
    pub description: Option<String>,
    /// The components, in element order (the stepping order).
    pub components: Vec<ComponentDef>,
    /// The connections.
    pub connections: Vec<ConnectionDef>,
    /// Parameters bound at the system level, named `component.variable`; they take
    /// precedence over the components' own bindings.
    pub system_parameters: Vec<ParameterDef>,
    /// Unit definitions.
    pub units: Vec<UnitDef>,
    /// Default experiment: start time.
    pub start_time: Option<f64>,
    /// Default experiment: stop time.
    pub stop_time: Option<f64>,
    /// The harness annotation of the default experiment, if any.
    pub harness: Option<HarnessExperiment>,
}

/// A unit for a message: its name quoted, or "no unit".
pub(super) fn unit_text(u: &Option<String>) -> String {
    u.as_ref()
        .map_or_else(|| "no unit".to_owned(), |u| format!("'{u}'"))
}
