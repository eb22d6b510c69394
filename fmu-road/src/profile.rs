//! Which profile the road FMU applies, and its value with two time derivatives at a time `t`.
//!
//! | `kind` | profile | source |
//! |---|---|---|
//! | 1 | square bump of `bump_height` from `bump_start` for `bump_width` s | `road_profiles::Road` (the quarter car's) |
//! | 2 | step of `bump_height` at `bump_start` | `road_profiles::Road` |
//! | 3 | sine of amplitude `bump_height`, `road_frequency` Hz, from `bump_start` | `road_profiles::Road` |
//! | 4 | cosine bump of `bump_height`, `bump_width` s long, from `bump_start` | `road_profiles::cosine_bump` |
//! | 5 | ISO 8608 random profile at `x = x_start + speed*t` | [`crate::iso8608`] |
//!
//! Codes 1-3 are the quarter car's own `road` codes. Every profile is right-continuous; the
//! square bump's and the step's edges are the only jumps ([`Profile::next_jump`]).

use crate::iso8608::Point;
use road_profiles::{Road, RoadKind, cosine_bump};
use serde::{Deserialize, Serialize};

/// The FMU's Integer parameter `kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(i32)]
pub enum Kind {
    SquareBump = 1,
    Step = 2,
    Sine = 3,
    CosineBump = 4,
    Iso8608 = 5,
}

impl Kind {
    pub fn from_code(code: i32) -> Option<Kind> {
        Some(match code {
            1 => Kind::SquareBump,
            2 => Kind::Step,
            3 => Kind::Sine,
            4 => Kind::CosineBump,
            5 => Kind::Iso8608,
            _ => return None,
        })
    }
}

/// `z_r` and its first two time derivatives at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// `z_r` \[m\].
    pub z: f64,
    /// `dz_r/dt` \[m/s\].
    pub rate: f64,
    /// `d2z_r/dt2` \[m/s2\].
    pub accel: f64,
}

/// The deterministic shapes' parameters (the quarter car's names) and the vehicle's travel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    pub kind: Kind,
    pub height: f64,
    pub start: f64,
    pub width: f64,
    pub frequency: f64,
    /// Vehicle speed \[m/s\] (random profile).
    pub speed: f64,
    /// Abscissa at `t = 0` \[m\] (random profile).
    pub x_start: f64,
}

impl Profile {
    /// The quarter car's road with this profile's shape, for kinds 1-3.
    fn car_road(&self) -> Option<Road> {
        let kind = match self.kind {
            Kind::SquareBump => RoadKind::SquareBump,
            Kind::Step => RoadKind::Step,
            Kind::Sine => RoadKind::Sine,
            Kind::CosineBump | Kind::Iso8608 => return None,
        };
        Some(Road { kind, height: self.height, start: self.start, width: self.width, frequency: self.frequency })
    }
    /// Distance travelled at `t`: `x_start + speed*t` \[m\].
    pub fn x(&self, t: f64) -> f64 {
        self.x_start + self.speed * t
    }
    /// `z_r`, `dz_r/dt`, `d2z_r/dt2` at `t` (right derivatives; on a flat piece of the bump
    /// and the step both are 0, the edge being a jump). `random(x)` is the random profile's
    /// height, slope and curvature at the abscissa `x` (called for kind 5 only).
    pub fn sample(&self, random: impl FnOnce(f64) -> Point, t: f64) -> Sample {
        if let Some(road) = self.car_road() {
            let seg = road.segment(t, 0.0);
            return Sample { z: road.z_r(t, 0.0), rate: seg.rate(0.0), accel: seg.second_rate(0.0) };
        }
        match self.kind {
            Kind::CosineBump => {
                let (z, rate, accel) = cosine_bump(self.height, self.start, self.width, t);
                Sample { z, rate, accel }
            }
            _ => {
                let p = random(self.x(t));
                Sample { z: p.z, rate: self.speed * p.slope, accel: self.speed * self.speed * p.curvature }
            }
        }
    }
    /// The next jump of `z_r` strictly after `t` (square bump and step edges), a time event of
    /// Model Exchange; `None` for the continuous profiles.
    pub fn next_jump(&self, t: f64) -> Option<f64> {
        match self.kind {
            Kind::SquareBump | Kind::Step => self.car_road().and_then(|r| r.next_discontinuity(t)),
            _ => None,
        }
    }
    /// Whether `z_r` is piecewise constant (held between events in Model Exchange).
    pub fn is_piecewise_constant(&self) -> bool {
        matches!(self.kind, Kind::SquareBump | Kind::Step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iso8608::Spectrum;

    fn profile(kind: Kind) -> Profile {
        Profile { kind, height: 0.05, start: 0.5, width: 0.4, frequency: 2.0, speed: 20.0, x_start: 3.0 }
    }

    /// Kinds 1-3 are the quarter car's road functions, bit for bit.
    #[test]
    fn the_car_kinds_are_the_car_road() {
        let h = |_: f64| -> Point { unreachable!("kinds 1-3 are not random") };
        for (k, rk) in [(Kind::SquareBump, RoadKind::SquareBump), (Kind::Step, RoadKind::Step), (Kind::Sine, RoadKind::Sine)] {
            let p = profile(k);
            let r = Road { kind: rk, height: 0.05, start: 0.5, width: 0.4, frequency: 2.0 };
            for t in [0.0, 0.5, 0.6, 0.9, 1.3] {
                assert_eq!(p.sample(h, t).z.to_bits(), r.z_r(t, 0.0).to_bits(), "{k:?} t={t}");
                assert_eq!(p.next_jump(t), if k == Kind::Sine { None } else { r.next_discontinuity(t) });
            }
        }
    }

    /// The random profile in time is the spatial profile at x_start + speed*t; its time
    /// derivatives are speed * slope and speed^2 * curvature.
    #[test]
    fn the_random_profile_moves_at_the_speed() {
        let h = Spectrum { class: 4, waviness: 2.0, n_min: 0.011, n_max: 2.83, harmonics: 128 }.harmonics(5);
        let p = profile(Kind::Iso8608);
        for t in [0.0, 0.37, 4.0] {
            let s = p.sample(|x| h.at(x), t);
            let q = h.at(3.0 + 20.0 * t);
            assert_eq!((s.z, s.rate, s.accel), (q.z, 20.0 * q.slope, 400.0 * q.curvature));
        }
        assert_eq!(p.next_jump(0.0), None);
    }

    #[test]
    fn codes_round_trip() {
        for c in 1..=5 {
            assert_eq!(Kind::from_code(c).map(|k| k as i32), Some(c));
        }
        for c in [0, 6, -1, i32::MAX] {
            assert_eq!(Kind::from_code(c), None);
        }
    }
}
