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
    /// First time derivatives of the inputs for the next step (`fmi2SetRealInputDerivatives`),
    /// 0 unless a master set them; consumed (reset to 0) by the step.
    pub f_d_der: f64,
    pub z_r_der: f64,
    /// Continuous states `[z_b, v_b, z_w, v_w]`.
    pub x: [f64; 4],
    pub time: f64,
    /// Model Exchange: the bump/step road level fixed at the latest event
    /// ([`Model::update_discrete_states`]) and held in Continuous-Time Mode until the next one,
    /// so a step that ends exactly on an edge integrates with the level before it. `None`
    /// (Co-Simulation, and before the first event): the profile at [`QuarterCar::time`].
    pub road_level: Option<f64>,
    pub propagator: Propagator,
}

impl QuarterCar {
    pub fn road_height(&self) -> f64 {
        match (self.road.kind, self.road_level) {
            (RoadKind::SquareBump | RoadKind::Step, Some(level)) => level,
            _ => self.road.z_r(self.time, self.z_r_external),
        }
    }
    /// The next time the road jumps (bump and step edges) strictly after `t`; the sine's
    /// start is no event (the road is continuous there) and the external road belongs to the
    /// master.
    pub fn next_road_jump(&self, t: f64) -> Option<f64> {
        match self.road.kind {
            RoadKind::SquareBump | RoadKind::Step => self.road.next_discontinuity(t),
            RoadKind::External | RoadKind::Sine => None,
        }
    }
    pub fn body_acceleration(&self) -> f64 {
        suspension::body_acceleration(&self.params, &self.x, self.f_d)
    }
    pub fn tyre_force(&self) -> f64 {
        self.params.k_t * (self.road_height() - self.x[2])
    }
    /// Right time derivative of the road height at the current time: the external input's
    /// derivative, 0 on the flat pieces of bump and step (an edge is a jump, not a slope), the
    /// sine's slope.
    pub fn road_rate(&self) -> f64 {
        if self.road.kind == RoadKind::External {
            return self.z_r_der;
        }
        self.road.segment(self.time, self.z_r_external).rate(0.0)
    }
    /// `[v_b, a_b, v_w, a_w]` at the current time and inputs.
    pub fn state_rates(&self) -> [f64; 4] {
        suspension::derivatives(&self.params, &self.x, self.f_d, self.road_height())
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
            f_d_der: 0.0,
            z_r_der: 0.0,
            x: [0.0; 4],
            time: 0.0,
            road_level: None,
            propagator: Propagator::default(),
        }
    }
    fn initialize(&mut self, t: f64) {
        self.x = [0.0; 4];
        self.time = t;
        self.road_level = None;
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let ramp = self.f_d_der != 0.0 || self.z_r_der != 0.0;
        let x = if ramp {
            self.propagator.advance_ramp(&self.params, self.x, (self.f_d, self.f_d_der), &self.road, (self.z_r_external, self.z_r_der), t, h)
        } else {
            self.propagator.advance(&self.params, self.x, self.f_d, &self.road, self.z_r_external, t, h)
        };
        if x.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "non-finite state {x:?} (F_d = {}, z_r = {}, dF_d/dt = {}, dz_r/dt = {})",
                self.f_d, self.z_r_external, self.f_d_der, self.z_r_der
            ));
        }
        self.x = x;
        self.time = t + h;
        if ramp {
            // the inputs end the step at their extrapolated values; the derivatives are used up
            self.f_d += self.f_d_der * h;
            self.z_r_external += self.z_r_der * h;
            self.f_d_der = 0.0;
            self.z_r_der = 0.0;
        }
        Ok(())
    }

    /// `F_d` and `z_r` are integrated exactly for linear inputs ([`Propagator::advance_ramp`]).
    const MAX_INPUT_DERIVATIVE_ORDER: i32 = 1;
    fn set_input_derivative(&mut self, vr: u32, _order: i32, value: f64) -> Result<(), String> {
        match VARIABLES.get(vr as usize).map(|v| v.name) {
            Some("F_d") => self.f_d_der = value,
            Some("z_r") => self.z_r_der = value,
            _ => return Err(format!("value reference {vr} is not an input of quarter_car")),
        }
        Ok(())
    }
    /// Exact first derivatives from eq. (3): `z' = v`, `v_b' = a_b`, `v_w' = a_w`,
    /// `x_rel' = v_rel`, `v_rel' = a_b - a_w`, `a_b' = -(k v_rel + c_s (a_b - a_w) + F_d')/m_b`,
    /// `z_r_used'` = [`QuarterCar::road_rate`], `F_tyre' = k_t (z_r_used' - v_w)`.
    fn output_derivative(&self, vr: u32, _order: i32) -> Result<f64, String> {
        let [v_b, a_b, v_w, a_w] = self.state_rates();
        let p = &self.params;
        Ok(match VARIABLES.get(vr as usize).map(|v| v.name) {
            Some("z_b") => v_b,
            Some("z_w") => v_w,
            Some("v_b") => a_b,
            Some("v_w") => a_w,
            Some("x_rel") => v_b - v_w,
            Some("v_rel") => a_b - a_w,
            Some("a_b") => -(p.k * (v_b - v_w) + p.c_s * (a_b - a_w) + self.f_d_der) / p.m_b,
            Some("z_r_used") => self.road_rate(),
            Some("F_tyre") => p.k_t * (self.road_rate() - v_w),
            _ => return Err(format!("value reference {vr} is not an output of quarter_car")),
        })
    }

    /// Exact (constant) partials of [`crate::jacobian`]: unknowns `der(z_b)`, `der(v_b)`,
    /// `der(z_w)`, `der(v_w)` and every output; knowns the states `z_b, v_b, z_w, v_w` and the
    /// inputs `F_d`, `z_r` (whose column is zero unless `road = 0`, external).
    fn partial_derivative(&self, unknown: u32, known: u32) -> Result<f64, String> {
        use crate::jacobian::Known;
        let name = |vr: u32| VARIABLES.get(vr as usize).map(|v| v.name);
        let col = match name(known) {
            Some("z_b") => Known::ZB,
            Some("v_b") => Known::VB,
            Some("z_w") => Known::ZW,
            Some("v_w") => Known::VW,
            Some("F_d") => Known::FD,
            Some("z_r") => Known::ZR,
            _ => return Err(format!("value reference {known} is not a state or an input of quarter_car")),
        };
        let j = crate::jacobian::jacobian(&self.params, self.road.kind);
        let row = match name(unknown) {
            Some("der(z_b)") => j.rates[0],
            Some("der(v_b)") => j.rates[1],
            Some("der(z_w)") => j.rates[2],
            Some("der(v_w)") => j.rates[3],
            Some("z_b") => j.states[0],
            Some("v_b") => j.states[1],
            Some("z_w") => j.states[2],
            Some("v_w") => j.states[3],
            Some("x_rel") => j.x_rel,
            Some("v_rel") => j.v_rel,
            Some("a_b") => j.a_b,
            Some("z_r_used") => j.z_r_used,
            Some("F_tyre") => j.f_tyre,
            _ => return Err(format!("value reference {unknown} is not an output or a state derivative of quarter_car")),
        };
        Ok(row[col as usize])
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
    fn set_states(&mut self, x: &[f64]) {
        self.x.copy_from_slice(&x[..4]);
    }
    fn set_time(&mut self, t: f64) {
        self.time = t;
    }
    /// At an event at `t` the bump/step level becomes the profile's value at `t` (right-
    /// continuous: on an edge, the level after it); the next time event is the next edge.
    fn update_discrete_states(&mut self, t: f64) -> Option<f64> {
        self.time = t;
        self.road_level = match self.road.kind {
            RoadKind::SquareBump | RoadKind::Step => Some(self.road.z_r(t, self.z_r_external)),
            RoadKind::External | RoadKind::Sine => None,
        };
        self.next_road_jump(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_export::instance::model_with_start_values;
    use fmi2_export::structure_check::value_reference;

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

    fn vr(name: &str) -> u32 {
        value_reference::<QuarterCar>(name)
    }

    /// The capability flags rendered into modelDescription.xml say what the model implements.
    #[test]
    fn declared_capabilities_match_the_implementation() {
        let cs = INFO.co_simulation;
        assert!(cs.can_interpolate_inputs && QuarterCar::MAX_INPUT_DERIVATIVE_ORDER == 1);
        assert_eq!(cs.max_output_derivative_order, 1);
        fmi2_export::structure_check::check_declared_capabilities::<QuarterCar>().unwrap();
    }

    /// A step with input derivatives is the propagator's ramped step (bitwise), ends with the
    /// inputs at their extrapolated values and the derivatives consumed.
    #[test]
    fn input_derivatives_apply_to_one_step() {
        let mut m = model_with_start_values::<QuarterCar>();
        m.road.kind = RoadKind::External;
        m.initialize(0.0);
        m.x = [0.01, -0.2, 0.003, 0.5];
        m.f_d = 120.0;
        m.z_r_external = 0.02;
        m.set_input_derivative(vr("F_d"), 1, -3000.0).unwrap();
        m.set_input_derivative(vr("z_r"), 1, 0.4).unwrap();
        let h = 2e-3;
        let expected = Propagator::new().advance_ramp(&m.params, m.x, (120.0, -3000.0), &m.road, (0.02, 0.4), 0.0, h);
        m.do_step(0.0, h).unwrap();
        assert_eq!(m.x, expected);
        assert_eq!((m.f_d, m.z_r_external, m.f_d_der, m.z_r_der), (120.0 - 3000.0 * h, 0.02 + 0.4 * h, 0.0, 0.0));
    }

    /// Output derivatives against the second-order forward difference
    /// `(-3 y(0) + 4 y(d) - y(2d)) / (2 d)`, `d = 1e-7 s`, of ramped steps (same input
    /// derivatives), on the external road (z_r ramping), the sine road and the bump (away from
    /// its edges). Tolerance 1e-6 * max(1, |y'|).
    #[test]
    fn output_derivatives_match_finite_differences() {
        for kind in [RoadKind::External, RoadKind::Sine, RoadKind::SquareBump] {
            let mut m = model_with_start_values::<QuarterCar>();
            m.road.kind = kind;
            m.road.start = 0.1;
            m.initialize(0.3);
            m.x = [0.01, -0.2, 0.003, 0.5];
            m.f_d = 120.0;
            m.z_r_external = 0.02;
            m.f_d_der = -3000.0;
            m.z_r_der = 0.4;
            for o in fmi2_export::structure_check::output_derivative_differences(&m, 0.3, 1e-7) {
                let (fd, exact) = (o.difference, o.exact);
                assert!((fd - exact).abs() <= 1e-6 * exact.abs().max(1.0), "{kind:?} {}: fd {fd} vs exact {exact}", o.name);
            }
        }
    }

    /// The ModelStructure the table declares holds numerically, on every road kind
    /// (`fmi2_export::structure_check`).
    #[test]
    fn declared_model_structure_holds() {
        for kind in [RoadKind::External, RoadKind::SquareBump, RoadKind::Step, RoadKind::Sine] {
            let mut m = model_with_start_values::<QuarterCar>();
            m.road.kind = kind;
            m.initialize(0.0);
            m.set_time(0.7);
            m.set_states(&[0.01, -0.2, 0.003, 0.5]);
            m.f_d = 120.0;
            m.z_r_external = 0.02;
            fmi2_export::structure_check::check_model_structure(&m).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        }
        fmi2_export::check_model_exchange_view::<QuarterCar>().unwrap();
    }

    /// Model Exchange time events of the bump: the level is held between events (even at the
    /// edge itself), updated at the event, the next edge reported; the sine road has none.
    #[test]
    fn time_events_hold_the_road_level_between_events() {
        let mut m = model_with_start_values::<QuarterCar>();
        m.initialize(0.0);
        let (start, end, h) = (m.road.start, m.road.start + m.road.width, m.road.height);
        assert_eq!(m.update_discrete_states(0.0), Some(start));
        m.set_time(start);
        assert_eq!(m.road_height(), 0.0, "at the edge before the event: the level before it");
        assert_eq!(m.update_discrete_states(start), Some(end));
        assert_eq!(m.road_height(), h);
        m.set_time(end);
        assert_eq!(m.road_height(), h);
        assert_eq!(m.update_discrete_states(end), None);
        assert_eq!(m.road_height(), 0.0);
        m.road.kind = RoadKind::Sine;
        m.initialize(0.0);
        assert_eq!(m.update_discrete_states(0.0), None);
        m.set_time(start + 0.1);
        assert_eq!(m.road_height(), m.road.z_r(start + 0.1, 0.0), "the sine is evaluated, not held");
        m.road.kind = RoadKind::Step;
        m.initialize(0.0);
        assert_eq!(m.update_discrete_states(0.0), Some(start));
        assert_eq!(m.update_discrete_states(start), None);
    }

    /// Road rate on the bump: 0 on the flat pieces and on the edge itself (right derivative;
    /// the edge is a jump); the sine's slope at its start is amplitude * omega.
    #[test]
    fn road_rate_is_the_right_derivative() {
        let mut m = model_with_start_values::<QuarterCar>();
        m.road.kind = RoadKind::SquareBump;
        for t in [0.0, m.road.start, m.road.start + 0.1, m.road.start + m.road.width] {
            m.time = t;
            assert_eq!(m.road_rate(), 0.0);
        }
        m.road.kind = RoadKind::Sine;
        m.time = m.road.start;
        let slope = m.road.height * std::f64::consts::TAU * m.road.frequency;
        assert!((m.road_rate() - slope).abs() <= 1e-15 * slope);
        m.time = m.road.start - 1e-3;
        assert_eq!(m.road_rate(), 0.0);
    }
}
