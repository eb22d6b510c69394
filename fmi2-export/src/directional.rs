//! `fmi2GetDirectionalDerivative` (FMI 2.0 section 2.1.9), written once for both interfaces:
//! `dvUnknown = J * dvKnown` with `J[i][k] = d unknown_i / d known_k` from
//! [`Model::partial_derivative`] (exact, not finite differences).
//!
//! What may be asked (checked for every element before anything is computed or written):
//! * **unknowns**: Real outputs, and state derivatives (rows with `derivative_of`, listed in
//!   `ModelStructure/Derivatives`), in both interfaces (the spec lists the state derivatives as
//!   unknowns of Co-Simulation's step mode too when `<Derivatives>` is present);
//! * **knowns**: Real inputs, in both interfaces; the continuous states (rows named by a
//!   `derivative_of`) in Model Exchange only. A Co-Simulation master has no
//!   `fmi2SetContinuousStates`: the states change only inside `fmi2DoStep`, so they are not
//!   knowns of its mode (the spec's knowns are the Real variables the environment changes in the
//!   current mode), and a state column asked through the Co-Simulation interface is an error.
//!   Parameters are not knowns here, also not in Initialization Mode (where the spec would allow
//!   the `initial = exact` variables of `InitialUnknowns/@dependencies`): a request for one is
//!   rejected with a message, never answered with a wrong number.
//!
//! Values are taken at the instance's current time, states and inputs, every other known held
//! fixed; at a kink of the model the partial is the one-sided derivative the model documents.
//! Errors (`fmi2Error`, logged naming the function, the variable and the value, nothing
//! written): NULL arrays with a nonzero length, an unknown value reference, a variable that is
//! not an unknown / known of the interface, a non-finite `dvKnown`, a non-finite partial or
//! result. Allowed states: [`crate::state::allowed::GET_DIRECTIONAL_DERIVATIVE`].

use crate::instance::{Fail, c_slice, c_slice_mut, guard, reject};
use crate::model::Model;
use crate::state::{Interface, allowed};
use crate::types::*;
use model_description::{BaseType, Causality, Variable};

/// Is row `index` of the table a continuous state (named by some row's `derivative_of`)?
pub fn is_state<M>(vars: &[Variable<M>], index: usize) -> bool {
    let name = vars[index].name;
    vars.iter().any(|v| v.derivative_of == Some(name))
}

/// The table row of `vr`, `Err` naming the argument, its position and the value.
fn row<M: Model>(vr: fmi2ValueReference, arg: &str, i: usize) -> Result<&'static Variable<M>, Fail> {
    let vars = M::variables();
    match vars.get(vr as usize) {
        Some(v) => Ok(v),
        None => reject(format!(
            "{arg}[{i}] = {vr} is not a value reference of `{}` (value references 0..={})",
            M::info().model_identifier,
            vars.len().saturating_sub(1)
        )),
    }
}

/// Checks that `vr` (position `i` of `vUnknown_ref`) may be an unknown.
fn check_unknown<M: Model>(vr: fmi2ValueReference, i: usize) -> Result<&'static Variable<M>, Fail> {
    let v = row::<M>(vr, "vUnknown_ref", i)?;
    let real = v.base_type() == BaseType::Real;
    if real && (v.causality == Causality::Output || v.derivative_of.is_some()) {
        return Ok(v);
    }
    let what = if real { format!("causality {:?}", v.causality) } else { format!("type {:?}", v.base_type()) };
    reject(format!(
        "vUnknown_ref[{i}] = {vr} is `{}` ({what}): an unknown must be a Real output or a state derivative",
        v.name
    ))
}

/// Checks that `vr` (position `i` of `vKnown_ref`) may be a known in `interface`.
fn check_known<M: Model>(vr: fmi2ValueReference, i: usize, interface: Interface) -> Result<&'static Variable<M>, Fail> {
    let v = row::<M>(vr, "vKnown_ref", i)?;
    let vars = M::variables();
    let real = v.base_type() == BaseType::Real;
    if real && v.causality == Causality::Input {
        return Ok(v);
    }
    let state = is_state(vars, vr as usize);
    match interface {
        Interface::ModelExchange if state => Ok(v),
        Interface::CoSimulation if state => reject(format!(
            "vKnown_ref[{i}] = {vr} is the continuous state `{}`: in Co-Simulation the knowns are the inputs \
             (states change only in fmi2DoStep); instantiate as Model Exchange for derivatives with respect to states",
            v.name
        )),
        _ => {
            let what = if real { format!("causality {:?}", v.causality) } else { format!("type {:?}", v.base_type()) };
            let allowed = match interface {
                Interface::CoSimulation => "a Real input",
                Interface::ModelExchange => "a Real input or a continuous state",
            };
            reject(format!("vKnown_ref[{i}] = {vr} is `{}` ({what}): a known must be {allowed} ({})", v.name, interface.name()))
        }
    }
}

