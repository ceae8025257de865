//! FMI 2.0 modelDescription.xml types: write, read and check; and the same
//! description written as FMI 3.0 ([`ModelDescription::to_fmi3_xml`]). FMI 3.0
//! descriptions are read into the types of [`fmi3`].
//!
//! [`ModelDescription`] holds everything an FMI 2.0 `modelDescription.xml` says that an
//! importer or exporter acts on. [`ModelDescription::to_xml`] writes it in the schema's
//! element order, [`ModelDescription::from_xml`] reads third-party files (ignoring vendor
//! annotations and attributes it does not know) and checks them with
//! [`ModelDescription::validate`]; [`ModelDescription::validate_strict`] adds the
//! remaining rules that fmpy's `validate_fmu` applies.
//!
//! ```
//! use model_description::*;
//!
//! let md = ModelDescription {
//!     model_name: "Gain".into(),
//!     guid: "{0a1b}".into(),
//!     co_simulation: Some(CoSimulation { model_identifier: "Gain".into(), ..Default::default() }),
//!     model_variables: vec![
//!         ScalarVariable {
//!             name: "u".into(),
//!             value_reference: 0,
//!             causality: Causality::Input,
//!             kind: VariableKind::Real(RealVar { start: Some(0.0), ..Default::default() }),
//!             ..Default::default()
//!         },
//!         ScalarVariable {
//!             name: "y".into(),
//!             value_reference: 1,
//!             causality: Causality::Output,
//!             ..Default::default()
//!         },
//!     ],
//!     model_structure: ModelStructure {
//!         outputs: vec![Unknown { index: 2, dependencies: Some(vec![1]), dependencies_kind: None }],
//!         initial_unknowns: vec![Unknown { index: 2, dependencies: Some(vec![]), dependencies_kind: None }],
//!         ..Default::default()
//!     },
//!     ..Default::default()
//! };
//! md.validate_strict()?;
//! let xml = md.to_xml()?;
//! assert_eq!(ModelDescription::from_xml(&xml)?, md);
//! # Ok::<(), model_description::Error>(())
//! ```

pub mod fmi3;
mod read;
mod types;
mod validate;
mod write;
mod write3;
pub mod xml;

pub use types::*;
pub use validate::Strictness;

/// What went wrong reading, writing or checking a description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The text is not well-formed XML. `line` and `column` are 1-based; the column
    /// counts characters.
    #[error("XML error at line {line}, column {column}: {message}")]
    Xml {
        line: usize,
        column: usize,
        message: String,
    },
    /// The XML is well-formed but breaks a rule of the FMI version. `element` names
    /// where, such as `ScalarVariable "k"`, `ModelStructure/Outputs/Unknown[2]` or
    /// (FMI 3.0) `Float64 "y"`.
    #[error("{element}: {message}")]
    Invalid { element: String, message: String },
}

impl Error {
    pub(crate) fn invalid(element: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            element: element.into(),
            message: message.into(),
        }
    }
}

impl ModelDescription {
    /// Reads a description and checks it with [`ModelDescription::validate`].
    pub fn from_xml(xml: &str) -> Result<Self, Error> {
        let md = Self::from_xml_unchecked(xml)?;
        md.validate()?;
        Ok(md)
    }

    /// Reads a description without the semantic checks. It still fails on malformed
    /// XML, a root other than `fmiModelDescription`, an `fmiVersion` other than `"2.0"`,
    /// missing required attributes and attribute values of the wrong form.
    pub fn from_xml_unchecked(xml: &str) -> Result<Self, Error> {
        read::read(xml)
    }

    /// [`ModelDescription::from_xml`] for the bytes of a file, decoded as its XML
    /// declaration says: UTF-8 (the default), US-ASCII or ISO-8859-1.
    pub fn from_xml_bytes(xml: &[u8]) -> Result<Self, Error> {
        Self::from_xml(&read::decode(xml)?)
    }

    /// [`ModelDescription::from_xml_unchecked`] for the bytes of a file.
    pub fn from_xml_bytes_unchecked(xml: &[u8]) -> Result<Self, Error> {
        Self::from_xml_unchecked(&read::decode(xml)?)
    }

    /// Writes the description as UTF-8 XML, indented, in the schema's element order.
    /// Empty lists are left out rather than written as empty elements, and an empty
    /// dependency list is written as `dependencies=""`. It does not check the
    /// description; call [`ModelDescription::validate`] for that.
    pub fn to_xml(&self) -> Result<String, Error> {
        write::write(self)
    }

    /// Writes the description as an FMI 3.0 `modelDescription.xml`: the same
    /// variables, units, types and structure in FMI 3.0's terms (`Float64`,
    /// `Int32`, `Boolean`, `Enumeration`; value references in the model
    /// structure), the GUID as `instantiationToken`, and, if the description
    /// has no independent variable, `time` with `time_value_reference`.
    pub fn to_fmi3_xml(&self, time_value_reference: u32) -> Result<String, Error> {
        write3::write(self, time_value_reference)
    }

    /// Checks the rules without which an importer cannot use the description or would
    /// misread it: required content, unique names, the causality / variability /
    /// initial table, required start values, references to types, units and variables,
    /// bounds, the model structure's indices and its outputs. Returns the first problem.
    pub fn validate(&self) -> Result<(), Error> {
        first(self.problems(Strictness::Standard))
    }

    /// [`ModelDescription::validate`] plus the remaining rules fmpy's `validate_fmu`
    /// applies (the exact set of initial unknowns, no `start` where `initial` is
    /// calculated, no continuous non-Real variables, no `initial` on inputs, all states
    /// listed for Model Exchange, names that follow the naming convention). Some
    /// published descriptions break these; a description this project writes must not.
    pub fn validate_strict(&self) -> Result<(), Error> {
        first(self.problems(Strictness::Strict))
    }

    /// Every problem found at the given strictness, in document order.
    pub fn problems(&self, strictness: Strictness) -> Vec<Error> {
        validate::problems(self, strictness)
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The FMI "ScalarVariable index" of the variable with this name: 1-based, as used by
    /// [`Unknown::index`], [`Unknown::dependencies`] and [`RealVar::derivative`]. The
    /// variable is `model_variables[index - 1]`.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.model_variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i + 1)
    }

    /// The variable at a 1-based FMI index, as found in [`Unknown::index`].
    pub fn variable_at(&self, index: u32) -> Option<&ScalarVariable> {
        let i = usize::try_from(index).ok()?.checked_sub(1)?;
        self.model_variables.get(i)
    }

    /// The simple type with this name.
    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The unit with this name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.iter().find(|u| u.name == name)
    }
}

fn first(problems: Vec<Error>) -> Result<(), Error> {
    match problems.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
