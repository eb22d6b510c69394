//! Model Exchange through the raw C API of the packaged FMUs (`tests/rust/common/raw.rs`):
//!
//! * the call sequence of FMI 2.0.4 section 3.2: instantiate, initialization, event iteration,
//!   Continuous-Time Mode, states and time set by the "integrator", derivatives, completed
//!   integrator step, FMU states in every ME state, terminate, reset;
//! * wrong-state and wrong-interface calls rejected with messages naming function and state;
//!   bad arguments (NULL, wrong lengths, non-finite values, time going back across an event)
//!   rejected naming the argument and the value;
//! * the derivatives are the model's: against the independent formulas of eq. (2) and eq. (3)
//!   evaluated here from parameters read back through fmi2GetReal, and equal to the `der(..)`
//!   variables; non-finite derivatives are never handed out with fmi2OK;
//! * the car's bump edges are time events: `nextEventTime` at and after each edge, the
//!   integrator landing exactly on an edge sees the road before it, and a fixed-step RK4 ME
//!   integration through both edges agrees with the exact Co-Simulation run of the same FMU.

use integration_tests::fmi2_export::types::*;
use integration_tests::raw::{Inst, load};
use integration_tests::vr::vr;

/// `numberOfEventIndicators` of the packaged XML.
fn event_indicators(name: &str) -> usize {
    integration_tests::xml_attr(&load(name).model_description, "fmiModelDescription", "numberOfEventIndicators")
        .and_then(|n| n.parse().ok())
        .expect("numberOfEventIndicators")
}

fn me(name: &str, label: &str) -> Inst {
    Inst::model_exchange(load(name), label)
}

/// Setup at `start`, Initialization Mode, `set` there, exit (-> Event Mode), asserted OK.
#[track_caller]
fn init(inst: &Inst, start: f64, set: impl FnOnce(&Inst)) {
    inst.init_with(start, None, set);
}

/// Event iteration at the current time and entry into Continuous-Time Mode; returns the next
/// time event.
#[track_caller]
fn to_continuous(inst: &Inst) -> Option<f64> {
    let next = inst.event_update();
    inst.log.expect_ok(inst.enter_continuous_time_mode(), "fmi2EnterContinuousTimeMode");
    next
}

/// One classical RK4 step of the FMU's ODE from `(t, x)` by `h`, through fmi2SetTime,
/// fmi2SetContinuousStates and fmi2GetDerivatives (inputs held), ending with the FMU at
/// `(t + h, x_new)`.
#[track_caller]
fn rk4_step(inst: &Inst, t: f64, x: &[f64], h: f64) -> Vec<f64> {
    let n = x.len();
    let f = |tt: f64, xx: &[f64]| {
        inst.log.expect_ok(inst.set_time(tt), "fmi2SetTime");
        inst.log.expect_ok(inst.set_continuous_states(xx), "fmi2SetContinuousStates");
        inst.derivatives(n)
    };
    let add = |a: &[f64], b: &[f64], s: f64| a.iter().zip(b).map(|(p, q)| p + s * q).collect::<Vec<_>>();
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, &add(x, &k1, h / 2.0));
    let k3 = f(t + h / 2.0, &add(x, &k2, h / 2.0));
    let k4 = f(t + h, &add(x, &k3, h));
    let xn: Vec<f64> = (0..n).map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
    inst.log.expect_ok(inst.set_time(t + h), "fmi2SetTime");
    inst.log.expect_ok(inst.set_continuous_states(&xn), "fmi2SetContinuousStates");
    let (s, enter, terminate) = inst.completed_integrator_step();
    inst.log.expect_ok(s, "fmi2CompletedIntegratorStep");
    assert!(!enter && !terminate, "fmi2CompletedIntegratorStep asked for an event or termination");
    xn
}

