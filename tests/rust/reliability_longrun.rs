//! Long runs: 10^7 steps per FMU with drifting communication step sizes
//! (`canHandleVariableCommunicationStepSize = true`).
//!
//! * The FMU's time is exactly what the master says: after every `fmi2DoStep(t, h)`,
//!   `fmi2LastSuccessfulTime == t + h` bit for bit (checked at every step), so the FMU adds no
//!   drift of its own; against the exact sum of the steps (compensated summation) the time is
//!   off by the master's own rounding only, which stays below the summation bound
//!   `gamma_n * sum|h|` and is reported.
//! * No growth in memory: heap in use (glibc `mallinfo2`) and the resident set size are sampled
//!   ten times after a warm-up; the heap must not grow by more than 64 KiB, the RSS by more than
//!   1 MiB.
//! * Every output stays finite.
//!
//! `RELIABILITY_LONG_STEPS` (default 10_000_000) sets the number of steps per FMU.

#[path = "reliability_common.rs"]
mod rcommon;

use rcommon::{Slave, SplitMix, env_or, figure, heap_in_use, lib, rss_bytes, vr};
use std::f64::consts::TAU;
use std::sync::Mutex;

/// The runs measure process-wide memory: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

/// Neumaier's compensated sum.
#[derive(Default)]
struct ExactSum {
    s: f64,
    c: f64,
}
impl ExactSum {
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }
    fn value(&self) -> f64 {
        self.s + self.c
    }
}

struct Report {
    steps: usize,
    distinct_h: usize,
    t_end: f64,
    drift: f64,
    bound: f64,
    heap: Vec<usize>,
    rss: Vec<usize>,
    secs: f64,
}

/// Drive `slave` for `n` steps; `h(i)` is the step size, `inputs(t, &mut values)` the inputs,
/// `outs` the outputs checked finite every 1024 steps.
fn drive(slave: &Slave, n: usize, h: impl Fn(usize) -> f64, in_vr: &[u32], inputs: impl Fn(f64, &mut [f64]), outs: &[u32]) -> Report {
    let api = &slave.lib.api;
    let mut t = 0.0f64;
    let mut exact = ExactSum::default();
    let mut sum_abs = 0.0;
    let mut u = vec![0.0; in_vr.len()];
    let mut y = vec![0.0; outs.len()];
    let mut heap = Vec::new();
    let mut rss = Vec::new();
    let mut max_drift = 0.0f64;
    let mut distinct = 0usize;
    let mut last_h = f64::NAN;
    let warm = n / 10;
    let t0 = std::time::Instant::now();
    for i in 0..n {
        let hi = h(i);
        if hi.to_bits() != last_h.to_bits() {
            distinct += 1;
            last_h = hi;
        }
        inputs(t, &mut u);
        let s = slave.set_reals(in_vr, &u);
        assert_eq!(s, 0, "{}: fmi2SetReal at step {i}: {:?}", slave.lib.name, slave.rec.all());
        let s = slave.do_step(t, hi);
        assert_eq!(s, 0, "{}: fmi2DoStep({t}, {hi}) at step {i}: {:?}", slave.lib.name, slave.rec.all());
        let want = t + hi;
        let mut ft = f64::NAN;
        unsafe { (api.fmi2GetRealStatus)(slave.c, integration_tests::fmi2_export::types::fmi2LastSuccessfulTime, &mut ft) };
        assert!(ft.to_bits() == want.to_bits(), "{}: after fmi2DoStep({t:e}, {hi:e}) at step {i} the FMU's time is {ft:e}, not {want:e}", slave.lib.name);
        t = want;
        exact.add(hi);
        sum_abs += hi.abs();
        if i % 1024 == 0 {
            assert_eq!(slave.get_reals(outs, &mut y), 0);
            assert!(y.iter().all(|x| x.is_finite()), "{}: non-finite output at step {i}: {y:?}", slave.lib.name);
            max_drift = max_drift.max((t - exact.value()).abs());
        }
        if i >= warm && (i - warm) % ((n - warm) / 10).max(1) == 0 {
            heap.push(heap_in_use());
            rss.push(rss_bytes());
        }
    }
    heap.push(heap_in_use());
    rss.push(rss_bytes());
    max_drift = max_drift.max((t - exact.value()).abs());
    let eps = f64::EPSILON / 2.0;
    let gamma = n as f64 * eps / (1.0 - n as f64 * eps);
    Report { steps: n, distinct_h: distinct, t_end: t, drift: max_drift, bound: gamma * sum_abs, heap, rss, secs: t0.elapsed().as_secs_f64() }
}

