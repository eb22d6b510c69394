//! The FMI 3.0 functions of features these FMUs do not have (clocks, model partitions,
//! per-element variable dependencies): each is exported, checks its instance and state like
//! every other function, and returns `fmi3Error` with a message saying what is missing.

use crate::types::*;
use fmi2_export::instance::{guard, reject};
use fmi2_export::model::Model;
use fmi2_export::state::allowed;

/// Clock functions (`fmi3GetClock`, `fmi3SetIntervalDecimal`, ...) and
/// `fmi3ActivateModelPartition`.
pub unsafe fn clocks<M: Model>(c: fmi3Instance, func: &'static str) -> fmi3Status {
    guard::<M>(c, func, allowed::SET_DEBUG_LOGGING, |_| {
        reject(format!("`{}` has no clocks (no Clock variables, no model partitions)", M::info().model_identifier))
    })
}

/// `fmi3GetNumberOfVariableDependencies` / `fmi3GetVariableDependencies`.
pub unsafe fn variable_dependencies<M: Model>(c: fmi3Instance, func: &'static str) -> fmi3Status {
    guard::<M>(c, func, allowed::SET_DEBUG_LOGGING, |_| {
        reject("not provided (providesPerElementDependencies = false): the dependencies are in modelDescription.xml, <ModelStructure>")
    })
}