/// `out = J * seed` for `model`, every argument checked first; `out` is written only when the
/// whole call succeeds.
pub fn directional<M: Model>(model: &M, interface: Interface, unknowns: &[fmi2ValueReference], knowns: &[fmi2ValueReference], seed: &[f64], out: &mut [f64]) -> Result<(), Fail> {
    let urows = unknowns.iter().enumerate().map(|(i, &r)| check_unknown::<M>(r, i)).collect::<Result<Vec<_>, _>>()?;
    let krows = knowns.iter().enumerate().map(|(i, &r)| check_known::<M>(r, i, interface)).collect::<Result<Vec<_>, _>>()?;
    for (k, (&x, v)) in seed.iter().zip(&krows).enumerate() {
        if !x.is_finite() {
            return reject(format!("dvKnown[{k}] = {x} (for `{}`, vr {}) is not finite", v.name, knowns[k]));
        }
    }
    let mut result = vec![0.0; unknowns.len()];
    for (i, (&ur, uv)) in unknowns.iter().zip(&urows).enumerate() {
        let mut sum = 0.0;
        for ((&kr, kv), &x) in knowns.iter().zip(&krows).zip(seed) {
            let d = model
                .partial_derivative(ur, kr)
                .map_err(|e| Fail::Reject(format!("partial derivative of `{}` (vr {ur}) with respect to `{}` (vr {kr}): {e}", uv.name, kv.name)))?;
            if !d.is_finite() {
                return reject(format!("partial derivative of `{}` (vr {ur}) with respect to `{}` (vr {kr}) = {d} is not finite at the current operating point", uv.name, kv.name));
            }
            sum += d * x;
        }
        if !sum.is_finite() {
            return reject(format!("dvUnknown[{i}] (`{}`, vr {ur}) = {sum} is not finite (dvKnown = {seed:?})", uv.name));
        }
        result[i] = sum;
    }
    out.copy_from_slice(&result);
    Ok(())
}

/// The adjoint product `out = J^T * seed` (FMI 3.0 `fmi3GetAdjointDerivative`): `seed` has
/// one element per unknown, `out` one per known, `out[k] = sum_i seed[i] J[i][k]`, from the same
/// partials and the same checks as [`directional`]; `out` is written only when the whole call
/// succeeds.
pub fn adjoint<M: Model>(model: &M, interface: Interface, unknowns: &[fmi2ValueReference], knowns: &[fmi2ValueReference], seed: &[f64], out: &mut [f64]) -> Result<(), Fail> {
    let urows = unknowns.iter().enumerate().map(|(i, &r)| check_unknown::<M>(r, i)).collect::<Result<Vec<_>, _>>()?;
    let krows = knowns.iter().enumerate().map(|(i, &r)| check_known::<M>(r, i, interface)).collect::<Result<Vec<_>, _>>()?;
    for (i, (&x, v)) in seed.iter().zip(&urows).enumerate() {
        if !x.is_finite() {
            return reject(format!("seed[{i}] = {x} (for `{}`, vr {}) is not finite", v.name, unknowns[i]));
        }
    }
    let mut result = vec![0.0; knowns.len()];
    for (k, (&kr, kv)) in knowns.iter().zip(&krows).enumerate() {
        let mut sum = 0.0;
        for ((&ur, uv), &x) in unknowns.iter().zip(&urows).zip(seed) {
            let d = model
                .partial_derivative(ur, kr)
                .map_err(|e| Fail::Reject(format!("partial derivative of `{}` (vr {ur}) with respect to `{}` (vr {kr}): {e}", uv.name, kv.name)))?;
            if !d.is_finite() {
                return reject(format!("partial derivative of `{}` (vr {ur}) with respect to `{}` (vr {kr}) = {d} is not finite at the current operating point", uv.name, kv.name));
            }
            sum += x * d;
        }
        if !sum.is_finite() {
            return reject(format!("sensitivity[{k}] (`{}`, vr {kr}) = {sum} is not finite (seed = {seed:?})", kv.name));
        }
        result[k] = sum;
    }
    out.copy_from_slice(&result);
    Ok(())
}

/// Whether `interface` of `M` declares directional (and so adjoint) derivatives.
pub fn provided<M: Model>(interface: Interface) -> bool {
    match interface {
        Interface::CoSimulation => M::info().co_simulation.provides_directional_derivative,
        Interface::ModelExchange => M::info().model_exchange.is_some_and(|me| me.provides_directional_derivative),
    }
}

