//! Quarter-car suspension, eq. (3) of the paper with the dissipative damper sign.
//!
//! ```text
//! m_b a_b = -k (z_b - z_w) - c_s (v_b - v_w) - F_d
//! m_w a_w =  k (z_b - z_w) + c_s (v_b - v_w) + F_d - k_t (z_w - z_r)
//! ```
//!
//! `F_d` is the damper force, positive when it resists extension (`docs/contract.md`): it acts
//! as `-F_d` on the body and `+F_d` on the wheel. The paper prints `+F_d` on the body, which
//! with eq. (1) of the paper would inject energy.
//!
//! The state is `x = [z_b, v_b, z_w, v_w]` (displacements from static equilibrium, upward).
//!
//! For `F_d` held constant over a step the system is linear time-invariant, and so is the road
//! on each piece between its edges (a constant, or a sine produced by a harmonic exosystem).
//! [`Propagator::advance`] therefore advances the state exactly with the matrix exponential of
//! the augmented 8x8 system
//!
//! ```text
//! y = [z_b, v_b, z_w, v_w, F_d, z_c, q1, q2],   z_r = z_c + q1,
//! F_d' = 0,  z_c' = 0,  q1' = omega q2,  q2' = -omega q1,
//! ```
//!
//! so that `x(t0 + h) = Phi(h, omega) y(t0)` with `Phi` the first four rows of `exp(A h)`.

use crate::road::{Road, RoadKind, RoadSegment};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Parameters of the quarter car.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CarParameters {
    /// Sprung (body) mass `m_b` \[kg\].
    pub m_b: f64,
    /// Unsprung (wheel) mass `m_w` \[kg\].
    pub m_w: f64,
    /// Suspension spring stiffness `k` \[N/m\].
    pub k: f64,
    /// Tyre stiffness `k_t` \[N/m\].
    pub k_t: f64,
    /// Optional passive damper in parallel with the MR damper, `c_s` \[N.s/m\].
    pub c_s: f64,
}

impl CarParameters {
    /// The paper's car: `m_b = 342 kg`, `m_w = 38 kg`, `k = 12500 N/m`, `k_t = 76000 N/m`,
    /// and no passive damper (`c_s = 0`).
    pub const PAPER: CarParameters = CarParameters {
        m_b: 342.0,
        m_w: 38.0,
        k: 12500.0,
        k_t: 76000.0,
        c_s: 0.0,
    };
}

/// Total suspension force `k (z_b - z_w) + c_s (v_b - v_w) + F_d` \[N\] of spring, passive damper
/// and MR damper, positive when it resists extension: it acts `+` on the wheel, `-` on the body.
fn suspension_force(p: &CarParameters, x: &[f64; 4], f_d: f64) -> f64 {
    let [z_b, v_b, z_w, v_w] = *x;
    p.k * (z_b - z_w) + p.c_s * (v_b - v_w) + f_d
}

/// Time derivative `[v_b, a_b, v_w, a_w]` of the state `x = [z_b, v_b, z_w, v_w]`, eq. (3).
pub fn derivatives(p: &CarParameters, x: &[f64; 4], f_d: f64, z_r: f64) -> [f64; 4] {
    let [_, v_b, z_w, v_w] = *x;
    let f_s = suspension_force(p, x, f_d);
    [v_b, -f_s / p.m_b, v_w, (f_s - p.k_t * (z_w - z_r)) / p.m_w]
}

/// Body acceleration `a_b = -(k (z_b - z_w) + c_s (v_b - v_w) + F_d) / m_b` \[m/s2\]; it depends
/// on `F_d` directly (direct feed-through), not on the road.
pub fn body_acceleration(p: &CarParameters, x: &[f64; 4], f_d: f64) -> f64 {
    -suspension_force(p, x, f_d) / p.m_b
}

/// Mechanical energy \[J\], conserved when `c_s = 0`, `F_d = 0` and the road is still:
///
/// ```text
/// E = 1/2 m_b v_b^2 + 1/2 m_w v_w^2 + 1/2 k (z_b - z_w)^2 + 1/2 k_t (z_w - z_r)^2
/// ```
pub fn mechanical_energy(p: &CarParameters, x: &[f64; 4], z_r: f64) -> f64 {
    let [z_b, v_b, z_w, v_w] = *x;
    0.5 * (p.m_b * v_b * v_b
        + p.m_w * v_w * v_w
        + p.k * (z_b - z_w) * (z_b - z_w)
        + p.k_t * (z_w - z_r) * (z_w - z_r))
}

/// Natural frequencies `(body, wheel)` \[Hz\] of the undamped 2-DOF system, from the eigenvalues
/// `lambda = omega^2` of
///
/// ```text
/// M^-1 K = [  k/m_b        -k/m_b      ]
///          [ -k/m_w   (k + k_t)/m_w    ]
/// ```
///
/// computed in closed form as `lambda = (tr -+ sqrt(disc))/2` with the discriminant written as
/// a sum of squares (never negative) and the smaller root as `det / lambda_max` (no
/// cancellation). The first is the lower (body, "bounce") mode.
pub fn undamped_frequencies(p: &CarParameters) -> (f64, f64) {
    let a = p.k / p.m_b;
    let d = (p.k + p.k_t) / p.m_w;
    let off = p.k * p.k / (p.m_b * p.m_w); // product of the off-diagonal terms
    let det = p.k * p.k_t / (p.m_b * p.m_w);
    let lambda_max = 0.5 * (a + d + ((a - d) * (a - d) + 4.0 * off).sqrt());
    let lambda_min = det / lambda_max;
    (lambda_min.sqrt() / TAU, lambda_max.sqrt() / TAU)
}

/// Augmented state dimension: 4 car states, `F_d`, constant road part, two exosystem states.
const AUG: usize = 8;
/// Transition of the car states over one step, stored as the increment: the first four rows
/// of `exp(A h) - I` (see [`transition`]).
type Transition = SMatrix<f64, 4, AUG>;

/// How many exponentials the propagator keeps (fixed master step, the pieces around edges,
/// constant and sine road).
const CACHE_SIZE: usize = 4;

/// Relative tolerance for road edges: an edge closer than `EDGE_TOLERANCE * max(1, |t|)` to the
/// end of a step counts as being on the end, one that close after the start as already passed.
pub const EDGE_TOLERANCE: f64 = 1e-12;