#[test]
fn damper_model_exchange_call_sequence() {
    let d = "mr_damper";
    let inst = me(d, "me-damper");
    let (v_rel, u, w_start) = (vr(d, "v_rel"), vr(d, "u"), vr(d, "w_start"));
    let (w, energy, force) = (vr(d, "w"), vr(d, "E_dissipated"), vr(d, "F"));
    let (der_w, der_e) = (vr(d, "der(w)"), vr(d, "der(E_dissipated)"));
    // nominals already in Instantiated
    let (s, nominals) = inst.get_array(inst.api().fmi2GetNominalsOfContinuousStates, 2);
    inst.log.expect_ok(s, "fmi2GetNominalsOfContinuousStates");
    assert_eq!(nominals, [1.0, 1.0]);
    init(&inst, 0.0, |i| i.set(&[w_start, v_rel, u], &[0.3, 0.2, 1.5]));
    // Event Mode after initialization: states readable, derivatives too
    assert_eq!(inst.continuous_states(2), [0.3, 0.0]);
    assert_eq!(to_continuous(&inst), None, "the damper has no time events");
    // Continuous-Time Mode: the derivatives are eq. (2) and F*v_rel (parameters read back)
    let p = inst.reals(&[vr(d, "k_d"), vr(d, "k_wa"), vr(d, "k_wb"), vr(d, "rho")]);
    let (k_d, k_wa, k_wb, rho) = (p[0], p[1], p[2], p[3]);
    for &(t, x, v, volts) in &[(0.01, [0.3, 0.0], 0.2, 1.5), (0.02, [-0.7, 1.25], -0.4, 0.0), (0.5, [0.99, 3.0], 0.0, 2.0)] {
        inst.log.expect_ok(inst.set_time(t), "fmi2SetTime");
        inst.log.expect_ok(inst.set_continuous_states(&x), "fmi2SetContinuousStates");
        inst.set(&[v_rel, u], &[v, volts]);
        let dx = inst.derivatives(2);
        let f = k_d * v + (k_wa + k_wb * volts) * x[0];
        let expected = [rho * (v - v.abs() * x[0]), f * v];
        for i in 0..2 {
            assert!((dx[i] - expected[i]).abs() <= 1e-12 * expected[i].abs().max(1.0), "dx[{i}] = {} vs eq. (2): {}", dx[i], expected[i]);
        }
        assert_eq!(inst.reals(&[der_w, der_e]), dx, "the der(..) variables are the derivatives");
        assert_eq!(inst.reals(&[w, energy]), x, "the state outputs are the states set");
        assert!((inst.real(force) - f).abs() <= 1e-12 * f.abs().max(1.0));
        assert_eq!(inst.continuous_states(2), x);
    }
    // event indicators as declared (numberOfEventIndicators); with one declared it is v_rel
    let ni = event_indicators(d);
    let (s, z) = inst.get_array(inst.api().fmi2GetEventIndicators, ni);
    inst.log.expect_ok(s, "fmi2GetEventIndicators");
    if ni == 1 {
        assert_eq!(z, [0.0], "z = v_rel");
    }
    // FMU state in Continuous-Time Mode: serialize, change, restore
    let snap = inst.get_state();
    let bytes = inst.serialize(snap);
    inst.log.expect_ok(inst.set_continuous_states(&[0.5, 9.0]), "fmi2SetContinuousStates");
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    inst.log.expect_ok(inst.deserialize_into(&bytes, &mut restored), "fmi2DeSerializeFMUstate");
    inst.log.expect_ok(inst.set_state(restored), "fmi2SetFMUstate");
    assert_eq!(inst.continuous_states(2), [0.99, 3.0]);
    // still in Continuous-Time Mode: Event Mode and back, terminate, reset
    inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode");
    inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode in Event Mode");
    assert_eq!(to_continuous(&inst), None);
    inst.log.expect_ok(inst.terminate(), "fmi2Terminate");
    assert_eq!(inst.continuous_states(2), [0.99, 3.0]);
    inst.derivatives(2);
    inst.log.expect_ok(inst.reset(), "fmi2Reset");
    init(&inst, 0.0, |_| {});
    assert_eq!(inst.continuous_states(2), [0.0, 0.0], "fmi2Reset restores the start values");
    for mut s in [snap, restored] {
        inst.log.expect_ok(inst.free_state(&mut s), "fmi2FreeFMUstate");
    }
}

