//! FMI 3.0 modelDescription.xml read into typed structs and checked.
//!
//! [`ModelDescription::from_xml`] reads every variable type of FMI 3.0 (the
//! float and integer types of each width, Boolean, String, Binary, Enumeration
//! and Clock), scalars and arrays, with the XML tree, helpers and [`Error`] of
//! the FMI 2.0 reader; an error names the element and, for what the text
//! says, its line and column.
//!
//! ```
//! use model_description::fmi3::*;
//!
//! let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
//!   <CoSimulation modelIdentifier="M" canSerializeFMUState="true"/>
//!   <ModelVariables>
//!     <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
//!     <Int64 name="big" valueReference="2" causality="parameter" variability="fixed" start="9007199254740993"/>
//!     <Float64 name="y" valueReference="3" causality="output"><Dimension valueReference="1"/></Float64>
//!   </ModelVariables>
//!   <ModelStructure><Output valueReference="3"/></ModelStructure>
//! </fmiModelDescription>"#;
//! let md = ModelDescription::from_xml(xml)?;
//! assert!(md.co_simulation.as_ref().is_some_and(|cs| cs.interface.can_serialize_fmu_state));
//! match &md.variable("big").map(|v| &v.kind) {
//!     Some(VariableKind::Int64(v)) => assert_eq!(v.start, [9_007_199_254_740_993]),
//!     other => panic!("{other:?}"),
//! }
//! assert_eq!(md.variable("y").map(|v| v.dimensions.clone()), Some(vec![Dimension::Parameter(1)]));
//! # Ok::<(), model_description::Error>(())
//! ```

mod read;
mod types;

pub use types::*;

use crate::Error;

impl ModelDescription {
    /// Reads an FMI 3.0 description and checks it: unique variable, unit and
    /// type names and value references; declared types, units, derivatives,
    /// clocks, dimensions and the model structure refer to what exists; array
    /// start values agree with the dimensions.
    pub fn from_xml(xml: &str) -> Result<Self, Error> {
        read::read(xml)
    }

    /// [`ModelDescription::from_xml`] for the bytes of a file, decoded as its XML
    /// declaration says.
    pub fn from_xml_bytes(xml: &[u8]) -> Result<Self, Error> {
        Self::from_xml(&crate::read::decode(xml)?)
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The variable with this value reference.
    pub fn variable_by_vr(&self, value_reference: u32) -> Option<&Variable> {
        self.model_variables
            .iter()
            .find(|v| v.value_reference == value_reference)
    }

    /// The type definition with this name.
    pub fn type_definition(&self, name: &str) -> Option<&TypeDefinition> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The unit with this name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.iter().find(|u| u.name == name)
    }
}