/// The augmented system matrix `A` (see the module documentation).
fn augmented_matrix(p: &CarParameters, omega: f64) -> SMatrix<f64, AUG, AUG> {
    let mut a = SMatrix::<f64, AUG, AUG>::zeros();
    // z_b' = v_b
    a[(0, 1)] = 1.0;
    // m_b v_b' = -k (z_b - z_w) - c_s (v_b - v_w) - F_d
    a[(1, 0)] = -p.k / p.m_b;
    a[(1, 1)] = -p.c_s / p.m_b;
    a[(1, 2)] = p.k / p.m_b;
    a[(1, 3)] = p.c_s / p.m_b;
    a[(1, 4)] = -1.0 / p.m_b;
    // z_w' = v_w
    a[(2, 3)] = 1.0;
    // m_w v_w' = k (z_b - z_w) + c_s (v_b - v_w) + F_d - k_t (z_w - z_c - q1)
    a[(3, 0)] = p.k / p.m_w;
    a[(3, 1)] = p.c_s / p.m_w;
    a[(3, 2)] = -(p.k + p.k_t) / p.m_w;
    a[(3, 3)] = -p.c_s / p.m_w;
    a[(3, 4)] = 1.0 / p.m_w;
    a[(3, 5)] = p.k_t / p.m_w;
    a[(3, 6)] = p.k_t / p.m_w;
    // F_d' = 0, z_c' = 0; harmonic exosystem q1' = omega q2, q2' = -omega q1
    a[(6, 7)] = omega;
    a[(7, 6)] = -omega;
    a
}

/// The nearest power of two to `x > 0` (1 for zero, negative or non-finite `x`).
fn nearest_power_of_two(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 {
        let e = libm::log2(x).round().clamp(-1000.0, 1000.0);
        2f64.powi(e as i32)
    } else {
        1.0
    }
}

/// Diagonal balancing `D` of the augmented system, all powers of two (exact scaling).
///
/// Displacement-like states (`z_b`, `z_w`, `z_c`, `q1`, `q2`) are measured in units of
/// `1/omega_s` with `omega_s` about the highest natural frequency, `F_d` in units of
/// `m * omega_s`. `D^-1 A D` then has entries of the order of `omega_s` instead of
/// `omega_s^2`, which spares the exponential most of its squarings and keeps the transition
/// matrix within a few ulps (and the undamped energy drift at ~2e-16 per step).
fn balancing(p: &CarParameters) -> [f64; AUG] {
    let stiffness = (p.k / p.m_b).abs().max(((p.k + p.k_t) / p.m_w).abs());
    let omega_s = nearest_power_of_two(stiffness.sqrt());
    let z = 1.0 / omega_s;
    let f = nearest_power_of_two(p.m_b.abs().min(p.m_w.abs()) * omega_s);
    [z, 1.0, z, 1.0, f, z, z, z]
}

/// `Phi(h, omega) - [I 0]`: the first four rows of `exp(A h) - I`, the increment form that
/// [`Propagator::advance_segment`] applies as `x + (Phi - [I 0]) y`.
///
/// Storing the increment rather than `Phi` makes the rounding of the stored matrix relative
/// to `|A h|` instead of to 1, so for small steps the systematic error per step (which a
/// fixed-step master repeats thousands of times) shrinks by that factor.
///
/// Computed on the balanced matrix `M = D^-1 A D h` ([`balancing`]), then scaled back as
/// `D (.) D^-1`:
/// * `|M|_1 <= 1/2`: the Taylor series `M + M^2/2! + ...` to below 1e-20 relative;
/// * otherwise nalgebra's scaling-and-squaring Pade exponential (Al-Mohy & Higham) minus `I`.
///   An `M` whose 1-norm exceeds 2^20 is pre-scaled by `2^-j` and squared back `j` times, so
///   the approximant never forms overflowing powers.
///
/// Non-finite `A h` (a zero mass, an infinite step) gives NaN instead of a panic or a hang.
// Cold and never inlined: otherwise LLVM speculates the (pure) log2 calls of `balancing` into
// the cache-hit path of every step.
#[cold]
#[inline(never)]
fn transition(p: &CarParameters, h: f64, omega: f64) -> Transition {
    type Square = SMatrix<f64, AUG, AUG>;
    let d = balancing(p);
    let a = augmented_matrix(p, omega);
    let m = Square::from_fn(|i, j| a[(i, j)] * d[j] / d[i] * h);
    let norm = m.one_norm();
    if !norm.is_finite() {
        return Transition::from_element(f64::NAN);
    }
    let expm1 = if norm <= 0.5 {
        // 0.5^k / k! < 1e-20 for k >= 18
        let mut term = m;
        let mut sum = m;
        for k in 2..=20 {
            term = term * m / f64::from(k);
            sum += term;
        }
        sum
    } else {
        const MAX_NORM: f64 = 1048576.0; // 2^20
        let squarings = if norm > MAX_NORM {
            libm::log2(norm / MAX_NORM).ceil() as i32
        } else {
            0
        };
        let mut e = (m * 2f64.powi(-squarings)).exp();
        for _ in 0..squarings {
            e = e * e;
        }
        e - Square::identity()
    };
    Transition::from_fn(|i, j| d[i] * expm1[(i, j)] / d[j])
}

