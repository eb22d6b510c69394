//! The road's one declarative variable table: value references (= row index), get/set, start
//! values, ranges, units and `modelDescription.xml` all come from here.
//!
//! Defaults: ISO 8608 class C (an average road), 20 m/s, seed 1, waviness 2, 2048 harmonics on
//! 0.011-2.83 cycles/m (wavelengths 0.35-91 m: what a car's wheel and body respond to); the
//! deterministic shapes default to the quarter car's (5 cm, from 0.5 s, 2 s wide, 1 Hz).

use crate::model::Road;
use crate::profile::Kind;
use model_description::{CoSimulationCapabilities, DefaultExperiment, ModelExchangeCapabilities, ModelInfo, Range, Variable, initially};

pub static INFO: ModelInfo = ModelInfo {
    // no inputs (nothing to interpolate), no Jacobian (no inputs, no states); exact first
    // output derivatives
    co_simulation: CoSimulationCapabilities { max_output_derivative_order: 1, ..fmi2_export::CO_SIMULATION_CAPABILITIES_ZOH },
    model_exchange: Some(ModelExchangeCapabilities { provides_directional_derivative: false, ..fmi2_export::MODEL_EXCHANGE_CAPABILITIES }),
    ..fmi2_export::model_info::<Road>(
        "Road profile (ISO 8608 random, bump, step, sine, cosine bump)",
        "road",
        "Road height z_r(t) under a wheel travelling at a constant speed: ISO 8608 random profiles \
        (classes A-H by their reference PSD Gd(n0) at n0 = 0.1 cycles/m, waviness w, Gd(n) = \
        Gd(n0)*(n/n0)^-w) as a sum of harmonics with seeded random phases (SplitMix64, bit \
        reproducible), or the quarter car's square bump, step and sine, or a cosine bump. Outputs \
        z_r and dz_r/dt for the plant's external road input.",
        DefaultExperiment { start_time: 0.0, stop_time: 20.0, tolerance: 1e-6, step_size: 1e-3 },
    )
};

/// Rows are only ever appended, so value references stay stable across versions.
pub static VARIABLES: &[Variable<Road>] = &[
    initially(Variable::output("z_r", "m", &[], "Road height under the wheel, up positive (connect to the plant's z_r)", |m| m.z_r()), EVERYTHING),
    initially(Variable::output("dz_r", "m/s", &[], "Time derivative of z_r (right derivative; 0 on the flat pieces of bump and step)", |m| m.rate()), EVERYTHING),
    initially(Variable::output("distance", "m", &[], "Distance travelled x_start + speed*t (the random profile's abscissa)", |m| m.distance()), &["speed", "x_start"]),
    Variable::integer_parameter(
        "kind",
        Kind::Iso8608 as i32,
        1,
        5,
        "Profile: 1 = square bump, 2 = step, 3 = sine (the quarter car's road codes), 4 = cosine bump, 5 = ISO 8608 random",
        |m| m.profile.kind as i32,
        |m, i| m.profile.kind = Kind::from_code(i).unwrap_or(Kind::Iso8608),
    ),
    Variable::integer_parameter("iso_class", 3, 1, 8, "ISO 8608 class 1 = A .. 8 = H: Gd(n0) = 16e-6*4^(class-1) m^3 (kind = 5)", |m| m.spectrum.class, |m, i| m.spectrum.class = i),
    Variable::parameter("speed", "m/s", 20.0, Range::NON_NEGATIVE, "Vehicle speed (>= 0; kind = 5)", |m| m.profile.speed, |m, x| m.profile.speed = x),
    Variable::integer_parameter("seed", 1, 0, i32::MAX, "Seed of the random phases (SplitMix64; kind = 5): same seed, same profile bit for bit", |m| m.seed, |m, i| m.seed = i),
    Variable::parameter("waviness", "1", 2.0, Range::POSITIVE, "Waviness w of Gd(n) = Gd(n0)*(n/n0)^-w (> 0; ISO 8608: 2)", |m| m.spectrum.waviness, |m, x| m.spectrum.waviness = x),
    Variable::parameter("n_min", "1/m", 0.011, Range::POSITIVE, "Lowest spatial frequency of the random profile, cycles/m (> 0, < n_max)", |m| m.spectrum.n_min, |m, x| m.spectrum.n_min = x),
    Variable::parameter("n_max", "1/m", 2.83, Range::POSITIVE, "Highest spatial frequency of the random profile, cycles/m (> n_min)", |m| m.spectrum.n_max, |m, x| m.spectrum.n_max = x),
    Variable::integer_parameter("harmonics", 2048, 1, 65536, "Number of harmonics of the random profile (equally spaced in n)", |m| m.spectrum.harmonics, |m, i| m.spectrum.harmonics = i),
    Variable::parameter("x_start", "m", 0.0, Range::ANY, "Abscissa of the wheel at t = 0 on the random profile", |m| m.profile.x_start, |m, x| m.profile.x_start = x),
    Variable::parameter("bump_height", "m", 0.05, Range::ANY, "Height of the square bump, the step and the cosine bump, amplitude of the sine (kinds 1-4)", |m| m.profile.height, |m, x| m.profile.height = x),
    Variable::parameter("bump_start", "s", 0.5, Range::ANY, "Time at which the bump, the step or the sine starts (kinds 1-4)", |m| m.profile.start, |m, x| m.profile.start = x),
    Variable::parameter("bump_width", "s", 2.0, Range::POSITIVE, "Duration of the square bump and of the cosine bump (> 0)", |m| m.profile.width, |m, x| m.profile.width = x),
    Variable::parameter("road_frequency", "Hz", 1.0, Range::POSITIVE, "Frequency of the sine (> 0; kind = 3)", |m| m.profile.frequency, |m, x| m.profile.frequency = x),
];

/// What `z_r` and `dz_r` depend on at the start time: every parameter but none of the outputs.
const EVERYTHING: &[&str] = &["kind", "iso_class", "speed", "seed", "waviness", "n_min", "n_max", "harmonics", "x_start", "bump_height", "bump_start", "bump_width", "road_frequency"];
