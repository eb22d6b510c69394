//! The road's state and its [`Model`] implementation: a thin layer over [`crate::profile`] and
//! [`crate::iso8608`].

use crate::iso8608::{Harmonics, Spectrum};
use crate::profile::{Kind, Profile, Sample};
use crate::variables::{INFO, VARIABLES};
use fmi2_export::Model;
use model_description::{ModelInfo, Variable};
use serde::{Deserialize, Serialize};

/// Everything the road FMU knows. Field values come from the variable table's start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Road {
    pub profile: Profile,
    pub spectrum: Spectrum,
    /// Seed of the random phases (the FMU's Integer `seed`, `>= 0`).
    pub seed: i32,
    /// The random profile's harmonics: a pure function of `spectrum` and `seed`, so not part
    /// of the FMU state's bytes (they would be 48 KiB for 2048 harmonics); regenerated when
    /// missing or stale ([`Road::harmonics`]).
    #[serde(skip)]
    pub cache: HarmonicsCache,
    /// Current time (set by the step, `fmi2SetTime` and initialization).
    pub time: f64,
    /// `z_r` and its derivatives at [`Road::time`] (recomputed whenever the time changes: the
    /// getters only read it).
    pub sample: Sample,
    /// Model Exchange: the level of a square bump or step, updated only at its edges (time
    /// events), so an integrator step ending on an edge sees the level before it. `None`
    /// (Co-Simulation, and before the first event): the profile at [`Road::time`].
    pub level: Option<f64>,
}

/// The harmonics and the `(spectrum, seed)` they were generated for. Equality ignores the
/// cache (two roads with the same parameters are equal whether or not it is filled).
#[derive(Clone, Debug, Default)]
pub struct HarmonicsCache {
    pub harmonics: Harmonics,
    pub key: Option<(Spectrum, i32)>,
}