/// Effect of input *rates* over one step: the first four rows of columns 8 and 9 of
/// `exp(A_r h)` for the 10-state system `[y, g_F, g_z]` that extends the augmented system of
/// [`augmented_matrix`] with `F_d' = g_F` and `z_c' = g_z` (`g_F`, `g_z` constant). So
/// `x(h) = [ZOH transition] y(0) + R(h) [g_F, g_z]` exactly, for `F_d` and an external `z_r`
/// varying linearly over the step (block-triangular exponential: the first eight columns of
/// `exp(A_r h)` are those of `exp(A h)`, which [`transition`] computes unchanged).
///
/// Same method as [`transition`]: balanced (the rate states in units of `F scale * omega_s`
/// and `1` m/s), Taylor series for `|M|_1 <= 1/2`, else scaling-and-squaring Pade.
#[cold]
#[inline(never)]
fn ramp_transition(p: &CarParameters, h: f64, omega: f64) -> RampTransition {
    const N: usize = AUG + 2;
    type Square = SMatrix<f64, N, N>;
    let d8 = balancing(p);
    let mut d = [1.0; N];
    d[..AUG].copy_from_slice(&d8);
    d[AUG] = d8[4] / d8[0]; // F rate: (4, 8) entry ~ omega_s
    d[AUG + 1] = 1.0; // z rate: (5, 9) entry ~ omega_s
    let a8 = augmented_matrix(p, omega);
    let a = Square::from_fn(|i, j| {
        if i < AUG && j < AUG {
            a8[(i, j)]
        } else if (i, j) == (4, AUG) || (i, j) == (5, AUG + 1) {
            1.0
        } else {
            0.0
        }
    });
    let m = Square::from_fn(|i, j| a[(i, j)] * d[j] / d[i] * h);
    let norm = m.one_norm();
    if !norm.is_finite() {
        return RampTransition::from_element(f64::NAN);
    }
    let e = if norm <= 0.5 {
        let mut term = m;
        let mut sum = m;
        for k in 2..=20 {
            term = term * m / f64::from(k);
            sum += term;
        }
        sum // off-diagonal block: exp - I has the same entries
    } else {
        const MAX_NORM: f64 = 1048576.0; // 2^20
        let squarings = if norm > MAX_NORM { libm::log2(norm / MAX_NORM).ceil() as i32 } else { 0 };
        let mut e = (m * 2f64.powi(-squarings)).exp();
        for _ in 0..squarings {
            e = e * e;
        }
        e
    };
    RampTransition::from_fn(|i, j| d[i] * e[(i, AUG + j)] / d[AUG + j])
}

/// The rate columns of [`ramp_transition`].
type RampTransition = SMatrix<f64, 4, 2>;

/// One cached rate transition.
#[derive(Clone, Debug)]
struct RampEntry {
    h_bits: u64,
    omega_bits: u64,
    r: RampTransition,
}

/// The pieces of a step `[t0, t0 + h]` between road edges (see [`Propagator::advance`]):
/// `(t_road, done, len)` = time at which the road segment is evaluated, time from `t0` to the
/// start of the piece, length of the piece. At most 8.
#[inline(always)] // built in place in the caller: returned by value it is a 200-byte memcpy per step
fn road_pieces(road: &Road, t0: f64, h: f64) -> ([(f64, f64, f64); 8], usize) {
    let mut out = [(0.0, 0.0, 0.0); 8];
    let mut n = 0;
    let t_end = t0 + h;
    let tol = EDGE_TOLERANCE * t0.abs().max(t_end.abs()).max(1.0);
    let mut t = t0;
    // The last piece has length `h - (t - t0)`, not `t_end - t`: a step without edges then
    // uses exactly `h`, the cache key of a fixed-step master, whatever the rounding of t0.
    let mut done = 0.0;
    // A road has at most two edges, so at most three pieces; the bound is only defensive.
    for _ in 0..8 {
        let mut t_road = t;
        let mut next = road.next_discontinuity(t);
        while let Some(edge) = next {
            if edge - t > tol {
                break;
            }
            t_road = edge;
            next = road.next_discontinuity(edge);
        }
        match next {
            Some(edge) if edge < t_end - tol => {
                out[n] = (t_road, done, edge - t);
                n += 1;
                done = edge - t0;
                t = edge;
            }
            _ => {
                out[n] = (t_road, done, h - done);
                n += 1;
                break;
            }
        }
    }
    (out, n)
}

/// One cached transition.
#[derive(Clone, Debug)]
struct CacheEntry {
    h_bits: u64,
    omega_bits: u64,
    phi: Transition,
}

/// Exact propagator of the quarter car for `F_d` held constant over each step.
///
/// Keeps the last few transition matrices keyed by `(h, omega)` for the parameters they were
/// built with, so a fixed-step master pays one 4x8 matrix-vector product per step. The cache is
/// not serialized: a deserialized propagator rebuilds it lazily.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Propagator {
    /// Bit pattern of the parameters the cached matrices belong to (valid when
    /// `params_valid`). Plain integers rather than an `Option<CarParameters>`, so the comparison
    /// never touches uninitialised bytes of a `None` (which memcheck would flag).
    #[serde(skip)]
    params_key: [u64; 5],
    #[serde(skip)]
    params_valid: bool,
    #[serde(skip)]
    cache: Vec<CacheEntry>,
    /// Slot replaced on the next miss once the cache is full (round robin).
    #[serde(skip)]
    next_slot: usize,
    /// Rate transitions ([`ramp_transition`]), used only with input derivatives.
    #[serde(skip)]
    ramp_cache: Vec<RampEntry>,
    #[serde(skip)]
    ramp_next_slot: usize,
}

impl Propagator {
    /// An empty propagator (same as `Default`).
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of cached transition matrices (for tests and diagnostics).
    pub fn cached_matrices(&self) -> usize {
        self.cache.len()
    }

    /// Empty the caches when the parameters differ from those they were built with.
    fn invalidate_if_changed(&mut self, p: &CarParameters) {
        let key = [p.m_b.to_bits(), p.m_w.to_bits(), p.k.to_bits(), p.k_t.to_bits(), p.c_s.to_bits()];
        // xor/or instead of `self.params_key != key`: LLVM turns the array comparison into a
        // call of libc's memcmp (40 bytes) on every step, 17 % of the car's in-process step
        let diff = key.iter().zip(&self.params_key).fold(0u64, |d, (a, b)| d | (a ^ b));
        if !self.params_valid || diff != 0 {
            self.cache.clear();
            self.next_slot = 0;
            self.ramp_cache.clear();
            self.ramp_next_slot = 0;
            self.params_key = key;
            self.params_valid = true;
        }
    }

    /// Index in the cache of the transition for `(h, omega)`, computed on a miss. (An index,
    /// not a copy: the 4x8 matrix is read in place on every step.)
    fn transition(&mut self, p: &CarParameters, h: f64, omega: f64) -> usize {
        self.invalidate_if_changed(p);
        let omega = if omega == 0.0 { 0.0 } else { omega }; // one key for 0.0 and -0.0
        let (h_bits, omega_bits) = (h.to_bits(), omega.to_bits());
        if let Some(i) = self
            .cache
            .iter()
            .position(|e| e.h_bits == h_bits && e.omega_bits == omega_bits)
        {
            return i;
        }
        let phi = transition(p, h, omega);
        let entry = CacheEntry {
            h_bits,
            omega_bits,
            phi,
        };
        if self.cache.len() < CACHE_SIZE {
            self.cache.push(entry);
            self.cache.len() - 1
        } else {
            let i = self.next_slot;
            self.cache[i] = entry;
            self.next_slot = (self.next_slot + 1) % CACHE_SIZE;
            i
        }
    }

