//! The FMI 2.0 model description as plain Rust data.
//!
//! Field names follow the XML attribute names in snake case. Optional XML attributes are
//! `Option`s, so that a description read from a file writes back the way it was read;
//! attributes whose XML default is `false` or `0` are plain values.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The root element `fmiModelDescription`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelDescription {
    /// Always `"2.0"` for this crate; kept as read so that a wrong version can be reported.
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    /// `"flat"` (the default when absent) or `"structured"`.
    pub variable_naming_convention: Option<String>,
    pub number_of_event_indicators: Option<u32>,
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: Option<CoSimulation>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<Category>,
    pub default_experiment: Option<DefaultExperiment>,
    pub model_variables: Vec<ScalarVariable>,
    pub model_structure: ModelStructure,
}

impl Default for ModelDescription {
    fn default() -> Self {
        Self {
            fmi_version: "2.0".to_owned(),
            model_name: String::new(),
            guid: String::new(),
            description: None,
            author: None,
            version: None,
            copyright: None,
            license: None,
            generation_tool: None,
            generation_date_and_time: None,
            variable_naming_convention: None,
            number_of_event_indicators: None,
            model_exchange: None,
            co_simulation: None,
            unit_definitions: Vec::new(),
            type_definitions: Vec::new(),
            log_categories: Vec::new(),
            default_experiment: None,
            model_variables: Vec::new(),
            model_structure: ModelStructure::default(),
        }
    }
}

/// The `ModelExchange` element: capability flags of the Model Exchange interface.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    /// `SourceFiles/File/@name`, relative to the archive's `sources/` folder.
    pub source_files: Vec<String>,
}

/// The `CoSimulation` element: capability flags of the Co-Simulation interface.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// Spelled as in the standard (`canRunAsynchronuously`).
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    /// `SourceFiles/File/@name`, relative to the archive's `sources/` folder.
    pub source_files: Vec<String>,
}

/// A `UnitDefinitions/Unit` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// Exponents of the SI base units, plus `factor` and `offset`:
/// `value_in_SI = factor * value + offset`.
///
/// The XML attributes `A` and `K` are the fields `a` and `k`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    /// Ampere (XML attribute `A`).
    #[serde(rename = "A")]
    pub a: i32,
    /// Kelvin (XML attribute `K`).
    #[serde(rename = "K")]
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        Self {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// A `DisplayUnit` of a [`Unit`]: `value_in_display_unit = factor * value + offset`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

impl Default for DisplayUnit {
    fn default() -> Self {
        Self {
            name: String::new(),
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// A `TypeDefinitions/SimpleType` element.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimpleType {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

/// The type element inside a [`SimpleType`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        relative_quantity: Option<bool>,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        unbounded: Option<bool>,
    },
    Integer {
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    String,
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumerationItem>,
    },
}

impl SimpleTypeKind {
    /// The XML element name: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Real { .. } => "Real",
            Self::Integer { .. } => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration { .. } => "Enumeration",
        }
    }
}

/// An `Item` of an enumeration type.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// A `LogCategories/Category` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Category {
    pub name: String,
    pub description: Option<String>,
}

/// The `DefaultExperiment` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// A `ModelVariables/ScalarVariable` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// As written; [`ScalarVariable::effective_initial`] applies the standard's defaults.
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    pub kind: VariableKind,
}

impl ScalarVariable {
    /// The value of `initial` in force: the written one, or the default the FMI 2.0
    /// table gives for this causality and variability (`None` where `initial` is not
    /// defined: inputs, the independent variable and illegal combinations).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| default_initial(self.causality, self.variability))
    }

    /// Whether a `start` attribute is present on the type element.
    pub fn has_start(&self) -> bool {
        match &self.kind {
            VariableKind::Real(v) => v.start.is_some(),
            VariableKind::Integer(v) => v.start.is_some(),
            VariableKind::Boolean(v) => v.start.is_some(),
            VariableKind::String(v) => v.start.is_some(),
            VariableKind::Enumeration(v) => v.start.is_some(),
        }
    }

    /// The declared type name, if any.
    pub fn declared_type(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(v) => v.declared_type.as_deref(),
            VariableKind::Integer(v) => v.declared_type.as_deref(),
            VariableKind::Boolean(v) => v.declared_type.as_deref(),
            VariableKind::String(v) => v.declared_type.as_deref(),
            VariableKind::Enumeration(v) => Some(v.declared_type.as_str()),
        }
    }
}

