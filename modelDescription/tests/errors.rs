//! Broken descriptions: each is rejected with an error that names the element and the
//! problem (and, for XML syntax, the line and column).

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

use model_description::*;

/// A valid description, assembled from parts that a test replaces.
struct Doc {
    root_attrs: &'static str,
    interfaces: &'static str,
    units: &'static str,
    types: &'static str,
    variables: String,
    structure: String,
}

const X: &str = r#"<ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1" derivative="0"/></ScalarVariable>"#;

impl Doc {
    fn new() -> Self {
        Self {
            root_attrs: r#"fmiVersion="2.0" modelName="m" guid="{g}""#,
            interfaces: r#"<CoSimulation modelIdentifier="m"/>"#,
            units: r#"<UnitDefinitions><Unit name="m"><DisplayUnit name="mm" factor="1000"/></Unit></UnitDefinitions>"#,
            types: r#"<TypeDefinitions>
                <SimpleType name="Length"><Real unit="m" min="0" max="10"/></SimpleType>
                <SimpleType name="Count"><Integer min="0" max="5"/></SimpleType>
                <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="3"/></Enumeration></SimpleType>
              </TypeDefinitions>"#,
            variables: r#"
              <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
              <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
              <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="2" unit="m"/></ScalarVariable>"#
                .into(),
            structure: r#"<Outputs><Unknown index="2" dependencies="1 3" dependenciesKind="dependent constant"/></Outputs>
                <InitialUnknowns><Unknown index="2"/></InitialUnknowns>"#
                .into(),
        }
    }

    fn vars(mut self, v: &str) -> Self {
        self.variables = v.into();
        self
    }

    fn structure(mut self, s: &str) -> Self {
        self.structure = s.into();
        self
    }

    fn xml(&self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription {}>\n{}\n{}\n{}\n<ModelVariables>{}\n</ModelVariables>\n<ModelStructure>{}</ModelStructure>\n</fmiModelDescription>\n",
            self.root_attrs, self.interfaces, self.units, self.types, self.variables, self.structure
        )
    }
}

/// The one problem `from_xml` reports; its element, and its message containing `part`.
#[track_caller]
fn rejects(doc: &Doc, element: &str, part: &str) {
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
        }
        other => panic!("expected Invalid {element}: {part}, got {other:?}\n{xml}"),
    }
}

#[track_caller]
fn xml_error(xml: &str, line: usize, column: usize, part: &str) {
    match ModelDescription::from_xml(xml) {
        Err(Error::Xml {
            line: l,
            column: c,
            message,
        }) => {
            assert_eq!((l, c), (line, column), "{message}");
            assert!(message.contains(part), "message {message:?} lacks {part:?}");
        }
        other => panic!("expected an XML error at {line}:{column}, got {other:?}"),
    }
}

