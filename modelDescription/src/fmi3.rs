//! The FMI 3.0 `modelDescription.xml`, rendered from the same variable table and [`ModelInfo`]
//! as the FMI 2.0 one ([`crate::xml`]), so a model is declared once and described twice.
//!
//! What differs from FMI 2.0 (FMI 3.0 section 2.4):
//! * root: `instantiationToken` instead of `guid`, no `numberOfEventIndicators` (FMI 3.0
//!   declares event indicators in `ModelStructure`; a table with event indicators is refused,
//!   see [`render_fmi3_xml`]);
//! * variables are typed elements (`Float64`, `Int32`, `Boolean`) with the attributes of the
//!   FMI 2.0 `ScalarVariable` and its type child on one element; `derivative` is the value
//!   reference of the state;
//! * exactly one variable of causality `independent`: the table's, or, when the table has
//!   none, `time` (unit s) with the first free value reference, [`independent_time`];
//! * `ModelStructure` lists `Output`, `ContinuousStateDerivative` and `InitialUnknown`
//!   elements by value reference, `dependencies` are value references: the same data as
//!   FMI 2.0's `Outputs`, `Derivatives`, `InitialUnknowns`;
//! * capability flags: the FMI 2.0 ones under their FMI 3.0 names (`canGetAndSetFMUState`,
//!   `providesDirectionalDerivatives`), plus [`Fmi3Capabilities`] for what FMI 3.0 adds.
//!
//! The instantiation token is derived like the FMI 2.0 GUID ([`crate::guid`]): the SHA-256 of
//! the XML rendered with the placeholder plus the runtime-only facts.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use sha2::{Digest, Sha256};

use crate::error::DescriptionError;
use crate::guid::{PLACEHOLDER_GUID, format_uuid, runtime_only_facts};
use crate::validate::{CheckedTable, check_table, check_text};
use crate::variables::{Access, Causality, ModelInfo, Variable, value_reference};
use crate::xml::{
    Attrs, Xml, bool_name, causality_name, initial_name, push_real_attrs, push_text, root_attributes,
    variability_name, write_default_experiment, write_log_categories, write_units,
};

/// The FMI 3.0 capability flags that FMI 2.0 does not have, the same for every FMU of this
/// project (what the runtime `fmi3-export` implements).
#[derive(Clone, Copy, Debug)]
pub struct Fmi3Capabilities {
    /// `fmi3GetAdjointDerivative` from the same exact partials as the directional derivatives.
    pub provides_adjoint_derivatives: bool,
    /// Co-Simulation Event Mode (`eventModeUsed`): not implemented, the models have no
    /// events a Co-Simulation master must handle.
    pub has_event_mode: bool,
    /// `fmi3EvaluateDiscreteStates`: no discrete states to evaluate.
    pub provides_evaluate_discrete_states: bool,
    /// Intermediate update callbacks during `fmi3DoStep`: never called.
    pub provides_intermediate_update: bool,
    /// `fmi3DoStep` never returns early.
    pub might_return_early_from_do_step: bool,
}

/// What `fmi3-export` implements.
pub const FMI3_CAPABILITIES: Fmi3Capabilities = Fmi3Capabilities {
    provides_adjoint_derivatives: true,
    has_event_mode: false,
    provides_evaluate_discrete_states: false,
    provides_intermediate_update: false,
    might_return_early_from_do_step: false,
};

/// The independent variable the FMI 3.0 description adds when the table has none: its name
/// and value reference (`vars.len()`, the first one the table does not use). `None` when the
/// table declares its own independent variable.
pub fn independent_time<M>(vars: &[Variable<M>]) -> Option<(&'static str, u32)> {
    if vars.iter().any(|v| v.causality == Causality::Independent) {
        None
    } else {
        Some(("time", value_reference(vars.len())))
    }
}

