//! The semi-active control laws, in the project's sign convention (`docs/contract.md`):
//! `v_rel = v_b - v_w` extension positive, damper force `F` positive when it resists
//! extension, acting `-F` on the body and `+F` on the wheel.
//!
//! **Passivity.** A semi-active damper can only dissipate: it delivers a force with
//! `F * v_rel >= 0`. Every law below asks for a force only when it has the sign of `v_rel`
//! (strictly: `F_req * v_rel > 0`), else for none (`F_desired = 0`, the damper's minimum, 0 V).
//!
//! | law (`law`) | requested force `F_desired` | voltage `u` | source |
//! |---|---|---|---|
//! | 0 constant | 0 (no request) | `u_const` | open loop, the paper's hand-set voltage |
//! | 1 on-off skyhook | `c_sky*v_b` if `v_b*v_rel > 0`, else 0 | `u_max` if `v_b*v_rel > 0`, else 0 | Karnopp, Crosby and Harwood 1974 (on-off form: Sammier, Sename and Dugard 2003) |
//! | 2 skyhook | `c_sky*v_b` if `v_b*v_rel > 0`, else 0 | `map(F_desired)` | Karnopp, Crosby and Harwood 1974 |
//! | 3 groundhook | `-c_ground*v_w` if `-v_w*v_rel > 0`, else 0 | `map(F_desired)` | Valasek, Novak, Sika and Vaculin 1997 |
//! | 4 hybrid | `alpha*sky + (1 - alpha)*ground`, each term passivity-filtered as above | `map(F_desired)` | Ahmadian and Pare 2000 |
//!
//! The skyhook force `c_sky*v_b` is the damper force that puts `-c_sky*v_b` on the body, a
//! damper to a fixed "sky"; the groundhook force `-c_ground*v_w` puts `-c_ground*v_w` on the
//! wheel, a damper to the ground.
//!
//! **Force to voltage** (`force_map`), for the viscous Dahl damper `mr_damper`, eq. (1)
//! `F = k_d*v_rel + (k_wa + k_wb*u)*w`:
//!
//! * 0, inverse of eq. (1) with the damper's current `w` (its output, an input here):
//!   `u = (F_desired - k_d*v_rel - k_wa*w) / (k_wb*w)`;
//! * 1, inverse of eq. (1) with a saturated hysteresis `w = sign(v_rel)` (needs no `w`):
//!   `u = (|F_desired| - k_d*|v_rel| - k_wa) / k_wb`.
//!
//! Both then **saturate** to `[0, u_max]`: the coil cannot take a negative voltage and has a
//! maximum; the clip is part of the law. No request (`F_desired = 0`) gives `u = 0`. With
//! `w = 0` (no hysteresis force yet, e.g. at the start) eq. (1) does not depend on `u`; a
//! non-zero request then gives `u_max` (w grows towards `sign(v_rel)`, the request's sign).

use serde::{Deserialize, Serialize};

/// The FMU's Integer parameter `law`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(i32)]
pub enum Law {
    Constant = 0,
    SkyhookOnOff = 1,
    Skyhook = 2,
    Groundhook = 3,
    Hybrid = 4,
}

impl Law {
    pub const ALL: [Law; 5] = [Law::Constant, Law::SkyhookOnOff, Law::Skyhook, Law::Groundhook, Law::Hybrid];
    pub fn from_code(code: i32) -> Option<Law> {
        Law::ALL.get(usize::try_from(code).ok()?).copied()
    }
    /// Short name (the study's tables).
    pub fn name(self) -> &'static str {
        match self {
            Law::Constant => "constant",
            Law::SkyhookOnOff => "skyhook on-off",
            Law::Skyhook => "skyhook",
            Law::Groundhook => "groundhook",
            Law::Hybrid => "hybrid",
        }
    }
}

/// The FMU's Integer parameter `force_map`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(i32)]
pub enum ForceMap {
    /// Inverse of eq. (1) with the damper's `w`.
    InverseDahl = 0,
    /// Inverse of eq. (1) with `w = sign(v_rel)`.
    SaturatedDahl = 1,
}

