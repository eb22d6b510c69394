//! Instantiation, experiment setup, initialization, termination, reset, free, debug logging.

use crate::instance::{Fail, INSTANCE_MAGIC, Instance, c_slice, guard, guard_free, model_with_start_values, reject};
use crate::logging::{CAT_EVENTS, LOG_CATEGORIES, Logger, emit};
use crate::model::Model;
use crate::state::{FmuState, Interface, allowed};
use crate::types::*;
use std::collections::HashSet;
use std::ffi::{CStr, CString};

/// A C string argument as `&str`; `Err` names the argument.
pub(crate) fn c_str<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("`{what}` is NULL"));
    }
    // SAFETY: non-NULL, NUL-terminated by the FMI contract.
    unsafe { CStr::from_ptr(p) }.to_str().map_err(|_| format!("`{what}` is not valid UTF-8"))
}

/// `instanceName` as the standards require it: not NULL, UTF-8, and (FMI 2.0.4 section 2.1.5,
/// FMI 3.0 section 2.3.1) "a non empty string (in other words, must have at least one
/// character that is not a white space)". Shared by `fmi2Instantiate` and `fmi3Instantiate*`.
pub fn check_instance_name(p: fmi2String) -> Result<String, String> {
    let name = c_str(p, "instanceName")?;
    if name.is_empty() {
        return Err("`instanceName` is the empty string; it must have at least one character that is not a white space".to_string());
    }
    if name.chars().all(char::is_whitespace) {
        return Err(format!("`instanceName` = {name:?} has only white space; it must have at least one character that is not a white space"));
    }
    Ok(name.to_string())
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Pointer arguments must be NULL or valid as the FMI 2.0 standard requires.
pub unsafe fn instantiate<M: Model>(
    expected_guid: Result<&'static str, &'static str>,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    guard_free(std::ptr::null_mut(), || {
        if functions.is_null() {
            return std::ptr::null_mut(); // no logger to report to
        }
        // SAFETY: non-NULL, points to the environment's callback struct; copied here.
        let callbacks = unsafe { *functions };
        let name = check_instance_name(instance_name);
        // the logger is given the name as passed (an empty or blank one too), "(unnamed)" for
        // NULL or non-UTF-8
        let shown = c_str(instance_name, "instanceName").map_or_else(|_| "(unnamed)".to_string(), str::to_owned);
        let cname = CString::new(shown).unwrap_or_default();
        let fail = |msg: String| -> fmi2Component {
            emit(&callbacks, &cname, fmi2Error, LOG_CATEGORIES[0].name, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        let id = M::info().model_identifier;
        if let Err(e) = name {
            return fail(e);
        }
        let interface = match fmu_type {
            fmi2CoSimulation => Interface::CoSimulation,
            fmi2ModelExchange if M::info().model_exchange.is_some() => Interface::ModelExchange,
            fmi2ModelExchange => return fail(format!("fmuType is fmi2ModelExchange, but `{id}` implements Co-Simulation only (fmi2CoSimulation)")),
            other => {
                return fail(format!(
                    "fmuType is {other}, not one of fmi2ModelExchange ({fmi2ModelExchange}) and fmi2CoSimulation ({fmi2CoSimulation})"
                ));
            }
        };
        let expected_guid = match expected_guid {
            Ok(g) => g,
            Err(e) => return fail(format!("this binary cannot derive its GUID from its variable table: {e}")),
        };
        match c_str(fmu_guid, "fmuGUID") {
            Err(e) => return fail(e),
            Ok(g) if g != expected_guid => {
                return fail(format!("fmuGUID {g} does not match this binary's GUID {expected_guid} (modelDescription.xml and binary come from different builds)"));
            }
            Ok(_) => {}
        }
        let logger = Logger::new(callbacks, cname, logging_on != fmi2False);
        new_instance::<M>(logger, expected_guid, interface, "fmi2Instantiate")
    })
}

/// A new instance of `M` for `interface` (start values applied, state Instantiated) behind an
/// FMI instance pointer; `guid` is the GUID (FMI 2.0) or instantiation token (FMI 3.0) the
/// caller has checked. Shared by `fmi2Instantiate` and the `fmi3Instantiate*` functions.
pub fn new_instance<M: Model>(logger: Logger, guid: &'static str, interface: Interface, func: &str) -> fmi2Component {
    let logging_on = logger.logging_on;
    let inst = Box::new(Instance::<M> {
        magic: INSTANCE_MAGIC,
        logger,
        initial_logging_on: logging_on,
        guid,
        interface,
        state: FmuState::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        tolerance: None,
        event_time: 0.0,
        model: model_with_start_values::<M>(),
        fmu_states: HashSet::new(),
    });
    let id = M::info().model_identifier;
    inst.logger.log(fmi2OK, CAT_EVENTS, &format!("{func}: `{id}` instantiated for {} (GUID {guid})", interface.name()));
    Box::into_raw(inst) as fmi2Component
}

/// `fmi2FreeInstance`. NULL is ignored.
///
/// # Safety
/// `c` is NULL or an instance of this library not yet freed.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let mut ok = false;
    guard::<M>(c, "fmi2FreeInstance", allowed::FREE_INSTANCE, |inst| {
        for &s in &inst.fmu_states {
            // SAFETY: every address in the registry came from Box::into_raw of a Snapshot<M>.
            drop(unsafe { Box::from_raw(s as *mut crate::snapshot::Snapshot<M>) });
        }
        inst.fmu_states.clear();
        inst.magic = 0;
        ok = true;
        Ok(fmi2OK)
    });
    if ok {
        // SAFETY: `c` came from Box::into_raw in instantiate and is freed exactly once.
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    }
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(c: fmi2Component, logging_on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status {
    guard::<M>(c, "fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING, |inst| {
        let cats = c_slice(categories, n, "categories")?;
        let on = logging_on != fmi2False;
        let mut idx = Vec::with_capacity(n);
        for (i, &p) in cats.iter().enumerate() {
            let name = c_str(p, &format!("categories[{i}]")).map_err(Fail::Reject)?;
            match LOG_CATEGORIES.iter().position(|c| c.name == name) {
                Some(k) => idx.push(k),
                None => {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|c| c.name).collect();
                    return reject(format!("unknown log category `{name}` (declared: {})", known.join(", ")));
                }
            }
        }
        if idx.is_empty() {
            inst.logger.logging_on = on;
            inst.logger.enabled = [on; LOG_CATEGORIES.len()];
        } else {
            for k in idx {
                inst.logger.enabled[k] = on;
            }
            inst.logger.logging_on = inst.logger.enabled.iter().any(|&e| e);
        }
        Ok(fmi2OK)
    })
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(c: fmi2Component, tolerance_defined: fmi2Boolean, tolerance: f64, start: f64, stop_defined: fmi2Boolean, stop: f64) -> fmi2Status {
    guard::<M>(c, "fmi2SetupExperiment", allowed::SETUP_EXPERIMENT, |inst| {
        inst.log_call(|| format!("fmi2SetupExperiment(toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start}, stopTimeDefined={stop_defined}, stopTime={stop})"));
        if !start.is_finite() {
            return reject(format!("startTime = {start} is not finite"));
        }
        let tol = if tolerance_defined != fmi2False {
            if !(tolerance.is_finite() && tolerance > 0.0) {
                return reject(format!("tolerance = {tolerance} must be finite and > 0"));
            }
            Some(tolerance)
        } else {
            None
        };
        let stop = if stop_defined != fmi2False {
            if !stop.is_finite() || stop < start {
                return reject(format!("stopTime = {stop} must be finite and >= startTime = {start}"));
            }
            Some(stop)
        } else {
            None
        };
        inst.tolerance = tol;
        inst.start_time = start;
        inst.stop_time = stop;
        inst.time = start;
        inst.model.initialize(start);
        Ok(fmi2OK)
    })
}

pub(crate) fn transition<M: Model>(inst: &mut Instance<M>, to: FmuState, func: &str) {
    inst.logger.log(fmi2OK, CAT_EVENTS, &format!("{func}: {} -> {} at t = {}", inst.state.name(), to.name(), inst.time));
    inst.state = to;
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2EnterInitializationMode", allowed::ENTER_INITIALIZATION_MODE, |inst| {
        inst.model.initialize(inst.time);
        transition(inst, FmuState::InitializationMode, "fmi2EnterInitializationMode");
        Ok(fmi2OK)
    })
}

/// `fmi2ExitInitializationMode`: runs the model's cross-variable checks; Co-Simulation goes to
/// StepComplete, Model Exchange to EventMode (the first event instant is the start time).
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2ExitInitializationMode", allowed::EXIT_INITIALIZATION_MODE, |inst| {
        inst.model.validate().map_err(Fail::Reject)?;
        inst.model.initialize(inst.time);
        let to = match inst.interface {
            Interface::CoSimulation => FmuState::StepComplete,
            Interface::ModelExchange => {
                inst.event_time = inst.time;
                FmuState::EventMode
            }
        };
        transition(inst, to, "fmi2ExitInitializationMode");
        Ok(fmi2OK)
    })
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2Terminate", allowed::TERMINATE, |inst| {
        transition(inst, FmuState::Terminated, "fmi2Terminate");
        Ok(fmi2OK)
    })
}

/// `fmi2Reset`: back to the state right after `fmi2Instantiate` (start values, logging flags);
/// FMU states already handed out stay valid.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2Reset", allowed::RESET, |inst| {
        inst.model = model_with_start_values::<M>();
        inst.time = 0.0;
        inst.start_time = 0.0;
        inst.stop_time = None;
        inst.tolerance = None;
        inst.event_time = 0.0;
        let on = inst.initial_logging_on;
        inst.logger.logging_on = on;
        inst.logger.enabled = [on; LOG_CATEGORIES.len()];
        transition(inst, FmuState::Instantiated, "fmi2Reset");
        Ok(fmi2OK)
    })
}
