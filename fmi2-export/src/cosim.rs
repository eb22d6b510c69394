//! `fmi2DoStep` and the rest of the Co-Simulation-specific functions.

use crate::instance::{Fail, c_slice, c_slice_mut, guard, reject};
use crate::logging::CAT_EVENTS;
use crate::model::Model;
use crate::state::allowed;
use crate::types::*;
use model_description::{BaseType, Causality, Variable};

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
    guard::<M>(c, "fmi2DoStep", allowed::DO_STEP, |inst| step(inst, current, h))
}

/// The body of `fmi2DoStep` / `fmi3DoStep` on a guarded instance (see [`do_step`]).
pub fn step<M: Model>(inst: &mut crate::instance::Instance<M>, current: f64, h: f64) -> Result<fmi2Status, Fail> {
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
    if !end.is_finite() {
        return reject(format!("currentCommunicationPoint + communicationStepSize = {current:e} + {h:e} is not finite"));
    }
    if let Some(stop) = inst.stop_time {
        if end > stop + time_slack(end, stop) {
            return reject(format!("step to t = {end} goes beyond stopTime = {stop} set in fmi2SetupExperiment"));
        }
    }
    inst.model.do_step(current, h).map_err(|e| Fail::Broken(format!("step from t = {current} by {h} failed: {e}")))?;
    crate::model_exchange::check_states_finite(&inst.model).map_err(|e| Fail::Broken(format!("step from t = {current} by {h} failed: {e}")))?;
    inst.time = end;
    Ok(fmi2OK)
}

/// `fmi2CancelStep`: there is never a step in progress.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    guard::<M>(c, "fmi2CancelStep", allowed::GET_STATUS, |_| reject("no asynchronous step is in progress (fmi2DoStep is synchronous)"))
}

/// The table row of Real variable `vr` for an input/output-derivative call; `Err` names the
/// value reference and the value that was not set (`shown`, for a set) in the style of
/// `fmi2SetReal`.
fn derivative_row<M: Model>(vr: fmi2ValueReference, want: Causality, shown: Option<f64>) -> Result<&'static Variable<M>, Fail> {
    // formatted only on the error paths (this runs on every call of a master's hot loop)
    let tail = || shown.map(|x| format!("; value {x} not set")).unwrap_or_default();
    let vars = M::variables();
    let Some(v) = vars.get(vr as usize) else {
        return reject(format!(
            "unknown value reference {vr} (`{}` has value references 0..={}){tail}",
            M::info().model_identifier,
            vars.len().saturating_sub(1),
            tail = tail()
        ));
    };
    if v.base_type() != BaseType::Real {
        return reject(format!("value reference {vr} is `{}`, a {:?} variable, not Real (only Real variables have derivatives){}", v.name, v.base_type(), tail()));
    }
    if v.causality != want {
        let what = if want == Causality::Input { "only inputs take derivatives" } else { "only outputs provide derivatives" };
        return reject(format!("variable `{}` (vr {vr}) has causality {:?}: {what}{}", v.name, v.causality, tail()));
    }
    Ok(v)
}

/// Every element of a `fmi2SetRealInputDerivatives` call checked before any is applied.
fn check_input_derivatives<M: Model>(vrs: &[fmi2ValueReference], orders: &[fmi2Integer], xs: &[fmi2Real]) -> Result<(), Fail> {
    let max = M::MAX_INPUT_DERIVATIVE_ORDER;
    for ((&r, &o), &x) in vrs.iter().zip(orders).zip(xs) {
        let row = derivative_row::<M>(r, Causality::Input, Some(x))?;
        if !(1..=max).contains(&o) {
            return reject(format!(
                "variable `{}` (vr {r}): derivative order {o} is not supported (this FMU takes input derivatives of order 1..={max}); value {x} not set",
                row.name
            ));
        }
        if !x.is_finite() {
            return reject(format!("variable `{}` (vr {r}): derivative of order {o} = {x} is not finite", row.name));
        }
    }
    Ok(())
}

/// The output derivatives of a `fmi2GetRealOutputDerivatives` call into `buf` (`buf.len()`
/// elements); the first invalid element rejects the call.
fn output_derivatives<M: Model>(model: &M, vrs: &[fmi2ValueReference], orders: &[fmi2Integer], buf: &mut [f64]) -> Result<(), Fail> {
    let max = M::info().co_simulation.max_output_derivative_order;
    for ((&r, &o), slot) in vrs.iter().zip(orders).zip(buf.iter_mut()) {
        let row = derivative_row::<M>(r, Causality::Output, None)?;
        if !(o >= 1 && i64::from(o) <= i64::from(max)) {
            return reject(format!("variable `{}` (vr {r}): derivative order {o} is not provided (maxOutputDerivativeOrder = {max})", row.name));
        }
        let d = model.output_derivative(r, o).map_err(|e| Fail::Reject(format!("variable `{}` (vr {r}), order {o}: {e}", row.name)))?;
        if !d.is_finite() {
            return reject(format!("variable `{}` (vr {r}): derivative of order {o} = {d} is not finite (an input or parameter is too large for this model); no value returned", row.name));
        }
        *slot = d;
    }
    Ok(())
}