/// ME functions on a CS instance and vice versa; functions in states the ME state machine
/// does not allow; every rejection names the function and the reason, and changes nothing.
#[test]
fn wrong_interface_and_wrong_state_calls_are_rejected() {
    let d = "mr_damper";
    let cs = Inst::new(load(d), "cs-gets-me-call").recovering();
    cs.init(0.0, None);
    let (s, _) = cs.get_array(cs.api().fmi2GetDerivatives, 2);
    cs.log.expect_error(s, "fmi2GetDerivatives on a CS instance", &["fmi2GetDerivatives", "Model Exchange", "fmi2CoSimulation"]);
    cs.log.expect_error(cs.set_time(0.5), "fmi2SetTime on a CS instance", &["fmi2SetTime", "fmi2CoSimulation"]);
    cs.log.expect_error(cs.enter_event_mode(), "fmi2EnterEventMode on a CS instance", &["fmi2EnterEventMode", "fmi2CoSimulation"]);
    cs.step(0.0, 1e-3);

    // every fmi2Error leads to the Error state (tested in errors.rs); here each call is checked
    // for its message, then the state before it is restored (Inst::recovering)
    let inst = me(d, "me-wrong-calls").recovering();
    let (s, _) = inst.get_array(inst.api().fmi2GetDerivatives, 2);
    inst.log.expect_error(s, "fmi2GetDerivatives in Instantiated", &["fmi2GetDerivatives", "not allowed", "Instantiated", "Model Exchange"]);
    inst.log.expect_error(inst.enter_event_mode(), "fmi2EnterEventMode in Instantiated", &["fmi2EnterEventMode", "Instantiated"]);
    init(&inst, 0.0, |_| {});
    // Event Mode
    inst.log.expect_error(inst.do_step(0.0, 1e-3), "fmi2DoStep on an ME instance", &["fmi2DoStep", "Co-Simulation", "fmi2ModelExchange"]);
    let mut t = f64::NAN;
    let s = inst.call(|| inst.call(|| unsafe { (inst.api().fmi2GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut t) }));
    inst.log.expect_error(s, "fmi2GetRealStatus on an ME instance", &["fmi2GetRealStatus", "fmi2ModelExchange"]);
    inst.log.expect_error(inst.set_continuous_states(&[0.1, 0.0]), "fmi2SetContinuousStates in Event Mode", &["fmi2SetContinuousStates", "EventMode"]);
    let (s, _, _) = inst.completed_integrator_step();
    inst.log.expect_error(s, "fmi2CompletedIntegratorStep in Event Mode", &["fmi2CompletedIntegratorStep", "EventMode"]);
    assert_eq!(inst.set_real(&[vr(d, "k_d")], &[100.0]), fmi2Error, "a fixed parameter after initialization");
    inst.log.new_messages();
    let s = inst.call(|| inst.call(|| unsafe { (inst.api().fmi2NewDiscreteStates)(inst.c, std::ptr::null_mut()) }));
    inst.log.expect_error(s, "fmi2NewDiscreteStates(NULL)", &["fmi2NewDiscreteStates", "NULL"]);
    to_continuous(&inst);
    // Continuous-Time Mode
    let (s, _) = inst.new_discrete_states();
    inst.log.expect_error(s, "fmi2NewDiscreteStates in CT mode", &["fmi2NewDiscreteStates", "ContinuousTimeMode"]);
    inst.log.expect_error(inst.enter_continuous_time_mode(), "fmi2EnterContinuousTimeMode in CT mode", &["fmi2EnterContinuousTimeMode", "ContinuousTimeMode"]);
    inst.log.expect_error(inst.set_integer(&[vr(d, "voltage_law")], &[1]), "fmi2SetInteger in CT mode", &["fmi2SetInteger", "ContinuousTimeMode"]);
    inst.log.expect_error(inst.set_real(&[vr(d, "R_coil")], &[2.0]), "a parameter in CT mode", &["R_coil", "ContinuousTimeMode"]);
    inst.set(&[vr(d, "v_rel")], &[0.1]); // a continuous input is fine
    // bad arguments, named with their values
    inst.log.expect_error(inst.set_continuous_states(&[0.1]), "nx = 1", &["fmi2SetContinuousStates", "nx", "1", "2"]);
    inst.log.expect_error(inst.set_continuous_states(&[f64::NAN, 0.0]), "NaN state", &["fmi2SetContinuousStates", "w", "NaN"]);
    inst.log.expect_error(inst.set_continuous_states(&[0.0, f64::INFINITY]), "inf state", &["E_dissipated", "inf"]);
    let s = inst.call(|| inst.call(|| unsafe { (inst.api().fmi2SetContinuousStates)(inst.c, std::ptr::null(), 2) }));
    inst.log.expect_error(s, "NULL states", &["fmi2SetContinuousStates", "NULL"]);
    let (s, v) = inst.get_array(inst.api().fmi2GetDerivatives, 3);
    inst.log.expect_error(s, "nx = 3", &["fmi2GetDerivatives", "nx", "3"]);
    assert!(v.iter().all(|x| x.is_nan()), "written on error: {v:?}");
    let s = inst.call(|| inst.call(|| unsafe { (inst.api().fmi2GetDerivatives)(inst.c, std::ptr::null_mut(), 2) }));
    inst.log.expect_error(s, "NULL derivatives", &["fmi2GetDerivatives", "NULL"]);
    let ni = event_indicators(d);
    let (s, _) = inst.get_array(inst.api().fmi2GetEventIndicators, ni + 1);
    inst.log.expect_error(s, "ni one too many", &["fmi2GetEventIndicators", "ni", &(ni + 1).to_string(), &ni.to_string()]);
    let (s, _) = inst.get_array(inst.api().fmi2GetNominalsOfContinuousStates, 1);
    inst.log.expect_error(s, "nominals nx = 1", &["fmi2GetNominalsOfContinuousStates", "nx"]);
    let s = inst.call(|| inst.call(|| unsafe { (inst.api().fmi2CompletedIntegratorStep)(inst.c, fmi2True, std::ptr::null_mut(), std::ptr::null_mut()) }));
    inst.log.expect_error(s, "NULL enterEventMode", &["fmi2CompletedIntegratorStep", "NULL"]);
    inst.log.expect_error(inst.set_time(f64::NAN), "time NaN", &["fmi2SetTime", "NaN"]);
    inst.log.expect_ok(inst.set_time(0.25), "fmi2SetTime(0.25)");
    inst.log.expect_ok(inst.set_time(0.125), "back within the step, after the last event");
    inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode");
    to_continuous(&inst);
    inst.log.expect_error(inst.set_time(0.1), "before the event at 0.125", &["fmi2SetTime", "0.1", "0.125", "event"]);
    // nothing changed by the rejected calls
    assert_eq!(inst.continuous_states(2), [0.0, 0.0]);
}