/// `fmi2GetDirectionalDerivative`: `dvUnknown = J * dvKnown` (see the module documentation).
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    v_unknown: *const fmi2ValueReference,
    n_unknown: usize,
    v_known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    guard::<M>(c, "fmi2GetDirectionalDerivative", allowed::GET_DIRECTIONAL_DERIVATIVE, |inst| {
        let unknowns = c_slice(v_unknown, n_unknown, "vUnknown_ref")?;
        let knowns = c_slice(v_known, n_known, "vKnown_ref")?;
        let seed = c_slice(dv_known, n_known, "dvKnown")?;
        let out = c_slice_mut(dv_unknown, n_unknown, "dvUnknown")?;
        inst.log_call(|| format!("fmi2GetDirectionalDerivative(vUnknown_ref={unknowns:?}, vKnown_ref={knowns:?}, dvKnown={seed:?})"));
        let interface = inst.interface;
        let provided = match interface {
            Interface::CoSimulation => M::info().co_simulation.provides_directional_derivative,
            Interface::ModelExchange => M::info().model_exchange.is_some_and(|me| me.provides_directional_derivative),
        };
        if !provided && n_unknown > 0 && n_known > 0 {
            return reject(format!("directional derivatives are not provided (providesDirectionalDerivative = false in {})", interface.name()));
        }
        directional(&inst.model, interface, unknowns, knowns, seed, out)?;
        Ok(fmi2OK)
    })
}

#[cfg(test)]
mod tests {
    //! The argument checks and the product on a toy model: input `x`, state `s` (an output, as
    //! in both FMUs) with `der(s) = -k s + x`, output `y = k x^2 + s`, parameter `k`, Integer
    //! parameter `n`. The value references are found by name.
    use super::*;
    use model_description::{DefaultExperiment, ModelInfo, Range};
    use serde::{Deserialize, Serialize};

    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    struct Toy {
        x: f64,
        s: f64,
        k: f64,
    }

