//! `fmi3InstantiateModelExchange`, `fmi3InstantiateCoSimulation`,
//! `fmi3InstantiateScheduledExecution` (refused), `fmi3EnterInitializationMode` (FMI 2.0's
//! `fmi2SetupExperiment` + `fmi2EnterInitializationMode` in one call) and the FMI 3.0
//! Configuration Mode (refused: no structural parameters). The other lifecycle functions are
//! FMI 2.0's, forwarded by [`crate::export_fmi3!`].

use crate::names::translate;
use crate::types::*;
use fmi2_export::instance::{guard, guard_free, reject};
use fmi2_export::logging::{LOG_CATEGORIES, Logger, emit_fmi3};
use fmi2_export::model::Model;
use fmi2_export::state::{Interface, allowed};
use fmi2_export::types::{fmi2Component, fmi2False, fmi2True};
use std::ffi::{CStr, CString};

fn c_str<'a>(p: fmi3String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("`{what}` is NULL"));
    }
    // SAFETY: non-NULL, NUL-terminated by the FMI contract.
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|_| format!("`{what}` is not valid UTF-8"))
}

/// What every `fmi3Instantiate*` shares: name, token, logger; then `extra` (interface-specific
/// checks, `Err` = refused with that message).
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate<M: Model>(
    func: &'static str,
    interface: Interface,
    expected_token: Result<&'static str, &'static str>,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    extra: impl FnOnce() -> Result<(), String>,
) -> fmi3Instance {
    guard_free(std::ptr::null_mut(), || {
        let name = fmi2_export::lifecycle::check_instance_name(instance_name);
        // FMI 3.0 section 2.3.1: with loggingOn = fmi3False "any logging is disabled and the
        // logMessage callback function must not be called by the FMU", a refusal included.
        let fail = |msg: String| -> fmi3Instance {
            if logging_on != fmi3False {
                emit_fmi3(environment, log_message, fmi3Error, LOG_CATEGORIES[0].name, &format!("{func}: {msg}"));
            }
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(n) => n,
            Err(e) => return fail(e),
        };
        let id = M::info().model_identifier;
        if interface == Interface::ModelExchange && M::info().model_exchange.is_none() {
            return fail(format!("`{id}` implements Co-Simulation only (fmi3InstantiateCoSimulation)"));
        }
        let expected = match expected_token {
            Ok(t) => t,
            Err(e) => return fail(format!("this binary cannot derive its instantiation token from its variable table: {e}")),
        };
        match c_str(token, "instantiationToken") {
            Err(e) => return fail(e),
            Ok(t) if t != expected => {
                return fail(format!(
                    "instantiationToken {t} does not match this binary's token {expected} (modelDescription.xml and binary come from different builds, or an FMI 2.0 GUID was passed)"
                ));
            }
            Ok(_) => {}
        }
        if let Err(e) = extra() {
            return fail(e);
        }
        let cname = CString::new(name).unwrap_or_default();
        let logger = Logger::new_fmi3(environment, log_message, translate, cname, logging_on != fmi3False);
        fmi2_export::lifecycle::new_instance::<M>(logger, expected, interface, func) as fmi3Instance
    })
}

/// `fmi3InstantiateModelExchange`.
///
/// # Safety
/// Pointer arguments must be NULL or valid as the FMI 3.0 standard requires.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_model_exchange<M: Model>(
    expected_token: Result<&'static str, &'static str>,
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>("fmi3InstantiateModelExchange", Interface::ModelExchange, expected_token, instance_name, token, logging_on, environment, log_message, || Ok(()))
    }
}

/// `fmi3InstantiateCoSimulation`: Event Mode (`eventModeUsed`) and intermediate variables are
/// refused (`hasEventMode = false`, `providesIntermediateUpdate = false`); `earlyReturnAllowed`
/// is accepted and never used (`mightReturnEarlyFromDoStep = false`).
///
/// # Safety
/// Pointer arguments must be NULL or valid as the FMI 3.0 standard requires.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    expected_token: Result<&'static str, &'static str>,
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    n_required_intermediate: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let extra = || {
        if event_mode_used != fmi3False {
            return Err("eventModeUsed = true, but this FMU has no Co-Simulation Event Mode (hasEventMode = false): instantiate with eventModeUsed = false".to_string());
        }
        if n_required_intermediate != 0 {
            return Err(format!(
                "nRequiredIntermediateVariables = {n_required_intermediate}, but this FMU provides no intermediate update (providesIntermediateUpdate = false)"
            ));
        }
        Ok(())
    };
    unsafe { instantiate::<M>("fmi3InstantiateCoSimulation", Interface::CoSimulation, expected_token, instance_name, token, logging_on, environment, log_message, extra) }
}

/// `fmi3InstantiateScheduledExecution`: not implemented (the FMUs have no clocks and model
/// partitions); refused with a message, NULL returned.
pub fn instantiate_scheduled_execution<M: Model>(environment: fmi3InstanceEnvironment, log_message: fmi3LogMessageCallback) -> fmi3Instance {
    guard_free(std::ptr::null_mut(), || {
        emit_fmi3(
            environment,
            log_message,
            fmi3Error,
            LOG_CATEGORIES[0].name,
            &format!(
                "fmi3InstantiateScheduledExecution: `{}` does not implement Scheduled Execution (no <ScheduledExecution> element: no clocks, no model partitions); use fmi3InstantiateCoSimulation or fmi3InstantiateModelExchange",
                M::info().model_identifier
            ),
        );
        std::ptr::null_mut()
    })
}

/// `fmi3EnterInitializationMode`: the experiment (tolerance, start and stop time, checked as
/// by `fmi2SetupExperiment`) and the transition to Initialization Mode in one call; nothing
/// changes when the experiment is rejected.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi3Instance, tolerance_defined: fmi3Boolean, tolerance: f64, start: f64, stop_defined: fmi3Boolean, stop: f64) -> fmi3Status {
    let b = |x: fmi3Boolean| if x != fmi3False { fmi2True } else { fmi2False };
    let c = c as fmi2Component;
    let s = unsafe { fmi2_export::lifecycle::setup_experiment::<M>(c, b(tolerance_defined), tolerance, start, b(stop_defined), stop) };
    if s != fmi3OK {
        return s;
    }
    unsafe { fmi2_export::lifecycle::enter_initialization_mode::<M>(c) }
}

/// `fmi3EnterConfigurationMode` / `fmi3ExitConfigurationMode`: the FMUs have no structural
/// parameters, so there is no Configuration Mode to enter or leave.
pub unsafe fn configuration_mode<M: Model>(c: fmi3Instance, func: &'static str) -> fmi3Status {
    guard::<M>(c, func, allowed::SET_DEBUG_LOGGING, |_| {
        reject(format!("`{}` has no structural parameters, so it has no Configuration Mode", M::info().model_identifier))
    })
}