/// `fmi2SetRealInputDerivatives`: first derivatives of Real inputs for the next step (see
/// [`Model::set_input_derivative`] for the semantics). Rejected as a whole, nothing applied,
/// when any element is invalid: unknown or non-input value reference, order other than
/// `1..=M::MAX_INPUT_DERIVATIVE_ORDER`, non-finite value. A model that holds its inputs
/// (`canInterpolateInputs = false`) rejects every non-empty call.
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2SetRealInputDerivatives", allowed::SET_REAL_INPUT_DERIVATIVES, |inst| {
        if n == 0 {
            return Ok(fmi2OK);
        }
        let max = M::MAX_INPUT_DERIVATIVE_ORDER;
        if !M::info().co_simulation.can_interpolate_inputs || max < 1 {
            return reject("input derivatives are not supported (canInterpolateInputs = false): inputs are held constant over a step");
        }
        let vrs = c_slice(vr, n, "vr")?;
        let orders = c_slice(order, n, "order")?;
        let xs = c_slice(v, n, "value")?;
        inst.log_call(|| format!("fmi2SetRealInputDerivatives(vr={vrs:?}, order={orders:?}, value={xs:?})"));
        check_input_derivatives::<M>(vrs, orders, xs)?;
        for ((&r, &o), &x) in vrs.iter().zip(orders).zip(xs) {
            inst.model.set_input_derivative(r, o, x).map_err(Fail::Reject)?;
        }
        Ok(fmi2OK)
    })
}

