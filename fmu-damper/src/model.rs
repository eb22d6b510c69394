//! The damper's state and its [`Model`] implementation: a thin layer over [`crate::dahl`].

use crate::dahl::{self, DahlParameters};
use crate::variables::{INFO, VARIABLES};
use fmi2_export::Model;
use model_description::{ModelInfo, Variable};
use serde::{Deserialize, Serialize};

/// Everything the damper FMU knows. Field values come from the variable table's start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MrDamper {
    pub params: DahlParameters,
    pub r_coil: f64,
    pub w_start: f64,
    // inputs
    pub v_rel: f64,
    pub u: f64,
    // continuous states
    pub w: f64,
    pub energy: f64,
}

impl MrDamper {
    pub fn force(&self) -> f64 {
        dahl::force(&self.params, self.v_rel, self.u, self.w)
    }
    pub fn coil_power(&self) -> f64 {
        self.u * self.u / self.r_coil
    }
}

impl Model for MrDamper {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }
    fn blank() -> Self {
        MrDamper {
            params: DahlParameters { k_d: 0.0, k_wa: 0.0, k_wb: 0.0, rho: 0.0 },
            r_coil: 1.0,
            w_start: 0.0,
            v_rel: 0.0,
            u: 0.0,
            w: 0.0,
            energy: 0.0,
        }
    }
    fn initialize(&mut self, _t: f64) {
        self.w = self.w_start;
        self.energy = 0.0;
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        let s = dahl::step_exact(&self.params, self.v_rel, self.u, self.w, h);
        if !(s.w.is_finite() && s.energy.is_finite()) {
            return Err(format!("non-finite result w = {}, energy = {} (v_rel = {}, u = {})", s.w, s.energy, self.v_rel, self.u));
        }
        self.w = s.w;
        self.energy += s.energy;
        Ok(())
    }

    /// `[w, E_dissipated]`.
    const NUMBER_OF_STATES: usize = 2;
    fn states(&self, x: &mut [f64]) {
        x[0] = self.w;
        x[1] = self.energy;
    }
    fn derivatives(&self, dx: &mut [f64]) {
        let d = dahl::derivatives(&self.params, self.v_rel, self.u, self.w);
        dx[..2].copy_from_slice(&d);
    }
}
