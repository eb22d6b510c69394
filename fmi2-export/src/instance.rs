//! One FMU instance and the guard every exported function goes through.

use crate::logging::{CAT_CALLS, Logger};
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::state::{FmuState, Interface, Mask};
use crate::types::*;
use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Marks a live instance; checked on every call to catch NULL-like misuse early.
pub(crate) const INSTANCE_MAGIC: u64 = 0x4d52_4655_3249_4e53; // "MRFU2INS"

/// Why a call failed. Either way the call returns `fmi2Error`/`fmi3Error` and the instance
/// leaves the states in which the simulation goes on ([`state_after_error`]): FMI 2.0 enters
/// Error, FMI 3.0 Terminated; `fmi2Reset`/`fmi3Reset`, `fmi2SetFMUstate`/`fmi3SetFMUState` or
/// `fmi2FreeInstance`/`fmi3FreeInstance` continue (docs/design.md, "Errors").
pub enum Fail {
    /// Rejected before anything was modified (bad argument, wrong state): apart from the
    /// state-machine state the instance is unchanged (its variables, time, experiment).
    Reject(String),
    /// Failed after the simulation state may have changed (a failed step).
    Broken(String),
}

pub type CallResult = Result<fmi2Status, Fail>;

pub fn reject<T>(msg: impl Into<String>) -> Result<T, Fail> {
    Err(Fail::Reject(msg.into()))
}

pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub logger: Logger,
    pub(crate) initial_logging_on: bool,
    pub guid: &'static str,
    /// `fmuType` of `fmi2Instantiate`: which state machine and functions apply.
    pub interface: Interface,
    pub state: FmuState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    /// Model Exchange: the time of the latest event instant (end of initialization,
    /// `fmi2EnterEventMode`); `fmi2SetTime` may not go back before it.
    pub event_time: f64,
    pub model: M,
    /// FMU states handed out by this instance and not yet freed (their addresses), so a pointer
    /// that is not one of them is rejected instead of dereferenced.
    pub(crate) fmu_states: HashSet<usize>,
}

impl<M: Model> Instance<M> {
    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            interface: self.interface,
            event_time: self.event_time,
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            tolerance: self.tolerance,
            model: self.model.clone(),
        }
    }

    /// Restore `s`; the caller has checked `s.interface == self.interface`.
    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.event_time = s.event_time;
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.tolerance = s.tolerance;
        self.model = s.model.clone();
    }

    pub fn log_call(&self, f: impl FnOnce() -> String) {
        if self.logger.wants(CAT_CALLS) {
            self.logger.log(fmi2OK, CAT_CALLS, &f());
        }
    }
}

/// A fresh model with every start value of the table applied.
pub fn model_with_start_values<M: Model>() -> M {
    use model_description::Access;
    let mut m = M::blank();
    for v in M::variables() {
        let Some(start) = v.start else { continue };
        match v.access {
            Access::Real { set: Some(set), .. } => set(&mut m, start),
            Access::Integer { set: Some(set), .. } => set(&mut m, start as i32),
            Access::Boolean { set: Some(set), .. } => set(&mut m, start != 0.0),
            _ => {}
        }
    }
    m
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// The state an instance in `from` enters when a call returns `fmi2Error`/`fmi3Error`.
///
/// * FMI 3.0 (section 2.3.1, super state FMU State Settable, which holds every state an instance
///   can be in): "If any function called in super state FMU State Settable returns fmi3Error,
///   the FMU enters state Terminated".
/// * FMI 2.0 (sections 3.2.3 and 4.2.4, the state machines): "a function call for this
///   instance returns fmi2Error" leads from every state of modelUnderEvaluation /
///   slaveUnderEvaluation (Instantiated, InitializationMode and the initialized states) to
///   Error; Terminated and Error are outside it and stay.
pub fn state_after_error(fmi3: bool, from: FmuState) -> FmuState {
    match (fmi3, from) {
        (_, FmuState::Fatal) => FmuState::Fatal,
        (true, _) => FmuState::Terminated,
        (false, FmuState::Terminated | FmuState::Error) => from,
        (false, _) => FmuState::Error,
    }
}

/// Log `"<func>: <msg>"` for a call that returns `fmi2Error`, move the instance to
/// [`state_after_error`] and say so in the message when the state changes.
fn failed<M: Model>(inst: &mut Instance<M>, func: &str, msg: &str) -> fmi2Status {
    let fmi3 = inst.logger.is_fmi3();
    let to = state_after_error(fmi3, inst.state);
    let tail = if to == inst.state {
        String::new()
    } else if fmi3 {
        // written in FMI 2.0 names like every runtime message; the FMI 3.0 logger translates
        format!(
            "; the instance is now in state {} (FMI 3.0: an fmi2Error in FMU State Settable terminates it; fmi2Reset or fmi2SetFMUstate continue)",
            to.name()
        )
    } else {
        "; the instance is now in the Error state (fmi2Reset or fmi2SetFMUstate continue)".to_string()
    };
    inst.state = to;
    inst.logger.error(&format!("{func}: {msg}{tail}"));
    fmi2Error
}

/// Run `f` on the instance behind `c` if `c` is a live instance in a state allowed by `mask`.
/// Every `fmi2Error` is logged as `"<func>: <reason>"` and moves the instance to
/// [`state_after_error`]; panics never cross the C boundary: they are caught and logged.
pub fn guard<M: Model>(c: fmi2Component, func: &'static str, mask: Mask, f: impl FnOnce(&mut Instance<M>) -> CallResult) -> fmi2Status {
    if c.is_null() {
        return fmi2Error;
    }
    let p = c as *mut Instance<M>;
    // SAFETY: `c` was returned by fmi2Instantiate of this library (the FMI contract) and not
    // yet freed; the magic check catches some misuse but a dangling pointer is the caller's UB.
    let inst = unsafe { &mut *p };
    if inst.magic != INSTANCE_MAGIC {
        return fmi2Error;
    }
    if !mask.belongs_to(inst.interface) {
        let other = if inst.interface == Interface::CoSimulation { Interface::ModelExchange } else { Interface::CoSimulation };
        let msg = format!("is a {} function, but this instance was instantiated as {} ({})", other.name(), inst.interface.type_name(), inst.interface.name());
        return failed(inst, func, &msg);
    }
    if !mask.contains(inst.state) {
        let msg = format!("not allowed in state {} (see the FMI 2.0 {} state machine)", inst.state.name(), inst.interface.name());
        return failed(inst, func, &msg);
    }
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p }))) {
        Ok(Ok(status)) => status,
        // SAFETY (all three): the closure's borrow has ended (returned or unwound).
        Ok(Err(Fail::Reject(msg) | Fail::Broken(msg))) => failed(unsafe { &mut *p }, func, &msg),
        Err(payload) => failed(unsafe { &mut *p }, func, &format!("internal error (panic: {})", panic_text(&*payload))),
    }
}

/// Like [`guard`] for functions that take no instance; only catches panics.
pub fn guard_free<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// `&[T]` from a C array; NULL is accepted when `n == 0`.
pub fn c_slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], Fail> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return reject(format!("`{what}` is NULL but its length is {n}"));
    }
    // SAFETY: the caller passes `n` valid elements (FMI contract).
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// `&mut [T]` from a C array; NULL is accepted when `n == 0`.
pub fn c_slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Fail> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return reject(format!("`{what}` is NULL but its length is {n}"));
    }
    // SAFETY: as for c_slice.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}