/// A Co-Simulation FMU state does not restore into a Model Exchange instance (different state
/// machines), and the reverse.
#[test]
fn fmu_states_do_not_cross_interfaces() {
    let d = "mr_damper";
    let cs = Inst::new(load(d), "cs-state");
    cs.init(0.0, None);
    let mut s_cs = cs.get_state();
    let cs_bytes = cs.serialize(s_cs);
    let m = me(d, "me-state");
    init(&m, 0.0, |_| {});
    let mut s_me = m.get_state();
    let me_bytes = m.serialize(s_me);
    let mut into: fmi2FMUstate = std::ptr::null_mut();
    m.log.expect_error(m.deserialize_into(&cs_bytes, &mut into), "CS bytes into ME", &["fmi2DeSerializeFMUstate", "Co-Simulation", "Model Exchange"]);
    cs.log.expect_error(cs.deserialize_into(&me_bytes, &mut into), "ME bytes into CS", &["fmi2DeSerializeFMUstate", "Model Exchange", "Co-Simulation"]);
    assert!(into.is_null());
    cs.log.expect_ok(cs.free_state(&mut s_cs), "free");
    m.log.expect_ok(m.free_state(&mut s_me), "free");
}

/// Item 6 of issue 10: a derivative or an output that is not finite is an fmi2Error naming the
/// variable, never a value returned with fmi2OK (ME and CS).
#[test]
fn non_finite_derivatives_and_outputs_are_errors() {
    let d = "mr_damper";
    // recovering: each refusal leads to Error, the state before it is restored
    let inst = me(d, "me-nonfinite").recovering();
    init(&inst, 0.0, |i| i.set(&[vr(d, "w_start")], &[0.5]));
    to_continuous(&inst);
    // k_wb*u overflows: F, and so der(E_dissipated) = F*v_rel, are infinite
    inst.set(&[vr(d, "v_rel"), vr(d, "u")], &[1.0, 1e307]);
    let (s, v) = inst.get_array(inst.api().fmi2GetDerivatives, 2);
    inst.log.expect_error(s, "infinite derivative", &["fmi2GetDerivatives", "der(E_dissipated)", "inf"]);
    assert!(v.iter().all(|x| x.is_nan()), "written on error: {v:?}");
    let (s, _) = inst.get_real(&[vr(d, "F")]);
    inst.log.expect_error(s, "infinite F", &["fmi2GetReal", "F", "inf"]);
    // u = 1e200: P_coil = u^2/R_coil overflows (the case of the issue), ME and CS
    inst.set(&[vr(d, "u")], &[1e200]);
    let (s, _) = inst.get_real(&[vr(d, "w"), vr(d, "P_coil")]);
    inst.log.expect_error(s, "P_coil", &["fmi2GetReal", "P_coil", "inf"]);
    let cs = Inst::new(load(d), "cs-nonfinite");
    cs.init(0.0, None);
    cs.set(&[vr(d, "u")], &[1e200]);
    cs.step(0.0, 1e-3);
    let (s, _) = cs.get_real(&[vr(d, "P_coil")]);
    cs.log.expect_error(s, "P_coil after a CS step", &["fmi2GetReal", "P_coil", "inf"]);
    assert!(cs.real(vr(d, "w")).is_finite());
}

