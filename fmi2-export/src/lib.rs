//! The FMI 2.0 Co-Simulation C API, written once for every FMU of this project.
//!
//! An FMU crate implements [`Model`] (physics + one declarative variable table) and invokes
//! [`export_fmi2!`] once; everything the C side sees is here:
//! * [`types`]: the `#[repr(C)]` FMI 2.0 types;
//! * [`state`]: the call-sequence state machine, one allowed-state mask per function;
//! * [`instance`]: the instance and the guard (state check, panic catching, error logging);
//! * [`lifecycle`], [`values`], [`fmu_state`], [`cosim`]: the functions, by group;
//! * [`snapshot`]: FMU states and their versioned byte format;
//! * [`logging`]: the environment's logger, log categories;
//! * [`export`]: the `#[no_mangle]` entry points.

// FMI names (fmi2OK, fmi2DoStepStatus, ...) are used as constants in patterns.
#![allow(non_upper_case_globals)]

pub mod cosim;
pub mod export;
pub mod fmu_state;
pub mod instance;
pub mod lifecycle;
pub mod logging;
pub mod model;
pub mod snapshot;
pub mod state;
pub mod types;
pub mod values;

pub use model::Model;
pub use model_description;

/// What this runtime implements, declared by every FMU built on it whose model implements
/// first-order input interpolation and output derivatives ([`Model::MAX_INPUT_DERIVATIVE_ORDER`]
/// `= 1`, [`Model::set_input_derivative`], [`Model::output_derivative`]; both FMUs of this
/// project do). The capability flags must say exactly what is implemented, and that is decided
/// here, not per model: a model keeping the trait's rejecting defaults declares
/// [`CO_SIMULATION_CAPABILITIES_ZOH`] instead.
///
/// `canInterpolateInputs = true`, `maxOutputDerivativeOrder = 1`: a master may pass first
/// derivatives of the inputs for the next step (`fmi2SetRealInputDerivatives`, integrated
/// exactly) and read exact first derivatives of the outputs (`fmi2GetRealOutputDerivatives`).
/// A master that does neither gets the exact zero-order hold, as before.
pub const CO_SIMULATION_CAPABILITIES: model_description::CoSimulationCapabilities = model_description::CoSimulationCapabilities {
    can_interpolate_inputs: true,
    max_output_derivative_order: 1,
    ..CO_SIMULATION_CAPABILITIES_ZOH
};

/// The capabilities of a model that holds its inputs constant over a step and provides no
/// output derivatives (the [`Model`] trait's defaults).
pub const CO_SIMULATION_CAPABILITIES_ZOH: model_description::CoSimulationCapabilities = model_description::CoSimulationCapabilities {
    can_handle_variable_communication_step_size: true,
    can_interpolate_inputs: false,
    max_output_derivative_order: 0,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    provides_directional_derivative: false,
    can_be_instantiated_only_once_per_process: false,
    needs_execution_tool: false,
    can_not_use_memory_management_functions: true,
};

/// The GUID of model `M`, derived from its generated model description.
pub fn guid_of<M: Model>() -> Result<String, String> {
    model_description::guid(M::info(), M::variables()).map_err(|e| e.to_string())
}
