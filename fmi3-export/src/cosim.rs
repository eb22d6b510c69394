//! The FMI 3.0 Co-Simulation functions: `fmi3DoStep` with its out-parameters,
//! `fmi3EnterStepMode` (refused: no Co-Simulation Event Mode), `fmi3GetOutputDerivatives`.

use crate::types::*;
use fmi2_export::instance::{guard, reject};
use fmi2_export::model::Model;
use fmi2_export::state::allowed;
use fmi2_export::types::fmi2Component;

/// `fmi3DoStep`: the step of FMI 2.0 (`fmi2_export::cosim::step`: same checks, same exact
/// integration, so the same bits). The step is never cut short and raises no event:
/// `eventHandlingNeeded = terminateSimulation = earlyReturn = false`, `lastSuccessfulTime` is
/// the end of the step (the FMU's time when the step is rejected). NULL out-parameters are
/// rejected before anything is computed.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    current: f64,
    h: f64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut f64,
) -> fmi3Status {
    guard::<M>(c, "fmi3DoStep", allowed::DO_STEP, |inst| {
        for (p, name) in [(event_handling_needed, "eventHandlingNeeded"), (terminate_simulation, "terminateSimulation"), (early_return, "earlyReturn")] {
            if p.is_null() {
                return reject(format!("`{name}` is NULL"));
            }
        }
        if last_successful_time.is_null() {
            return reject("`lastSuccessfulTime` is NULL");
        }
        // SAFETY: non-NULL output pointers (FMI contract), written before the step so they are
        // defined on every return.
        unsafe {
            *event_handling_needed = fmi3False;
            *terminate_simulation = fmi3False;
            *early_return = fmi3False;
            *last_successful_time = inst.time;
        }
        let status = fmi2_export::cosim::step(inst, current, h)?;
        // SAFETY: as above.
        unsafe { *last_successful_time = inst.time };
        Ok(status)
    })
}

/// `fmi3EnterStepMode`: only allowed in the Co-Simulation Event Mode, which this FMU does not
/// have (`hasEventMode = false`, instances are created with `eventModeUsed = false` and go from
/// Initialization Mode straight to Step Mode).
pub unsafe fn enter_step_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    guard::<M>(c, "fmi3EnterStepMode", allowed::SET_DEBUG_LOGGING, |inst| {
        reject(format!(
            "not allowed in state {}: this FMU has no Co-Simulation Event Mode (hasEventMode = false), \
             fmi3ExitInitializationMode enters Step Mode directly",
            inst.state.name()
        ))
    })
}

/// `fmi3GetOutputDerivatives`: FMI 2.0's `fmi2GetRealOutputDerivatives` (exact time derivatives
/// of the outputs; FMI 3.0 has no input derivatives, so inputs are held over a step) after the
/// count check.
pub unsafe fn get_output_derivatives<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, orders: *const i32, values: *mut f64, n_values: usize) -> fmi3Status {
    if n_values != n {
        return guard::<M>(c, "fmi3GetOutputDerivatives", allowed::GET_REAL_OUTPUT_DERIVATIVES, |_| {
            reject(format!("nValues = {n_values} but nValueReferences = {n} (every output of this FMU is a scalar)"))
        });
    }
    unsafe { fmi2_export::cosim::get_real_output_derivatives::<M>(c as fmi2Component, vr, n, orders, values) }
}