/// The FMI 3.0 `modelDescription.xml` for `token`, after validating the table.
pub fn render_fmi3_xml<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    token: &str,
) -> Result<String, DescriptionError> {
    check_text(|| "instantiationToken".to_string(), token)?;
    let table = check_table(info, vars)?;
    if info.number_of_event_indicators != 0 {
        return Err(DescriptionError::Xml {
            message: format!(
                "`{}` declares {} event indicators; FMI 3.0 declares each as a variable \
                 (ModelStructure/EventIndicator), which the table does not have: no FMI 3.0 edition",
                info.model_identifier, info.number_of_event_indicators
            ),
        });
    }
    let mut xml = Xml { w: Writer::new_with_indent(Vec::new(), b' ', 2) };
    xml.w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let root = root_attributes(info, "3.0", ("instantiationToken", token));
    xml.open("fmiModelDescription", &root)?;
    write_model_exchange(&mut xml, info)?;
    write_co_simulation(&mut xml, info)?;
    let mut units = table.units.clone();
    if independent_time(vars).is_some() && !units.iter().any(|u| u.name == "s") {
        units.push(crate::units::find("s").expect("the unit s is known"));
        units.sort_by_key(|u| u.name);
    }
    write_units(&mut xml, &units)?;
    write_log_categories(&mut xml, info)?;
    write_default_experiment(&mut xml, info)?;
    write_model_variables(&mut xml, vars, &table)?;
    write_model_structure(&mut xml, vars, &table)?;
    xml.close("fmiModelDescription")?;
    let mut bytes = xml.w.into_inner();
    bytes.push(b'\n');
    String::from_utf8(bytes).map_err(|e| DescriptionError::Xml { message: e.to_string() })
}

/// The instantiation token of the table: `{8-4-4-4-12}` from the SHA-256 of the FMI 3.0 XML
/// rendered with the placeholder, followed by the runtime-only facts (as [`crate::guid()`]).
pub fn instantiation_token<M>(info: &ModelInfo, vars: &[Variable<M>]) -> Result<String, DescriptionError> {
    let xml = render_fmi3_xml(info, vars, PLACEHOLDER_GUID)?;
    let mut hasher = Sha256::new();
    hasher.update(xml.as_bytes());
    hasher.update(runtime_only_facts(vars).as_bytes());
    Ok(format_uuid(&hasher.finalize()))
}

/// The FMI 3.0 `modelDescription.xml` that goes into `dist/fmi3/<id>.fmu`.
pub fn fmi3_model_description_xml<M>(info: &ModelInfo, vars: &[Variable<M>]) -> Result<String, DescriptionError> {
    render_fmi3_xml(info, vars, &instantiation_token(info, vars)?)
}

fn flag(key: &'static str, value: bool) -> (&'static str, String) {
    (key, bool_name(value).to_string())
}

fn write_model_exchange(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    let Some(me) = &info.model_exchange else { return Ok(()) };
    let f3 = FMI3_CAPABILITIES;
    let attrs: Attrs = vec![
        ("modelIdentifier", info.model_identifier.to_string()),
        flag("needsExecutionTool", me.needs_execution_tool),
        flag("canBeInstantiatedOnlyOncePerProcess", me.can_be_instantiated_only_once_per_process),
        flag("canGetAndSetFMUState", me.can_get_and_set_fmu_state),
        flag("canSerializeFMUState", me.can_serialize_fmu_state),
        flag("providesDirectionalDerivatives", me.provides_directional_derivative),
        flag("providesAdjointDerivatives", me.provides_directional_derivative && f3.provides_adjoint_derivatives),
        flag("providesPerElementDependencies", false),
        flag("needsCompletedIntegratorStep", !me.completed_integrator_step_not_needed),
        flag("providesEvaluateDiscreteStates", f3.provides_evaluate_discrete_states),
    ];
    xml.empty("ModelExchange", &attrs)
}

fn write_co_simulation(xml: &mut Xml, info: &ModelInfo) -> Result<(), DescriptionError> {
    let cs = &info.co_simulation;
    let f3 = FMI3_CAPABILITIES;
    let attrs: Attrs = vec![
        ("modelIdentifier", info.model_identifier.to_string()),
        flag("needsExecutionTool", cs.needs_execution_tool),
        flag("canBeInstantiatedOnlyOncePerProcess", cs.can_be_instantiated_only_once_per_process),
        flag("canGetAndSetFMUState", cs.can_get_and_set_fmu_state),
        flag("canSerializeFMUState", cs.can_serialize_fmu_state),
        flag("providesDirectionalDerivatives", cs.provides_directional_derivative),
        flag("providesAdjointDerivatives", cs.provides_directional_derivative && f3.provides_adjoint_derivatives),
        flag("providesPerElementDependencies", false),
        flag("canHandleVariableCommunicationStepSize", cs.can_handle_variable_communication_step_size),
        ("maxOutputDerivativeOrder", cs.max_output_derivative_order.to_string()),
        flag("providesIntermediateUpdate", f3.provides_intermediate_update),
        flag("mightReturnEarlyFromDoStep", f3.might_return_early_from_do_step),
        flag("canReturnEarlyAfterIntermediateUpdate", false),
        flag("hasEventMode", f3.has_event_mode),
        flag("providesEvaluateDiscreteStates", f3.provides_evaluate_discrete_states),
    ];
    xml.empty("CoSimulation", &attrs)
}

