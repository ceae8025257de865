//! The FMI 3.0 model description as plain Rust data.
//!
//! As for FMI 2.0, field names follow the XML attribute names in snake case,
//! optional attributes are `Option`s and attributes whose default is `false` are
//! plain values. Values keep their FMI type: an `Int64` start is an `i64`, a
//! `UInt64` one a `u64`, never an `f64` that would round them. Start values are
//! lists, one value for a scalar and one per element for an array (empty when
//! the description gives none).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::types::xml_enum;
pub use crate::types::{
    BaseUnit, Category, DefaultExperiment, DependencyKind, Initial, Variability,
};

/// The root element `fmiModelDescription`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelDescription {
    /// `3.0`, or a later 3.x as read.
    pub fmi_version: String,
    pub model_name: String,
    /// The string the binary checks at instantiation (FMI 2.0's GUID).
    pub instantiation_token: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    /// `"flat"` (the default when absent) or `"structured"`.
    pub variable_naming_convention: Option<String>,
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: Option<CoSimulation>,
    pub scheduled_execution: Option<ScheduledExecution>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<TypeDefinition>,
    pub log_categories: Vec<Category>,
    pub default_experiment: Option<DefaultExperiment>,
    pub model_variables: Vec<Variable>,
    pub model_structure: ModelStructure,
}

/// The attributes every interface element has (`fmi3InterfaceType`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Interface {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub provides_per_element_dependencies: bool,
}

/// The `ModelExchange` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelExchange {
    pub interface: Interface,
    pub needs_completed_integrator_step: bool,
    pub provides_evaluate_discrete_states: bool,
}

/// The `CoSimulation` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CoSimulation {
    pub interface: Interface,
    pub can_handle_variable_communication_step_size: bool,
    pub fixed_internal_step_size: Option<f64>,
    pub max_output_derivative_order: u32,
    pub recommended_intermediate_input_smoothness: i32,
    pub provides_intermediate_update: bool,
    pub might_return_early_from_do_step: bool,
    pub can_return_early_after_intermediate_update: bool,
    pub has_event_mode: bool,
    pub provides_evaluate_discrete_states: bool,
}

/// The `ScheduledExecution` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScheduledExecution {
    pub interface: Interface,
}

/// A `UnitDefinitions/Unit` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// A `DisplayUnit`: `value_in_display_unit = factor * value + offset`, or its
/// reciprocal when `inverse` (FMI 3.0 adds it to FMI 2.0's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
    pub inverse: bool,
}

impl Default for DisplayUnit {
    fn default() -> Self {
        Self {
            name: String::new(),
            factor: 1.0,
            offset: 0.0,
            inverse: false,
        }
    }
}

/// A `TypeDefinitions` entry (`Float64Type`, `EnumerationType`, ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TypeDefinition {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
    pub kind: TypeKind,
}

/// What a type definition defines; the variants are named as the variable
/// types they serve (`Float64` for `Float64Type`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TypeKind {
    Float32(FloatAttributes<f32>),
    Float64(FloatAttributes<f64>),
    Int8(IntAttributes<i8>),
    UInt8(IntAttributes<u8>),
    Int16(IntAttributes<i16>),
    UInt16(IntAttributes<u16>),
    Int32(IntAttributes<i32>),
    UInt32(IntAttributes<u32>),
    Int64(IntAttributes<i64>),
    UInt64(IntAttributes<u64>),
    Boolean,
    String,
    Binary(BinaryAttributes),
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumerationItem>,
    },
    Clock(ClockAttributes),
}

impl TypeKind {
    /// The variable type it serves: `Float64`, `Int8`, ..., `Clock`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Float32(_) => "Float32",
            Self::Float64(_) => "Float64",
            Self::Int8(_) => "Int8",
            Self::UInt8(_) => "UInt8",
            Self::Int16(_) => "Int16",
            Self::UInt16(_) => "UInt16",
            Self::Int32(_) => "Int32",
            Self::UInt32(_) => "UInt32",
            Self::Int64(_) => "Int64",
            Self::UInt64(_) => "UInt64",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Binary(_) => "Binary",
            Self::Enumeration { .. } => "Enumeration",
            Self::Clock(_) => "Clock",
        }
    }
}

/// The attributes a float type and a float variable share.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatAttributes<T> {
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub unbounded: Option<bool>,
    pub min: Option<T>,
    pub max: Option<T>,
    pub nominal: Option<T>,
}

/// The attributes an integer type and an integer variable share.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntAttributes<T> {
    pub quantity: Option<String>,
    pub min: Option<T>,
    pub max: Option<T>,
}

/// The attributes a Binary type and a Binary variable share.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BinaryAttributes {
    /// `application/octet-stream` when absent.
    pub mime_type: Option<String>,
    pub max_size: Option<u32>,
}

/// An `Item` of an enumeration type; FMI 3.0 values are 64-bit.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i64,
    pub description: Option<String>,
}

/// The attributes a Clock type and a Clock variable share.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ClockAttributes {
    pub can_be_deactivated: bool,
    pub priority: Option<u32>,
    /// Required on a clock, but may come from its declared type.
    pub interval_variability: Option<IntervalVariability>,
    pub interval_decimal: Option<f32>,
    pub shift_decimal: Option<f32>,
    pub supports_fraction: bool,
    pub resolution: Option<u64>,
    pub interval_counter: Option<u64>,
    pub shift_counter: Option<u64>,
}

/// `intervalVariability` of a clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum IntervalVariability {
    Constant,
    Fixed,
    Tunable,
    Changing,
    Countdown,
    Triggered,
}

