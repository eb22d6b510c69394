//! The unit table: dimensional consistency, and the XML it produces.
mod common;

use common::{Dummy, INFO, table};
use model_description::units::{BaseUnit, UNITS, find, units_used};
use model_description::*;

/// Exponent vector (kg, m, s, A, K, mol, cd, rad).
fn dim(name: &str) -> [i32; 8] {
    let b = find(name)
        .unwrap_or_else(|| panic!("unit {name} missing"))
        .base;
    [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad]
}

fn combine(a: [i32; 8], b: [i32; 8], sign: i32) -> [i32; 8] {
    std::array::from_fn(|i| a[i] + sign * b[i])
}

#[test]
fn required_units_exist() {
    for name in [
        "m", "m/s", "m/s2", "N", "N.s/m", "N/m", "N/V", "kg", "s", "Hz", "V", "W", "J", "Ohm",
        "1/m", "1",
    ] {
        assert!(find(name).is_some(), "{name}");
    }
    assert!(find("furlong").is_none());
}

#[test]
fn derived_units_are_dimensionally_consistent() {
    let div = |a: &str, b: &str| combine(dim(a), dim(b), -1);
    let mul = |a: &str, b: &str| combine(dim(a), dim(b), 1);
    assert_eq!(dim("N"), mul("kg", "m/s2"));
    assert_eq!(dim("m/s"), div("m", "s"));
    assert_eq!(dim("m/s2"), div("m/s", "s"));
    assert_eq!(dim("N/m"), div("N", "m"));
    assert_eq!(dim("N.s/m"), combine(mul("N", "s"), dim("m"), -1));
    assert_eq!(dim("N/V"), div("N", "V"));
    assert_eq!(dim("J"), mul("N", "m"));
    assert_eq!(dim("W"), div("J", "s"));
    assert_eq!(dim("V"), div("W", "A"));
    assert_eq!(dim("Ohm"), div("V", "A"));
    assert_eq!(dim("Hz"), div("1", "s"));
    assert_eq!(dim("1/m"), div("1", "m"));
    assert_eq!(dim("1"), [0; 8]);
    // W = N * m/s: the coil power / dissipation bookkeeping of the damper.
    assert_eq!(dim("W"), mul("N", "m/s"));
}

#[test]
fn names_are_unique_and_sorted() {
    let names: Vec<&str> = UNITS.iter().map(|u| u.name).collect();
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(
        names, sorted,
        "UNITS is sorted by name and has no duplicates"
    );
    assert!(
        UNITS.iter().all(|u| u.base.factor.is_finite()
            && u.base.offset.is_finite()
            && u.base.factor != 0.0)
    );
}

#[test]
fn units_used_lists_each_used_unit_once_sorted() {
    let mut vars = table();
    vars[0].unit = Some("N"); // now "N" is used twice, "m/s" not at all
    let names: Vec<&str> = units_used(&vars).unwrap().iter().map(|u| u.name).collect();
    assert_eq!(names, ["1", "N", "N.s/m", "V", "m"]);
}

#[test]
fn every_unit_renders_with_its_exponents() {
    use fmi_schema::fmi2::Fmi2ModelDescription;
    use std::str::FromStr;
    let mut vars: Vec<Variable<Dummy>> = Vec::new();
    for (i, unit) in UNITS.iter().enumerate() {
        let mut v = table().remove(common::idx::GAIN);
        v.name = Box::leak(format!("p{i}").into_boxed_str());
        v.unit = Some(unit.name);
        vars.push(v);
    }
    let xml = render_xml(&INFO, &vars, "{g}").unwrap();
    let md = Fmi2ModelDescription::from_str(&xml).unwrap();
    let defs = md.unit_definitions.unwrap().units;
    assert_eq!(defs.len(), UNITS.len());
    for (def, unit) in defs.iter().zip(UNITS) {
        assert_eq!(def.name, unit.name);
        let b = def.base_unit.as_ref().unwrap();
        let nz = |x: i32| (x != 0).then_some(x);
        let BaseUnit {
            kg,
            m,
            s,
            a,
            k,
            mol,
            cd,
            rad,
            factor,
            offset,
        } = unit.base;
        assert_eq!(
            (b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad),
            (nz(kg), nz(m), nz(s), nz(a), nz(k), nz(mol), nz(cd), nz(rad)),
            "{}",
            unit.name
        );
        assert_eq!(b.factor.unwrap_or(1.0), factor);
        assert_eq!(b.offset.unwrap_or(0.0), offset);
    }
}
