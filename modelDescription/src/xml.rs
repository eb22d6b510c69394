//! Rendering of `modelDescription.xml` (FMI 2.0, Co-Simulation) from a variable table.
//!
//! The document is written with `quick_xml`'s event writer: every attribute value goes through
//! its escaper (`<`, `&`, quotes, tabs and line breaks become entities), so descriptions may
//! contain anything XML 1.0 can carry. The table is validated first ([`check_table`]); nothing
//! is written for an invalid table.
//!
//! The output is a pure function of its inputs (no date, no hash-map order), so the GUID
//! derived from it ([`crate::guid()`]) is reproducible.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::error::DescriptionError;
use crate::units::Unit;
use crate::validate::{CheckedTable, check_table, check_text};
use crate::variables::{
    Access, Causality, Initial, ModelInfo, Variability, Variable, value_reference,
};

/// The `generationTool` attribute.
pub const GENERATION_TOOL: &str = concat!(
    "mr-damper-fmu model-description ",
    env!("CARGO_PKG_VERSION")
);

/// Formats `x` so that parsing the text gives back exactly `x` (shortest round-trip
/// representation, in exponent notation for very large or small magnitudes). `None` for NaN
/// and infinities, which `xs:double` could carry but FMI tools do not accept.
pub fn format_real(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    let magnitude = x.abs();
    Some(if magnitude == 0.0 || (1e-4..1e15).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    })
}

/// [`format_real`], with an error naming `context` for non-finite values.
pub(crate) fn real_attr(context: impl Fn() -> String, x: f64) -> Result<String, DescriptionError> {
    format_real(x).ok_or_else(|| DescriptionError::NonFinite {
        context: context(),
        value: x,
    })
}

/// The FMI spelling of a causality.
pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// The FMI spelling of a variability.
pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// The FMI spelling of an initial.
pub fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

