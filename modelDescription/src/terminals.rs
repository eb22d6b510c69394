//! `terminalsAndIcons/terminalsAndIcons.xml` of the FMI 3.0 editions (FMI 3.0 section 2.4.9):
//! the connections a tool can make in one gesture, found in the variable table by name.
//!
//! * `mechanical` (kind [`MECHANICAL_KIND`]): the relative motion across the damper and the
//!   force through it, members `v_rel`, `x_rel` (where the table has them) and `F` (the table's
//!   `F`, or `F_d` for the quarter car's damper force input). A damper has `v_rel`/`x_rel` as
//!   inputs and `F` as output, a plant the other way round, so connecting the two terminals
//!   connects every member. Only a table with a force row and a motion row has one.
//! * `coil` (kind [`COIL_KIND`]): the coil voltage `u` (a damper's input, the rig's output).
//!
//! Matching rule `bus`: members connect by `memberName`; a member one side lacks (the passive
//! damper has no `x_rel`) stays unconnected. The icon is `terminalsAndIcons/icon.png` (the same
//! picture as the FMI 2.0 edition's `model.png`), on a 200 x 200 coordinate system.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};

use crate::error::DescriptionError;
use crate::variables::Variable;
use crate::xml::{Attrs, Xml};

/// Archive path of the document.
pub const TERMINALS_ENTRY: &str = "terminalsAndIcons/terminalsAndIcons.xml";
/// Archive path of the icon.
pub const ICON_ENTRY: &str = "terminalsAndIcons/icon.png";
/// `terminalKind` of the mechanical terminal.
pub const MECHANICAL_KIND: &str = "org.mr-damper-fmu.mechanical.translational";
/// `terminalKind` of the coil terminal.
pub const COIL_KIND: &str = "org.mr-damper-fmu.coil";
pub const ROAD_KIND: &str = "org.mr-damper-fmu.road";

/// One terminal found in a table: name, kind, description, `(memberName, variableName)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Terminal {
    pub name: &'static str,
    pub kind: &'static str,
    pub description: &'static str,
    pub members: Vec<(&'static str, &'static str)>,
}

/// The terminal rules: name, kind, description, members as (memberName, accepted variable
/// names), and the members without which the terminal is not declared.
const RULES: &[(&str, &str, &str, &[(&str, &[&str])], &[&str])] = &[
    (
        "mechanical",
        MECHANICAL_KIND,
        "Relative motion across the damper (v_rel, x_rel) and the damper force F",
        &[("v_rel", &["v_rel"]), ("x_rel", &["x_rel"]), ("F", &["F", "F_d"])],
        &["v_rel", "F"],
    ),
    ("coil", COIL_KIND, "Coil voltage u of the MR damper", &[("u", &["u"])], &["u"]),
    (
        "road",
        ROAD_KIND,
        "Road height z_r under the wheel (and its rate dz_r where the FMU has it)",
        &[("z_r", &["z_r"]), ("dz_r", &["dz_r"])],
        &["z_r"],
    ),
];

/// The terminals of `vars` by [`RULES`], in rule order.
pub fn terminals<M>(vars: &[Variable<M>]) -> Vec<Terminal> {
    let mut out = Vec::new();
    for &(name, kind, description, members, required) in RULES {
        let found: Vec<(&'static str, &'static str)> = members
            .iter()
            .filter_map(|&(member, names)| vars.iter().find(|v| names.contains(&v.name)).map(|v| (member, v.name)))
            .collect();
        if required.iter().all(|r| found.iter().any(|(m, _)| m == r)) {
            out.push(Terminal { name, kind, description, members: found });
        }
    }
    out
}

/// The document, `None` when the table has no terminal and there is no icon.
pub fn terminals_and_icons_xml<M>(vars: &[Variable<M>], with_icon: bool) -> Result<Option<String>, DescriptionError> {
    let terminals = terminals(vars);
    if terminals.is_empty() && !with_icon {
        return Ok(None);
    }
    let mut xml = Xml { w: Writer::new_with_indent(Vec::new(), b' ', 2) };
    xml.w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    xml.open("fmiTerminalsAndIcons", &vec![("fmiVersion", "3.0".to_string())])?;
    if with_icon {
        let square = |extra: &[(&'static str, &str)]| -> Attrs {
            let mut a: Attrs = vec![("x1", "-100".into()), ("y1", "-100".into()), ("x2", "100".into()), ("y2", "100".into())];
            a.extend(extra.iter().map(|(k, v)| (*k, v.to_string())));
            a
        };
        xml.open("GraphicalRepresentation", &Attrs::new())?;
        xml.empty("CoordinateSystem", &square(&[("suggestedScalingFactorTo_mm", "0.1")]))?;
        xml.empty("Icon", &square(&[]))?;
        xml.close("GraphicalRepresentation")?;
    }
    if !terminals.is_empty() {
        xml.open("Terminals", &Attrs::new())?;
        for t in &terminals {
            let attrs: Attrs = vec![
                ("name", t.name.to_string()),
                ("matchingRule", "bus".to_string()),
                ("terminalKind", t.kind.to_string()),
                ("description", t.description.to_string()),
            ];
            xml.open("Terminal", &attrs)?;
            for (member, variable) in &t.members {
                let attrs: Attrs = vec![
                    ("variableName", variable.to_string()),
                    ("memberName", member.to_string()),
                    ("variableKind", "signal".to_string()),
                ];
                xml.empty("TerminalMemberVariable", &attrs)?;
            }
            xml.close("Terminal")?;
        }
        xml.close("Terminals")?;
    }
    xml.close("fmiTerminalsAndIcons")?;
    let mut bytes = xml.w.into_inner();
    bytes.push(b'\n');
    String::from_utf8(bytes).map(Some).map_err(|e| DescriptionError::Xml { message: e.to_string() })
}