impl ForceMap {
    pub fn from_code(code: i32) -> Option<ForceMap> {
        match code {
            0 => Some(ForceMap::InverseDahl),
            1 => Some(ForceMap::SaturatedDahl),
            _ => None,
        }
    }
}

/// Everything the laws are parametrised by (the FMU's parameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub law: Law,
    pub force_map: ForceMap,
    /// Voltage of the constant law \[V\], `0 <= u_const <= u_max`.
    pub u_const: f64,
    /// Saturation voltage \[V\], `> 0`.
    pub u_max: f64,
    /// Skyhook gain \[N.s/m\].
    pub c_sky: f64,
    /// Groundhook gain \[N.s/m\].
    pub c_ground: f64,
    /// Hybrid weight of the skyhook term, `0 <= alpha <= 1`.
    pub alpha: f64,
    /// The damper's eq. (1): `k_d` \[N.s/m\], `k_wa` \[N\], `k_wb` \[N/V\] (`> 0`).
    pub k_d: f64,
    pub k_wa: f64,
    pub k_wb: f64,
}

/// The controller's inputs: body and wheel velocities, piston velocity, the damper's `w`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    pub v_b: f64,
    pub v_w: f64,
    pub v_rel: f64,
    pub w: f64,
}

/// What the controller outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Requested damper force \[N\] (positive resists extension), after the passivity rule.
    pub force: f64,
    /// Coil voltage \[V\], in `[0, u_max]`.
    pub u: f64,
    /// Which piece of the law the inputs are in (for the Jacobian).
    pub branch: Branch,
}

/// The piece of the piecewise law: the request's active terms and the voltage's regime.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Branch {
    /// The skyhook term is on (its passivity condition holds).
    pub sky: bool,
    /// The groundhook term is on.
    pub ground: bool,
    /// The voltage regime.
    pub voltage: Regime,
}

/// How `u` was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// Set by the law, independent of the inputs (constant, on-off, no request, `w = 0`).
    Fixed,
    /// Saturated at 0 or `u_max`.
    Clipped,
    /// The inverse of eq. (1), strictly inside `(0, u_max)`.
    Inverse,
}

/// `true` when a request `f` is dissipative at `v_rel`: `f * v_rel > 0`.
pub fn passive(f: f64, v_rel: f64) -> bool {
    f * v_rel > 0.0
}

/// The requested force and which terms are on (see the module documentation).
pub fn request(p: &Parameters, x: &Inputs) -> (f64, bool, bool) {
    let sky = p.c_sky * x.v_b;
    let ground = -p.c_ground * x.v_w;
    let sky_on = passive(sky, x.v_rel);
    let ground_on = passive(ground, x.v_rel);
    let s = if sky_on { sky } else { 0.0 };
    let g = if ground_on { ground } else { 0.0 };
    match p.law {
        Law::Constant => (0.0, false, false),
        Law::SkyhookOnOff | Law::Skyhook => (s, sky_on, false),
        Law::Groundhook => (g, false, ground_on),
        Law::Hybrid => (p.alpha * s + (1.0 - p.alpha) * g, sky_on, ground_on),
    }
}

/// The `w` the force map uses: the damper's, or `sign(v_rel)` for the saturated map.
pub fn map_w(p: &Parameters, x: &Inputs) -> f64 {
    match p.force_map {
        ForceMap::InverseDahl => x.w,
        ForceMap::SaturatedDahl => {
            if x.v_rel < 0.0 {
                -1.0
            } else {
                1.0
            }
        }
    }
}

/// The unsaturated inverse of eq. (1): `(F - k_d*v_rel - k_wa*w) / (k_wb*w)` \[V\].
pub fn inverse_voltage(p: &Parameters, f: f64, v_rel: f64, w: f64) -> f64 {
    (f - p.k_d * v_rel - p.k_wa * w) / (p.k_wb * w)
}

