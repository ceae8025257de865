//! Broken FMI 3.0 descriptions: each is rejected with an error that names the
//! element and the problem, and the line and column it is at.

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

use model_description::fmi3::ModelDescription;
use model_description::Error;

/// A valid description; a test adds a variable on line 10 (or replaces a part).
struct Doc {
    root: String,
    variables: String,
    structure: String,
    types: String,
}

impl Doc {
    fn new() -> Self {
        Self {
            root: r#"fmiVersion="3.0" modelName="m" instantiationToken="{t}""#.into(),
            variables: [
                r#"<Float64 name="u" valueReference="1" causality="input" start="0"/>"#,
                r#"<Float64 name="y" valueReference="2" causality="output"/>"#,
                r#"<UInt64 name="n" valueReference="3" causality="structuralParameter" variability="fixed" start="2"/>"#,
            ]
            .join("\n"),
            structure: r#"<Output valueReference="2" dependencies="1"/>"#.into(),
            types: r#"<TypeDefinitions><Float64Type name="Length" unit="m"/><EnumerationType name="Mode"><Item name="a" value="1"/></EnumerationType><ClockType name="Tick" intervalVariability="constant"/></TypeDefinitions>"#.into(),
        }
    }

    /// The description with `line` added as line 10.
    fn with(line: &str) -> Self {
        let mut doc = Self::new();
        doc.variables = format!("{}\n{line}", doc.variables);
        doc
    }

    fn root(mut self, root: &str) -> Self {
        self.root = root.into();
        self
    }

    fn structure(mut self, structure: &str) -> Self {
        self.structure = structure.into();
        self
    }

    fn types(mut self, types: &str) -> Self {
        self.types = types.into();
        self
    }

    fn xml(&self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription {}>\n<CoSimulation modelIdentifier=\"m\"/>\n<UnitDefinitions><Unit name=\"m\"><DisplayUnit name=\"mm\" factor=\"1000\"/></Unit></UnitDefinitions>\n{}\n<ModelVariables>\n{}\n</ModelVariables>\n<ModelStructure>{}</ModelStructure>\n</fmiModelDescription>\n",
            self.root, self.types, self.variables, self.structure
        )
    }
}

/// The error for `doc`: its element, a part of its message, and where.
#[track_caller]
fn rejects(doc: &Doc, element: &str, part: &str, line: usize, column: usize) {
    let xml = doc.xml();
    match ModelDescription::from_xml(&xml) {
        Err(Error::Invalid {
            element: e,
            message,
        }) => {
            assert_eq!(e, element, "message: {message}\n{xml}");
            assert!(
                message.contains(part),
                "message {message:?} lacks {part:?}\n{xml}"
            );
            let at = format!("(line {line}, column {column})");
            assert!(
                message.ends_with(&at),
                "message {message:?} is not {at}\n{xml}"
            );
        }
        other => panic!("expected Invalid {element}: {part}, got {other:?}\n{xml}"),
    }
}

