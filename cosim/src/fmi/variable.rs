//! The importer's view of a model description: what the master indexes, the same
//! whatever FMI version the file was written for.

use std::collections::HashMap;
use std::path::Path;

use model_description as md;
pub use model_description::{Causality, Variability};

/// Base type of a variable; enumerations are integers on the C ABI.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum BaseType {
    /// A floating-point number (`fmi2Real`).
    Real,
    /// A 32-bit integer (`fmi2Integer`).
    Integer,
    /// A Boolean (`fmi2Boolean`).
    Boolean,
    /// A string (`fmi2String`).
    String,
    /// An item of an enumeration type, passed as its integer value.
    Enumeration,
}

impl BaseType {
    /// The C type the value travels as (`fmi2Real`, `fmi2Integer`, ...).
    pub fn wire(self) -> WireType {
        match self {
            BaseType::Real => WireType::Real,
            BaseType::Integer | BaseType::Enumeration => WireType::Integer,
            BaseType::Boolean => WireType::Boolean,
            BaseType::String => WireType::String,
        }
    }

    /// The type's name in a description of `fmi_version` (FMI 3.0 spells Real
    /// `Float64` and Integer `Int32`).
    pub fn name_in(self, fmi_version: &str) -> &'static str {
        match (self, fmi_version.starts_with("3.")) {
            (BaseType::Real, true) => "Float64",
            (BaseType::Integer, true) => "Int32",
            _ => self.name(),
        }
    }

    /// The type's name as an FMI 2.0 model description spells it.
    pub fn name(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
            BaseType::Enumeration => "Enumeration",
        }
    }
}

/// The C type a value travels as: what decides which get/set call carries it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum WireType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer` (also enumerations).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// One scalar variable.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VarInfo {
    /// The variable's name, unique in its FMU.
    pub name: String,
    /// Value reference: the variable's handle in get/set calls.
    pub vr: u32,
    /// The model description's `description`, if any.
    pub description: Option<String>,
    /// Declared type.
    pub base: BaseType,
    /// What the variable is for.
    #[serde(serialize_with = "variant_name")]
    pub causality: Causality,
    /// When it may change.
    #[serde(serialize_with = "variant_name")]
    pub variability: Variability,
    /// The start value's text as the XML gives it, if any.
    pub start: Option<String>,
    /// Unit of a Real, if declared.
    pub unit: Option<String>,
    /// Enumeration items `(name, value)`; empty for other types.
    pub items: Vec<(String, i32)>,
    /// The declared `min` of a Real, Integer or Enumeration (the variable's own,
    /// else its type's), which the FMU may enforce.
    pub min: Option<f64>,
    /// The declared `max`, likewise.
    pub max: Option<f64>,
}

impl VarInfo {
    /// Why `x` is outside the declared range, if it is: `0.2 is below min = 0.5`.
    pub fn out_of_range(&self, x: f64) -> Option<String> {
        match (self.min, self.max) {
            (Some(lo), _) if x < lo => Some(format!("{x} is below the declared min = {lo}")),
            (_, Some(hi)) if x > hi => Some(format!("{x} is above the declared max = {hi}")),
            _ => None,
        }
    }

    /// `[min, max]` as declared, `-` for a side not declared; `None` without both.
    pub fn range_text(&self) -> Option<String> {
        if self.min.is_none() && self.max.is_none() {
            return None;
        }
        let side = |v: Option<f64>| v.map_or("-".to_owned(), |x| x.to_string());
        Some(format!("[{}, {}]", side(self.min), side(self.max)))
    }

    /// The name of enumeration item `value`; `None` for other types or no such item.
    pub fn item_name(&self, value: i32) -> Option<&str> {
        self.items
            .iter()
            .find(|(_, v)| *v == value)
            .map(|(n, _)| n.as_str())
    }
}

/// What the importer keeps from a parsed modelDescription.xml.
pub struct Description {
    /// `fmiVersion` of the file.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// The GUID the binary checks at instantiation.
    pub guid: String,
    /// The interfaces the FMU offers (`CoSimulation`, `ModelExchange`, ...), in
    /// file order; the importer uses Co-Simulation.
    pub interfaces: Vec<String>,
    /// Name of the binary (without platform suffix) and of its function prefix.
    pub model_identifier: String,
    /// The FMU accepts a communication step that changes between steps.
    pub can_handle_variable_step: bool,
    /// The FMU can save and restore its state.
    pub can_get_and_set_state: bool,
    /// The FMU can also write a saved state to bytes and read it back, which a
    /// state file needs.
    pub can_serialize_state: bool,
    /// Default experiment: start time.
    pub default_start: Option<f64>,
    /// Default experiment: stop time.
    pub default_stop: Option<f64>,
    /// Default experiment: tolerance.
    pub default_tolerance: Option<f64>,
    /// Default experiment: communication step.
    pub default_step: Option<f64>,
    /// Every scalar variable, in file order.
    pub variables: Vec<VarInfo>,
    /// Index into `variables` by name.
    pub by_name: HashMap<String, usize>,
    /// Variables of a type the importer does not exchange (FMI 3.0), in file order.
    pub not_exchanged: Vec<NotExchanged>,
    /// The unit definitions.
    pub units: Vec<md::Unit>,
}

/// A `model-description` error about the description read from `path`, the
/// same for both FMI versions.
pub(crate) fn description_error(path: &Path, e: md::Error) -> crate::error::Error {
    match e {
        md::Error::Xml {
            line,
            column,
            message,
        } => crate::error::Error::Xml {
            path: path.to_path_buf(),
            line,
            column,
            message,
        },
        md::Error::Invalid { element, message } => crate::error::Error::InvalidDescription {
            path: path.to_path_buf(),
            element,
            message,
        },
    }
}

/// A variable of a type the importer does not exchange: naming it is an error
/// that says its type.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NotExchanged {
    /// The variable's name.
    pub name: String,
    /// Its type as the description spells it (`Binary`; `Float64[]` for an array).
    pub type_name: String,
}

/// Writes an enumeration as its Rust name (`"Parameter"`), not as the XML spells it
/// (`"parameter"`): the JSON the importer's users read has always carried that name.
fn variant_name<T: std::fmt::Debug, S: serde::Serializer>(
    value: &T,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    serializer.serialize_str(&format!("{value:?}"))
}
