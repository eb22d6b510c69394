//! The GUID: deterministic, well formed, and sensitive to every attribute of the table.
mod common;

use common::{Dummy, INFO, idx, table};
use model_description::guid::PLACEHOLDER_GUID;
use model_description::*;

/// A named edit of the table or of the model info.
type Edit<T> = (&'static str, Box<dyn Fn(&mut T)>);

fn guid_of(vars: &[Variable<Dummy>]) -> String {
    guid(&INFO, vars).expect("valid table")
}

fn is_well_formed(g: &str) -> bool {
    let inner = g.strip_prefix('{').and_then(|s| s.strip_suffix('}'));
    let Some(inner) = inner else { return false };
    let groups: Vec<&str> = inner.split('-').collect();
    groups.iter().map(|s| s.len()).eq([8, 4, 4, 4, 12])
        && groups.iter().all(|s| {
            s.chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
        })
}

#[test]
fn deterministic_and_well_formed() {
    let a = guid_of(&table());
    assert_eq!(a, guid_of(&table()));
    assert!(is_well_formed(&a), "{a}");
    assert_ne!(a, PLACEHOLDER_GUID);
    assert_eq!(&a[15..16], "8", "RFC 9562 version 8: {a}");
    assert!("89ab".contains(&a[20..21]), "RFC 9562 variant: {a}");
}

#[test]
fn model_description_xml_carries_the_guid() {
    let xml = model_description_xml(&INFO, &table()).unwrap();
    assert!(xml.contains(&format!("guid=\"{}\"", guid_of(&table()))));
    assert_eq!(
        xml,
        render_xml(&INFO, &table(), &guid_of(&table())).unwrap()
    );
}

#[test]
fn cache_returns_the_same_guid() {
    static CACHE: GuidCache = GuidCache::new();
    let vars = table();
    assert_eq!(CACHE.get(&INFO, &vars).unwrap(), guid_of(&vars));
    assert_eq!(CACHE.get(&INFO, &vars).unwrap(), guid_of(&vars));
    let bad = GuidCache::new();
    assert!(bad.get(&INFO, &Vec::<Variable<Dummy>>::new()).is_err());
}

#[test]
fn changes_with_every_variable_attribute() {
    let base = guid_of(&table());
    let edits: Vec<Edit<Vec<Variable<Dummy>>>> = vec![
        ("name", Box::new(|v| v[idx::GAIN].name = "gain2")),
        (
            "description",
            Box::new(|v| v[idx::V].description = "velocity!"),
        ),
        (
            "causality",
            Box::new(|v| {
                v[idx::INTERNAL].causality = Causality::Output;
            }),
        ),
        (
            "variability",
            Box::new(|v| v[idx::ENABLED].variability = Variability::Fixed),
        ),
        (
            "initial",
            Box::new(|v| v[idx::FORCE].initial = Some(Initial::Calculated)),
        ),
        ("unit", Box::new(|v| v[idx::FORCE].unit = Some("kg"))),
        ("no unit", Box::new(|v| v[idx::FORCE].unit = None)),
        (
            "start",
            Box::new(|v| v[idx::GAIN].start = Some(1500.0000000000002)),
        ),
        (
            "integer start",
            Box::new(|v| v[idx::MODE].start = Some(3.0)),
        ),
        (
            "boolean start",
            Box::new(|v| v[idx::ENABLED].start = Some(0.0)),
        ),
        (
            "range max",
            Box::new(|v| v[idx::N].range = Range::closed(0.0, 11.0)),
        ),
        (
            "range min",
            Box::new(|v| v[idx::N].range = Range::closed(1.0, 10.0)),
        ),
        (
            "min exclusive",
            Box::new(|v| v[idx::HELD].range.min_exclusive = true),
        ),
        (
            "exclusive bound",
            Box::new(|v| v[idx::GAIN].range.min = Some(1.0)),
        ),
        (
            "depends_on",
            Box::new(|v| v[idx::FORCE].depends_on = &["v"]),
        ),
        (
            "settable local",
            Box::new(|v| {
                v[idx::INTERNAL].access = Access::Real {
                    get: |m: &Dummy| m.internal,
                    set: Some(|m: &mut Dummy, x| m.internal = x),
                }
            }),
        ),
        ("order", Box::new(|v| v.swap(idx::V, idx::N))),
        (
            "one more variable",
            Box::new(|v| {
                let mut extra = table().remove(idx::INTERNAL);
                extra.name = "internal2";
                v.push(extra);
            }),
        ),
    ];
    for (what, edit) in edits {
        let mut vars = table();
        edit(&mut vars);
        assert_ne!(guid_of(&vars), base, "changing {what} must change the GUID");
    }
}

#[test]
fn changes_with_model_info() {
    let base = guid_of(&table());
    let edits: Vec<Edit<ModelInfo>> = vec![
        ("model name", Box::new(|i| i.model_name = "other")),
        ("identifier", Box::new(|i| i.model_identifier = "other")),
        ("version", Box::new(|i| i.version = "0.0.2")),
        (
            "capability",
            Box::new(|i| i.co_simulation.can_interpolate_inputs = true),
        ),
        (
            "derivative order",
            Box::new(|i| i.co_simulation.max_output_derivative_order = 1),
        ),
        (
            "default experiment",
            Box::new(|i| i.default_experiment.stop_time = 3.0),
        ),
        ("log categories", Box::new(|i| i.log_categories = &[])),
    ];
    for (what, edit) in edits {
        let mut info = INFO;
        edit(&mut info);
        assert_ne!(
            guid(&info, &table()).unwrap(),
            base,
            "changing {what} must change the GUID"
        );
    }
}