/// The car on the default bump (up at bump_start, down at bump_start + bump_width): the edges
/// are time events; at an edge reached in Continuous-Time Mode the road is the level before it
/// (the integrator's last stage evaluates the left limit), after the event the level after it.
#[test]
fn bump_edges_are_time_events() {
    let c = "quarter_car";
    let inst = me(c, "me-bump-events");
    init(&inst, 0.0, |_| {});
    let start = inst.real(vr(c, "bump_start"));
    let end = start + inst.real(vr(c, "bump_width"));
    let height = inst.real(vr(c, "bump_height"));
    let z_r = vr(c, "z_r_used");
    assert_eq!(to_continuous(&inst), Some(start), "first time event");
    for (edge, before, after, next) in [(start, 0.0, height, Some(end)), (end, height, 0.0, None)] {
        inst.log.expect_ok(inst.set_time(edge), "fmi2SetTime(edge)");
        assert_eq!(inst.real(z_r), before, "at t = {edge} in CT mode: the road before the edge");
        inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode");
        assert_eq!(to_continuous(&inst), next, "next time event after the edge at {edge}");
        assert_eq!(inst.real(z_r), after, "after the event at {edge}");
    }
    // a later event without an edge: no further time event
    inst.log.expect_ok(inst.set_time(end + 1.0), "fmi2SetTime");
    inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode");
    assert_eq!(to_continuous(&inst), None);
    // sine road (road = 3): no time events; step road (road = 2): one
    for (code, expected) in [(3, None), (2, Some(start))] {
        let i = me(c, "me-road-kinds");
        init(&i, 0.0, |i| assert_eq!(i.set_integer(&[vr(c, "road")], &[code]), fmi2OK));
        assert_eq!(to_continuous(&i), expected, "road = {code}");
    }
    // starting exactly on the rising edge: the road is up, the next event is the falling edge
    let i = me(c, "me-start-on-edge");
    init(&i, start, |_| {});
    assert_eq!(to_continuous(&i), Some(end));
    assert_eq!(i.real(z_r), height);
}

/// The car's ME derivatives against eq. (3) with parameters read back, on the external road.
#[test]
fn car_derivatives_are_equation_3() {
    let c = "quarter_car";
    let inst = me(c, "me-car-rhs");
    init(&inst, 0.0, |i| assert_eq!(i.set_integer(&[vr(c, "road")], &[0]), fmi2OK));
    to_continuous(&inst);
    let p = inst.reals(&[vr(c, "m_b"), vr(c, "m_w"), vr(c, "k"), vr(c, "k_t"), vr(c, "c_s")]);
    let (m_b, m_w, k, k_t, c_s) = (p[0], p[1], p[2], p[3], p[4]);
    let x = [0.01, -0.2, 0.003, 0.5];
    let (f_d, z_r) = (120.0, 0.02);
    inst.set(&[vr(c, "F_d"), vr(c, "z_r")], &[f_d, z_r]);
    inst.log.expect_ok(inst.set_continuous_states(&x), "fmi2SetContinuousStates");
    let dx = inst.derivatives(4);
    let (x_rel, v_rel) = (x[0] - x[2], x[1] - x[3]);
    let a_b = (-k * x_rel - c_s * v_rel - f_d) / m_b;
    let a_w = (k * x_rel + c_s * v_rel + f_d - k_t * (x[2] - z_r)) / m_w;
    let expected = [x[1], a_b, x[3], a_w];
    for i in 0..4 {
        assert!((dx[i] - expected[i]).abs() <= 1e-12 * expected[i].abs().max(1.0), "dx[{i}] {} vs eq. (3) {}", dx[i], expected[i]);
    }
    let ders = ["der(z_b)", "der(v_b)", "der(z_w)", "der(v_w)"].map(|n| vr(c, n));
    assert_eq!(inst.reals(&ders), dx);
    assert_eq!(inst.reals(&[vr(c, "z_b"), vr(c, "v_b"), vr(c, "z_w"), vr(c, "v_w")]), x, "state order [z_b, v_b, z_w, v_w]");
    assert_eq!(inst.real(vr(c, "a_b")), dx[1]);
}