/// `fmi2GetRealOutputDerivatives`: exact derivatives of Real outputs at the current time, of
/// order `1..=maxOutputDerivativeOrder` (see [`Model::output_derivative`]). Nothing is written
/// unless every element is valid.
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status {
    guard::<M>(c, "fmi2GetRealOutputDerivatives", allowed::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
        if n == 0 {
            return Ok(fmi2OK);
        }
        let max = M::info().co_simulation.max_output_derivative_order;
        if max == 0 {
            return reject("output derivatives are not provided (maxOutputDerivativeOrder = 0)");
        }
        let vrs = c_slice(vr, n, "vr")?;
        let orders = c_slice(order, n, "order")?;
        let out = c_slice_mut(v, n, "value")?;
        let mut values = [0.0; 16];
        let mut heap = Vec::new();
        let buf: &mut [f64] = if n <= values.len() {
            &mut values[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        output_derivatives(&inst.model, vrs, orders, buf)?;
        out.copy_from_slice(buf);
        Ok(fmi2OK)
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

#[cfg(test)]
mod tests {
    //! The input/output-derivative paths of the runtime on two toy models: `Ramped` (one input
    //! `x`, one output `y = 2 x`, parameter `k`; takes first input derivatives) and `Held` (the
    //! trait's rejecting defaults, ZOH capabilities).
    use super::*;
    use crate::instance::{INSTANCE_MAGIC, Instance};
    use crate::logging::Logger;
    use crate::state::FmuState;
    use model_description::{DefaultExperiment, ModelInfo, Range};
    use serde::{Deserialize, Serialize};
    use std::collections::HashSet;
    use std::ffi::CString;

    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    struct Ramped {
        x: f64,
        x_der: f64,
        k: f64,
    }

    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    struct Held {
        x: f64,
    }

    const fn info(id: &'static str, caps: model_description::CoSimulationCapabilities) -> ModelInfo {
        ModelInfo {
            model_name: id,
            model_identifier: id,
            description: "",
            author: "",
            version: "0",
            copyright: "",
            license: "",
            log_categories: crate::logging::LOG_CATEGORIES,
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: 1e-6, step_size: 1e-3 },
            co_simulation: caps,
            model_exchange: None,
            number_of_event_indicators: 0,
        }
    }
    static RAMPED_INFO: ModelInfo = info("ramped", crate::CO_SIMULATION_CAPABILITIES);
    static HELD_INFO: ModelInfo = info("held", crate::CO_SIMULATION_CAPABILITIES_ZOH);
    static RAMPED_VARS: &[Variable<Ramped>] = &[
        Variable::input("x", "1", 0.0, "input", |m| m.x, |m, v| m.x = v),
        Variable::output("y", "1", &["x"], "output", |m| 2.0 * m.x),
        Variable::parameter("k", "1", 1.0, Range::ANY, "parameter", |m| m.k, |m, v| m.k = v),
        Variable::integer_parameter("n", 0, 0, 3, "integer", |_| 0, |_, _| {}),
    ];
    static HELD_VARS: &[Variable<Held>] = &[
        Variable::input("x", "1", 0.0, "input", |m| m.x, |m, v| m.x = v),
        Variable::output("y", "1", &["x"], "output", |m| 2.0 * m.x),
    ];

    impl Model for Ramped {
        fn info() -> &'static ModelInfo {
            &RAMPED_INFO
        }
        fn variables() -> &'static [Variable<Self>] {
            RAMPED_VARS
        }
        fn blank() -> Self {
            Ramped::default()
        }
        fn initialize(&mut self, _t: f64) {}
        fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
            self.x += self.x_der * h;
            self.x_der = 0.0;
            Ok(())
        }
        const NUMBER_OF_STATES: usize = 0;
        fn states(&self, _x: &mut [f64]) {}
        fn derivatives(&self, _dx: &mut [f64]) {}
        fn set_states(&mut self, _x: &[f64]) {}
        const MAX_INPUT_DERIVATIVE_ORDER: i32 = 1;
        fn set_input_derivative(&mut self, _vr: u32, _order: i32, value: f64) -> Result<(), String> {
            self.x_der = value;
            Ok(())
        }
        fn output_derivative(&self, _vr: u32, _order: i32) -> Result<f64, String> {
            Ok(2.0 * self.x_der)
        }
    }

    impl Model for Held {
        fn info() -> &'static ModelInfo {
            &HELD_INFO
        }
        fn variables() -> &'static [Variable<Self>] {
            HELD_VARS
        }
        fn blank() -> Self {
            Held::default()
        }
        fn initialize(&mut self, _t: f64) {}
        fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), String> {
            Ok(())
        }
        const NUMBER_OF_STATES: usize = 0;
        fn states(&self, _x: &mut [f64]) {}
        fn derivatives(&self, _dx: &mut [f64]) {}
        fn set_states(&mut self, _x: &[f64]) {}
    }

    /// A live instance in StepComplete, logging to nowhere (messages are checked on the
    /// `Fail` values of the helpers instead).
    fn instance<M: Model + Default>() -> Box<Instance<M>> {
        let callbacks = fmi2CallbackFunctions { logger: None, allocateMemory: None, freeMemory: None, stepFinished: None, componentEnvironment: std::ptr::null_mut() };
        Box::new(Instance {
            magic: INSTANCE_MAGIC,
            logger: Logger::new(callbacks, CString::new("t").unwrap(), false),
            initial_logging_on: false,
            guid: "{g}",
            interface: crate::state::Interface::CoSimulation,
            state: FmuState::StepComplete,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            event_time: 0.0,
            model: M::default(),
            fmu_states: HashSet::new(),
        })
    }

    fn message(r: Result<(), Fail>) -> String {
        match r {
            Err(Fail::Reject(m)) => m,
            Err(Fail::Broken(m)) => panic!("broken, not rejected: {m}"),
            Ok(()) => panic!("accepted"),
        }
    }

    #[test]
    fn bad_input_derivatives_are_rejected_naming_variable_and_value() {
        let m = message(check_input_derivatives::<Ramped>(&[1], &[1], &[2.5]));
        assert!(m.contains("`y`") && m.contains("Output") && m.contains("value 2.5 not set"), "{m}");
        let m = message(check_input_derivatives::<Ramped>(&[2], &[1], &[3.0]));
        assert!(m.contains("`k`") && m.contains("Parameter") && m.contains("value 3 not set"), "{m}");
        let m = message(check_input_derivatives::<Ramped>(&[3], &[1], &[3.0]));
        assert!(m.contains("`n`") && m.contains("Integer") && m.contains("value 3 not set"), "{m}");
        let m = message(check_input_derivatives::<Ramped>(&[7], &[1], &[4.0]));
        assert!(m.contains("unknown value reference 7") && m.contains("0..=3") && m.contains("value 4 not set"), "{m}");
        for o in [0, 2, -1] {
            let m = message(check_input_derivatives::<Ramped>(&[0], &[o], &[5.0]));
            assert!(m.contains("`x`") && m.contains(&format!("order {o}")) && m.contains("1..=1") && m.contains("value 5 not set"), "{m}");
        }
        for bad in [f64::NAN, f64::INFINITY] {
            let m = message(check_input_derivatives::<Ramped>(&[0], &[1], &[bad]));
            assert!(m.contains("`x`") && m.contains(&format!("{bad}")) && m.contains("not finite"), "{m}");
        }
        assert!(check_input_derivatives::<Ramped>(&[0, 0], &[1, 1], &[1.0, -2.0]).is_ok());
    }

    #[test]
    fn bad_output_derivative_requests_are_rejected_naming_the_variable() {
        let model = Ramped { x: 1.0, x_der: 3.0, k: 1.0 };
        let mut buf = [0.0; 2];
        assert!(output_derivatives(&model, &[1, 1], &[1, 1], &mut buf).is_ok());
        assert_eq!(buf, [6.0, 6.0]);
        let m = message(output_derivatives(&model, &[0], &[1], &mut buf[..1]));
        assert!(m.contains("`x`") && m.contains("Input") && m.contains("only outputs"), "{m}");
        let m = message(output_derivatives(&model, &[1], &[2], &mut buf[..1]));
        assert!(m.contains("`y`") && m.contains("order 2") && m.contains("maxOutputDerivativeOrder = 1"), "{m}");
        let m = message(output_derivatives(&model, &[9], &[1], &mut buf[..1]));
        assert!(m.contains("unknown value reference 9"), "{m}");
    }

    /// After an fmi2Error: the instance is in Error (every fmi2Error leads there, FMI 2.0.4
    /// 4.2.4); put it back in StepComplete as `fmi2SetFMUstate` of the state before would.
    unsafe fn back<M: Model>(c: fmi2Component) {
        let inst = unsafe { &mut *(c as *mut Instance<M>) };
        assert_eq!(inst.state, FmuState::Error);
        inst.state = FmuState::StepComplete;
    }

    /// Through the exported functions: an invalid element rejects the whole call and changes
    /// nothing but the state (atomic); a valid call applies, the step consumes it;
    /// a ZOH model rejects every non-empty call and accepts the empty one; NULL arrays with
    /// n > 0 are rejected.
    #[test]
    fn calls_are_atomic_and_zoh_models_reject() {
        let mut inst = instance::<Ramped>();
        let c = &mut *inst as *mut Instance<Ramped> as fmi2Component;
        unsafe {
            let s = set_real_input_derivatives::<Ramped>(c, [0, 1].as_ptr(), 2, [1, 1].as_ptr(), [4.0, 1.0].as_ptr());
            assert_eq!(s, fmi2Error);
            back::<Ramped>(c);
            assert_eq!((*(c as *mut Instance<Ramped>)).model.x_der, 0.0, "partially applied");
            assert_eq!(set_real_input_derivatives::<Ramped>(c, std::ptr::null(), 1, [1].as_ptr(), [1.0].as_ptr()), fmi2Error);
            back::<Ramped>(c);
            assert_eq!(set_real_input_derivatives::<Ramped>(c, [0].as_ptr(), 1, [1].as_ptr(), [4.0].as_ptr()), fmi2OK);
            let mut out = [0.0];
            assert_eq!(get_real_output_derivatives::<Ramped>(c, [1].as_ptr(), 1, [1].as_ptr(), out.as_mut_ptr()), fmi2OK);
            assert_eq!(out, [8.0]);
            assert_eq!(get_real_output_derivatives::<Ramped>(c, [1, 0].as_ptr(), 2, [1, 1].as_ptr(), out.as_mut_ptr()), fmi2Error);
            back::<Ramped>(c);
            assert_eq!(do_step::<Ramped>(c, 0.0, 0.5, fmi2True), fmi2OK);
            let m = &(*(c as *mut Instance<Ramped>)).model;
            assert_eq!((m.x, m.x_der), (2.0, 0.0));
            assert_eq!((*(c as *mut Instance<Ramped>)).state, FmuState::StepComplete);
        }
        let mut held = instance::<Held>();
        let c = &mut *held as *mut Instance<Held> as fmi2Component;
        unsafe {
            assert_eq!(set_real_input_derivatives::<Held>(c, [0].as_ptr(), 1, [1].as_ptr(), [4.0].as_ptr()), fmi2Error);
            back::<Held>(c);
            assert_eq!(set_real_input_derivatives::<Held>(c, std::ptr::null(), 0, std::ptr::null(), std::ptr::null()), fmi2OK);
            let mut out = [0.0];
            assert_eq!(get_real_output_derivatives::<Held>(c, [1].as_ptr(), 1, [1].as_ptr(), out.as_mut_ptr()), fmi2Error);
            back::<Held>(c);
        }
        // the defaults reject too when called directly
        assert!(Held::default().set_input_derivative(0, 1, 1.0).is_err());
        assert!(Held::default().output_derivative(1, 1).is_err());
    }
}
