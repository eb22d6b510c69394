//! The controller's one declarative variable table: value references (= row index), get/set,
//! start values, ranges, units and `modelDescription.xml` all come from here.
//!
//! Defaults: continuous skyhook with the inverse of eq. (1); `u_max` = 2 V (the top of the
//! paper's voltage range); the damper constants are `mr_damper`'s defaults (`k_d` 500 N.s/m,
//! `k_wa` 80 N, `k_wb` 80 N/V); `c_sky` 2500 N.s/m (0.6 of the quarter car's body critical
//! damping 2*sqrt(k*m_b) = 4135 N.s/m), `c_ground` 1500 N.s/m (0.4 of the wheel's
//! 2*sqrt((k + k_t)*m_w) = 3668 N.s/m), `alpha` 0.5. Sources: `docs/semi-active.md`.

use crate::laws::{ForceMap, Law, Parameters};
use crate::model::Controller;
use model_description::{CoSimulationCapabilities, DefaultExperiment, ModelInfo, Range, Variable, initially};

pub static INFO: ModelInfo = ModelInfo {
    // algebraic in its inputs: nothing to interpolate and no output derivatives (the laws
    // switch); exact directional derivatives
    co_simulation: CoSimulationCapabilities { provides_directional_derivative: true, ..fmi2_export::CO_SIMULATION_CAPABILITIES_ZOH },
    ..fmi2_export::model_info::<Controller>(
        "Semi-active suspension controller (skyhook, groundhook, hybrid) for the MR damper",
        "semi_active_controller",
        "Coil voltage u of an MR damper from the body velocity v_b, the wheel velocity v_w, the \
        piston velocity v_rel = v_b - v_w and the damper's hysteresis variable w. Laws: 0 constant, \
        1 on-off skyhook, 2 skyhook, 3 groundhook, 4 hybrid; a force is requested only when it \
        opposes the stroke (F_desired*v_rel > 0, F > 0 resists extension), turned into a voltage by \
        the inverse of the Dahl model's eq. (1) and saturated to [0, u_max].",
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, tolerance: 1e-6, step_size: 1e-3 },
    )
};

pub const DEFAULT: Parameters = Parameters {
    law: Law::Skyhook,
    force_map: ForceMap::InverseDahl,
    u_const: 0.0,
    u_max: 2.0,
    c_sky: 2500.0,
    c_ground: 1500.0,
    alpha: 0.5,
    k_d: 500.0,
    k_wa: 80.0,
    k_wb: 80.0,
};

/// Rows are only ever appended, so value references stay stable across versions.
pub static VARIABLES: &[Variable<Controller>] = &[
    Variable::input("v_b", "m/s", 0.0, "Body velocity, up positive (the plant's v_b)", |m| m.inputs.v_b, |m, x| m.inputs.v_b = x),
    Variable::input("v_w", "m/s", 0.0, "Wheel velocity, up positive (the plant's v_w)", |m| m.inputs.v_w, |m, x| m.inputs.v_w = x),
    Variable::input("v_rel", "m/s", 0.0, "Piston velocity v_b - v_w, extension positive (the plant's v_rel)", |m| m.inputs.v_rel, |m, x| m.inputs.v_rel = x),
    Variable::input("w", "1", 0.0, "The MR damper's hysteresis variable w (its output; used by force_map = 0)", |m| m.inputs.w, |m, x| m.inputs.w = x),
    initially(Variable::output("u", "V", INPUTS, "Coil voltage for the damper's u, saturated to [0, u_max]", |m| m.command().u), EVERYTHING),
    initially(Variable::output("F_desired", "N", &["v_b", "v_w", "v_rel"], "Requested damper force after the passivity rule (F_desired*v_rel >= 0), positive resists extension", |m| m.command().force), EVERYTHING),
    Variable::integer_parameter(
        "law",
        DEFAULT.law as i32,
        0,
        4,
        "Control law: 0 = constant u_const, 1 = on-off skyhook, 2 = skyhook, 3 = groundhook, 4 = hybrid skyhook-groundhook",
        |m| m.params.law as i32,
        |m, i| m.params.law = Law::from_code(i).unwrap_or(Law::Constant),
    ),
    Variable::integer_parameter(
        "force_map",
        DEFAULT.force_map as i32,
        0,
        1,
        "Force to voltage: 0 = inverse of eq. (1) with the damper's w, 1 = inverse of eq. (1) with w = sign(v_rel)",
        |m| m.params.force_map as i32,
        |m, i| m.params.force_map = ForceMap::from_code(i).unwrap_or(ForceMap::InverseDahl),
    ),
    Variable::parameter("u_const", "V", DEFAULT.u_const, Range::NON_NEGATIVE, "Voltage of the constant law (0 <= u_const <= u_max)", |m| m.params.u_const, |m, x| m.params.u_const = x),
    Variable::parameter("u_max", "V", DEFAULT.u_max, Range::POSITIVE, "Saturation voltage of the coil (> 0)", |m| m.params.u_max, |m, x| m.params.u_max = x),
    Variable::parameter("c_sky", "N.s/m", DEFAULT.c_sky, Range::NON_NEGATIVE, "Skyhook gain (>= 0)", |m| m.params.c_sky, |m, x| m.params.c_sky = x),
    Variable::parameter("c_ground", "N.s/m", DEFAULT.c_ground, Range::NON_NEGATIVE, "Groundhook gain (>= 0)", |m| m.params.c_ground, |m, x| m.params.c_ground = x),
    Variable::parameter("alpha", "1", DEFAULT.alpha, Range::closed(0.0, 1.0), "Hybrid law: weight of the skyhook term (1 - alpha: groundhook)", |m| m.params.alpha, |m, x| m.params.alpha = x),
    Variable::parameter("k_d", "N.s/m", DEFAULT.k_d, Range::NON_NEGATIVE, "The damper's viscous coefficient in eq. (1) (mr_damper's k_d)", |m| m.params.k_d, |m, x| m.params.k_d = x),
    Variable::parameter("k_wa", "N", DEFAULT.k_wa, Range::NON_NEGATIVE, "The damper's hysteresis force at 0 V in eq. (1) (mr_damper's k_wa)", |m| m.params.k_wa, |m, x| m.params.k_wa = x),
    Variable::parameter("k_wb", "N/V", DEFAULT.k_wb, Range::POSITIVE, "The damper's hysteresis force per volt in eq. (1) (mr_damper's k_wb, > 0)", |m| m.params.k_wb, |m, x| m.params.k_wb = x),
];

const INPUTS: &[&str] = &["v_b", "v_w", "v_rel", "w"];
/// What the outputs depend on at the start time: the inputs and every parameter.
const EVERYTHING: &[&str] = &["v_b", "v_w", "v_rel", "w", "law", "force_map", "u_const", "u_max", "c_sky", "c_ground", "alpha", "k_d", "k_wa", "k_wb"];