/// Default of `initial` by the FMI 2.0 table (section 2.2.7), `None` where it is not
/// defined.
pub fn default_initial(causality: Causality, variability: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (variability, causality) {
        (V::Constant, C::Output | C::Local) => Some(Initial::Exact),
        (V::Fixed | V::Tunable, C::Parameter) => Some(Initial::Exact),
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(Initial::Calculated),
        (V::Discrete | V::Continuous, C::Output | C::Local) => Some(Initial::Calculated),
        _ => None,
    }
}

/// `causality` of a [`ScalarVariable`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// `variability` of a [`ScalarVariable`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

/// `initial` of a [`ScalarVariable`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// An entry of `dependenciesKind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

/// The XML spelling of an FMI enumeration attribute value, and its parsing.
macro_rules! xml_enum {
    ($ty:ident, $what:literal, { $($variant:ident => $text:literal),+ $(,)? }) => {
        impl $ty {
            /// All values, in the standard's order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The XML attribute value.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($ty::$variant => $text),+
                }
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $ty {
            type Err = String;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s.trim() {
                    $($text => Ok($ty::$variant),)+
                    other => Err(format!(
                        "invalid {} \"{}\" (expected one of: {})",
                        $what,
                        other,
                        [$($text),+].join(", ")
                    )),
                }
            }
        }
    };
}
pub(crate) use xml_enum;

xml_enum!(Causality, "causality", {
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});

xml_enum!(Variability, "variability", {
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
    Continuous => "continuous",
});

xml_enum!(Initial, "initial", {
    Exact => "exact",
    Approx => "approx",
    Calculated => "calculated",
});

xml_enum!(DependencyKind, "dependenciesKind", {
    Dependent => "dependent",
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
});

/// The type element inside a [`ScalarVariable`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    Real(RealVar),
    Integer(IntegerVar),
    Boolean(BooleanVar),
    String(StringVar),
    Enumeration(EnumerationVar),
}

impl Default for VariableKind {
    fn default() -> Self {
        Self::Real(RealVar::default())
    }
}

impl VariableKind {
    /// The XML element name: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Real(_) => "Real",
            Self::Integer(_) => "Integer",
            Self::Boolean(_) => "Boolean",
            Self::String(_) => "String",
            Self::Enumeration(_) => "Enumeration",
        }
    }

    /// The set of `fmi2Get*`/`fmi2Set*` functions this kind is accessed with; within one
    /// set a value reference names one value (Integer and Enumeration share a set).
    pub fn value_reference_space(&self) -> &'static str {
        match self {
            Self::Real(_) => "Real",
            Self::Integer(_) | Self::Enumeration(_) => "Integer",
            Self::Boolean(_) => "Boolean",
            Self::String(_) => "String",
        }
    }
}

/// `Real` element of a variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RealVar {
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    pub unbounded: Option<bool>,
    pub start: Option<f64>,
    /// 1-based index of the variable this one is the time derivative of.
    pub derivative: Option<u32>,
    pub reinit: Option<bool>,
}

/// `Integer` element of a variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IntegerVar {
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub start: Option<i32>,
}

/// `Boolean` element of a variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BooleanVar {
    pub declared_type: Option<String>,
    pub start: Option<bool>,
}

/// `String` element of a variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StringVar {
    pub declared_type: Option<String>,
    pub start: Option<String>,
}

/// `Enumeration` element of a variable; its `declaredType` is required.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnumerationVar {
    pub declared_type: String,
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub start: Option<i32>,
}

/// The `ModelStructure` element.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// An `Unknown` of the model structure.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Unknown {
    /// 1-based index into `model_variables`.
    pub index: u32,
    /// `None`: depends on all knowns (attribute absent); `Some(vec![])`: depends on
    /// none (written `dependencies=""`); otherwise 1-based indices of the knowns.
    pub dependencies: Option<Vec<u32>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

impl Unknown {
    /// An unknown with no dependency information (depends on all knowns).
    pub fn new(index: u32) -> Self {
        Self {
            index,
            dependencies: None,
            dependencies_kind: None,
        }
    }
}