fn write_model_variables<M>(xml: &mut Xml, vars: &[Variable<M>], table: &CheckedTable) -> Result<(), DescriptionError> {
    xml.open("ModelVariables", &Attrs::new())?;
    for (i, (var, checked)) in vars.iter().zip(&table.variables).enumerate() {
        let mut attrs: Attrs = vec![("name", var.name.to_string()), ("valueReference", value_reference(i).to_string())];
        push_text(&mut attrs, "description", var.description);
        attrs.push(("causality", causality_name(var.causality).to_string()));
        attrs.push(("variability", variability_name(var.variability).to_string()));
        if let Some(initial) = var.initial {
            attrs.push(("initial", initial_name(initial).to_string()));
        }
        let min = var.range.min.filter(|_| !var.range.min_exclusive);
        let tag = match var.access {
            Access::Real { .. } => {
                push_real_attrs(&mut attrs, var, min)?;
                if let Some(state) = checked.derivative_of {
                    attrs.push(("derivative", value_reference(state).to_string()));
                }
                "Float64"
            }
            Access::Integer { .. } => {
                for (key, value) in [("start", var.start), ("min", min), ("max", var.range.max)] {
                    if let Some(v) = value {
                        attrs.push((key, (v as i32).to_string()));
                    }
                }
                "Int32"
            }
            Access::Boolean { .. } => {
                if let Some(start) = var.start {
                    attrs.push(("start", bool_name(start != 0.0).to_string()));
                }
                "Boolean"
            }
        };
        xml.empty(tag, &attrs)?;
    }
    if let Some((name, vr)) = independent_time(vars) {
        let attrs: Attrs = vec![
            ("name", name.to_string()),
            ("valueReference", vr.to_string()),
            ("description", "Simulation time (the independent variable)".to_string()),
            ("causality", "independent".to_string()),
            ("variability", "continuous".to_string()),
            ("unit", "s".to_string()),
        ];
        xml.empty("Float64", &attrs)?;
    }
    xml.close("ModelVariables")
}

/// Value references of table indices, space separated.
fn vr_list(indices: &[usize]) -> String {
    indices.iter().map(|&i| value_reference(i).to_string()).collect::<Vec<_>>().join(" ")
}

/// `ModelStructure` (FMI 3.0 section 2.4.8): `Output`, then `ContinuousStateDerivative`, then
/// `InitialUnknown` elements (the schema's order), each with `dependencies` from the same
/// table data as FMI 2.0's lists.
fn write_model_structure<M>(xml: &mut Xml, vars: &[Variable<M>], table: &CheckedTable) -> Result<(), DescriptionError> {
    let checked = &table.variables;
    let mut unknowns: Vec<(&str, usize, Option<String>)> = Vec::new();
    for i in (0..vars.len()).filter(|&i| vars[i].causality == Causality::Output) {
        unknowns.push(("Output", i, Some(vr_list(&checked[i].dependencies))));
    }
    for i in (0..vars.len()).filter(|&i| checked[i].derivative_of.is_some()) {
        unknowns.push(("ContinuousStateDerivative", i, Some(vr_list(&checked[i].dependencies))));
    }
    for i in (0..vars.len()).filter(|&i| table.is_initial_unknown(vars, i)) {
        unknowns.push(("InitialUnknown", i, checked[i].initial_dependencies.as_deref().map(vr_list)));
    }
    if unknowns.is_empty() {
        return xml.empty("ModelStructure", &Attrs::new());
    }
    xml.open("ModelStructure", &Attrs::new())?;
    for (tag, i, deps) in unknowns {
        let mut attrs: Attrs = vec![("valueReference", value_reference(i).to_string())];
        if let Some(deps) = deps {
            attrs.push(("dependencies", deps));
        }
        xml.empty(tag, &attrs)?;
    }
    xml.close("ModelStructure")
}