/// Fixed-step RK4 through the ME interface (h = 0.5 ms, steps landing exactly on both bump
/// edges, events handled there) against the exact Co-Simulation run (matrix exponential) of the
/// same FMU, default bump, F_d = 0, on the 1 ms grid to t = 3 s. RK4 is fourth order in
/// h * omega_w = 0.024 (omega_w = sqrt((k + k_t)/m_w) = 48 rad/s); measured: 1.7e-8 m, 1.7e-7
/// of the 0.10 m peak. Tolerance 1e-6 of the peak |z_b|, |z_w| (6x margin); exactly two time
/// events. A last stage that saw the road after the edge (the edge effectively h/6 = 83 us
/// early) would be off by about 2e-3 of the peak: the test tells the two apart.
#[test]
fn rk4_through_model_exchange_matches_co_simulation() {
    let c = "quarter_car";
    let (z_b, z_w) = (vr(c, "z_b"), vr(c, "z_w"));
    let cs = Inst::new(load(c), "cs-bump-reference");
    cs.init(0.0, None);
    let inst = me(c, "me-bump-rk4");
    init(&inst, 0.0, |_| {});
    let mut next = to_continuous(&inst);
    let mut x = inst.continuous_states(4);
    let (h, n_per_ms, t_end_ms) = (0.5e-3, 2, 3000);
    let (mut events, mut err, mut peak) = (0, 0.0f64, 0.0f64);
    for ms in 0..t_end_ms {
        for sub in 0..n_per_ms {
            // time on the exact grid (no accumulated rounding): both edges are grid points
            let t = (ms * n_per_ms + sub) as f64 * h;
            let t1 = (ms * n_per_ms + sub + 1) as f64 * h;
            x = rk4_step(&inst, t, &x, t1 - t);
            if let Some(te) = next {
                assert!(te >= t1 - 1e-12, "stepped over the time event at {te}");
                if (te - t1).abs() <= 1e-12 {
                    inst.log.expect_ok(inst.enter_event_mode(), "fmi2EnterEventMode");
                    next = to_continuous(&inst);
                    events += 1;
                }
            }
        }
        cs.step(ms as f64 * 1e-3, 1e-3);
        let (me_zb, me_zw) = (x[0], x[2]);
        let r = cs.reals(&[z_b, z_w]);
        assert_eq!(inst.reals(&[z_b, z_w]), [me_zb, me_zw]);
        err = err.max((me_zb - r[0]).abs()).max((me_zw - r[1]).abs());
        peak = peak.max(r[0].abs()).max(r[1].abs());
    }
    eprintln!("[model exchange] car, default bump, RK4 h = 0.5 ms through ME vs exact CS: max |dz| = {err:.3e} (peak {peak:.4} m), {events} time events");
    assert_eq!(events, 2, "time events of the default bump run");
    assert!(peak > 0.04, "the bump did not excite the car: peak {peak}");
    assert!(err <= 1e-6 * peak, "ME (RK4, h = 0.5 ms) vs CS (exact): max |dz| = {err:e}, peak {peak}");
    inst.log.expect_ok(inst.terminate(), "fmi2Terminate");
}

/// The damper through ME (RK4, h = 10 us) against its exact CS step for constant inputs:
/// eq. (2) with v_rel, u held is integrated in closed form by the CS step. RK4 error with
/// rho*|v_rel| = 200 1/s and h = 1e-5 s: (2e-3)^4/120 ~ 1e-13 per unit; tolerance 1e-9.
#[test]
fn damper_rk4_matches_the_exact_step() {
    let d = "mr_damper";
    let set = |i: &Inst| i.set(&[vr(d, "v_rel"), vr(d, "u"), vr(d, "w_start")], &[0.2, 1.5, -0.4]);
    let cs = Inst::new(load(d), "cs-damper-exact");
    cs.init_with(0.0, None, set);
    let inst = me(d, "me-damper-rk4");
    init(&inst, 0.0, set);
    to_continuous(&inst);
    let mut x = inst.continuous_states(2);
    let h = 1e-5;
    for k in 0..2000 {
        x = rk4_step(&inst, k as f64 * h, &x, h);
    }
    cs.step(0.0, 0.02);
    let r = cs.reals(&[vr(d, "w"), vr(d, "E_dissipated")]);
    for i in 0..2 {
        assert!((x[i] - r[i]).abs() <= 1e-9 * r[i].abs().max(1.0), "state {i}: ME {} vs CS {}", x[i], r[i]);
    }
}