pub(crate) fn bool_name(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// Attribute list of one element: `(name, unescaped value)`.
pub(crate) type Attrs = Vec<(&'static str, String)>;

/// Thin layer over the event writer, so every element goes through one escaping path.
pub(crate) struct Xml {
    pub(crate) w: Writer<Vec<u8>>,
}

impl Xml {
    fn tag<'a>(name: &'a str, attrs: &'a Attrs) -> BytesStart<'a> {
        let mut tag = BytesStart::new(name);
        for (key, value) in attrs {
            // `From<(&str, &str)>` escapes the value.
            tag.push_attribute((*key, value.as_str()));
        }
        tag
    }
    pub(crate) fn open(&mut self, name: &str, attrs: &Attrs) -> Result<(), DescriptionError> {
        Ok(self.w.write_event(Event::Start(Self::tag(name, attrs)))?)
    }
    pub(crate) fn empty(&mut self, name: &str, attrs: &Attrs) -> Result<(), DescriptionError> {
        Ok(self.w.write_event(Event::Empty(Self::tag(name, attrs)))?)
    }
    pub(crate) fn close(&mut self, name: &str) -> Result<(), DescriptionError> {
        Ok(self.w.write_event(Event::End(BytesEnd::new(name)))?)
    }
}

/// Pushes `(key, value)` when `value` is not empty.
pub(crate) fn push_text(attrs: &mut Attrs, key: &'static str, value: &str) {
    if !value.is_empty() {
        attrs.push((key, value.to_string()));
    }
}

/// The attributes of `<fmiModelDescription>` both editions share, in order: `fmiVersion`,
/// `modelName`, the identity (`guid` in FMI 2.0, `instantiationToken` in FMI 3.0), the texts of
/// [`ModelInfo`], `generationTool`, `variableNamingConvention`.
pub(crate) fn root_attributes(info: &ModelInfo, fmi_version: &str, identity: (&'static str, &str)) -> Attrs {
    let mut root: Attrs = vec![
        ("fmiVersion", fmi_version.to_string()),
        ("modelName", info.model_name.to_string()),
        (identity.0, identity.1.to_string()),
    ];
    push_text(&mut root, "description", info.description);
    push_text(&mut root, "author", info.author);
    push_text(&mut root, "version", info.version);
    push_text(&mut root, "copyright", info.copyright);
    push_text(&mut root, "license", info.license);
    root.push(("generationTool", GENERATION_TOOL.to_string()));
    root.push(("variableNamingConvention", "flat".to_string()));
    root
}

/// Renders the complete `modelDescription.xml` for `guid`, after validating the table.
pub fn render_xml<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    guid: &str,
) -> Result<String, DescriptionError> {
    check_text(|| "guid".to_string(), guid)?;
    let table = check_table(info, vars)?;
    let mut xml = Xml {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    xml.w
        .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;

    let mut root = root_attributes(info, "2.0", ("guid", guid));
    root.push(("numberOfEventIndicators", info.number_of_event_indicators.to_string()));
    xml.open("fmiModelDescription", &root)?;

    write_model_exchange(&mut xml, info)?;
    write_co_simulation(&mut xml, info)?;
    write_units(&mut xml, &table.units)?;
    write_log_categories(&mut xml, info)?;
    write_default_experiment(&mut xml, info)?;
    write_model_variables(&mut xml, vars, &table)?;
    write_model_structure(&mut xml, vars, &table)?;

    xml.close("fmiModelDescription")?;
    let mut bytes = xml.w.into_inner();
    bytes.push(b'\n');
    String::from_utf8(bytes).map_err(|e| DescriptionError::Xml {
        message: e.to_string(),
    })
}

fn write_model_exchange(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    let Some(me) = &info.model_exchange else {
        return Ok(());
    };
    let flag = |key: &'static str, value: bool| (key, bool_name(value).to_string());
    let attrs: Attrs = vec![
        ("modelIdentifier", info.model_identifier.to_string()),
        flag("needsExecutionTool", me.needs_execution_tool),
        flag(
            "completedIntegratorStepNotNeeded",
            me.completed_integrator_step_not_needed,
        ),
        flag(
            "canBeInstantiatedOnlyOncePerProcess",
            me.can_be_instantiated_only_once_per_process,
        ),
        flag(
            "canNotUseMemoryManagementFunctions",
            me.can_not_use_memory_management_functions,
        ),
        flag("canGetAndSetFMUstate", me.can_get_and_set_fmu_state),
        flag("canSerializeFMUstate", me.can_serialize_fmu_state),
        flag(
            "providesDirectionalDerivative",
            me.provides_directional_derivative,
        ),
    ];
    xml.empty("ModelExchange", &attrs)
}

fn write_co_simulation(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    let cs = &info.co_simulation;
    let flag = |key: &'static str, value: bool| (key, bool_name(value).to_string());
    let attrs: Attrs = vec![
        ("modelIdentifier", info.model_identifier.to_string()),
        flag("needsExecutionTool", cs.needs_execution_tool),
        flag(
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        ),
        flag("canInterpolateInputs", cs.can_interpolate_inputs),
        (
            "maxOutputDerivativeOrder",
            cs.max_output_derivative_order.to_string(),
        ),
        flag(
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        ),
        flag(
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
        ),
        flag("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
        flag("canSerializeFMUstate", cs.can_serialize_fmu_state),
        flag(
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        ),
    ];
    xml.empty("CoSimulation", &attrs)
}

pub(crate) fn write_units(xml: &mut Xml, units: &[&'static Unit]) -> Result<(), DescriptionError> {
    if units.is_empty() {
        return Ok(());
    }
    xml.open("UnitDefinitions", &Attrs::new())?;
    for unit in units {
        xml.open("Unit", &vec![("name", unit.name.to_string())])?;
        let mut base: Attrs = unit
            .base
            .exponents()
            .map(|(k, e)| (k, e.to_string()))
            .collect();
        let context = |what: &str| format!("unit {:?} {what}", unit.name);
        if unit.base.factor != 1.0 {
            base.push(("factor", real_attr(|| context("factor"), unit.base.factor)?));
        }
        if unit.base.offset != 0.0 {
            base.push(("offset", real_attr(|| context("offset"), unit.base.offset)?));
        }
        xml.empty("BaseUnit", &base)?;
        xml.close("Unit")?;
    }
    xml.close("UnitDefinitions")
}

pub(crate) fn write_log_categories(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    if info.log_categories.is_empty() {
        return Ok(());
    }
    xml.open("LogCategories", &Attrs::new())?;
    for cat in info.log_categories {
        let mut attrs: Attrs = vec![("name", cat.name.to_string())];
        push_text(&mut attrs, "description", cat.description);
        xml.empty("Category", &attrs)?;
    }
    xml.close("LogCategories")
}

pub(crate) fn write_default_experiment(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    let de = &info.default_experiment;
    let mut attrs = Attrs::new();
    for (key, value) in [
        ("startTime", de.start_time),
        ("stopTime", de.stop_time),
        ("tolerance", de.tolerance),
        ("stepSize", de.step_size),
    ] {
        attrs.push((
            key,
            real_attr(|| format!("DefaultExperiment.{key}"), value)?,
        ));
    }
    xml.empty("DefaultExperiment", &attrs)
}

fn write_model_variables<M>(
    xml: &mut Xml,
    vars: &[Variable<M>],
    table: &CheckedTable,
) -> Result<(), DescriptionError> {
    xml.open("ModelVariables", &Attrs::new())?;
    for (i, (var, checked)) in vars.iter().zip(&table.variables).enumerate() {
        let mut attrs: Attrs = vec![
            ("name", var.name.to_string()),
            ("valueReference", value_reference(i).to_string()),
        ];
        push_text(&mut attrs, "description", var.description);
        attrs.push(("causality", causality_name(var.causality).to_string()));
        attrs.push(("variability", variability_name(var.variability).to_string()));
        if let Some(initial) = var.initial {
            attrs.push(("initial", initial_name(initial).to_string()));
        }
        xml.open("ScalarVariable", &attrs)?;
        let (tag, type_attrs) = type_element(var, checked.derivative_of)?;
        xml.empty(tag, &type_attrs)?;
        xml.close("ScalarVariable")?;
    }
    xml.close("ModelVariables")
}

/// The `<Real>`/`<Integer>`/`<Boolean>` child of a ScalarVariable.
/// `unit`, `start`, `min`, `max` of a Real variable, in this order: the same in both editions
/// (`<Real>` in FMI 2.0, `<Float64>` in FMI 3.0). `min` is the inclusive lower bound, if any.
pub(crate) fn push_real_attrs<M>(attrs: &mut Attrs, var: &Variable<M>, min: Option<f64>) -> Result<(), DescriptionError> {
    let context = |what: &'static str| move || format!("variable {:?} {what}", var.name);
    if let Some(unit) = var.unit {
        attrs.push(("unit", unit.to_string()));
    }
    if let Some(start) = var.start {
        attrs.push(("start", real_attr(context("start"), start)?));
    }
    if let Some(min) = min {
        attrs.push(("min", real_attr(context("min"), min)?));
    }
    if let Some(max) = var.range.max {
        attrs.push(("max", real_attr(context("max"), max)?));
    }
    Ok(())
}

fn type_element<M>(
    var: &Variable<M>,
    derivative_of: Option<usize>,
) -> Result<(&'static str, Attrs), DescriptionError> {
    let mut attrs = Attrs::new();
    let min = var.range.min.filter(|_| !var.range.min_exclusive);
    match var.access {
        Access::Real { .. } => {
            push_real_attrs(&mut attrs, var, min)?;
            if let Some(state) = derivative_of {
                attrs.push(("derivative", (state + 1).to_string()));
            }
            Ok(("Real", attrs))
        }
        Access::Integer { .. } => {
            // Validation guarantees these are exact i32 values.
            for (key, value) in [("start", var.start), ("min", min), ("max", var.range.max)] {
                if let Some(v) = value {
                    attrs.push((key, (v as i32).to_string()));
                }
            }
            Ok(("Integer", attrs))
        }
        Access::Boolean { .. } => {
            if let Some(start) = var.start {
                attrs.push(("start", bool_name(start != 0.0).to_string()));
            }
            Ok(("Boolean", attrs))
        }
    }
}

/// The 1-based ModelVariables indices of table indices, space separated.
fn index_list(indices: &[usize]) -> String {
    indices
        .iter()
        .map(|i| (i + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

fn write_unknowns(
    xml: &mut Xml,
    element: &str,
    unknowns: &[(usize, Option<String>)],
) -> Result<(), DescriptionError> {
    if unknowns.is_empty() {
        // An empty list element is a schema violation (fmpy rejects it): leave it out.
        return Ok(());
    }
    xml.open(element, &Attrs::new())?;
    for (index, dependencies) in unknowns {
        let mut attrs: Attrs = vec![("index", (index + 1).to_string())];
        if let Some(deps) = dependencies {
            attrs.push(("dependencies", deps.clone()));
        }
        xml.empty("Unknown", &attrs)?;
    }
    xml.close(element)
}

/// `ModelStructure`: Outputs, Derivatives, InitialUnknowns (FMI 2.0 section 2.2.8).
///
/// * Outputs: every output, with `dependencies` from `depends_on` (inputs and states; `""`:
///   depends on no known).
/// * Derivatives: every variable with `derivative_of`, in table order (= state order), with
///   `dependencies` from `depends_on`.
/// * InitialUnknowns: outputs with initial approx/calculated, calculated parameters, and
///   states and derivatives with initial approx/calculated, with `dependencies` from
///   `initial_depends_on` where the table declares it (otherwise no attribute: "depends on
///   all knowns").
fn write_model_structure<M>(
    xml: &mut Xml,
    vars: &[Variable<M>],
    table: &CheckedTable,
) -> Result<(), DescriptionError> {
    let checked = &table.variables;
    let outputs: Vec<_> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .map(|i| (i, Some(index_list(&checked[i].dependencies))))
        .collect();
    let derivatives: Vec<_> = (0..vars.len())
        .filter(|&i| checked[i].derivative_of.is_some())
        .map(|i| (i, Some(index_list(&checked[i].dependencies))))
        .collect();
    let initial_unknowns: Vec<_> = (0..vars.len())
        .filter(|&i| table.is_initial_unknown(vars, i))
        .map(|i| (i, checked[i].initial_dependencies.as_deref().map(index_list)))
        .collect();

    if outputs.is_empty() && derivatives.is_empty() && initial_unknowns.is_empty() {
        return xml.empty("ModelStructure", &Attrs::new());
    }
    xml.open("ModelStructure", &Attrs::new())?;
    write_unknowns(xml, "Outputs", &outputs)?;
    write_unknowns(xml, "Derivatives", &derivatives)?;
    write_unknowns(xml, "InitialUnknowns", &initial_unknowns)?;
    xml.close("ModelStructure")
}
