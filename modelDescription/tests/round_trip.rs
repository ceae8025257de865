//! Writing and reading back: nothing is lost, and what is written is what the schema
//! and fmpy accept (no empty list elements, `dependencies=""` for an empty list).

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

use model_description::*;

mod common;

use common::*;

#[test]
fn built_description_is_valid_and_round_trips() {
    let md = everything();
    assert_eq!(md.validate_strict(), Ok(()));
    let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
    let back = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(back, md, "\n{xml}");
    // -0.0 == 0.0 for PartialEq; the sign must survive too.
    match &back.model_variables[3].kind {
        VariableKind::Real(r) => assert!(r.start.is_some_and(|s| s == 0.0 && s.is_sign_negative())),
        other => panic!("{other:?}"),
    }
    // Writing is deterministic.
    assert_eq!(back.to_xml().ok(), Some(xml));
}

#[test]
fn minimal_description_round_trips() {
    let md = minimal();
    assert_eq!(md.validate_strict(), Ok(()));
    let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ModelDescription::from_xml(&xml), Ok(md));
}

#[test]
fn third_party_descriptions_round_trip() {
    for name in FIXTURES {
        let md =
            ModelDescription::from_xml(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let xml = md.to_xml().unwrap_or_else(|e| panic!("{name}: {e}"));
        let back =
            ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{name}: {e}\n{xml}"));
        assert_eq!(back, md, "{name}");
        assert_eq!(back.to_xml().as_deref(), Ok(xml.as_str()), "{name}");
    }
}

#[test]
fn empty_dependencies_are_written_as_empty_attribute() {
    let xml = everything().to_xml().unwrap_or_else(|e| panic!("{e}"));
    assert!(
        xml.contains(r#"<Unknown index="2" dependencies="" dependenciesKind=""/>"#),
        "{xml}"
    );
    assert!(
        xml.contains(
            r#"<Unknown index="8" dependencies="4 6" dependenciesKind="discrete dependent"/>"#
        ),
        "{xml}"
    );
    // No dependency information: neither attribute.
    assert!(xml.contains(r#"<Unknown index="3"/>"#), "{xml}");
}

#[test]
fn no_empty_list_elements_are_written() {
    let xml = minimal().to_xml().unwrap_or_else(|e| panic!("{e}"));
    for absent in [
        "<Derivatives",
        "<InitialUnknowns",
        "<SourceFiles",
        "<UnitDefinitions",
        "<TypeDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<ModelExchange",
    ] {
        assert!(!xml.contains(absent), "{absent} written:\n{xml}");
    }
    assert!(xml.contains("<Outputs>"), "{xml}");

    let mut md = minimal();
    md.model_structure.outputs.clear();
    md.model_variables[0].causality = Causality::Local;
    let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
    assert!(xml.contains("<ModelStructure/>"), "{xml}");
    assert!(!xml.contains("<Outputs"), "{xml}");
    assert_eq!(ModelDescription::from_xml(&xml), Ok(md));
}

#[test]
fn elements_are_written_in_schema_order() {
    let xml = everything().to_xml().unwrap_or_else(|e| panic!("{e}"));
    assert!(
        xml.starts_with(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\""
        ),
        "{xml}"
    );
    let order = [
        "<ModelExchange",
        "<CoSimulation",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment",
        "<ModelVariables>",
        "<ModelStructure>",
        "<Outputs>",
        "<Derivatives>",
        "<InitialUnknowns>",
        "</fmiModelDescription>",
    ];
    let positions: Vec<usize> = order
        .iter()
        .map(|tag| {
            xml.find(tag)
                .unwrap_or_else(|| panic!("{tag} missing:\n{xml}"))
        })
        .collect();
    assert!(
        positions.windows(2).all(|w| w[0] < w[1]),
        "{positions:?}\n{xml}"
    );
    // Indented: each ScalarVariable on its own line, two spaces per level.
    assert!(
        xml.contains("\n  <ModelVariables>\n    <ScalarVariable name=\"time\""),
        "{xml}"
    );
}

#[test]
fn numbers_are_written_so_they_read_back_exactly() {
    let values = [
        0.1,
        1.0 / 3.0,
        1e-3,
        2e-3,
        -273.15,
        1e-300,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        1e21,
        123_456_789.123_456_79,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for x in values {
        let mut md = minimal();
        md.model_variables[0].kind = real(Some(x));
        let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
        let back = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{x}: {e}"));
        match &back.model_variables[0].kind {
            VariableKind::Real(r) => {
                assert_eq!(r.start.map(f64::to_bits), Some(x.to_bits()), "{x}")
            }
            other => panic!("{other:?}"),
        }
    }
    let mut md = minimal();
    md.model_variables[0].kind = real(Some(f64::NAN));
    let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
    assert!(xml.contains(r#"start="NaN""#), "{xml}");
    let back = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        matches!(&back.model_variables[0].kind, VariableKind::Real(r) if r.start.is_some_and(f64::is_nan))
    );

    // The XML spellings of a few values.
    for (x, text) in [
        (1.0, "1"),
        (1e-3, "0.001"),
        (-0.5, "-0.5"),
        (1e-7, "1e-7"),
        (f64::INFINITY, "INF"),
        (f64::NEG_INFINITY, "-INF"),
    ] {
        let mut md = minimal();
        md.model_variables[0].kind = real(Some(x));
        let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}"));
        assert!(xml.contains(&format!("start=\"{text}\"")), "{x} -> {xml}");
    }
}

#[test]
fn characters_xml_cannot_carry_are_rejected_when_writing() {
    let mut md = minimal();
    md.model_variables[0].description = Some("bell \u{7}".into());
    match md.to_xml() {
        Err(Error::Invalid { element, message }) => {
            assert_eq!(element, "ScalarVariable \"y\"");
            assert!(
                message.contains("\"description\"") && message.contains("U+0007"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn json_round_trip() {
    let md = everything();
    let json = serde_json::to_string_pretty(&md).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        json.contains("\"causality\": \"calculatedParameter\""),
        "{json}"
    );
    let back: ModelDescription = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, md);
}