xml_enum!(IntervalVariability, "intervalVariability", {
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Changing => "changing",
    Countdown => "countdown",
    Triggered => "triggered",
});

/// `causality` of a variable: FMI 2.0's and `structuralParameter`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

xml_enum!(Causality, "causality", {
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    StructuralParameter => "structuralParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});

/// One variable of `ModelVariables`, of any type, scalar or array.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    /// As written; [`Variable::effective_variability`] applies the default.
    pub variability: Option<Variability>,
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    pub intermediate_update: bool,
    /// Value reference of the variable holding this one's previous value.
    pub previous: Option<u32>,
    /// Value references of the clocks this variable is clocked by.
    pub clocks: Option<Vec<u32>>,
    pub declared_type: Option<String>,
    /// Empty for a scalar; one entry per dimension of an array.
    pub dimensions: Vec<Dimension>,
    pub aliases: Vec<Alias>,
    pub kind: VariableKind,
}

impl Variable {
    /// `variability` in force: as written, else `continuous` for the float
    /// types and `discrete` for the others (FMI 3.0, section 2.4.7.4).
    pub fn effective_variability(&self) -> Variability {
        self.variability.unwrap_or(match self.kind {
            VariableKind::Float32(_) | VariableKind::Float64(_) => Variability::Continuous,
            _ => Variability::Discrete,
        })
    }

    /// Whether the variable is an array (has `Dimension` elements).
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }
}

/// The size of one dimension of an array variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Dimension {
    /// `start`: a fixed size.
    Fixed(u64),
    /// `valueReference`: the size is the value of this structural parameter.
    Parameter(u32),
}

/// An `Alias` of a variable: another name for the same value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Alias {
    pub name: String,
    pub description: Option<String>,
    pub display_unit: Option<String>,
}

/// A variable's type and the attributes that come with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    Float32(FloatVar<f32>),
    Float64(FloatVar<f64>),
    Int8(IntVar<i8>),
    UInt8(IntVar<u8>),
    Int16(IntVar<i16>),
    UInt16(IntVar<u16>),
    Int32(IntVar<i32>),
    UInt32(IntVar<u32>),
    Int64(IntVar<i64>),
    UInt64(IntVar<u64>),
    Boolean(Start<bool>),
    String(Start<String>),
    Binary(BinaryVar),
    Enumeration(EnumerationVar),
    Clock(ClockAttributes),
}

impl Default for VariableKind {
    fn default() -> Self {
        Self::Float64(FloatVar::default())
    }
}

impl VariableKind {
    /// The XML element name: `Float64`, `Int8`, ..., `Clock`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Float32(_) => "Float32",
            Self::Float64(_) => "Float64",
            Self::Int8(_) => "Int8",
            Self::UInt8(_) => "UInt8",
            Self::Int16(_) => "Int16",
            Self::UInt16(_) => "UInt16",
            Self::Int32(_) => "Int32",
            Self::UInt32(_) => "UInt32",
            Self::Int64(_) => "Int64",
            Self::UInt64(_) => "UInt64",
            Self::Boolean(_) => "Boolean",
            Self::String(_) => "String",
            Self::Binary(_) => "Binary",
            Self::Enumeration(_) => "Enumeration",
            Self::Clock(_) => "Clock",
        }
    }

    /// How many start values are given (one per element for an array).
    pub fn start_len(&self) -> usize {
        match self {
            Self::Float32(v) => v.start.len(),
            Self::Float64(v) => v.start.len(),
            Self::Int8(v) => v.start.len(),
            Self::UInt8(v) => v.start.len(),
            Self::Int16(v) => v.start.len(),
            Self::UInt16(v) => v.start.len(),
            Self::Int32(v) => v.start.len(),
            Self::UInt32(v) => v.start.len(),
            Self::Int64(v) => v.start.len(),
            Self::UInt64(v) => v.start.len(),
            Self::Boolean(v) => v.start.len(),
            Self::String(v) => v.start.len(),
            Self::Binary(v) => v.start.len(),
            Self::Enumeration(v) => v.start.len(),
            Self::Clock(_) => 0,
        }
    }
}

/// A float variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloatVar<T> {
    pub attributes: FloatAttributes<T>,
    pub start: Vec<T>,
    /// Value reference of the variable this one is the time derivative of.
    pub derivative: Option<u32>,
    pub reinit: bool,
}

/// An integer variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntVar<T> {
    pub attributes: IntAttributes<T>,
    pub start: Vec<T>,
}

/// A Boolean or String variable: only start values of its own.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Start<T> {
    pub start: Vec<T>,
}

/// A Binary variable; its start values are the bytes the hex text gives.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BinaryVar {
    pub attributes: BinaryAttributes,
    pub start: Vec<Vec<u8>>,
}

/// An Enumeration variable; its `declaredType` is required.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnumerationVar {
    pub quantity: Option<String>,
    pub min: Option<i64>,
    pub max: Option<i64>,
    pub start: Vec<i64>,
}

/// The `ModelStructure` element; FMI 3.0 names unknowns by value reference.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub continuous_state_derivatives: Vec<Unknown>,
    pub clocked_states: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    pub event_indicators: Vec<Unknown>,
}

/// An unknown of the model structure.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Unknown {
    pub value_reference: u32,
    /// `None`: depends on all knowns (attribute absent); otherwise the value
    /// references of the knowns (`Some(vec![])`: none).
    pub dependencies: Option<Vec<u32>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}