    /// Advance `x` exactly by `h` with `F_d = f_d` constant and the road given by `segment`
    /// (built for the start of the step) on the whole step.
    pub fn advance_segment(
        &mut self,
        p: &CarParameters,
        x: [f64; 4],
        f_d: f64,
        segment: RoadSegment,
        h: f64,
    ) -> [f64; 4] {
        let (omega, z_c, q1, q2) = match segment {
            RoadSegment::Constant(z) => (0.0, z, 0.0, 0.0),
            RoadSegment::Sine {
                amplitude,
                omega,
                phase_at_t,
            } => {
                let (sin, cos) = phase_at_t.sin_cos();
                (omega, 0.0, amplitude * sin, amplitude * cos)
            }
        };
        let i = self.transition(p, h, omega);
        let y = SVector::<f64, AUG>::from([x[0], x[1], x[2], x[3], f_d, z_c, q1, q2]);
        let dx = &self.cache[i].phi * y;
        [x[0] + dx[0], x[1] + dx[1], x[2] + dx[2], x[3] + dx[3]]
    }

    /// Advance the state `x` at time `t0` to `t0 + h`, exactly, with `F_d = f_d` held constant
    /// and the road `road` (`z_r_external` is the external road input, held constant too).
    ///
    /// The interval is split at every road edge inside it ([`Road::next_discontinuity`]), each
    /// piece being advanced with the road's closed form on it ([`Road::segment`]).
    ///
    /// Edge handling, with `tol = EDGE_TOLERANCE * max(1, |t0|, |t0 + h|)` (1e-12 relative):
    /// * an edge within `tol` before `t0 + h` is treated as lying on `t0 + h`: the step ends
    ///   with the old road value and the next step (which starts on the edge) uses the new one;
    /// * an edge within `tol` after `t0` (the start of this step or of a piece) is treated as
    ///   already passed: the piece uses the road value after it.
    ///
    /// So a master whose accumulated time lands a few ulps off an edge produces neither a
    /// micro-step nor a one-step delay; the error made is at most `tol` seconds of the road
    /// jump. (For a sine switched on within `tol` after `t0`, the phase is that at the edge.)
    ///
    /// `h <= 0` or NaN returns `x` unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        p: &CarParameters,
        x: [f64; 4],
        f_d: f64,
        road: &Road,
        z_r_external: f64,
        t0: f64,
        h: f64,
    ) -> [f64; 4] {
        if h.is_nan() || h <= 0.0 {
            return x;
        }
        let mut x = x;
        let (pieces, n) = road_pieces(road, t0, h);
        for &(t_road, _, len) in &pieces[..n] {
            x = self.advance_segment(p, x, f_d, road.segment(t_road, z_r_external), len);
        }
        x
    }

    /// The rate transition for `(h, omega)` ([`ramp_transition`]), cached like [`Self::transition`].
    fn ramp(&mut self, p: &CarParameters, h: f64, omega: f64) -> RampTransition {
        self.invalidate_if_changed(p);
        let omega = if omega == 0.0 { 0.0 } else { omega };
        let (h_bits, omega_bits) = (h.to_bits(), omega.to_bits());
        if let Some(e) = self.ramp_cache.iter().find(|e| e.h_bits == h_bits && e.omega_bits == omega_bits) {
            return e.r;
        }
        let r = ramp_transition(p, h, omega);
        let entry = RampEntry { h_bits, omega_bits, r };
        if self.ramp_cache.len() < CACHE_SIZE {
            self.ramp_cache.push(entry);
        } else {
            self.ramp_cache[self.ramp_next_slot] = entry;
            self.ramp_next_slot = (self.ramp_next_slot + 1) % CACHE_SIZE;
        }
        r
    }

    /// [`Self::advance`] with `F_d` and the external road input varying linearly over the
    /// step: `F_d(t0 + tau) = f_d + f_d_rate tau`, `z_r(t0 + tau) = z_r_external + z_r_rate tau`
    /// (`z_r_rate` matters only for the external road). Exact: each piece between road edges
    /// is the zero-order-hold transition from the inputs at the piece's start plus the rate
    /// transition [`ramp_transition`] times the rates.
    ///
    /// With both rates 0 this is [`Self::advance`] (same code path, bit for bit).
    #[allow(clippy::too_many_arguments)]
    pub fn advance_ramp(
        &mut self,
        p: &CarParameters,
        x: [f64; 4],
        (f_d, f_d_rate): (f64, f64),
        road: &Road,
        (z_r_external, z_r_rate): (f64, f64),
        t0: f64,
        h: f64,
    ) -> [f64; 4] {
        if f_d_rate == 0.0 && z_r_rate == 0.0 {
            return self.advance(p, x, f_d, road, z_r_external, t0, h);
        }
        if h.is_nan() || h <= 0.0 {
            return x;
        }
        let z_rate = if road.kind == RoadKind::External { z_r_rate } else { 0.0 };
        let mut x = x;
        let (pieces, n) = road_pieces(road, t0, h);
        for &(t_road, done, len) in &pieces[..n] {
            let f = f_d + f_d_rate * done;
            let segment = road.segment(t_road, z_r_external + z_r_rate * done);
            let omega = match segment {
                RoadSegment::Sine { omega, .. } => omega,
                RoadSegment::Constant(_) => 0.0,
            };
            x = self.advance_segment(p, x, f, segment, len);
            let r = self.ramp(p, len, omega);
            let g = SVector::<f64, 2>::new(f_d_rate, z_rate);
            let dx = r * g;
            x = [x[0] + dx[0], x[1] + dx[1], x[2] + dx[2], x[3] + dx[3]];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::RoadKind;

    const CAR: CarParameters = CarParameters::PAPER;

    fn road(kind: RoadKind) -> Road {
        Road {
            kind,
            height: 0.05,
            start: 0.3,
            width: 0.2,
            frequency: 1.7,
        }
    }

    /// Classical RK4 on `derivatives` from t0 to t1 with about `dt` steps, split at the road
    /// edges. Inside a piece [a, b) the road is evaluated at the stage times; at t = b (last
    /// stage) the left limit is used: for square bump and step the road is constant on the
    /// piece (value at a), the sine is continuous.
    #[allow(clippy::too_many_arguments)]
    fn rk4(
        p: &CarParameters,
        x0: [f64; 4],
        f_d: f64,
        road: &Road,
        ext: f64,
        t0: f64,
        t1: f64,
        dt: f64,
    ) -> [f64; 4] {
        let mut edges = vec![t0];
        let mut t = t0;
        while let Some(e) = road.next_discontinuity(t) {
            if e >= t1 {
                break;
            }
            edges.push(e);
            t = e;
        }
        edges.push(t1);
        let mut x = x0;
        for piece in edges.windows(2) {
            let (a, b) = (piece[0], piece[1]);
            let zr = |t: f64| {
                if t < b || road.kind == RoadKind::Sine {
                    road.z_r(t, ext)
                } else {
                    road.z_r(a, ext)
                }
            };
            let n = ((b - a) / dt).ceil().max(1.0) as usize;
            let h = (b - a) / n as f64;
            for i in 0..n {
                let t = a + i as f64 * h;
                let add = |x: &[f64; 4], k: &[f64; 4], s: f64| {
                    std::array::from_fn::<f64, 4, _>(|j| x[j] + s * k[j])
                };
                let k1 = derivatives(p, &x, f_d, zr(t));
                let k2 = derivatives(p, &add(&x, &k1, 0.5 * h), f_d, zr(t + 0.5 * h));
                let k3 = derivatives(p, &add(&x, &k2, 0.5 * h), f_d, zr(t + 0.5 * h));
                let k4 = derivatives(
                    p,
                    &add(&x, &k3, h),
                    f_d,
                    zr(if i + 1 == n { b } else { t + h }),
                );
                x = std::array::from_fn(|j| {
                    x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                });
            }
        }
        x
    }

    /// Relative difference of two states, displacements and velocities measured separately
    /// against the larger displacement / velocity of the reference.
    fn state_error(x: &[f64; 4], r: &[f64; 4]) -> f64 {
        let zs = r[0].abs().max(r[2].abs());
        let vs = r[1].abs().max(r[3].abs());
        let ez = (x[0] - r[0]).abs().max((x[2] - r[2]).abs()) / zs;
        let ev = (x[1] - r[1]).abs().max((x[3] - r[3]).abs()) / vs;
        ez.max(ev)
    }

    #[test]
    fn derivatives_follow_eq_3_with_the_dissipative_sign() {
        let p = CarParameters { c_s: 1000.0, ..CAR };
        let x = [0.01, 0.2, -0.02, -0.1];
        let d = derivatives(&p, &x, 50.0, 0.03);
        let f_s = 12500.0 * 0.03 + 1000.0 * 0.3 + 50.0;
        assert_eq!(d[0], 0.2);
        assert_eq!(d[2], -0.1);
        assert!((d[1] - (-f_s / 342.0)).abs() <= 1e-14);
        assert!((d[3] - (f_s - 76000.0 * (-0.05)) / 38.0).abs() <= 1e-12);
        assert_eq!(body_acceleration(&p, &x, 50.0), d[1]);
        // F_d > 0 resists extension: it pulls the body down and the wheel up.
        let free = derivatives(&CAR, &[0.0; 4], 0.0, 0.0);
        let pushed = derivatives(&CAR, &[0.0; 4], 100.0, 0.0);
        assert!(pushed[1] < free[1] && pushed[3] > free[3]);
        // and it dissipates: dE/dt = -F_d v_rel <= 0 for F_d v_rel >= 0 (c_s = 0, still road)
        let x = [0.0, 0.3, 0.0, -0.1];
        let d = derivatives(&CAR, &x, 20.0, 0.0);
        let de = CAR.m_b * x[1] * d[1] + CAR.m_w * x[3] * d[3];
        assert!((de - (-20.0 * 0.4)).abs() <= 1e-12);
    }

    /// Exact propagator over 1.2 s in one `advance` call vs RK4 with dt = 2e-5 s (wheel mode
    /// omega*dt = 1e-3, RK4 error ~1e-13). Every road kind, c_s in {0, 1500}, F_d in {0, 350}.
    /// Tolerance 1e-10 relative.
    #[test]
    fn exact_propagator_matches_fine_rk4() {
        let x0 = [0.004, -0.03, -0.002, 0.05];
        for kind in [
            RoadKind::External,
            RoadKind::SquareBump,
            RoadKind::Step,
            RoadKind::Sine,
        ] {
            for &c_s in &[0.0, 1500.0] {
                for &f_d in &[0.0, 350.0] {
                    let p = CarParameters { c_s, ..CAR };
                    let r = road(kind);
                    let ext = 0.013;
                    let (t0, t1) = (0.1, 1.3);
                    let mut prop = Propagator::new();
                    let x = prop.advance(&p, x0, f_d, &r, ext, t0, t1 - t0);
                    let x_ref = rk4(&p, x0, f_d, &r, ext, t0, t1, 2e-5);
                    let err = state_error(&x, &x_ref);
                    assert!(
                        err <= 1e-10,
                        "{kind:?} c_s={c_s} f_d={f_d}: {err:e}\n{x:?}\n{x_ref:?}"
                    );
                }
            }
        }
    }

    /// One 1 s step across the bump equals 1000 steps of 1 ms (whose accumulated time lands
    /// within ulps of both edges) and 1429 steps of 0.7 ms (edges inside steps).
    /// Tolerance 1e-11 relative.
    #[test]
    fn one_big_step_across_a_bump_equals_many_small_steps() {
        let p = CarParameters { c_s: 800.0, ..CAR };
        let r = road(RoadKind::SquareBump);
        let x0 = [0.0; 4];
        let big = Propagator::new().advance(&p, x0, 120.0, &r, 0.0, 0.0, 1.0);
        for &(n, h) in &[(1000usize, 1e-3), (1429, 0.7e-3)] {
            let mut prop = Propagator::new();
            let mut x = x0;
            let mut t = 0.0;
            for _ in 0..n {
                x = prop.advance(&p, x, 120.0, &r, 0.0, t, h);
                t += h; // accumulated like a master does, with rounding
            }
            // the 0.7 ms run ends at 1.0003 s: finish the comparison at exactly that time
            let big_n = Propagator::new().advance(&p, x0, 120.0, &r, 0.0, 0.0, t);
            let err = state_error(&x, &big_n);
            assert!(err <= 1e-11, "n={n}: {err:e}");
            if n == 1000 {
                assert!(state_error(&x, &big) <= 1e-11);
            }
            assert!(prop.cached_matrices() <= CACHE_SIZE);
        }
    }

    /// Steps that end a few ulps before / after an edge: the result equals stepping exactly
    /// onto the edge (1e-11 relative: a different split, so different rounding). An edge
    /// 1e-13 s off (inside the 1e-12 tolerance) is moved by that much: error bounded by 1e-13 s
    /// of the 5 cm road jump (1e-9 relative). No micro-step: a step that ends 1e-13 s before
    /// the edge builds one matrix only, and the next one sees the new road from its start.
    #[test]
    fn edges_within_tolerance_snap_to_the_step_end() {
        let p = CAR;
        let r = road(RoadKind::Step);
        let x0 = [0.01, 0.0, 0.0, 0.0];
        let exact = {
            let mut prop = Propagator::new();
            let x = prop.advance(&p, x0, 0.0, &r, 0.0, 0.0, 0.3);
            prop.advance(&p, x, 0.0, &r, 0.0, 0.3, 0.2)
        };
        let below = f64::from_bits(0.3f64.to_bits() - 3);
        let above = f64::from_bits(0.3f64.to_bits() + 3);
        for &(t_mid, tol) in &[
            (below, 1e-11),
            (above, 1e-11),
            (0.3 - 1e-13, 1e-9),
            (0.3 + 1e-13, 1e-9),
        ] {
            let mut prop = Propagator::new();
            let x = prop.advance(&p, x0, 0.0, &r, 0.0, 0.0, t_mid);
            let x = prop.advance(&p, x, 0.0, &r, 0.0, t_mid, 0.5 - t_mid);
            let err = state_error(&x, &exact);
            assert!(err <= tol, "t_mid={t_mid}: {err:e}");
        }
        // a step ending just before the edge does not see the step road (no micro-step)...
        let mut prop = Propagator::new();
        let x = prop.advance(&p, [0.0; 4], 0.0, &r, 0.0, 0.0, 0.3 - 1e-13);
        assert_eq!(x, [0.0; 4]);
        assert_eq!(prop.cached_matrices(), 1);
        // ...and a step starting just before it sees the step from its start
        let x = prop.advance(&p, [0.0; 4], 0.0, &r, 0.0, 0.3 - 1e-13, 0.1);
        let on_edge = Propagator::new().advance(&p, [0.0; 4], 0.0, &r, 0.0, 0.3, 0.1);
        assert_eq!(x, on_edge);
    }

    /// Undamped free response started on each mode shape phi of K phi = lambda M phi
    /// (lambda from `undamped_frequencies`) stays phi*cos(omega t): checked over 2 s to 1e-9
    /// relative. Frequencies also checked against nalgebra's symmetric eigen-solver (1e-12).
    #[test]
    fn free_response_oscillates_at_the_undamped_frequencies() {
        let p = CAR;
        let (f1, f2) = undamped_frequencies(&p);
        assert!(f1 < f2);
        // independent check: eigenvalues of M^-1/2 K M^-1/2
        let kk = nalgebra::Matrix2::new(p.k, -p.k, -p.k, p.k + p.k_t);
        let m = nalgebra::Matrix2::new(1.0 / p.m_b.sqrt(), 0.0, 0.0, 1.0 / p.m_w.sqrt());
        let eig = (m * kk * m).symmetric_eigenvalues();
        let mut f_ref: Vec<f64> = eig.iter().map(|l| l.sqrt() / TAU).collect();
        f_ref.sort_by(f64::total_cmp);
        assert!(
            ((f1 - f_ref[0]) / f_ref[0]).abs() <= 1e-12,
            "{f1} vs {}",
            f_ref[0]
        );
        assert!(
            ((f2 - f_ref[1]) / f_ref[1]).abs() <= 1e-12,
            "{f2} vs {}",
            f_ref[1]
        );
        // the paper's car: body bounce sqrt(k k_t/(k + k_t)/m_b)/2pi ~ 0.89 Hz,
        // wheel hop sqrt((k + k_t)/m_w)/2pi ~ 7.68 Hz
        assert!(
            (0.88..0.90).contains(&f1) && (7.6..7.8).contains(&f2),
            "{f1} {f2}"
        );

        let r = road(RoadKind::External);
        for f in [f1, f2] {
            let omega = TAU * f;
            let lambda = omega * omega;
            let (phi_b, phi_w) = (0.01, 0.01 * (p.k - lambda * p.m_b) / p.k);
            let mut prop = Propagator::new();
            let mut x = [phi_b, 0.0, phi_w, 0.0];
            let h = 1e-3;
            for i in 1..=2000 {
                x = prop.advance(&p, x, 0.0, &r, 0.0, (i - 1) as f64 * h, h);
                let t = i as f64 * h;
                let (c, s) = ((omega * t).cos(), (omega * t).sin());
                let expected = [phi_b * c, -phi_b * omega * s, phi_w * c, -phi_w * omega * s];
                let scale_z = phi_b.abs().max(phi_w.abs());
                for j in 0..4 {
                    let scale = if j % 2 == 0 { scale_z } else { scale_z * omega };
                    assert!(
                        (x[j] - expected[j]).abs() <= 1e-9 * scale,
                        "f={f} t={t} j={j}"
                    );
                }
            }
        }
    }

    /// c_s = 0, F_d = 0, still road: mechanical energy constant to 1e-12 relative (max over
    /// the run) for 10^4 steps of 1 ms, 10^3 steps of 10 ms and one 1 s step; 1e-11 for one
    /// 10 s step (squarings in the exponential). Measured: ~5e-15 after 10^4 steps of 1 ms,
    /// thanks to the increment form (a plain `Phi` gives ~1.5e-12 there).
    #[test]
    fn energy_is_conserved_without_damping() {
        let p = CAR;
        let r = road(RoadKind::External);
        let x0 = [0.02, 0.1, -0.01, 0.3];
        let e0 = mechanical_energy(&p, &x0, 0.0);
        for &(n, h, tol) in &[
            (10_000, 1e-3, 1e-12),
            (1000, 1e-2, 1e-12),
            (1, 1.0, 1e-12),
            (1, 10.0, 1e-11),
        ] {
            let mut prop = Propagator::new();
            let mut x = x0;
            let mut worst: f64 = 0.0;
            for i in 0..n {
                x = prop.advance(&p, x, 0.0, &r, 0.0, i as f64 * h, h);
                worst = worst.max(((mechanical_energy(&p, &x, 0.0) - e0) / e0).abs());
            }
            assert!(worst <= tol, "h={h}: energy drift {worst:e}");
            // fixed steps at drifting t0 reuse one matrix
            assert_eq!(prop.cached_matrices(), 1);
            // and the state really moved (not a trivially conserved identity map)
            assert!((x[0] - x0[0]).abs() > 1e-3);
        }
    }

    /// c_s > 0, F_d = 0, still road: energy never increases from one 1 ms step to the next
    /// (slack 1e-13 relative for rounding) and has decayed by > 99.9 % after 5 s.
    #[test]
    fn energy_decreases_with_passive_damping() {
        let p = CarParameters { c_s: 1500.0, ..CAR };
        let r = road(RoadKind::External);
        let mut x = [0.02, 0.1, -0.01, 0.3];
        let e0 = mechanical_energy(&p, &x, 0.0);
        let mut e_prev = e0;
        let mut prop = Propagator::new();
        for i in 0..5000 {
            x = prop.advance(&p, x, 0.0, &r, 0.0, i as f64 * 1e-3, 1e-3);
            let e = mechanical_energy(&p, &x, 0.0);
            assert!(e <= e_prev * (1.0 + 1e-13), "step {i}: {e} > {e_prev}");
            e_prev = e;
        }
        assert!(e_prev < 1e-3 * e0);
    }

    /// Constant road height h0 (external input) and constant F_d: the damped car settles at
    /// z_w = h0, z_b = h0 - F_d/k (zero F_d: z_b = z_w = h0). Tolerance 1e-10 m, 1e-10 m/s.
    #[test]
    fn settles_at_static_equilibrium_under_constant_road() {
        let p = CarParameters { c_s: 1500.0, ..CAR };
        let r = road(RoadKind::External);
        let h0 = 0.04;
        for &f_d in &[0.0, 200.0] {
            let mut prop = Propagator::new();
            let mut x = [0.0; 4];
            for i in 0..4000 {
                x = prop.advance(&p, x, f_d, &r, h0, i as f64 * 0.01, 0.01);
            }
            let expected = [h0 - f_d / p.k, 0.0, h0, 0.0];
            for j in 0..4 {
                assert!(
                    (x[j] - expected[j]).abs() <= 1e-10,
                    "f_d={f_d} j={j}: {x:?}"
                );
            }
        }
    }

    /// Step road of 5 cm at 0.3 s: after 40 s the car sits on the step, z_b = z_w = 0.05
    /// (1e-10 m, 1e-10 m/s), whether reached by 10 ms steps or by one 40 s step.
    #[test]
    fn step_road_final_state_is_the_step_height() {
        let p = CarParameters { c_s: 1500.0, ..CAR };
        let r = road(RoadKind::Step);
        let mut prop = Propagator::new();
        let mut x = [0.0; 4];
        for i in 0..4000 {
            x = prop.advance(&p, x, 0.0, &r, 0.0, i as f64 * 0.01, 0.01);
        }
        let one = Propagator::new().advance(&p, [0.0; 4], 0.0, &r, 0.0, 0.0, 40.0);
        for y in [x, one] {
            let expected = [0.05, 0.0, 0.05, 0.0];
            for j in 0..4 {
                assert!((y[j] - expected[j]).abs() <= 1e-10, "{y:?}");
            }
        }
    }

    /// The cache is keyed by parameters: changing them gives the new parameters' answer
    /// (bitwise equal to a fresh propagator), with one matrix per (h, omega) kept.
    #[test]
    fn cache_is_invalidated_when_parameters_change() {
        let r = road(RoadKind::Sine);
        let x0 = [0.01, 0.0, 0.0, 0.0];
        let stiff = CarParameters { k: 20000.0, ..CAR };
        let mut prop = Propagator::new();
        let a = prop.advance(&CAR, x0, 0.0, &r, 0.0, 1.0, 0.01);
        let b = prop.advance(&CAR, x0, 0.0, &r, 0.0, 1.0, 0.01);
        assert_eq!(a, b);
        assert_eq!(prop.cached_matrices(), 1);
        let c = prop.advance(&stiff, x0, 0.0, &r, 0.0, 1.0, 0.01);
        assert_eq!(
            c,
            Propagator::new().advance(&stiff, x0, 0.0, &r, 0.0, 1.0, 0.01)
        );
        assert_ne!(a, c);
        assert_eq!(prop.cached_matrices(), 1);
    }

    /// Degenerate input never panics: zero mass or infinite step give NaN, h <= 0 is a no-op.
    #[test]
    fn degenerate_inputs_do_not_panic() {
        let r = road(RoadKind::SquareBump);
        let x0 = [0.01, 0.0, 0.0, 0.0];
        let mut prop = Propagator::new();
        assert_eq!(prop.advance(&CAR, x0, 0.0, &r, 0.0, 0.0, 0.0), x0);
        assert_eq!(prop.advance(&CAR, x0, 0.0, &r, 0.0, 0.0, -1.0), x0);
        assert_eq!(prop.advance(&CAR, x0, 0.0, &r, 0.0, 0.0, f64::NAN), x0);
        let massless = CarParameters { m_w: 0.0, ..CAR };
        assert!(prop.advance(&massless, x0, 0.0, &r, 0.0, 0.0, 0.01)[0].is_nan());
        assert!(prop.advance(&CAR, x0, 0.0, &r, 0.0, 0.0, f64::INFINITY)[0].is_nan());
        // very long steps stay finite and settle (undamped: bounded by the energy)
        let x = prop.advance(&CAR, x0, 0.0, &road(RoadKind::External), 0.0, 0.0, 1e6);
        let e = mechanical_energy(&CAR, &x, 0.0);
        assert!(
            e.is_finite() && e <= 2.0 * mechanical_energy(&CAR, &x0, 0.0),
            "{x:?}"
        );
    }

    // --- advance_ramp (linear F_d and external z_r over a step) ----------------------------

    /// RK4 on `derivatives` with F_d(t) = f0 + gf (t - t0) and external z_r(t) = z0 + gz (t - t0)
    /// (ignored unless the road is external), split at the road edges like [`rk4`].
    #[allow(clippy::too_many_arguments)]
    fn rk4_ramp(p: &CarParameters, x0: [f64; 4], (f0, gf): (f64, f64), road: &Road, (z0, gz): (f64, f64), t0: f64, t1: f64, dt: f64) -> [f64; 4] {
        let mut edges = vec![t0];
        let mut t = t0;
        while let Some(e) = road.next_discontinuity(t) {
            if e >= t1 {
                break;
            }
            edges.push(e);
            t = e;
        }
        edges.push(t1);
        let mut x = x0;
        for piece in edges.windows(2) {
            let (a, b) = (piece[0], piece[1]);
            let zr = |t: f64| {
                let ext = z0 + gz * (t - t0);
                if t < b || road.kind == RoadKind::Sine || road.kind == RoadKind::External {
                    road.z_r(t, ext)
                } else {
                    road.z_r(a, ext)
                }
            };
            let f = |t: f64, x: &[f64; 4]| derivatives(p, x, f0 + gf * (t - t0), zr(t));
            let n = ((b - a) / dt).ceil().max(1.0) as usize;
            let h = (b - a) / n as f64;
            for i in 0..n {
                let t = a + i as f64 * h;
                let add = |x: &[f64; 4], k: &[f64; 4], s: f64| std::array::from_fn::<f64, 4, _>(|j| x[j] + s * k[j]);
                let k1 = f(t, &x);
                let k2 = f(t + 0.5 * h, &add(&x, &k1, 0.5 * h));
                let k3 = f(t + 0.5 * h, &add(&x, &k2, 0.5 * h));
                // last stage of the piece: left limit of the road (see rk4)
                let t4 = if i + 1 == n { b } else { t + h };
                let k4 = {
                    let xs = add(&x, &k3, h);
                    let z = if i + 1 == n && road.kind != RoadKind::Sine && road.kind != RoadKind::External {
                        road.z_r(a, 0.0)
                    } else {
                        zr(t4)
                    };
                    derivatives(p, &xs, f0 + gf * (t4 - t0), z)
                };
                x = std::array::from_fn(|j| x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
            }
        }
        x
    }

    /// No rates: advance_ramp is advance, bit for bit, on every road and across edges.
    #[test]
    fn advance_ramp_without_rates_is_advance() {
        for kind in [RoadKind::External, RoadKind::SquareBump, RoadKind::Step, RoadKind::Sine] {
            let r = road(kind);
            let x0 = [0.004, -0.03, -0.002, 0.05];
            for &(t0, h) in &[(0.0, 1e-3), (0.29, 0.02), (0.25, 0.3), (1.0, 7e-3)] {
                let a = Propagator::new().advance(&CAR, x0, 120.0, &r, 0.01, t0, h);
                let b = Propagator::new().advance_ramp(&CAR, x0, (120.0, 0.0), &r, (0.01, 0.0), t0, h);
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{kind:?} t0={t0} h={h}");
            }
        }
    }

    /// One advance_ramp over 1.2 s (with the edges of bump/step inside) vs RK4 with
    /// dt = 2e-5 s. F_d ramps by 2000 N/s, the external road by 0.05 m/s. Every road kind,
    /// c_s in {0, 1500}. Tolerance 1e-10 relative (state_error).
    #[test]
    fn advance_ramp_matches_fine_rk4() {
        let x0 = [0.004, -0.03, -0.002, 0.05];
        for kind in [RoadKind::External, RoadKind::SquareBump, RoadKind::Step, RoadKind::Sine] {
            for &c_s in &[0.0, 1500.0] {
                for &(f, gf, gz) in &[(0.0, 2000.0, 0.05), (350.0, -900.0, -0.02), (10.0, 0.0, 0.05)] {
                    let p = CarParameters { c_s, ..CAR };
                    let r = road(kind);
                    let (t0, t1) = (0.1, 1.3);
                    let x = Propagator::new().advance_ramp(&p, x0, (f, gf), &r, (0.013, gz), t0, t1 - t0);
                    let x_ref = rk4_ramp(&p, x0, (f, gf), &r, (0.013, gz), t0, t1, 2e-5);
                    let err = state_error(&x, &x_ref);
                    assert!(err <= 1e-10, "{kind:?} c_s={c_s} gf={gf} gz={gz}: {err:e}\n{x:?}\n{x_ref:?}");
                }
            }
        }
    }

    /// A master stepping F_d(t) = 100 + 5000 t as value + rate at each of 1000 steps of 1 ms
    /// (across both bump edges) gets the same state as one ramped 1 s step (1e-11 relative),
    /// and the rate cache stays bounded.
    #[test]
    fn many_ramped_steps_equal_one_big_ramped_step() {
        let p = CarParameters { c_s: 800.0, ..CAR };
        let r = road(RoadKind::SquareBump);
        let big = Propagator::new().advance_ramp(&p, [0.0; 4], (100.0, 5000.0), &r, (0.0, 0.0), 0.0, 1.0);
        let mut prop = Propagator::new();
        let mut x = [0.0; 4];
        let h = 1e-3;
        for i in 0..1000 {
            let t = i as f64 * h;
            x = prop.advance_ramp(&p, x, (100.0 + 5000.0 * t, 5000.0), &r, (0.0, 0.0), t, h);
        }
        let err = state_error(&x, &big);
        assert!(err <= 1e-11, "{err:e}");
        assert!(prop.ramp_cache.len() <= CACHE_SIZE && prop.cached_matrices() <= CACHE_SIZE);
        // a parameter change clears both caches
        let _ = prop.advance_ramp(&CAR, x, (1.0, 1.0), &r, (0.0, 0.0), 1.0, h);
        assert_eq!((prop.ramp_cache.len(), prop.cached_matrices()), (1, 1));
    }

    /// Rate transition on its own: with a pure F_d rate g from rest and a still road, the
    /// response equals the zero-order-hold responses integrated: x_ramp(h) =
    /// integral_0^h x_step(s) ds * g / F (superposition of steps), checked against a
    /// 2000-panel Simpson rule of the exact step response (1e-9 relative).
    #[test]
    fn rate_transition_is_the_integral_of_the_step_response() {
        let r = road(RoadKind::External);
        let h = 0.05;
        let ramp = Propagator::new().advance_ramp(&CAR, [0.0; 4], (0.0, 1.0), &r, (0.0, 0.0), 0.0, h);
        let mut prop = Propagator::new();
        let n = 2000;
        let ds = h / n as f64;
        let mut acc = [0.0; 4];
        for i in 0..=n {
            let s = i as f64 * ds;
            let wgt = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            let y = if s > 0.0 { prop.advance(&CAR, [0.0; 4], 1.0, &r, 0.0, 0.0, s) } else { [0.0; 4] };
            for j in 0..4 {
                acc[j] += wgt * y[j] * ds / 3.0;
            }
        }
        let err = state_error(&ramp, &acc);
        assert!(err <= 1e-9, "{err:e}: {ramp:?} vs {acc:?}");
    }
}