#[test]
fn the_base_document_is_valid() {
    let xml = Doc::new().xml();
    let md = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(md.model_variables.len(), 3);
    // An added line is line 10.
    let xml = Doc::with(r#"<Int8 name="k" valueReference="9"/>"#).xml();
    assert_eq!(
        xml.lines().nth(9),
        Some(r#"<Int8 name="k" valueReference="9"/>"#)
    );
    assert!(ModelDescription::from_xml(&xml).is_ok());
}

#[test]
fn syntax_errors_have_line_and_column() {
    let xml = Doc::with(r#"<Int8 name="k" valueReference=9/>"#).xml();
    match ModelDescription::from_xml(&xml) {
        Err(Error::Xml { line, .. }) => assert_eq!(line, 10),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_root_and_its_version() {
    rejects(
        &Doc::new().root(r#"fmiVersion="2.0" modelName="m" instantiationToken="{t}""#),
        "fmiModelDescription",
        "fmiVersion is \"2.0\"; this reader reads FMI 3.0",
        2,
        22,
    );
    rejects(
        &Doc::new().root(r#"fmiVersion="3.0" modelName="m" guid="{t}""#),
        "fmiModelDescription",
        "attribute \"instantiationToken\" is missing, and \"guid\", its FMI 2.0 name, is there",
        2,
        1,
    );
    rejects(
        &Doc::new().root(r#"fmiVersion="3.0" modelName="m""#),
        "fmiModelDescription",
        "missing required attribute \"instantiationToken\"",
        2,
        1,
    );
}

#[test]
fn values_out_of_their_types_range() {
    for (line, element, part, column) in [
        (
            r#"<Int8 name="k" valueReference="9" start="128"/>"#,
            r#"Int8 "k""#,
            r#"attribute "start" is "128", which is not an 8-bit integer"#,
            35,
        ),
        (
            r#"<UInt64 name="k" valueReference="9" start="-1"/>"#,
            r#"UInt64 "k""#,
            "which is not an unsigned 64-bit integer",
            37,
        ),
        (
            r#"<Int64 name="k" valueReference="9" start="9223372036854775808"/>"#,
            r#"Int64 "k""#,
            "which is not a 64-bit integer",
            36,
        ),
        (
            r#"<Float32 name="k" valueReference="9" start="inf"/>"#,
            r#"Float32 "k""#,
            "which is not a number",
            38,
        ),
        (
            r#"<Boolean name="k" valueReference="9" start="yes"/>"#,
            r#"Boolean "k""#,
            "which is not a boolean (true or false)",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" start="1 x"><Dimension start="2"/></Float64>"#,
            r#"Float64 "k""#,
            r#"attribute "start": "x" is not a number"#,
            38,
        ),
        // A scalar has one start value.
        (
            r#"<Float64 name="k" valueReference="9" start="1 2"/>"#,
            r#"Float64 "k""#,
            "which is not a number",
            38,
        ),
        (
            r#"<Clock name="k" valueReference="9" causality="input" intervalVariability="sometimes"/>"#,
            r#"Clock "k""#,
            "invalid intervalVariability \"sometimes\"",
            54,
        ),
        (
            r#"<Float64 name="k" valueReference="9" causality="structural"/>"#,
            r#"Float64 "k""#,
            "invalid causality \"structural\"",
            38,
        ),
    ] {
        rejects(&Doc::with(line), element, part, 10, column);
    }
}

#[test]
fn string_and_binary_start_elements() {
    rejects(
        &Doc::with(r#"<Binary name="b" valueReference="9"><Start value="abc"/></Binary>"#),
        r#"Binary "b"/Start[1]"#,
        "which is not hexadecimal bytes",
        10,
        44,
    );
    rejects(
        &Doc::with(r#"<Binary name="b" valueReference="9"><Start value="+f"/></Binary>"#),
        r#"Binary "b"/Start[1]"#,
        "which is not hexadecimal bytes",
        10,
        44,
    );
    rejects(
        &Doc::with(
            r#"<String name="s" valueReference="9"><Start value="a"/><Start value="b"/></String>"#,
        ),
        r#"String "s"/Start[2]"#,
        "a scalar variable has one <Start> at most",
        10,
        55,
    );
    rejects(
        &Doc::with(r#"<String name="s" valueReference="9"><Start/></String>"#),
        r#"String "s"/Start[1]"#,
        "missing required attribute \"value\"",
        10,
        37,
    );
}

#[test]
fn elements_fmi3_does_not_have() {
    rejects(
        &Doc::with(r#"<Float16 name="k" valueReference="9"/>"#),
        r#"Float16 "k""#,
        "<Float16> is not an FMI 3.0 variable type",
        10,
        1,
    );
    rejects(
        &Doc::with(r#"<ScalarVariable name="k" valueReference="9"/>"#),
        r#"ScalarVariable "k""#,
        "<ScalarVariable> is not an FMI 3.0 variable type",
        10,
        1,
    );
    rejects(
        &Doc::new().types(r#"<TypeDefinitions><SimpleType name="T"/></TypeDefinitions>"#),
        r#"SimpleType "T""#,
        "<SimpleType> is not an FMI 3.0 type definition",
        5,
        18,
    );
}

#[test]
fn names_and_value_references_are_unique() {
    rejects(
        &Doc::with(r#"<Int32 name="u" valueReference="9"/>"#),
        r#"Int32 "u""#,
        "variable name \"u\" is not unique (also at line 7, column 1)",
        10,
        1,
    );
    rejects(
        &Doc::with(r#"<Int32 name="k" valueReference="9"><Alias name="y"/></Int32>"#),
        r#"Int32 "k""#,
        "variable name \"y\" is not unique (also at line 8, column 1)",
        10,
        1,
    );
    rejects(
        &Doc::with(r#"<Int32 name="k" valueReference="2"/>"#),
        r#"Int32 "k""#,
        "value reference 2 is also that of Float64 \"y\"",
        10,
        17,
    );
    rejects(
        &Doc::new().types(
            r#"<TypeDefinitions><Int8Type name="T"/><BooleanType name="T"/></TypeDefinitions>"#,
        ),
        r#"BooleanType "T""#,
        "type name \"T\" is defined more than once (also at line 5, column 18)",
        5,
        38,
    );
}

#[test]
fn references_resolve() {
    for (line, part, column) in [
        (
            r#"<Float64 name="k" valueReference="9" declaredType="Width"/>"#,
            "declaredType \"Width\" is not defined in TypeDefinitions",
            38,
        ),
        (
            r#"<Float32 name="k" valueReference="9" declaredType="Length"/>"#,
            "declaredType \"Length\" is a Float64Type, not a Float32Type",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" unit="kg"/>"#,
            "unit \"kg\" is not defined in UnitDefinitions",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" declaredType="Length" displayUnit="km"/>"#,
            "displayUnit \"km\" is not a display unit of unit \"m\"",
            60,
        ),
        (
            r#"<Float64 name="k" valueReference="9" derivative="99"/>"#,
            "derivative 99 is the value reference of no variable",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" derivative="3"/>"#,
            "derivative 3 is UInt64 \"n\", which is not a float variable",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" clocks="1"/>"#,
            "clocks 1 is Float64 \"u\", which is not a Clock",
            38,
        ),
        (
            r#"<Float64 name="k" valueReference="9" previous="42"/>"#,
            "previous 42 is the value reference of no variable",
            38,
        ),
    ] {
        let element = if line.starts_with("<Float32") {
            r#"Float32 "k""#
        } else {
            r#"Float64 "k""#
        };
        rejects(&Doc::with(line), element, part, 10, column);
    }
    rejects(
        &Doc::with(r#"<Enumeration name="k" valueReference="9"/>"#),
        r#"Enumeration "k""#,
        "missing required attribute \"declaredType\"",
        10,
        1,
    );
    rejects(
        &Doc::with(r#"<Clock name="k" valueReference="9" declaredType="Mode"/>"#),
        r#"Clock "k""#,
        "declaredType \"Mode\" is a EnumerationType, not a ClockType",
        10,
        36,
    );
}

#[test]
fn dimensions() {
    rejects(
        &Doc::with(r#"<Float64 name="k" valueReference="9"><Dimension/></Float64>"#),
        r#"Float64 "k"/Dimension[1]"#,
        "needs exactly one of the attributes \"start\" and \"valueReference\"",
        10,
        38,
    );
    rejects(
        &Doc::with(
            r#"<Float64 name="k" valueReference="9"><Dimension start="2" valueReference="3"/></Float64>"#,
        ),
        r#"Float64 "k"/Dimension[1]"#,
        "needs exactly one",
        10,
        38,
    );
    rejects(
        &Doc::with(r#"<Float64 name="k" valueReference="9"><Dimension valueReference="1"/></Float64>"#),
        r#"Float64 "k"/Dimension[1]"#,
        "valueReference 1 is Float64 \"u\", which is not a scalar UInt64 with causality=\"structuralParameter\"",
        10,
        49,
    );
    rejects(
        &Doc::with(
            r#"<Float64 name="k" valueReference="9" start="1 2 3"><Dimension start="2"/></Float64>"#,
        ),
        r#"Float64 "k""#,
        "has 3 start values, but its dimensions give 2 elements",
        10,
        38,
    );
    // n is 2: a 2 x 2 matrix has four.
    rejects(
        &Doc::with(
            r#"<Int32 name="k" valueReference="9" start="1 2 3"><Dimension valueReference="3"/><Dimension start="2"/></Int32>"#,
        ),
        r#"Int32 "k""#,
        "has 3 start values, but its dimensions give 4 elements",
        10,
        36,
    );
    let xml = Doc::with(
        r#"<Int32 name="k" valueReference="9" start="1 2 3 4"><Dimension valueReference="3"/><Dimension start="2"/></Int32>"#,
    )
    .xml();
    assert!(ModelDescription::from_xml(&xml).is_ok());
}

#[test]
fn the_model_structure() {
    for (structure, element, part, column) in [
        (
            r#"<Output valueReference="2"/><Output valueReference="7"/>"#,
            "ModelStructure/Output[2]",
            "valueReference 7 is the value reference of no variable",
            53,
        ),
        (
            r#"<Output valueReference="2"/><Output valueReference="1"/>"#,
            "ModelStructure/Output[2]",
            "refers to Float64 \"u\", whose causality is \"input\", not \"output\"",
            45,
        ),
        (
            r#"<Output valueReference="2"/><Output valueReference="2"/>"#,
            "ModelStructure/Output[2]",
            "Float64 \"y\" is listed more than once (also Output[1])",
            45,
        ),
        (
            r#"<Output valueReference="2"/><ContinuousStateDerivative valueReference="1"/>"#,
            "ModelStructure/ContinuousStateDerivative[1]",
            "refers to Float64 \"u\", which has no derivative attribute",
            45,
        ),
        (
            r#"<Output valueReference="2" dependencies="1 8"/>"#,
            "ModelStructure/Output[1]",
            "dependencies names 8, the value reference of no variable",
            44,
        ),
        (
            r#"<Output valueReference="2" dependencies="1" dependenciesKind="fixed constant"/>"#,
            "ModelStructure/Output[1]",
            "dependencies has 1 entries but dependenciesKind has 2",
            17,
        ),
        (
            r#"<Output valueReference="2" dependenciesKind="fixed"/>"#,
            "ModelStructure/Output[1]",
            "dependenciesKind is given without dependencies",
            17,
        ),
        (
            r#"<Output valueReference="2" dependencies="1 x"/>"#,
            "ModelStructure/Output[1]",
            "attribute \"dependencies\": \"x\" is not a value reference",
            44,
        ),
    ] {
        rejects(&Doc::new().structure(structure), element, part, 11, column);
    }
    rejects(
        &Doc::new().structure(""),
        r#"Float64 "y""#,
        "has causality=\"output\" but is not listed as an <Output> of the ModelStructure",
        8,
        1,
    );
}
