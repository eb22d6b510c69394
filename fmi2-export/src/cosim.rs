//! `fmi2DoStep` and the rest of the Co-Simulation-specific functions.

use crate::instance::{Fail, guard, reject};
use crate::logging::CAT_EVENTS;
use crate::model::Model;
use crate::state::allowed;
use crate::types::*;

/// How far `currentCommunicationPoint` may drift from the FMU's own time (accumulated rounding
/// in the master's time keeping) before it is an error: relative to the larger magnitude.
pub const TIME_TOLERANCE: f64 = 1e-9;

fn time_slack(a: f64, b: f64) -> f64 {
    TIME_TOLERANCE * a.abs().max(b.abs()).max(1.0)
}

/// `fmi2DoStep`: advance from `current` to `current + h`. A `current` within
/// [`TIME_TOLERANCE`] (relative) of the FMU's time is taken as the master's clock; the FMU's time
/// becomes exactly `current + h`. The step is synchronous (never `fmi2Pending`).
pub unsafe fn do_step<M: Model>(c: fmi2Component, current: f64, h: f64, _no_set_prior: fmi2Boolean) -> fmi2Status {
    guard::<M>(c, "fmi2DoStep", allowed::DO_STEP, |inst| {
        inst.log_call(|| format!("fmi2DoStep(currentCommunicationPoint={current}, communicationStepSize={h})"));
        if !current.is_finite() {
            return reject(format!("currentCommunicationPoint = {current} is not finite"));
        }
        if !(h.is_finite() && h > 0.0) {
            return reject(format!("communicationStepSize = {h} must be finite and > 0"));
        }
        if (current - inst.time).abs() > time_slack(current, inst.time) {
            return reject(format!(
                "currentCommunicationPoint = {current} but the FMU is at t = {} (difference {:e} exceeds the tolerance {:e}; this FMU does not roll back)",
                inst.time,
                current - inst.time,
                time_slack(current, inst.time)
            ));
        }
        let end = current + h;
        if let Some(stop) = inst.stop_time {
            if end > stop + time_slack(end, stop) {
                return reject(format!("step to t = {end} goes beyond stopTime = {stop} set in fmi2SetupExperiment"));
            }
        }
        inst.model.do_step(current, h).map_err(|e| Fail::Broken(format!("step from t = {current} by {h} failed: {e}")))?;
        inst.time = end;
        Ok(fmi2OK)
    })
}

/// `fmi2CancelStep`: there is never a step in progress.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2CancelStep", allowed::GET_STATUS, |_| reject("no asynchronous step is in progress (fmi2DoStep is synchronous)"))
}

/// `fmi2SetRealInputDerivatives`: declared unsupported (`canInterpolateInputs = false`).
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component, _vr: *const fmi2ValueReference, n: usize, _order: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2SetRealInputDerivatives", allowed::SET_REAL_INPUT_DERIVATIVES, |_| {
        if n == 0 {
            return Ok(fmi2OK);
        }
        reject("input derivatives are not supported (canInterpolateInputs = false): inputs are held constant over a step")
    })
}

/// `fmi2GetRealOutputDerivatives`: declared unsupported (`maxOutputDerivativeOrder = 0`).
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component, _vr: *const fmi2ValueReference, n: usize, _order: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2GetRealOutputDerivatives", allowed::GET_REAL_OUTPUT_DERIVATIVES, |_| {
        if n == 0 {
            return Ok(fmi2OK);
        }
        reject("output derivatives are not provided (maxOutputDerivativeOrder = 0)")
    })
}

/// `fmi2GetDirectionalDerivative`: declared unsupported (`providesDirectionalDerivative = false`).
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component, _u: *const fmi2ValueReference, nu: usize, _z: *const fmi2ValueReference, nz: usize, _dv: *const fmi2Real, _dz: *mut fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2GetDirectionalDerivative", allowed::GET_DIRECTIONAL_DERIVATIVE, |_| {
        if nu == 0 || nz == 0 {
            return Ok(fmi2OK);
        }
        reject("directional derivatives are not provided (providesDirectionalDerivative = false)")
    })
}

fn status_kind_name(s: fmi2StatusKind) -> String {
    match s {
        fmi2DoStepStatus => "fmi2DoStepStatus".into(),
        fmi2PendingStatus => "fmi2PendingStatus".into(),
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime".into(),
        fmi2Terminated => "fmi2Terminated".into(),
        k => format!("unknown status kind {k}"),
    }
}

fn discard<M: Model>(inst: &crate::instance::Instance<M>, func: &str, kind: fmi2StatusKind) -> Result<fmi2Status, Fail> {
    inst.logger.log(fmi2Discard, CAT_EVENTS, &format!("{func}: {} is not available (no asynchronous steps)", status_kind_name(kind)));
    Ok(fmi2Discard)
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    guard::<M>(c, "fmi2GetStatus", allowed::GET_STATUS, |inst| {
        if value.is_null() {
            return reject("`value` is NULL");
        }
        discard(inst, "fmi2GetStatus", kind)
    })
}

pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2GetRealStatus", allowed::GET_STATUS, |inst| {
        if value.is_null() {
            return reject("`value` is NULL");
        }
        if kind == fmi2LastSuccessfulTime {
            // SAFETY: non-NULL output pointer.
            unsafe { *value = inst.time };
            return Ok(fmi2OK);
        }
        discard(inst, "fmi2GetRealStatus", kind)
    })
}

pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    guard::<M>(c, "fmi2GetIntegerStatus", allowed::GET_STATUS, |inst| {
        if value.is_null() {
            return reject("`value` is NULL");
        }
        discard(inst, "fmi2GetIntegerStatus", kind)
    })
}

pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    guard::<M>(c, "fmi2GetBooleanStatus", allowed::GET_STATUS, |inst| {
        if value.is_null() {
            return reject("`value` is NULL");
        }
        if kind == fmi2Terminated {
            // SAFETY: non-NULL output pointer.
            unsafe { *value = fmi2False };
            return Ok(fmi2OK);
        }
        discard(inst, "fmi2GetBooleanStatus", kind)
    })
}

pub unsafe fn get_string_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    guard::<M>(c, "fmi2GetStringStatus", allowed::GET_STATUS, |inst| {
        if value.is_null() {
            return reject("`value` is NULL");
        }
        discard(inst, "fmi2GetStringStatus", kind)
    })
}