    static INFO: ModelInfo = ModelInfo {
        model_name: "toy",
        model_identifier: "toy",
        description: "",
        author: "",
        version: "0",
        copyright: "",
        license: "",
        log_categories: crate::logging::LOG_CATEGORIES,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, tolerance: 1e-6, step_size: 1e-3 },
        co_simulation: crate::CO_SIMULATION_CAPABILITIES,
        model_exchange: None,
        number_of_event_indicators: 0,
    };
    static VARS: &[Variable<Toy>] = &[
        Variable::parameter("k", "1", 2.0, Range::ANY, "parameter", |m| m.k, |m, v| m.k = v),
        Variable::input("x", "1", 0.0, "input", |m| m.x, |m, v| m.x = v),
        Variable::output("y", "1", &["x"], "output", |m| m.k * m.x * m.x + m.s),
        Variable::output("s", "1", &[], "state", |m| m.s),
        Variable::derivative("der(s)", "1", "s", &["x", "s"], "derivative", |m| -m.k * m.s + m.x),
        Variable::integer_parameter("n", 0, 0, 3, "integer", |_| 0, |_, _| {}),
    ];

    impl Model for Toy {
        fn info() -> &'static ModelInfo {
            &INFO
        }
        fn variables() -> &'static [Variable<Self>] {
            VARS
        }
        fn blank() -> Self {
            Toy::default()
        }
        fn initialize(&mut self, _t: f64) {}
        fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), String> {
            Ok(())
        }
        const NUMBER_OF_STATES: usize = 1;
        fn states(&self, x: &mut [f64]) {
            x[0] = self.s;
        }
        fn derivatives(&self, dx: &mut [f64]) {
            dx[0] = -self.k * self.s + self.x;
        }
        fn set_states(&mut self, x: &[f64]) {
            self.s = x[0];
        }
        fn partial_derivative(&self, unknown: u32, known: u32) -> Result<f64, String> {
            Ok(match (VARS[unknown as usize].name, VARS[known as usize].name) {
                ("y", "x") => 2.0 * self.k * self.x,
                ("y", "s") | ("s", "s") | ("der(s)", "x") => 1.0,
                ("s", "x") => 0.0,
                ("der(s)", "s") => -self.k,
                (u, k) => return Err(format!("no partial of {u} by {k}")),
            })
        }
    }

    fn vr(name: &str) -> u32 {
        VARS.iter().position(|v| v.name == name).unwrap() as u32
    }

    fn message(r: Result<(), Fail>) -> String {
        match r {
            Err(Fail::Reject(m)) => m,
            Err(Fail::Broken(m)) => panic!("broken, not rejected: {m}"),
            Ok(()) => panic!("accepted"),
        }
    }

    const SENTINEL: f64 = -12345.0;

    #[test]
    fn the_product_is_the_jacobian_times_the_seed() {
        let m = Toy { x: 1.5, s: 0.25, k: 2.0 };
        let (x, s, y, ds) = (vr("x"), vr("s"), vr("y"), vr("der(s)"));
        let mut out = [SENTINEL; 3];
        directional(&m, Interface::ModelExchange, &[y, ds, s], &[x, s], &[0.5, -2.0], &mut out).ok().unwrap();
        assert_eq!(out, [6.0 * 0.5 + 1.0 * -2.0, 1.0 * 0.5 + -2.0 * -2.0, -2.0]);
        // Co-Simulation: inputs only; outputs and derivatives alike as unknowns
        directional(&m, Interface::CoSimulation, &[y, ds, s], &[x], &[0.5], &mut out).ok().unwrap();
        assert_eq!(out, [3.0, 0.5, 0.0]);
        // a known listed twice adds up; no knowns: zero
        let mut one = [SENTINEL];
        directional(&m, Interface::CoSimulation, &[y], &[x, x], &[1.0, 2.0], &mut one).ok().unwrap();
        assert_eq!(one, [18.0]);
        directional(&m, Interface::CoSimulation, &[y], &[], &[], &mut one).ok().unwrap();
        assert_eq!(one, [0.0]);
        directional::<Toy>(&m, Interface::CoSimulation, &[], &[x], &[1.0], &mut []).ok().unwrap();
    }

    #[test]
    fn bad_arguments_are_rejected_naming_the_variable_and_the_value_and_nothing_is_written() {
        let m = Toy { x: 1.5, s: 0.25, k: 2.0 };
        let (x, s, y, ds, k, n) = (vr("x"), vr("s"), vr("y"), vr("der(s)"), vr("k"), vr("n"));
        let cs = Interface::CoSimulation;
        let me = Interface::ModelExchange;
        let mut out = [SENTINEL; 2];
        let mut call = |i: Interface, u: &[u32], kn: &[u32], seed: &[f64]| {
            let r = directional(&m, i, u, kn, seed, &mut out[..u.len()]);
            assert!(out.iter().all(|&v| v == SENTINEL), "written on error: {out:?}");
            message(r)
        };
        let msg = call(cs, &[y, 17], &[x], &[1.0]);
        assert!(msg.contains("vUnknown_ref[1] = 17") && msg.contains("not a value reference of `toy`") && msg.contains("0..=5"), "{msg}");
        let msg = call(cs, &[y], &[x, 99], &[1.0, 1.0]);
        assert!(msg.contains("vKnown_ref[1] = 99"), "{msg}");
        let msg = call(me, &[x], &[x], &[1.0]);
        assert!(msg.contains("vUnknown_ref[0]") && msg.contains("`x`") && msg.contains("Input") && msg.contains("Real output or a state derivative"), "{msg}");
        let msg = call(me, &[n], &[x], &[1.0]);
        assert!(msg.contains("`n`") && msg.contains("Integer"), "{msg}");
        let msg = call(me, &[y], &[k], &[1.0]);
        assert!(msg.contains("vKnown_ref[0]") && msg.contains("`k`") && msg.contains("Parameter") && msg.contains("a Real input or a continuous state"), "{msg}");
        let msg = call(me, &[y], &[y], &[1.0]);
        assert!(msg.contains("`y`") && msg.contains("Output"), "{msg}");
        let msg = call(me, &[y], &[ds], &[1.0]);
        assert!(msg.contains("`der(s)`") && msg.contains("Local"), "{msg}");
        let msg = call(cs, &[y], &[s], &[1.0]);
        assert!(msg.contains("continuous state `s`") && msg.contains("Co-Simulation"), "{msg}");
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let msg = call(me, &[y], &[s, x], &[1.0, bad]);
            assert!(msg.contains(&format!("dvKnown[1] = {bad}")) && msg.contains("`x`") && msg.contains("not finite"), "{msg}");
        }
        // non-finite partial (2 k x overflows) and non-finite product
        let big = Toy { x: 10.0, s: 0.0, k: 1e308 };
        let mut o = [SENTINEL];
        let msg = message(directional(&big, cs, &[y], &[x], &[1.0], &mut o));
        assert!(msg.contains("partial derivative of `y`") && msg.contains("`x`") && msg.contains("inf"), "{msg}");
        assert_eq!(o, [SENTINEL]);
        let large = Toy { x: 1e150, s: 0.0, k: 1e150 };
        let msg = message(directional(&large, cs, &[y], &[x], &[1e300], &mut o));
        assert!(msg.contains("dvUnknown[0]") && msg.contains("`y`") && msg.contains("not finite"), "{msg}");
        assert_eq!(o, [SENTINEL]);
    }

    #[test]
    fn states_are_the_rows_named_by_a_derivative() {
        assert!(is_state(VARS, vr("s") as usize));
        for name in ["k", "x", "y", "der(s)", "n"] {
            assert!(!is_state(VARS, vr(name) as usize), "{name}");
        }
    }
}