/// The controller's command for inputs `x`.
pub fn command(p: &Parameters, x: &Inputs) -> Command {
    let (force, sky, ground) = request(p, x);
    let fixed = |u: f64| Command { force, u, branch: Branch { sky, ground, voltage: Regime::Fixed } };
    match p.law {
        Law::Constant => return fixed(p.u_const),
        Law::SkyhookOnOff => return fixed(if sky { p.u_max } else { 0.0 }),
        _ => {}
    }
    if force == 0.0 {
        return fixed(0.0);
    }
    let w = map_w(p, x);
    if w == 0.0 {
        return fixed(p.u_max);
    }
    let raw = inverse_voltage(p, force, x.v_rel, w);
    if raw > 0.0 && raw < p.u_max {
        Command { force, u: raw, branch: Branch { sky, ground, voltage: Regime::Inverse } }
    } else {
        // Eq. (1) is linear in u with slope k_wb*w, so the clipped inverse is the u of
        // [0, u_max] whose force is closest to the request, whatever the sign of w: raw <= 0
        // when no voltage brings the force nearer (the 0 V force already exceeds the request
        // and w has its sign, or it falls short and w has the other sign: raising u lowers
        // |F|), raw >= u_max when even u_max falls short (or, with w of the other sign,
        // still exceeds it). A NaN raw (non-finite inputs) stays NaN and is reported by the step.
        let u = if raw >= p.u_max { p.u_max } else if raw <= 0.0 { 0.0 } else { raw };
        Command { force, u, branch: Branch { sky, ground, voltage: Regime::Clipped } }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FMU's defaults (skyhook, inverse of eq. (1), u_max 2 V, the damper's eq. (1) values).
    pub const P: Parameters = crate::variables::DEFAULT;

    fn x(v_b: f64, v_w: f64, w: f64) -> Inputs {
        Inputs { v_b, v_w, v_rel: v_b - v_w, w }
    }

    /// Small deterministic generator for the property tests (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// Property: over 200 000 random inputs (velocities up to 3 m/s, either sign, exact zeros
    /// and equal velocities mixed in, |w| <= 1) and random parameters (every law and map, gains
    /// 0..1e4, u_max 0.1..10 V, damper constants 0..2000), the voltage stays in [0, u_max] and
    /// the request is never active: F_desired * v_rel >= 0, and F_desired = 0 when v_rel = 0.
    #[test]
    fn never_outside_the_voltage_range_never_an_active_force() {
        let mut r = Rng(2024);
        let mut on = 0;
        for i in 0..200_000 {
            let u_max = r.range(0.1, 10.0);
            let p = Parameters {
                law: Law::ALL[i % 5],
                force_map: if r.next() < 0.5 { ForceMap::InverseDahl } else { ForceMap::SaturatedDahl },
                u_const: r.range(0.0, u_max),
                u_max,
                c_sky: r.range(0.0, 1e4),
                c_ground: r.range(0.0, 1e4),
                alpha: r.next(),
                k_d: r.range(0.0, 2000.0),
                k_wa: r.range(0.0, 500.0),
                k_wb: r.range(1e-3, 500.0),
            };
            let pick = |r: &mut Rng| match (r.next() * 10.0) as u32 {
                0 => 0.0,
                _ => r.range(-3.0, 3.0),
            };
            let v_b = pick(&mut r);
            let v_w = if r.next() < 0.05 { v_b } else { pick(&mut r) };
            let w = if r.next() < 0.05 { 0.0 } else { r.range(-1.0, 1.0) };
            let inp = x(v_b, v_w, w);
            let c = command(&p, &inp);
            assert!(c.u >= 0.0 && c.u <= p.u_max, "u = {} outside [0, {}] for {p:?} {inp:?}", c.u, p.u_max);
            assert!(c.force * inp.v_rel >= 0.0, "active request {} at v_rel {} ({p:?})", c.force, inp.v_rel);
            if inp.v_rel == 0.0 {
                assert_eq!(c.force, 0.0);
            }
            if c.force != 0.0 {
                on += 1;
            }
        }
        assert!(on > 50_000, "the test must exercise the requests, {on} were non-zero");
    }

    /// The skyhook request is on exactly when v_b * v_rel > 0 (Karnopp's condition).
    #[test]
    fn skyhook_switches_on_the_sign_of_v_b_v_rel() {
        assert_eq!(request(&P, &x(0.3, 0.1, 0.5)).0, 2500.0 * 0.3);
        assert_eq!(request(&P, &x(0.3, 0.5, 0.5)).0, 0.0, "v_rel < 0: the damper would push");
        assert_eq!(request(&P, &x(-0.3, -0.1, 0.5)).0, -2500.0 * 0.3);
        let g = Parameters { law: Law::Groundhook, ..P };
        assert_eq!(request(&g, &x(0.1, -0.3, 0.5)).0, 1500.0 * 0.3, "wheel moving down, stroke extending");
        assert_eq!(request(&g, &x(0.1, 0.3, 0.5)).0, -1500.0 * 0.3, "wheel moving up, stroke compressing");
        assert_eq!(request(&g, &x(0.5, 0.3, 0.5)).0, 0.0, "wheel moving up, stroke extending: the damper would pull the wheel up");
        let h = Parameters { law: Law::Hybrid, alpha: 0.25, ..P };
        assert_eq!(request(&h, &x(0.2, -0.3, 0.5)).0, 0.25 * 2500.0 * 0.2 + 0.75 * 1500.0 * 0.3);
        let on = Parameters { law: Law::SkyhookOnOff, ..P };
        assert_eq!(command(&on, &x(0.3, 0.1, 0.5)).u, 2.0);
        assert_eq!(command(&on, &x(0.3, 0.5, 0.5)).u, 0.0);
    }

    /// The inverse map: the damper's eq. (1) at the commanded u reproduces the request
    /// (1e-9 N) whenever u is strictly inside (0, u_max).
    #[test]
    fn the_inverse_map_reproduces_the_requested_force() {
        let mut hits = 0;
        for &(v_b, v_w, w) in &[(0.3, 0.1, 0.9), (0.05, 0.02, 0.95), (-0.1, -0.05, -0.99), (0.2, 0.15, 0.6), (0.4, 0.1, 1.0), (0.04, 0.01, 0.9), (0.06, 0.0, 0.8)] {
            let inp = x(v_b, v_w, w);
            let c = command(&P, &inp);
            if c.branch.voltage == Regime::Inverse {
                hits += 1;
                let f = P.k_d * inp.v_rel + (P.k_wa + P.k_wb * c.u) * w;
                assert!((f - c.force).abs() < 1e-9, "{f} vs {}", c.force);
            }
        }
        assert!(hits >= 3, "{hits}");
    }

    /// Saturation: a request above what 2 V gives is u_max; below the 0 V force, 0; a w of the
    /// wrong sign, 0; w = 0, u_max.
    #[test]
    fn the_clip_is_the_saturation() {
        assert_eq!(command(&P, &x(3.0, 2.9, 1.0)).u, 2.0);
        assert_eq!(command(&P, &x(0.01, -0.5, 1.0)).u, 0.0, "0 V force 500*0.51+80 above 25 N");
        assert_eq!(command(&P, &x(0.3, 0.1, -0.5)).u, 0.0);
        assert_eq!(command(&P, &x(0.3, 0.1, 0.0)).u, 2.0);
        let s = Parameters { force_map: ForceMap::SaturatedDahl, ..P };
        // 2500*0.3 = 750 = 500*0.2 + 80 + 80 u -> u = 7.125: saturated
        assert_eq!(command(&s, &x(0.3, 0.1, 0.0)).u, 2.0);
        // 2500*0.1 = 250 = 500*0.08 + 80 + 80 u -> u = 1.625
        assert!((command(&s, &x(0.1, 0.02, 0.0)).u - 1.625).abs() < 1e-12);
    }

    /// `w` of the other sign than the request (issue 20): eq. (1) then falls as u rises
    /// (slope `k_wb*w < 0` for a positive request), so a higher voltage helps only when the
    /// 0 V force is above the request. Numbers of the issue: v_b = 0.062, v_rel = 0.605,
    /// w = -0.369, request 2500*0.062 = 155 N; the 0 V force is 500*0.605 - 80*0.369 =
    /// 273.0 N, above it, so u_max (213.9 N) is nearer than 0 V and the map gives 2 V. With
    /// the 0 V force below the request (v_rel = 0.2), 0 V.
    #[test]
    fn w_of_the_other_sign_gives_the_nearest_force() {
        let force = |u: f64, inp: &Inputs| P.k_d * inp.v_rel + (P.k_wa + P.k_wb * u) * inp.w;
        let inp = x(0.062, 0.062 - 0.605, -0.369);
        let c = command(&P, &inp);
        assert!((c.force - 155.0).abs() < 1e-9, "request {}", c.force);
        assert_eq!(c.u, 2.0, "the 0 V force {} is above the request {}: u_max brings it nearest", force(0.0, &inp), c.force);
        assert!((force(0.0, &inp) - 272.98).abs() < 1e-9 && (force(2.0, &inp) - 213.94).abs() < 1e-9);
        assert!((force(c.u, &inp) - c.force).abs() < (force(0.0, &inp) - c.force).abs());
        let short = x(0.3, 0.1, -0.5); // request 750 N, 0 V force 500*0.2 - 80*0.5 = 60 N
        assert_eq!(command(&P, &short).u, 0.0, "raising u would lower the 60 N further from 750 N");
        // in between: the exact inverse, force = request
        let mid = x(0.062, 0.062 - 0.4, -0.369); // 0 V force 170.5 N > 155 N, u_max 111.5 N < 155 N
        let c = command(&P, &mid);
        assert_eq!(c.branch.voltage, Regime::Inverse);
        assert!((force(c.u, &mid) - c.force).abs() < 1e-9);
    }

    /// Property: for every request with `w != 0`, either sign of `w`, the commanded u is the
    /// voltage of [0, u_max] whose eq. (1) force is nearest the request: no u of a 2001-point
    /// grid comes nearer than 1e-9 N (the map may tie the grid but never lose to it). 20 000
    /// random points, about half with `w` of the other sign than the request.
    #[test]
    fn the_voltage_gives_the_nearest_achievable_force() {
        let mut r = Rng(20);
        let (mut other_sign, mut other_sign_positive) = (0, 0);
        for i in 0..20_000 {
            let p = Parameters { law: [Law::Skyhook, Law::Groundhook, Law::Hybrid][i % 3], alpha: r.next(), ..P };
            let inp = x(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0));
            let c = command(&p, &inp);
            if c.force == 0.0 || inp.w == 0.0 {
                continue;
            }
            let miss = |u: f64| (p.k_d * inp.v_rel + (p.k_wa + p.k_wb * u) * inp.w - c.force).abs();
            let best = (0..=2000).map(|k| miss(p.u_max * k as f64 / 2000.0)).fold(f64::INFINITY, f64::min);
            assert!(miss(c.u) <= best + 1e-9, "u = {} misses by {} N, a grid voltage by {best} N ({inp:?}, request {})", c.u, miss(c.u), c.force);
            if inp.w * c.force < 0.0 {
                other_sign += 1;
                if c.u > 0.0 {
                    other_sign_positive += 1;
                }
            }
        }
        assert!(other_sign > 3000 && other_sign_positive > 300, "both cases exercised: {other_sign} other-sign requests, {other_sign_positive} with u > 0");
    }

    #[test]
    fn codes_round_trip() {
        for c in 0..5 {
            assert_eq!(Law::from_code(c).map(|l| l as i32), Some(c));
        }
        assert_eq!(Law::from_code(5), None);
        assert_eq!(Law::from_code(-1), None);
        assert_eq!(ForceMap::from_code(1), Some(ForceMap::SaturatedDahl));
        assert_eq!(ForceMap::from_code(2), None);
    }
}
