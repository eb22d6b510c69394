//! Scale: a fleet of quarter cars, each driven by its own damper, in one process.
//! `cargo bench -p fmu-master --bench fleet [-- --out FILE] [--quick]`.
//!
//! * memory per instance: glibc heap in use (`mallinfo2`, counts the FMUs' allocations too)
//!   and RSS, before and after instantiating and initializing 1000 cars and 1000 dampers, and
//!   after their first step (the car's transition-matrix cache is filled lazily);
//! * cost vs number of instances: N = 1, 10, 100, 1000 car+damper pairs, 1 s of the bump
//!   scenario at 1 ms (zero-order hold, nothing recorded), ns per pair-step;
//! * cost vs simulated time: N = 1000 pairs, T = 0.25, 0.5, 1, 2 s.
//!
//! All pairs are one `System` (2N components, 2N connections) stepped together by the master;
//! the coil voltage differs per pair (0..2 V) so the dampers do not all compute the same.
//! Times are the thread CPU time of the stepping loop (median of `reps` runs).

use fmu_master::bench::{Json, dist, emit, heap_in_use, load_average, quick, rss_bytes};
use fmu_master::fmu::Fmu;
use fmu_master::system::{Interpolation, Options, Record, System, SystemBuilder};
use std::sync::Arc;

fn fleet(car: &Arc<Fmu>, damper: &Arc<Fmu>, n: usize, t_end: f64) -> System {
    let mut b = SystemBuilder::new();
    for i in 0..n {
        b = b.instance(&format!("car{i}"), car).unwrap().instance(&format!("damper{i}"), damper).unwrap();
        b = b
            .connect(&format!("car{i}.v_rel"), &format!("damper{i}.v_rel"))
            .connect(&format!("damper{i}.F"), &format!("car{i}.F_d"))
            .param(&format!("car{i}.road"), "1")
            .param(&format!("damper{i}.u"), &format!("{}", 2.0 * i as f64 / n.max(2) as f64));
    }
    b.build(0.0, Some(t_end)).unwrap()
}

/// Thread CPU time of the stepping loop [s].
fn run(sys: &mut System, t_end: f64) -> f64 {
    let o = Options { t0: 0.0, t_end, h: 1e-3, interpolation: Interpolation::Zoh, record: Record::None, every: 1 };
    sys.simulate(&o).unwrap().cpu
}

fn main() {
    fmu_master::init_logging(false);
    let quick = quick();
    let reps = if quick { 1 } else { 5 };
    let car = Fmu::load(dist().join("quarter_car.fmu")).expect("dist/quarter_car.fmu (run ./scripts/build)");
    let damper = Fmu::load(dist().join("mr_damper.fmu")).expect("dist/mr_damper.fmu");
    let load0 = load_average();

    // --- memory per instance ---------------------------------------------------------------
    let n_mem = 1000;
    let mut mem = Vec::new();
    for (label, fmu) in [("quarter_car", &car), ("mr_damper", &damper)] {
        let (h0, r0) = (heap_in_use(), rss_bytes());
        let mut b = SystemBuilder::new();
        for i in 0..n_mem {
            b = b.instance(&format!("x{i}"), fmu).unwrap();
        }
        let mut sys = b.build(0.0, Some(1.0)).unwrap();
        let (h1, r1) = (heap_in_use(), rss_bytes());
        let o = Options { t0: 0.0, t_end: 2e-3, h: 1e-3, interpolation: Interpolation::Zoh, record: Record::None, every: 1 };
        sys.simulate(&o).unwrap();
        let (h2, r2) = (heap_in_use(), rss_bytes());
        let per = |a: usize, b: usize| (b as f64 - a as f64) / n_mem as f64;
        eprintln!(
            "{label}: heap {:.0} B/instance after initialization, {:.0} B after the first steps; RSS {:.0} / {:.0} B/instance",
            per(h0, h1),
            per(h0, h2),
            per(r0, r1),
            per(r0, r2)
        );
        mem.push(Json::obj(vec![
            ("fmu", label.into()),
            ("instances", n_mem.into()),
            ("heap_bytes_per_instance_initialized", per(h0, h1).into()),
            ("heap_bytes_per_instance_stepped", per(h0, h2).into()),
            ("rss_bytes_per_instance_initialized", per(r0, r1).into()),
            ("rss_bytes_per_instance_stepped", per(r0, r2).into()),
        ]));
        drop(sys);
    }

    // --- cost vs number of pairs -----------------------------------------------------------
    let t1 = 1.0;
    let mut by_n = Vec::new();
    for n in [1usize, 10, 100, 1000] {
        let mut walls: Vec<f64> = (0..reps).map(|_| run(&mut fleet(&car, &damper, n, t1), t1)).collect();
        walls.sort_by(f64::total_cmp);
        let (med, best) = (walls[walls.len() / 2], walls[0]);
        let per_pair_step = med / (n as f64 * t1 / 1e-3) * 1e9;
        eprintln!("N = {n:5} pairs, T = {t1} s: {:.1} ms CPU (best {:.1}), {per_pair_step:.0} ns per pair-step", med * 1e3, best * 1e3);
        by_n.push(Json::obj(vec![("pairs", n.into()), ("t_end", t1.into()), ("cpu_median_s", med.into()), ("cpu_best_s", best.into()), ("ns_per_pair_step", per_pair_step.into())]));
    }

    // --- cost vs simulated time (N = 1000) -------------------------------------------------
    let n = 1000;
    let mut by_t = Vec::new();
    for t in [0.25, 0.5, 1.0, 2.0] {
        let mut walls: Vec<f64> = (0..reps).map(|_| run(&mut fleet(&car, &damper, n, t), t)).collect();
        walls.sort_by(f64::total_cmp);
        let med = walls[walls.len() / 2];
        let per_pair_step = med / (n as f64 * t / 1e-3) * 1e9;
        eprintln!("N = {n} pairs, T = {t} s: {:.1} ms CPU, {per_pair_step:.0} ns per pair-step", med * 1e3);
        by_t.push(Json::obj(vec![("pairs", n.into()), ("t_end", t.into()), ("cpu_median_s", med.into()), ("cpu_best_s", walls[0].into()), ("ns_per_pair_step", per_pair_step.into())]));
    }
    emit(&Json::obj(vec![
        ("memory", Json::Arr(mem)),
        ("by_instances", Json::Arr(by_n)),
        ("by_time", Json::Arr(by_t)),
        ("reps", reps.into()),
        ("load_average", Json::Arr(vec![load0.into(), load_average().into()])),
    ]));
}
