//! What an FMU crate implements: its physics behind one trait, plus its variable table.

use model_description::{ModelInfo, Variable};
use serde::{Serialize, de::DeserializeOwned};

/// A model exported as an FMI 2.0 FMU.
///
/// The runtime owns the FMI state machine, argument checking, logging and FMU states; the model
/// only computes. All model values are read and written through [`Model::variables`], whose
/// start values are applied by the runtime at instantiation and on `fmi2Reset`, so the model has
/// no second copy of its defaults.
///
/// Besides the Co-Simulation step, a model exposes its continuous states and their derivatives
/// (the Model Exchange view), which the runtime uses for FMU-state checks today and for the
/// Model Exchange interface on the roadmap.
pub trait Model: Clone + Serialize + DeserializeOwned + Send + 'static {
    /// Name, identifier, capabilities, default experiment, log categories.
    fn info() -> &'static ModelInfo;
    /// The declarative variable table: value reference = index.
    fn variables() -> &'static [Variable<Self>];
    /// A model with every field zero/neutral; the runtime then applies the table's start values.
    fn blank() -> Self;
    /// Recompute the initial continuous states from the parameters (e.g. `w = w_start`) at time
    /// `t`. Called after every successful set before initialization is complete and at
    /// `fmi2ExitInitializationMode`, so outputs read in Initialization Mode are consistent.
    fn initialize(&mut self, t: f64);
    /// Cross-variable checks run at `fmi2ExitInitializationMode` (single-variable ranges are
    /// checked by the runtime on every set). `Err` names the variables and values.
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }
    /// Advance the model from `t` to `t + h` with the inputs held constant (zero-order hold).
    /// Must be exact or error-controlled for any `h > 0`. `Err` on a numerical failure.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;

    /// Number of continuous states (Model Exchange view).
    const NUMBER_OF_STATES: usize;
    /// Continuous states, in a fixed documented order.
    fn states(&self, x: &mut [f64]);
    /// Time derivatives of [`Model::states`] at the current time and inputs.
    fn derivatives(&self, dx: &mut [f64]);
}