impl PartialEq for HarmonicsCache {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl Road {
    /// The harmonics of the current `spectrum` and `seed`, generated on first use.
    pub fn harmonics(&mut self) -> &Harmonics {
        let key = (self.spectrum, self.seed);
        if self.cache.key != Some(key) {
            self.cache.harmonics = self.spectrum.harmonics(self.seed.max(0) as u64);
            self.cache.key = Some(key);
        }
        &self.cache.harmonics
    }
    /// The profile at `t`.
    pub fn sample_at(&mut self, t: f64) -> Sample {
        let profile = self.profile;
        profile.sample(self.harmonics(), t)
    }
    fn refresh(&mut self) {
        self.sample = self.sample_at(self.time);
    }
    pub fn z_r(&self) -> f64 {
        match self.level {
            Some(level) if self.profile.is_piecewise_constant() => level,
            _ => self.sample.z,
        }
    }
    pub fn rate(&self) -> f64 {
        self.sample.rate
    }
    pub fn distance(&self) -> f64 {
        self.profile.x(self.time)
    }
}

impl Model for Road {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }
    fn blank() -> Self {
        Road {
            profile: Profile { kind: Kind::Iso8608, height: 0.0, start: 0.0, width: 1.0, frequency: 1.0, speed: 0.0, x_start: 0.0 },
            spectrum: Spectrum { class: 1, waviness: 2.0, n_min: 0.011, n_max: 2.83, harmonics: 0 },
            seed: 0,
            cache: HarmonicsCache::default(),
            time: 0.0,
            sample: Sample::default(),
            level: None,
        }
    }
    /// The band must be `0 < n_min < n_max` (the ranges check each end alone).
    fn validate(&self) -> Result<(), String> {
        let s = &self.spectrum;
        if !(s.n_min < s.n_max) {
            return Err(format!("n_min = {} must be below n_max = {} (the spatial band of the random profile)", s.n_min, s.n_max));
        }
        Ok(())
    }
    /// Generates the harmonics (every parameter set before initialization ends calls this
    /// again, so the last values count).
    fn initialize(&mut self, t: f64) {
        self.time = t;
        self.level = None;
        self.refresh();
    }
    /// The road is a function of time: the step moves the time and evaluates the profile at
    /// the step's end (right-continuous: on an edge, the level after it). A road height that
    /// is not finite fails the step (e.g. an abscissa `x_start + speed*t` whose phases
    /// `n_i*x` overflow); a non-finite derivative only makes its getter refuse it (the
    /// runtime never hands out a non-finite value).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let s = self.sample_at(t + h);
        if !s.z.is_finite() {
            return Err(format!(
                "non-finite road height z_r = {} at t = {} (x = {}: speed = {}, x_start = {}; bump_height = {})",
                s.z, t + h, self.profile.x(t + h), self.profile.speed, self.profile.x_start, self.profile.height
            ));
        }
        self.time = t + h;
        self.sample = s;
        self.level = None;
        Ok(())
    }

    /// Exact first derivatives: `z_r' = dz_r`, `dz_r' = d2z_r/dt2`, `distance' = speed` (0 for
    /// the held level of a bump or step).
    fn output_derivative(&self, vr: u32, _order: i32) -> Result<f64, String> {
        Ok(match VARIABLES.get(vr as usize).map(|v| v.name) {
            Some("z_r") => self.sample.rate,
            Some("dz_r") => self.sample.accel,
            Some("distance") => self.profile.speed,
            _ => return Err(format!("value reference {vr} is not an output of road")),
        })
    }

    /// No continuous state: Model Exchange with 0 states (time events only).
    const NUMBER_OF_STATES: usize = 0;
    fn states(&self, _x: &mut [f64]) {}
    fn derivatives(&self, _dx: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
    fn set_time(&mut self, t: f64) {
        self.time = t;
        self.refresh();
    }
    /// At an event at `t` a bump's or step's level becomes the level after `t`; the next time
    /// event is its next edge.
    fn update_discrete_states(&mut self, t: f64) -> Option<f64> {
        self.time = t;
        self.refresh();
        self.level = self.profile.is_piecewise_constant().then_some(self.sample.z);
        self.profile.next_jump(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_export::instance::model_with_start_values;

    #[test]
    fn the_table_is_valid_and_its_starts_are_the_defaults() {
        model_description::check_table(&INFO, VARIABLES).expect("table");
        fmi2_export::check_model_exchange_view::<Road>().expect("ME view");
        let mut m = model_with_start_values::<Road>();
        m.initialize(0.0);
        assert_eq!(m.profile.kind, Kind::Iso8608);
        assert_eq!((m.spectrum.class, m.spectrum.waviness, m.spectrum.n_min, m.spectrum.n_max, m.spectrum.harmonics), (3, 2.0, 0.011, 2.83, 2048));
        assert_eq!(m.harmonics().n.len(), 2048);
    }

    #[test]
    fn declared_capabilities_match_the_implementation() {
        fmi2_export::structure_check::check_declared_capabilities::<Road>().unwrap();
        assert!(!INFO.co_simulation.provides_directional_derivative);
    }

    /// Co-Simulation steps of any size land on the same profile: z_r(t) is a function of time.
    #[test]
    fn steps_evaluate_the_profile_at_their_end() {
        let mut a = model_with_start_values::<Road>();
        a.initialize(0.0);
        let mut b = a.clone();
        for n in 0..1000 {
            a.do_step(n as f64 * 1e-3, 1e-3).unwrap();
        }
        b.do_step(0.0, 0.5).unwrap();
        b.do_step(0.5, 0.5).unwrap();
        assert!((a.time - 1.0).abs() < 1e-12);
        let c = a.sample_at(a.time);
        assert_eq!(a.sample, c);
        assert!((a.z_r() - b.z_r()).abs() < 1e-12, "{} vs {}", a.z_r(), b.z_r());
    }

    /// Output derivatives against central differences in time (1e-6 relative).
    #[test]
    fn output_derivatives_match_finite_differences() {
        for kind in [Kind::Iso8608, Kind::Sine, Kind::CosineBump] {
            let mut m = model_with_start_values::<Road>();
            m.profile.kind = kind;
            m.initialize(0.0);
            m.set_time(0.73);
            let d = 1e-6;
            let (lo, hi) = (m.sample_at(0.73 - d), m.sample_at(0.73 + d));
            let vr = fmi2_export::structure_check::value_reference::<Road>;
            let (dz, ddz) = (m.output_derivative(vr("z_r"), 1).unwrap(), m.output_derivative(vr("dz_r"), 1).unwrap());
            assert!(((hi.z - lo.z) / (2.0 * d) - dz).abs() <= 1e-6 * dz.abs().max(1e-3), "{kind:?}");
            assert!(((hi.rate - lo.rate) / (2.0 * d) - ddz).abs() <= 1e-6 * ddz.abs().max(1e-2), "{kind:?}");
            assert_eq!(m.output_derivative(vr("distance"), 1).unwrap(), m.profile.speed);
        }
    }

    /// Model Exchange holds a bump's level between its edges, which are time events.
    #[test]
    fn model_exchange_holds_the_bump_between_edges() {
        let mut m = model_with_start_values::<Road>();
        m.profile.kind = Kind::SquareBump;
        m.initialize(0.0);
        assert_eq!(m.update_discrete_states(0.0), Some(m.profile.start));
        m.set_time(m.profile.start);
        assert_eq!(m.z_r(), 0.0, "the left limit until the event");
        assert_eq!(m.update_discrete_states(m.profile.start), Some(m.profile.start + m.profile.width));
        assert_eq!(m.z_r(), m.profile.height);
    }

    #[test]
    fn a_non_finite_step_is_an_error_not_a_panic() {
        let mut m = model_with_start_values::<Road>();
        m.profile.x_start = 1e308;
        m.initialize(0.0);
        let err = m.do_step(0.0, 1.0).unwrap_err();
        assert!(err.contains("x_start = 1"), "{err}");
    }

    /// The FMU state carries no harmonics; a restored copy regenerates them and continues with
    /// the same bits.
    #[test]
    fn a_restored_state_is_small_and_continues_bit_for_bit() {
        let mut m = model_with_start_values::<Road>();
        m.initialize(0.0);
        m.do_step(0.0, 0.25).unwrap();
        let bytes = bincode::serialize(&m).unwrap();
        assert!(bytes.len() < 1024, "{} bytes", bytes.len());
        let mut r: Road = bincode::deserialize(&bytes).unwrap();
        assert!(r.cache.key.is_none());
        m.do_step(0.25, 0.25).unwrap();
        r.do_step(0.25, 0.25).unwrap();
        assert_eq!(m.sample.z.to_bits(), r.sample.z.to_bits());
    }

    #[test]
    fn an_empty_band_is_rejected() {
        let mut m = model_with_start_values::<Road>();
        m.spectrum.n_min = 3.0;
        assert!(m.validate().unwrap_err().contains("n_min = 3"));
    }
}