#[test]
fn the_base_document_is_valid() {
    let md = ModelDescription::from_xml(&Doc::new().xml()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(md.validate_strict(), Ok(()));
    assert_eq!(md.model_variables.len(), 3);
}

#[test]
fn syntax_errors_have_line_and_column() {
    // Mismatched end tag: points at "</ModelExchange>".
    xml_error(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n  <CoSimulation modelIdentifier=\"m\">\n  </ModelExchange>\n</fmiModelDescription>\n",
        4,
        3,
        "expected `</CoSimulation>`, but `</ModelExchange>` was found",
    );
    // Columns count characters, not bytes: "µ" is two bytes.
    xml_error(
        "<fmiModelDescription modelName=\"µ\">\n <µ></c>\n</fmiModelDescription>",
        2,
        5,
        "expected `</µ>`",
    );
    // Duplicate attribute: points at the second one.
    xml_error(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n  <CoSimulation modelIdentifier=\"m\" modelIdentifier=\"n\"/>\n</fmiModelDescription>\n",
        2,
        37,
        "duplicated attribute",
    );
    // Unquoted value: points at the value.
    xml_error(
        "<fmiModelDescription fmiVersion=\"2.0\" a=b>\n</fmiModelDescription>",
        1,
        41,
        "must be enclosed",
    );
    // Unknown entity: points at the attribute.
    xml_error(
        "<fmiModelDescription fmiVersion=\"2.0\"\n    modelName=\"a&foo;\" guid=\"g\"/>",
        2,
        5,
        "unrecognized entity `foo`",
    );
    // Unclosed attribute value: points at the tag.
    xml_error(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n  <CoSimulation modelIdentifier=\"m/>\n</fmiModelDescription>\n",
        2,
        3,
        "not closed",
    );
    // Unclosed element at the end of the input.
    xml_error(
        "<fmiModelDescription fmiVersion=\"2.0\">\n  <CoSimulation modelIdentifier=\"m\"/>\n",
        3,
        1,
        "element <fmiModelDescription> opened at line 1, column 1 is not closed",
    );
    // Content after the root element.
    xml_error(
        "<fmiModelDescription/>\n\n  trailing",
        3,
        3,
        "text outside the root element",
    );
    xml_error(
        "<fmiModelDescription/>\n<again/>",
        2,
        1,
        "after the end of the root element",
    );
    xml_error("", 1, 1, "no root element");
    xml_error("  <!-- only a comment -->\n", 2, 1, "no root element");
}

#[test]
fn the_root_must_be_an_fmi_2_0_description() {
    match ModelDescription::from_xml("<fmiModelDescriptionX fmiVersion=\"2.0\"/>") {
        Err(Error::Invalid { element, message }) => {
            assert_eq!(element, "fmiModelDescriptionX");
            assert!(
                message.contains("expected <fmiModelDescription>"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    let mut doc = Doc::new();
    doc.root_attrs = r#"fmiVersion="3.0" modelName="m" guid="{g}""#;
    rejects(&doc, "fmiModelDescription", "fmiVersion is \"3.0\"");
    doc.root_attrs = r#"modelName="m" fmiVersion="1.0" guid="{g}""#;
    rejects(
        &doc,
        "fmiModelDescription",
        "fmiVersion is \"1.0\"; only FMI 2.0",
    );
    rejects(&doc, "fmiModelDescription", "(line 2, column 36)");
    // Checked also for descriptions built in code.
    let mut md = ModelDescription::from_xml(&Doc::new().xml()).unwrap_or_else(|e| panic!("{e}"));
    md.fmi_version = "2.0.1".into();
    assert_eq!(
        md.validate().map_err(|e| e.to_string()),
        Err("fmiModelDescription: fmiVersion is \"2.0.1\"; only FMI 2.0 (fmiVersion=\"2.0\") is supported".into())
    );
}

#[test]
fn missing_required_attributes() {
    let mut doc = Doc::new();
    doc.root_attrs = r#"fmiVersion="2.0" modelName="m""#;
    rejects(
        &doc,
        "fmiModelDescription",
        "missing required attribute \"guid\"",
    );
    doc.root_attrs = r#"fmiVersion="2.0" guid="g""#;
    rejects(
        &doc,
        "fmiModelDescription",
        "missing required attribute \"modelName\"",
    );
    doc.root_attrs = r#"modelName="m" guid="g""#;
    rejects(
        &doc,
        "fmiModelDescription",
        "missing required attribute \"fmiVersion\"",
    );

    let mut doc = Doc::new();
    doc.interfaces = r#"<CoSimulation canHandleVariableCommunicationStepSize="true"/>"#;
    rejects(
        &doc,
        "CoSimulation",
        "missing required attribute \"modelIdentifier\"",
    );
    doc.interfaces = r#"<ModelExchange/>"#;
    rejects(
        &doc,
        "ModelExchange",
        "missing required attribute \"modelIdentifier\"",
    );
    doc.interfaces =
        r#"<CoSimulation modelIdentifier="m"><SourceFiles><File/></SourceFiles></CoSimulation>"#;
    rejects(
        &doc,
        "CoSimulation/SourceFiles/File[1]",
        "missing required attribute \"name\"",
    );

    let doc = Doc::new().vars(
        r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
           <ScalarVariable valueReference="1" causality="output"><Real/></ScalarVariable>"#,
    );
    rejects(
        &doc,
        "ModelVariables/ScalarVariable[2]",
        "missing required attribute \"name\"",
    );
    rejects(
        &doc,
        "ModelVariables/ScalarVariable[2]",
        "(line 11, column 12)",
    );
    let doc = Doc::new()
        .vars(r#"<ScalarVariable name="u" causality="input"><Real start="0"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"",
        "missing required attribute \"valueReference\"",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="e" valueReference="0" variability="discrete"><Enumeration start="1"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"e\"/Enumeration",
        "missing required attribute \"declaredType\"",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="e" valueReference="0"/>"#);
    rejects(&doc, "ScalarVariable \"e\"", "has no type element");
    let doc = Doc::new()
        .structure(r#"<Outputs><Unknown index="2"/><Unknown dependencies=""/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[2]",
        "missing required attribute \"index\"",
    );

    let mut doc = Doc::new();
    doc.units = r#"<UnitDefinitions><Unit name="m"/><Unit/></UnitDefinitions>"#;
    rejects(
        &doc,
        "UnitDefinitions/Unit[2]",
        "missing required attribute \"name\"",
    );
    doc.units =
        r#"<UnitDefinitions><Unit name="m"><DisplayUnit factor="2"/></Unit></UnitDefinitions>"#;
    rejects(
        &doc,
        "Unit \"m\"/DisplayUnit[1]",
        "missing required attribute \"name\"",
    );
    let mut doc = Doc::new();
    doc.types = r#"<TypeDefinitions><SimpleType name="Mode"><Enumeration><Item name="a"/></Enumeration></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "SimpleType \"Mode\"/Enumeration/Item[1]",
        "missing required attribute \"value\"",
    );
    doc.types = r#"<TypeDefinitions><SimpleType><Real/></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "TypeDefinitions/SimpleType[1]",
        "missing required attribute \"name\"",
    );
}

#[test]
fn missing_required_elements() {
    let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/><ModelStructure/></fmiModelDescription>"#;
    match ModelDescription::from_xml(xml) {
        Err(Error::Invalid { element, message }) => {
            assert_eq!(element, "fmiModelDescription");
            assert!(
                message.contains("missing required element <ModelVariables>"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/><ModelVariables/></fmiModelDescription>"#;
    match ModelDescription::from_xml(xml) {
        Err(Error::Invalid { message, .. }) => {
            assert!(
                message.contains("missing required element <ModelStructure>"),
                "{message}"
            )
        }
        other => panic!("{other:?}"),
    }
    let mut doc = Doc::new();
    doc.interfaces = r#"<CoSimulation modelIdentifier="m"/><CoSimulation modelIdentifier="n"/>"#;
    rejects(
        &doc,
        "CoSimulation",
        "<CoSimulation> appears more than once",
    );
}

#[test]
fn bad_attribute_values() {
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" causality="foo"><Real start="0"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"",
        "invalid causality \"foo\" (expected one of: parameter, calculatedParameter, input, output, local, independent)",
    );
    // The position is that of the attribute.
    rejects(&doc, "ScalarVariable \"u\"", "(line 10, column 61)");
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" variability="sometimes"><Real start="0"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"",
        "invalid variability \"sometimes\"",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" initial="maybe"><Real start="0"/></ScalarVariable>"#);
    rejects(&doc, "ScalarVariable \"u\"", "invalid initial \"maybe\"");
    let doc = Doc::new()
        .vars(r#"<ScalarVariable name="u" valueReference="-1"><Real start="0"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"",
        "attribute \"valueReference\" is \"-1\", which is not an unsigned 32-bit integer",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real start="one"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"/Real",
        "attribute \"start\" is \"one\", which is not a number",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real start="inf"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"u\"/Real",
        "attribute \"start\" is \"inf\"",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="b" valueReference="0" causality="input" variability="discrete"><Boolean start="yes"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"b\"/Boolean",
        "is \"yes\", which is not a boolean",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="i" valueReference="0" causality="input" variability="discrete"><Integer start="2147483648"/></ScalarVariable>"#);
    rejects(
        &doc,
        "ScalarVariable \"i\"/Integer",
        "which is not a 32-bit integer",
    );
    let doc = Doc::new().structure(r#"<Outputs><Unknown index="2" dependencies="1 x"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "attribute \"dependencies\": \"x\" is not a variable index",
    );
    let doc = Doc::new().structure(
        r#"<Outputs><Unknown index="2" dependencies="1" dependenciesKind="weird"/></Outputs>"#,
    );
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "invalid dependenciesKind \"weird\"",
    );
    let mut doc = Doc::new();
    doc.interfaces = r#"<CoSimulation modelIdentifier="m" canInterpolateInputs="yes"/>"#;
    rejects(
        &doc,
        "CoSimulation",
        "attribute \"canInterpolateInputs\" is \"yes\"",
    );
}

#[test]
fn no_interface() {
    let mut doc = Doc::new();
    doc.interfaces = "";
    rejects(
        &doc,
        "fmiModelDescription",
        "neither <ModelExchange> nor <CoSimulation> is present",
    );
    doc.interfaces = r#"<CoSimulation modelIdentifier="my-model"/>"#;
    rejects(
        &doc,
        "CoSimulation",
        "modelIdentifier \"my-model\" is not a C identifier",
    );
}

#[test]
fn duplicate_names() {
    let doc = Doc::new().vars(&format!(
        "{}{}",
        Doc::new().variables,
        r#"<ScalarVariable name="k" valueReference="9" causality="parameter" variability="fixed"><Real start="2"/></ScalarVariable>"#
    ));
    rejects(
        &doc,
        "ScalarVariable \"k\"",
        "variable name is not unique (ModelVariables/ScalarVariable[3] and ScalarVariable[4])",
    );
    let mut doc = Doc::new();
    doc.units = r#"<UnitDefinitions><Unit name="m"/><Unit name="m"/></UnitDefinitions>"#;
    rejects(&doc, "Unit \"m\"", "defined more than once");
    let mut doc = Doc::new();
    doc.types = r#"<TypeDefinitions><SimpleType name="k"><Real/></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "SimpleType \"k\"",
        "a ScalarVariable has the same name \"k\"",
    );
    doc.types = r#"<TypeDefinitions><SimpleType name="E"><Enumeration><Item name="a" value="1"/><Item name="b" value="1"/></Enumeration></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "SimpleType \"E\"/Item \"b\"",
        "value 1 is used by another item",
    );
    doc.types =
        r#"<TypeDefinitions><SimpleType name="E"><Enumeration/></SimpleType></TypeDefinitions>"#;
    rejects(&doc, "SimpleType \"E\"", "enumeration has no Item");
}

#[test]
fn required_start_values() {
    let doc = Doc::new().vars(r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"u\"",
        "has no start value, which causality=\"input\" requires",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="b" valueReference="0" causality="input" variability="discrete"><Boolean/></ScalarVariable>"#).structure("");
    rejects(&doc, "ScalarVariable \"b\"", "has no start value");
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "has no start value, which initial=\"exact\" requires",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="t" valueReference="0" causality="independent"><Real start="0"/></ScalarVariable>"#).structure("");
    rejects(&doc, "ScalarVariable \"t\"", "must not have a start value");
}

#[test]
fn causality_variability_initial_table() {
    let case = |attrs: &str, element: &str, part: &str| {
        let v = format!(
            r#"<ScalarVariable name="v" valueReference="5" {attrs}><Real start="1"/></ScalarVariable>"#
        );
        let doc = Doc::new().vars(&v).structure("");
        rejects(&doc, element, part);
    };
    let el = "ScalarVariable \"v\"";
    case(
        r#"causality="parameter""#,
        el,
        "causality=\"parameter\" and variability=\"continuous\" is not allowed",
    );
    case(
        r#"causality="input" variability="constant""#,
        el,
        "causality=\"input\" and variability=\"constant\" is not allowed",
    );
    case(
        r#"causality="independent" variability="discrete""#,
        el,
        "is not allowed",
    );
    case(
        r#"causality="calculatedParameter" variability="constant""#,
        el,
        "is not allowed",
    );
    case(
        r#"causality="parameter" variability="fixed" initial="calculated""#,
        el,
        "initial=\"calculated\" is not allowed with causality=\"parameter\" and variability=\"fixed\" (allowed: exact)",
    );
    case(
        r#"causality="calculatedParameter" variability="tunable" initial="exact""#,
        el,
        "(allowed: calculated, approx)",
    );
    case(
        r#"variability="constant" initial="approx""#,
        el,
        "initial=\"approx\" is not allowed with causality=\"local\" and variability=\"constant\"",
    );
    case(
        r#"causality="input" initial="approx""#,
        el,
        "initial=\"approx\" is not allowed with causality=\"input\"",
    );

    // Legal combinations pass.
    for attrs in [
        r#"causality="local" variability="fixed" initial="approx""#,
        r#"causality="local" variability="discrete" initial="exact""#,
        r#"causality="parameter" variability="tunable""#,
        r#"variability="constant""#,
    ] {
        let v = format!(
            r#"<ScalarVariable name="v" valueReference="5" {attrs}><Real start="1"/></ScalarVariable>"#
        );
        let xml = Doc::new().vars(&v).structure("").xml();
        assert!(
            ModelDescription::from_xml(&xml).is_ok(),
            "{attrs}: {:?}",
            ModelDescription::from_xml(&xml)
        );
    }

    // initial="exact" on an input: fmpy accepts it, the FMI 2.0 table does not.
    let v = r#"<ScalarVariable name="v" valueReference="5" causality="input" initial="exact"><Real start="1"/></ScalarVariable>"#;
    let md = ModelDescription::from_xml(&Doc::new().vars(v).structure("").xml())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        md.validate_strict().map_err(|e| e.to_string()),
        Err("ScalarVariable \"v\": initial=\"exact\" is not allowed with causality=\"input\" and variability=\"continuous\" (allowed: none)".into())
    );
}

#[test]
fn model_structure_outputs() {
    let doc = Doc::new().structure(r#"<InitialUnknowns><Unknown index="2"/></InitialUnknowns>"#);
    rejects(
        &doc,
        "ScalarVariable \"y\"",
        "has causality=\"output\" but is not listed in ModelStructure/Outputs",
    );
    let doc =
        Doc::new().structure(r#"<Outputs><Unknown index="2"/><Unknown index="4"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[2]",
        "index 4 is out of range (there are 3 variables; indices start at 1)",
    );
    let doc =
        Doc::new().structure(r#"<Outputs><Unknown index="0"/><Unknown index="2"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "index 0 is out of range",
    );
    let doc =
        Doc::new().structure(r#"<Outputs><Unknown index="1"/><Unknown index="2"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "refers to ScalarVariable \"u\", whose causality is \"input\", not \"output\"",
    );
    let doc =
        Doc::new().structure(r#"<Outputs><Unknown index="2"/><Unknown index="2"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[2]",
        "index 2 (ScalarVariable \"y\") is listed more than once (also Unknown[1])",
    );
}

#[test]
fn model_structure_dependencies() {
    let doc = Doc::new().structure(r#"<Outputs><Unknown index="2" dependencies="1 7"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "dependencies refers to variable index 7, which is out of range",
    );
    let doc = Doc::new().structure(r#"<Outputs><Unknown index="2"/></Outputs><InitialUnknowns><Unknown index="2" dependencies="0"/></InitialUnknowns>"#);
    rejects(
        &doc,
        "ModelStructure/InitialUnknowns/Unknown[1]",
        "variable index 0, which is out of range",
    );
    let doc = Doc::new().structure(
        r#"<Outputs><Unknown index="2" dependencies="1 3" dependenciesKind="constant"/></Outputs>"#,
    );
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "dependencies has 2 entries but dependenciesKind has 1",
    );
    let doc = Doc::new()
        .structure(r#"<Outputs><Unknown index="2" dependenciesKind="constant"/></Outputs>"#);
    rejects(
        &doc,
        "ModelStructure/Outputs/Unknown[1]",
        "dependenciesKind is given without dependencies",
    );
}

#[test]
fn derivatives() {
    let vars = r#"
        <ScalarVariable name="x" valueReference="0" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
        <ScalarVariable name="der(x)" valueReference="1"><Real derivative="1"/></ScalarVariable>"#;
    let doc = Doc::new().vars(vars).structure(
        r#"<Outputs><Unknown index="1"/></Outputs><Derivatives><Unknown index="1"/></Derivatives>"#,
    );
    rejects(
        &doc,
        "ModelStructure/Derivatives/Unknown[1]",
        "refers to ScalarVariable \"x\", which has no derivative attribute",
    );
    let doc = Doc::new().vars(vars).structure(
        r#"<Outputs><Unknown index="1"/></Outputs><Derivatives><Unknown index="3"/></Derivatives>"#,
    );
    rejects(
        &doc,
        "ModelStructure/Derivatives/Unknown[1]",
        "index 3 is out of range",
    );
    let bad = r#"
        <ScalarVariable name="x" valueReference="0" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
        <ScalarVariable name="der(x)" valueReference="1"><Real derivative="5"/></ScalarVariable>"#;
    let doc = Doc::new()
        .vars(bad)
        .structure(r#"<Outputs><Unknown index="1"/></Outputs>"#);
    rejects(
        &doc,
        "ScalarVariable \"der(x)\"",
        "derivative=\"5\" refers to no variable (there are 2; indices start at 1)",
    );
    let doc = Doc::new()
        .vars(X)
        .structure(r#"<Outputs><Unknown index="1"/></Outputs>"#);
    rejects(
        &doc,
        "ScalarVariable \"x\"",
        "derivative=\"0\" refers to no variable",
    );

    // Model Exchange needs all state derivatives listed (strict only).
    let mut doc = Doc::new()
        .vars(vars)
        .structure(r#"<Outputs><Unknown index="1"/></Outputs>"#);
    doc.interfaces = r#"<ModelExchange modelIdentifier="m"/>"#;
    let md = ModelDescription::from_xml(&doc.xml()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        md.validate_strict().map_err(|e| e.to_string()),
        Err("ScalarVariable \"der(x)\": is a state derivative but is not listed in ModelStructure/Derivatives (required for Model Exchange)".into())
    );
}

#[test]
fn declared_types_and_units() {
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" declaredType="Pressure"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "declaredType \"Pressure\" is not defined in TypeDefinitions",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" declaredType="Count"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "declaredType \"Count\" is of type Integer, but the variable is Real",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" unit="bar"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "unit \"bar\" is not defined in UnitDefinitions",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" unit="m" displayUnit="km"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "displayUnit \"km\" is not a display unit of unit \"m\"",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" displayUnit="mm"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "displayUnit \"mm\" is given without a unit",
    );
    // The unit may come from the declared type.
    let ok = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" declaredType="Length" displayUnit="mm"/></ScalarVariable>"#).structure("");
    assert!(ModelDescription::from_xml(&ok.xml()).is_ok());
    let mut doc = Doc::new();
    doc.types = r#"<TypeDefinitions><SimpleType name="Speed"><Real unit="m/s"/></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "SimpleType \"Speed\"",
        "unit \"m/s\" is not defined in UnitDefinitions",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="e" valueReference="0" causality="input" variability="discrete"><Enumeration declaredType="Length" start="1"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"e\"",
        "declaredType \"Length\" is of type Real, but the variable is Enumeration",
    );
}

#[test]
fn bounds() {
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1" min="2" max="1"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "min (2) is greater than max (1)",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="1.5" min="0" max="1"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "start 1.5 is outside [min, max] = [0, 1]",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="-0.25" min="0"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "start -0.25 is outside [min, max] = [0, INF]",
    );
    // Bounds inherited from the declared type (Length: [0, 10]).
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="11" declaredType="Length"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "start 11 is outside [min, max] = [0, 10]",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="p" valueReference="0" causality="parameter" variability="fixed"><Real start="-1" declaredType="Length" min="12"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"p\"",
        "min (12) is greater than max (10)",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="i" valueReference="0" causality="parameter" variability="fixed"><Integer start="6" declaredType="Count"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"i\"",
        "start 6 is outside [min, max] = [0, 5]",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="i" valueReference="0" causality="parameter" variability="fixed"><Integer start="1" min="3" max="2"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"i\"",
        "min (3) is greater than max (2)",
    );
    let mut doc = Doc::new();
    doc.types = r#"<TypeDefinitions><SimpleType name="Count"><Integer min="9" max="5"/></SimpleType></TypeDefinitions>"#;
    rejects(
        &doc,
        "SimpleType \"Count\"",
        "min (9) is greater than max (5)",
    );
    let doc = Doc::new().vars(r#"<ScalarVariable name="e" valueReference="0" causality="input" variability="discrete"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>"#).structure("");
    rejects(
        &doc,
        "ScalarVariable \"e\"",
        "start 2 is not the value of any item of enumeration \"Mode\"",
    );
}

#[test]
fn value_references() {
    // Different types may share a value reference: each type has its own set.
    let ok = Doc::new().vars(
        r#"<ScalarVariable name="r" valueReference="0" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
           <ScalarVariable name="i" valueReference="0" causality="parameter" variability="fixed"><Integer start="2"/></ScalarVariable>
           <ScalarVariable name="b" valueReference="0" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
           <ScalarVariable name="s" valueReference="0" causality="parameter" variability="fixed"><String start="x"/></ScalarVariable>
           <ScalarVariable name="r_alias" valueReference="0" causality="local" variability="fixed"><Real/></ScalarVariable>
           <ScalarVariable name="r_same" valueReference="0" causality="local" variability="constant"><Real start="1.0"/></ScalarVariable>"#,
    ).structure("");
    let md = ModelDescription::from_xml(&ok.xml()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(md.validate_strict(), Ok(()));
    // Aliases of one value with different start values.
    let doc = Doc::new().vars(
        r#"<ScalarVariable name="r" valueReference="3" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
           <ScalarVariable name="r2" valueReference="3" causality="parameter" variability="fixed"><Real start="2"/></ScalarVariable>"#,
    ).structure("");
    rejects(&doc, "ScalarVariable \"r2\"", "has valueReference 3 like ScalarVariable \"r\", so the two are one Real value, but their start values differ (1 and 2)");
    // Integer and Enumeration share one set of value references.
    let doc = Doc::new().vars(
        r#"<ScalarVariable name="i" valueReference="3" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
           <ScalarVariable name="e" valueReference="3" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="3"/></ScalarVariable>"#,
    ).structure("");
    rejects(
        &doc,
        "ScalarVariable \"e\"",
        "one Integer value, but their start values differ (1 and 3)",
    );
}

#[test]
fn default_experiment() {
    let mut doc = Doc::new();
    doc.types = r#"<DefaultExperiment startTime="2" stopTime="1"/>"#;
    rejects(
        &doc,
        "DefaultExperiment",
        "stopTime (1) is before startTime (2)",
    );
    doc.types = r#"<DefaultExperiment stepSize="0"/>"#;
    rejects(
        &doc,
        "DefaultExperiment",
        "stepSize is 0, expected a positive number",
    );
    doc.types = r#"<DefaultExperiment tolerance="-1e-6"/>"#;
    rejects(
        &doc,
        "DefaultExperiment",
        "tolerance is -1e-6, expected a positive number",
    );
}

#[test]
fn all_problems_are_listed_in_document_order() {
    let doc = Doc::new()
        .vars(
            r#"<ScalarVariable name="u" valueReference="0" causality="input"><Real/></ScalarVariable>
               <ScalarVariable name="u" valueReference="1" causality="output"><Real declaredType="Nope"/></ScalarVariable>"#,
        )
        .structure(r#"<Outputs><Unknown index="9"/></Outputs>"#);
    let md = ModelDescription::from_xml_unchecked(&doc.xml()).unwrap_or_else(|e| panic!("{e}"));
    let problems: Vec<String> = md
        .problems(Strictness::Standard)
        .iter()
        .map(ToString::to_string)
        .collect();
    assert_eq!(
        problems,
        vec![
            "ScalarVariable \"u\": variable name is not unique (ModelVariables/ScalarVariable[1] and ScalarVariable[2])",
            "ScalarVariable \"u\": has no start value, which causality=\"input\" requires",
            "ScalarVariable \"u\": declaredType \"Nope\" is not defined in TypeDefinitions",
            "ModelStructure/Outputs/Unknown[1]: index 9 is out of range (there are 2 variables; indices start at 1)",
            "ScalarVariable \"u\": has causality=\"output\" but is not listed in ModelStructure/Outputs",
        ]
    );
    // from_xml reports the first.
    assert_eq!(
        ModelDescription::from_xml(&doc.xml())
            .err()
            .map(|e| e.to_string()),
        Some(problems[0].clone())
    );
}

#[test]
fn names_follow_the_naming_convention_in_strict_checks() {
    let named = |convention: &str, name: &str| {
        let mut doc = Doc::new().vars(&format!(
            r#"<ScalarVariable name="{name}" valueReference="0" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>"#
        )).structure("");
        doc.root_attrs = if convention == "structured" {
            r#"fmiVersion="2.0" modelName="m" guid="{g}" variableNamingConvention="structured""#
        } else {
            r#"fmiVersion="2.0" modelName="m" guid="{g}""#
        };
        let md = ModelDescription::from_xml(&doc.xml()).unwrap_or_else(|e| panic!("{name}: {e}"));
        md.validate_strict().map_err(|e| e.to_string())
    };
    for good in [
        "x",
        "_x1",
        "a.b.c",
        "a[1].b[2,3]",
        "der(x)",
        "der(a.b[1],2)",
        "'quoted name (with) [odd] chars'",
        "'it\\'s'",
        "a.'b c'.d",
    ] {
        assert_eq!(named("structured", good), Ok(()), "{good}");
    }
    for bad in [
        "1x",
        "a..b",
        "a[]",
        "a[1",
        "der(x",
        "der(x,)",
        "a b",
        "'unterminated",
        "''",
        "a.",
        "x-y",
    ] {
        let got = named("structured", bad);
        assert_eq!(
            got,
            Err(format!(
                "ScalarVariable \"{bad}\": \"{bad}\" is not a legal name for variableNamingConvention=\"structured\""
            )),
            "{bad}"
        );
    }
    // Flat names may hold anything but line breaks and tabs (escaped here as XML
    // character references so that they survive attribute normalization).
    assert_eq!(named("flat", "a b-c.d[x]"), Ok(()));
    assert_eq!(
        named("flat", "a&#9;b"),
        Err("ScalarVariable \"a\tb\": the name contains the character U+0009, which a flat name must not".into())
    );
}
