//! The controller's state and its [`Model`] implementation: a thin layer over
//! [`crate::laws`].

use crate::laws::{self, Command, Inputs, Parameters};
use crate::variables::{INFO, VARIABLES};
use fmi2_export::Model;
use model_description::{ModelInfo, Variable};
use serde::{Deserialize, Serialize};

/// Everything the controller FMU knows. Field values come from the variable table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    pub params: Parameters,
    pub inputs: Inputs,
}

impl Controller {
    pub fn command(&self) -> Command {
        laws::command(&self.params, &self.inputs)
    }
}

impl Model for Controller {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }
    fn blank() -> Self {
        Controller {
            params: Parameters {
                law: laws::Law::Constant,
                force_map: laws::ForceMap::InverseDahl,
                u_const: 0.0,
                u_max: 1.0,
                c_sky: 0.0,
                c_ground: 0.0,
                alpha: 0.0,
                k_d: 0.0,
                k_wa: 0.0,
                k_wb: 1.0,
            },
            inputs: Inputs::default(),
        }
    }
    /// `u_const <= u_max` (each is range-checked alone when set).
    fn validate(&self) -> Result<(), String> {
        let p = &self.params;
        if !(p.u_const <= p.u_max) {
            return Err(format!("u_const = {} must not exceed u_max = {} (the constant law's voltage lies in [0, u_max])", p.u_const, p.u_max));
        }
        Ok(())
    }
    fn initialize(&mut self, _t: f64) {}
    /// Algebraic: nothing to integrate. The step checks that the command at the held inputs is
    /// finite (a request overflowing `f64` is an error, not a voltage).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let c = self.command();
        if !(c.force.is_finite() && c.u.is_finite()) {
            let x = &self.inputs;
            return Err(format!(
                "non-finite command over the step [{t}, {}] (F_desired = {}, u = {}; v_b = {}, v_w = {}, v_rel = {}, w = {})",
                t + h, c.force, c.u, x.v_b, x.v_w, x.v_rel, x.w
            ));
        }
        Ok(())
    }

    /// Exact partials of [`crate::jacobian`]: unknowns `F_desired`, `u`; knowns the four
    /// inputs.
    fn partial_derivative(&self, unknown: u32, known: u32) -> Result<f64, String> {
        use crate::jacobian::Known;
        let name = |vr: u32| VARIABLES.get(vr as usize).map(|v| v.name);
        let col = match name(known) {
            Some("v_b") => Known::VB,
            Some("v_w") => Known::VW,
            Some("v_rel") => Known::VRel,
            Some("w") => Known::W,
            _ => return Err(format!("value reference {known} is not an input of semi_active_controller")),
        };
        let j = crate::jacobian::jacobian(&self.params, &self.inputs);
        let row = match name(unknown) {
            Some("F_desired") => j.force,
            Some("u") => j.u,
            _ => return Err(format!("value reference {unknown} is not an output of semi_active_controller")),
        };
        Ok(row[col as usize])
    }

    /// No continuous state (Model Exchange with 0 states, no events).
    const NUMBER_OF_STATES: usize = 0;
    fn states(&self, _x: &mut [f64]) {}
    fn derivatives(&self, _dx: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::Law;
    use fmi2_export::instance::model_with_start_values;

    #[test]
    fn the_table_is_valid_and_its_starts_are_the_defaults() {
        model_description::check_table(&INFO, VARIABLES).expect("table");
        fmi2_export::check_model_exchange_view::<Controller>().expect("ME view");
        let m = model_with_start_values::<Controller>();
        assert_eq!(m.params, crate::variables::DEFAULT);
        assert_eq!(m.params.law, Law::Skyhook);
    }

    #[test]
    fn declared_capabilities_match_the_implementation() {
        fmi2_export::structure_check::check_declared_capabilities::<Controller>().unwrap();
        assert!(INFO.co_simulation.provides_directional_derivative);
    }

    /// The ModelStructure the table declares holds numerically for every law.
    #[test]
    fn declared_model_structure_holds() {
        for law in Law::ALL {
            let mut m = model_with_start_values::<Controller>();
            m.params.law = law;
            m.inputs = Inputs { v_b: 0.2, v_w: -0.1, v_rel: 0.3, w: 0.8 };
            fmi2_export::structure_check::check_model_structure(&m).unwrap_or_else(|e| panic!("{law:?}: {e}"));
        }
    }

    #[test]
    fn a_non_finite_command_is_an_error_not_a_panic() {
        let mut m = model_with_start_values::<Controller>();
        m.inputs = Inputs { v_b: 1e306, v_w: 0.0, v_rel: 1.0, w: 1.0 };
        let err = m.do_step(0.0, 1e-3).unwrap_err();
        assert!(err.contains("F_desired = inf") && err.contains("v_b = "), "{err}");
    }

    #[test]
    fn u_const_above_u_max_is_rejected() {
        let mut m = model_with_start_values::<Controller>();
        m.params.u_const = 3.0;
        assert!(m.validate().unwrap_err().contains("u_const = 3"));
    }
}
