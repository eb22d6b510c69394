//! The FMI 3.0 description and the terminals, rendered from the same test table as the FMI 2.0
//! one, read back as text (fmpy validates the shipped ones: tests/python/test_fmi3.py).
mod common;

use common::{INFO, table};
use model_description::fmi3::{fmi3_model_description_xml, independent_time, instantiation_token, render_fmi3_xml};
use model_description::terminals::{terminals, terminals_and_icons_xml};
use model_description::*;

fn attr<'a>(xml: &'a str, element_start: &str, name: &str) -> Option<&'a str> {
    let i = xml.find(element_start)?;
    let tail = &xml[i..];
    let end = tail.find('>')?;
    let key = format!(" {name}=\"");
    let j = tail[..end].find(&key)? + key.len();
    let k = tail[j..].find('"')?;
    Some(&tail[j..j + k])
}

#[test]
fn token_is_derived_from_the_fmi3_xml_and_differs_from_the_guid() {
    let vars = table();
    let token = instantiation_token(&INFO, &vars).unwrap();
    assert_eq!(token, instantiation_token(&INFO, &vars).unwrap(), "deterministic");
    assert_ne!(token, guid(&INFO, &vars).unwrap());
    let xml = fmi3_model_description_xml(&INFO, &vars).unwrap();
    assert_eq!(attr(&xml, "<fmiModelDescription", "instantiationToken"), Some(token.as_str()));
    assert_eq!(attr(&xml, "<fmiModelDescription", "fmiVersion"), Some("3.0"));
    assert!(!xml.contains("numberOfEventIndicators") && !xml.contains("ScalarVariable") && !xml.contains("guid="));
    // any change of the table changes the token
    let mut other = table();
    other[0].description = "another description";
    assert_ne!(instantiation_token(&INFO, &other).unwrap(), token);
}

#[test]
fn variables_are_typed_elements_with_the_table_values_and_time_is_added() {
    let vars = table();
    let xml = render_fmi3_xml(&INFO, &vars, "{t}").unwrap();
    for (i, v) in vars.iter().enumerate() {
        let tag = match v.base_type() {
            BaseType::Real => "Float64",
            BaseType::Integer => "Int32",
            BaseType::Boolean => "Boolean",
        };
        let start = format!("<{tag} name=\"{}\" valueReference=\"{i}\"", v.name);
        assert!(xml.contains(&start), "{start} missing:\n{xml}");
        if let (BaseType::Real, Some(unit)) = (v.base_type(), v.unit) {
            assert_eq!(attr(&xml, &start, "unit"), Some(unit), "{}", v.name);
        }
    }
    assert_eq!(independent_time(&vars), Some(("time", vars.len() as u32)));
    let time = format!("<Float64 name=\"time\" valueReference=\"{}\"", vars.len());
    assert_eq!(attr(&xml, &time, "causality"), Some("independent"));
    assert_eq!(attr(&xml, &time, "unit"), Some("s"));
    assert!(xml.contains("<Unit name=\"s\">"), "the unit of time is declared");
}

#[test]
fn model_structure_lists_outputs_by_value_reference_in_schema_order() {
    let vars = table();
    let xml = render_fmi3_xml(&INFO, &vars, "{t}").unwrap();
    let outputs: Vec<usize> = (0..vars.len()).filter(|&i| vars[i].causality == Causality::Output).collect();
    assert!(!outputs.is_empty());
    for i in &outputs {
        assert!(xml.contains(&format!("<Output valueReference=\"{i}\"")), "output {i}:\n{xml}");
    }
    let first_output = xml.find("<Output ").unwrap();
    if let Some(iu) = xml.find("<InitialUnknown ") {
        assert!(iu > first_output, "InitialUnknown before Output");
    }
    assert!(!xml.contains("<Unknown ") && !xml.contains("index="));
}

#[test]
fn event_indicators_cannot_be_declared_in_fmi3_from_the_table() {
    let info = ModelInfo { number_of_event_indicators: 1, ..INFO };
    let err = render_fmi3_xml(&info, &table(), "{t}").unwrap_err().to_string();
    assert!(err.contains("event indicators") && err.contains("FMI 3.0"), "{err}");
}

#[test]
fn terminals_are_found_by_name() {
    let none = table();
    assert!(terminals(&none).iter().all(|t| t.name != "coil"));
    assert_eq!(terminals_and_icons_xml(&none, false).unwrap().is_some(), !terminals(&none).is_empty());
    let xml = terminals_and_icons_xml(&none, true).unwrap().unwrap();
    assert!(xml.contains("<fmiTerminalsAndIcons fmiVersion=\"3.0\">") && xml.contains("<Icon "), "{xml}");
    let mut damper = table();
    damper[common::idx::V].name = "v_rel";
    damper[common::idx::FORCE].name = "F_d";
    damper[common::idx::HELD].name = "u";
    let t = terminals(&damper);
    let names: Vec<&str> = t.iter().map(|t| t.name).collect();
    assert_eq!(names, ["mechanical", "coil"]);
    assert_eq!(t[0].members, [("v_rel", "v_rel"), ("F", "F_d")], "no x_rel in this table; F_d is the member F");
    assert_eq!(t[1].members, [("u", "u")]);
    let xml = terminals_and_icons_xml(&damper, false).unwrap().unwrap();
    assert!(xml.contains("<TerminalMemberVariable variableName=\"F_d\" memberName=\"F\" variableKind=\"signal\"/>"), "{xml}");
    assert!(!xml.contains("<GraphicalRepresentation"), "no icon given");
    // no force row: no mechanical terminal
    damper[common::idx::FORCE].name = "force";
    assert_eq!(terminals(&damper).iter().map(|t| t.name).collect::<Vec<_>>(), ["coil"]);
}
