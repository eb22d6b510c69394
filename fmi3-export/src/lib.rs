//! The FMI 3.0 Co-Simulation and Model Exchange C API, written once for every FMU of this
//! project, on the version-independent runtime of `fmi2-export`.
//!
//! An FMU crate that invokes `fmi2_export::export_fmi2!(X)` adds one line,
//! `fmi3_export::export_fmi3!(X);`, and its `cdylib` exports both the `fmi2*` and the `fmi3*`
//! symbols (disjoint name sets), so the same shared library goes into the FMI 2.0 and the FMI
//! 3.0 archive. Shared with FMI 2.0, not copied: the [`Model`] trait and the variable table,
//! the instance and its guard (state check with the FMI 2.0 masks, which are the FMI 3.0 ones
//! with Step Mode for StepComplete; argument checks; panics caught), values, FMU states and
//! their bytes, the step, the Model Exchange functions, the directional derivatives.
//! FMI 3.0-only here:
//! * [`types`]: the FMI 3.0 C types;
//! * [`names`]: the FMI 3.0 spelling of every runtime message;
//! * [`lifecycle`]: instantiation (token check, `fmi3LogMessageCallback`),
//!   `fmi3EnterInitializationMode` with the experiment, Configuration Mode (refused);
//! * [`values`]: Float64/Int32/Boolean with `nValues`, the independent variable `time`, the
//!   types the FMUs do not have;
//! * [`cosim`]: `fmi3DoStep` and its out-parameters, `fmi3GetOutputDerivatives`;
//! * [`model_exchange`]: `fmi3UpdateDiscreteStates`, `fmi3CompletedIntegratorStep`, counts;
//! * [`derivatives`]: directional and adjoint derivatives;
//! * [`unsupported`]: clocks, per-element dependencies (refused with a message);
//! * [`export`]: the `#[no_mangle]` entry points.

#![allow(non_upper_case_globals)]

pub mod cosim;
pub mod derivatives;
pub mod export;
pub mod lifecycle;
pub mod model_exchange;
pub mod names;
pub mod types;
pub mod unsupported;
pub mod values;

pub use fmi2_export;
pub use fmi2_export::Model;

/// The instantiation token of model `M`, derived from its generated FMI 3.0 model
/// description, after the same model/table checks as the FMI 2.0 GUID.
pub fn instantiation_token_of<M: Model>() -> Result<String, String> {
    fmi2_export::check_model_exchange_view::<M>()?;
    model_description::fmi3::instantiation_token(M::info(), M::variables()).map_err(|e| e.to_string())
}