fn check(name: &str, r: &Report) {
    let growth = |v: &[usize]| v.iter().max().unwrap() - v.first().unwrap();
    let (hg, rg) = (growth(&r.heap), growth(&r.rss));
    figure(&format!(
        "long run {name}: {} steps ({} distinct step sizes) to t = {:.3} s in {:.1} s; FMU time == t + h at every step; drift against the exact sum of steps {:.2e} s (summation bound {:.2e} s); heap growth after warm-up {} B (samples {:?}), RSS growth {} KiB",
        r.steps,
        r.distinct_h,
        r.t_end,
        r.secs,
        r.drift,
        r.bound,
        hg,
        r.heap,
        rg / 1024
    ));
    assert!(r.drift <= r.bound, "{name}: time drift {:e} s beyond the rounding bound {:e} s", r.drift, r.bound);
    if std::env::var_os("RELIABILITY_UNDER_VALGRIND").is_some() {
        // memcheck's shadow memory grows the RSS and its allocator is invisible to mallinfo2;
        // it checks leaks itself.
        return;
    }
    assert!(hg <= 64 * 1024, "{name}: heap grew by {hg} bytes during the run: {:?}", r.heap);
    assert!(rg <= 1024 * 1024, "{name}: RSS grew by {} KiB during the run: {:?}", rg / 1024, r.rss);
}

/// The damper: every step a different size (a smooth drift plus jitter).
#[test]
fn damper_ten_million_steps_of_drifting_size() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let n: usize = env_or("RELIABILITY_LONG_STEPS", 10_000_000);
    let l = lib("mr_damper");
    let d = Slave::new(l, "long-damper", false);
    d.init(0.0);
    let in_vr = [vr("mr_damper", "v_rel"), vr("mr_damper", "u")];
    let outs = [vr("mr_damper", "F"), vr("mr_damper", "w"), vr("mr_damper", "P_coil"), vr("mr_damper", "E_dissipated")];
    // h in [0.5e-4, 1.5e-4] s, drifting with a period of 10^5 steps, jitter 1e-3 relative.
    let jitter: Vec<f64> = {
        let mut g = SplitMix(7);
        (0..4096).map(|_| g.range(-5e-4, 5e-4)).collect()
    };
    let h = |i: usize| 1e-4 * (1.0 + 0.5 * (TAU * i as f64 / 1e5).sin()) * (1.0 + jitter[i % 4096]);
    let r = drive(
        &d,
        n,
        h,
        &in_vr,
        |t, u| {
            u[0] = 0.15 * (TAU * 1.5 * t).sin();
            u[1] = 1.0 + (TAU * 0.1 * t).sin();
        },
        &outs,
    );
    check("mr_damper", &r);
}

/// The quarter car with the sine road: the step size drifts (a new value every 64 steps, a
/// transition matrix each), plus a stretch where every step has a new size.
#[test]
fn quarter_car_ten_million_steps_of_drifting_size() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let n: usize = env_or("RELIABILITY_LONG_STEPS", 10_000_000);
    let l = lib("quarter_car");
    let c = Slave::new(l, "long-car", false);
    c.init_with(0.0, |s| {
        s.set_int(vr("quarter_car", "road"), 3);
        s.set(&[vr("quarter_car", "c_s")], &[1500.0]);
    });
    let in_vr = [vr("quarter_car", "F_d")];
    let outs = ["z_b", "z_w", "v_b", "v_w", "a_b", "F_tyre"].map(|v| vr("quarter_car", v));
    let mut g = SplitMix(11);
    let every: Vec<f64> = (0..n.min(100_000)).map(|_| g.range(0.8, 1.2)).collect();
    let h = |i: usize| {
        if i < every.len() {
            1e-4 * every[i] // every step a new size
        } else {
            1e-4 * (1.0 + 0.5 * (TAU * (i / 64) as f64 / 997.0).sin())
        }
    };
    let r = drive(&c, n, h, &in_vr, |t, u| u[0] = 200.0 * (TAU * 2.0 * t).sin(), &outs);
    check("quarter_car", &r);
}
