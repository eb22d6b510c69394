//! The quarter car's state and its [`Model`] implementation: a thin layer over
//! [`crate::suspension`] and [`crate::road`].

use crate::road::{Road, RoadKind};
use crate::suspension::{self, CarParameters, Propagator};
use crate::variables::{INFO, VARIABLES};
use fmi2_export::Model;
use model_description::{ModelInfo, Variable};
use serde::{Deserialize, Serialize};

/// Everything the quarter-car FMU knows. Field values come from the variable table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QuarterCar {
    pub params: CarParameters,
    pub road: Road,
    // inputs
    pub f_d: f64,
    pub z_r_external: f64,
    /// Continuous states `[z_b, v_b, z_w, v_w]`.
    pub x: [f64; 4],
    pub time: f64,
    pub propagator: Propagator,
}

impl QuarterCar {
    pub fn road_height(&self) -> f64 {
        self.road.z_r(self.time, self.z_r_external)
    }
    pub fn body_acceleration(&self) -> f64 {
        suspension::body_acceleration(&self.params, &self.x, self.f_d)
    }
    pub fn tyre_force(&self) -> f64 {
        self.params.k_t * (self.road_height() - self.x[2])
    }
}

impl Model for QuarterCar {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }
    fn blank() -> Self {
        QuarterCar {
            params: CarParameters { m_b: 1.0, m_w: 1.0, k: 1.0, k_t: 1.0, c_s: 0.0 },
            road: Road { kind: RoadKind::External, height: 0.0, start: 0.0, width: 1.0, frequency: 1.0 },
            f_d: 0.0,
            z_r_external: 0.0,
            x: [0.0; 4],
            time: 0.0,
            propagator: Propagator::default(),
        }
    }
    fn initialize(&mut self, t: f64) {
        self.x = [0.0; 4];
        self.time = t;
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let x = self.propagator.advance(&self.params, self.x, self.f_d, &self.road, self.z_r_external, t, h);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(format!("non-finite state {x:?} (F_d = {}, z_r = {})", self.f_d, self.z_r_external));
        }
        self.x = x;
        self.time = t + h;
        Ok(())
    }

    /// `[z_b, v_b, z_w, v_w]`.
    const NUMBER_OF_STATES: usize = 4;
    fn states(&self, x: &mut [f64]) {
        x[..4].copy_from_slice(&self.x);
    }
    fn derivatives(&self, dx: &mut [f64]) {
        let d = suspension::derivatives(&self.params, &self.x, self.f_d, self.road_height());
        dx[..4].copy_from_slice(&d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_export::instance::model_with_start_values;

    #[test]
    fn the_table_is_valid_and_its_starts_are_the_papers_car() {
        model_description::check_table(&INFO, VARIABLES).expect("table");
        let m = model_with_start_values::<QuarterCar>();
        assert_eq!(m.params, CarParameters::PAPER);
        assert_eq!(m.road.kind, RoadKind::SquareBump);
        assert_eq!(m.road.height, 0.05);
    }

    /// The Model-Exchange view (derivatives) is consistent with the Co-Simulation step
    /// (first order, tolerance 1e-5 relative to the largest derivative).
    #[test]
    fn derivatives_agree_with_a_small_step() {
        let mut m = model_with_start_values::<QuarterCar>();
        m.initialize(0.0);
        m.x = [0.01, -0.2, 0.003, 0.5];
        m.f_d = 120.0;
        m.road.kind = RoadKind::External;
        m.z_r_external = 0.02;
        let (mut x0, mut dx, mut x1) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        m.states(&mut x0);
        m.derivatives(&mut dx);
        let h = 1e-7;
        m.do_step(0.0, h).unwrap();
        m.states(&mut x1);
        let scale = dx.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        for i in 0..4 {
            let fd = (x1[i] - x0[i]) / h;
            assert!((fd - dx[i]).abs() <= 1e-5 * scale, "state {i}: {fd} vs {}", dx[i]);
        }
    }
}
