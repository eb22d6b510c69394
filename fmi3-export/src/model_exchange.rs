//! The FMI 3.0 Model Exchange functions whose signatures differ from FMI 2.0's:
//! `fmi3UpdateDiscreteStates` (separate out-parameters instead of `fmi2EventInfo`),
//! `fmi3CompletedIntegratorStep` (`bool` out-parameters), `fmi3GetNumberOfContinuousStates`,
//! `fmi3GetNumberOfEventIndicators`, and `fmi3EvaluateDiscreteStates` (refused:
//! `providesEvaluateDiscreteStates = false`). `fmi3EnterEventMode` in Co-Simulation is refused
//! (no Co-Simulation Event Mode). The rest is FMI 2.0's, forwarded by [`crate::export_fmi3!`].

use crate::types::*;
use fmi2_export::instance::{guard, reject};
use fmi2_export::model::Model;
use fmi2_export::state::{Interface, Mask, allowed};
use fmi2_export::types::{fmi2Boolean, fmi2Component, fmi2EventInfo, fmi2False};

/// Refuses a Co-Simulation instance for an Event Mode function (`hasEventMode = false`);
/// `fmi3OK` for Model Exchange.
unsafe fn model_exchange_only<M: Model>(c: fmi3Instance, func: &'static str, mask: Mask) -> fmi3Status {
    guard::<M>(c, func, allowed::SET_DEBUG_LOGGING, |inst| {
        if inst.interface == Interface::CoSimulation {
            return reject("this FMU has no Co-Simulation Event Mode (hasEventMode = false; instances are created with eventModeUsed = false)");
        }
        if !mask.contains(inst.state) {
            return reject(format!("not allowed in state {} (see the FMI 3.0 Model Exchange state machine)", inst.state.name()));
        }
        Ok(fmi3OK)
    })
}

/// `fmi3EnterEventMode`.
pub unsafe fn enter_event_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let s = unsafe { model_exchange_only::<M>(c, "fmi3EnterEventMode", allowed::ENTER_EVENT_MODE) };
    if s != fmi3OK {
        return s;
    }
    unsafe { fmi2_export::model_exchange::enter_event_mode::<M>(c as fmi2Component) }
}

/// `fmi3UpdateDiscreteStates`: the event handling of `fmi2NewDiscreteStates` (the iteration
/// converges at once, `discreteStatesNeedUpdate = false`), the next time event reported in
/// `nextEventTimeDefined`/`nextEventTime`. NULL out-parameters are rejected before anything
/// is changed.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut f64,
) -> fmi3Status {
    let s = unsafe { model_exchange_only::<M>(c, "fmi3UpdateDiscreteStates", allowed::NEW_DISCRETE_STATES) };
    if s != fmi3OK {
        return s;
    }
    let nulls = guard::<M>(c, "fmi3UpdateDiscreteStates", allowed::NEW_DISCRETE_STATES, |_| {
        for (p, name) in [
            (discrete_states_need_update, "discreteStatesNeedUpdate"),
            (terminate_simulation, "terminateSimulation"),
            (nominals_changed, "nominalsOfContinuousStatesChanged"),
            (values_changed, "valuesOfContinuousStatesChanged"),
            (next_event_time_defined, "nextEventTimeDefined"),
        ] {
            if p.is_null() {
                return reject(format!("`{name}` is NULL"));
            }
        }
        if next_event_time.is_null() {
            return reject("`nextEventTime` is NULL");
        }
        Ok(fmi3OK)
    });
    if nulls != fmi3OK {
        return nulls;
    }
    let mut info = fmi2EventInfo::default();
    let s = unsafe { fmi2_export::model_exchange::new_discrete_states::<M>(c as fmi2Component, &mut info) };
    if s == fmi3OK {
        // SAFETY: checked non-NULL above.
        unsafe {
            *discrete_states_need_update = boolean(info.newDiscreteStatesNeeded != fmi2False);
            *terminate_simulation = boolean(info.terminateSimulation != fmi2False);
            *nominals_changed = boolean(info.nominalsOfContinuousStatesChanged != fmi2False);
            *values_changed = boolean(info.valuesOfContinuousStatesChanged != fmi2False);
            *next_event_time_defined = boolean(info.nextEventTimeDefined != fmi2False);
            *next_event_time = info.nextEventTime;
        }
    }
    s
}

/// `fmi3CompletedIntegratorStep`.
pub unsafe fn completed_integrator_step<M: Model>(c: fmi3Instance, no_set_prior: fmi3Boolean, enter_event_mode: *mut fmi3Boolean, terminate: *mut fmi3Boolean) -> fmi3Status {
    let (mut e, mut t): (fmi2Boolean, fmi2Boolean) = (0, 0);
    let ep = if enter_event_mode.is_null() { std::ptr::null_mut() } else { &mut e as *mut fmi2Boolean };
    let tp = if terminate.is_null() { std::ptr::null_mut() } else { &mut t as *mut fmi2Boolean };
    let s = unsafe { fmi2_export::model_exchange::completed_integrator_step::<M>(c as fmi2Component, no_set_prior as fmi2Boolean, ep, tp) };
    if s == fmi3OK {
        // SAFETY: non-NULL (else the FMI 2.0 function rejected the call).
        unsafe {
            *enter_event_mode = boolean(e != 0);
            *terminate = boolean(t != 0);
        }
    }
    s
}

/// `fmi3GetNumberOfContinuousStates` / `fmi3GetNumberOfEventIndicators`: Model Exchange only
/// (FMI 3.0 section 2.3.2: "This function can only be called in Model Exchange"; 2.3.4 to 2.3.8:
/// "Not allowed in Co-Simulation and Scheduled Execution"), so a Co-Simulation instance is
/// refused naming the interface.
pub unsafe fn get_number<M: Model>(c: fmi3Instance, func: &'static str, n: usize, out: *mut usize) -> fmi3Status {
    guard::<M>(c, func, allowed::SET_DEBUG_LOGGING.only(Interface::ModelExchange), |_| {
        let name = if func.ends_with("States") { "nContinuousStates" } else { "nEventIndicators" };
        if out.is_null() {
            return reject(format!("`{name}` is NULL"));
        }
        // SAFETY: non-NULL output pointer.
        unsafe { *out = n };
        Ok(fmi3OK)
    })
}

/// `fmi3EvaluateDiscreteStates`: not provided.
pub unsafe fn evaluate_discrete_states<M: Model>(c: fmi3Instance) -> fmi3Status {
    guard::<M>(c, "fmi3EvaluateDiscreteStates", allowed::SET_DEBUG_LOGGING, |_| {
        reject("not provided (providesEvaluateDiscreteStates = false: the FMU has no discrete states to evaluate)")
    })
}
