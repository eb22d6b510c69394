//! Threads and several copies of the libraries in one process.
//!
//! * 8 threads, each with its own damper + quarter-car pair (different road and voltage per
//!   thread), step concurrently for 10^6 coupled steps; every thread's trajectory (a hash of
//!   the bits of every exchanged value at every step, and the final outputs) is identical to
//!   the same run done single-threaded before.
//! * 8 threads create, step, snapshot, serialize, restore and free instances concurrently.
//! * Both FMUs loaded twice into one process from two different paths (two extractions, two
//!   `dlopen`s): the copies run concurrently with identical results, a state serialized by one
//!   copy restores in the other, and a copy can be unloaded and loaded again (the "crash on
//!   the second run" of other exporters), 20 times.
//!
//! `RELIABILITY_THREADS` (default 8) and `RELIABILITY_THREAD_STEPS` (default 1_000_000).

#[path = "reliability_common.rs"]
mod rcommon;

use rcommon::{Fnv, Lib, Slave, env_or, figure, lib, vr};
use std::sync::Barrier;

/// The outcome of one coupled run.
#[derive(Clone, Debug, PartialEq)]
struct Run {
    hash: Fnv,
    last: Vec<f64>,
    time: f64,
}

struct Vrs {
    d_v: u32,
    d_u: u32,
    d_f: u32,
    c_fd: u32,
    c_vrel: u32,
    c_out: [u32; 4],
}

fn vrs() -> Vrs {
    Vrs {
        d_v: vr("mr_damper", "v_rel"),
        d_u: vr("mr_damper", "u"),
        d_f: vr("mr_damper", "F"),
        c_fd: vr("quarter_car", "F_d"),
        c_vrel: vr("quarter_car", "v_rel"),
        c_out: ["z_b", "z_w", "a_b", "F_tyre"].map(|v| vr("quarter_car", v)),
    }
}

/// Configuration `k`: road kind, bump start and coil voltage differ per `k`.
fn pair<'a>(car_lib: &'a Lib, damper_lib: &'a Lib, k: usize, label: &str) -> (Slave<'a>, Slave<'a>) {
    let car = Slave::new(car_lib, &format!("{label}-car-{k}"), false);
    let damper = Slave::new(damper_lib, &format!("{label}-damper-{k}"), false);
    car.init_with(0.0, |s| {
        s.set_int(vr("quarter_car", "road"), 1 + (k % 3) as i32);
        s.set(&[vr("quarter_car", "bump_start")], &[0.1 + 0.05 * k as f64]);
        s.set(&[vr("quarter_car", "road_frequency")], &[1.0 + 0.25 * k as f64]);
    });
    damper.init(0.0);
    damper.set(&[vrs().d_u], &[0.25 * k as f64]);
    (car, damper)
}

/// `n` coupled steps of 1 ms (car v_rel -> damper, damper F -> car, both step).
fn coupled(car: &Slave, damper: &Slave, v: &Vrs, from: usize, n: usize, hash: &mut Fnv) -> f64 {
    let h = 1e-3;
    let mut t = from as f64 * h;
    let mut x = [0.0];
    let mut f = [0.0];
    for _ in 0..n {
        assert_eq!(car.get_reals(&[v.c_vrel], &mut x), 0);
        assert_eq!(damper.set_reals(&[v.d_v], &x), 0);
        assert_eq!(damper.get_reals(&[v.d_f], &mut f), 0);
        assert_eq!(car.set_reals(&[v.c_fd], &f), 0);
        assert_eq!(damper.do_step(t, h), 0, "damper step at t = {t}: {:?}", damper.rec.all());
        assert_eq!(car.do_step(t, h), 0, "car step at t = {t}: {:?}", car.rec.all());
        hash.add(x[0]);
        hash.add(f[0]);
        t += h;
    }
    t
}

fn run_config(car_lib: &Lib, damper_lib: &Lib, k: usize, steps: usize, label: &str) -> Run {
    let v = vrs();
    let (car, damper) = pair(car_lib, damper_lib, k, label);
    let mut hash = Fnv::default();
    let t = coupled(&car, &damper, &v, 0, steps, &mut hash);
    let mut last = car.reals(&v.c_out);
    last.extend(damper.reals(&[v.d_f, vr("mr_damper", "w"), vr("mr_damper", "E_dissipated")]));
    assert!(last.iter().all(|x| x.is_finite()), "config {k}: {last:?}");
    assert_eq!(car.time().to_bits(), t.to_bits());
    Run { hash, last, time: t }
}

#[test]
fn eight_threads_step_concurrently_and_match_the_single_threaded_run() {
    let threads: usize = env_or("RELIABILITY_THREADS", 8);
    let steps: usize = env_or("RELIABILITY_THREAD_STEPS", 1_000_000);
    let (car, damper) = (lib("quarter_car"), lib("mr_damper"));
    let v = vrs();
    let _ = v.d_u;
    let t0 = std::time::Instant::now();
    let reference: Vec<Run> = (0..threads).map(|k| run_config(car, damper, k, steps, "single")).collect();
    let t_single = t0.elapsed().as_secs_f64();
    for a in 0..threads {
        for b in a + 1..threads {
            assert_ne!(reference[a].hash, reference[b].hash, "configurations {a} and {b} give the same run: the comparison would not see a mix-up");
        }
    }
    let t1 = std::time::Instant::now();
    let barrier = Barrier::new(threads);
    let concurrent: Vec<Run> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads)
            .map(|k| {
                let barrier = &barrier;
                s.spawn(move || {
                    barrier.wait();
                    run_config(car, damper, k, steps, "threaded")
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("a stepping thread panicked")).collect()
    });
    let t_multi = t1.elapsed().as_secs_f64();
    for k in 0..threads {
        assert_eq!(concurrent[k], reference[k], "thread {k}: the concurrent run differs from the single-threaded one");
    }
    figure(&format!(
        "threads: {threads} threads x {steps} coupled steps (car + damper, 4 exchanges + 2 fmi2DoStep per step), bit-identical to the single-threaded run; {:.1} s single-threaded, {:.1} s concurrent",
        t_single, t_multi
    ));
}

#[test]
fn instances_and_states_churn_concurrently() {
    let threads: usize = env_or("RELIABILITY_THREADS", 8);
    let rounds: usize = env_or("RELIABILITY_CHURN_ROUNDS", 300);
    let (car, damper) = (lib("quarter_car"), lib("mr_damper"));
    let v = vrs();
    // One round: a pair, 50 steps, state saved and serialized, 50 more steps, a new pair
    // restored from the bytes re-runs the last 50 steps: equal hashes; everything freed.
    let round = |k: usize| -> (Fnv, Fnv) {
        let (c1, d1) = pair(car, damper, k, "churn");
        let mut warm = Fnv::default();
        coupled(&c1, &d1, &v, 0, 50, &mut warm);
        let (sc, sd) = (c1.get_state(), d1.get_state());
        let (bc, bd) = (c1.serialize(sc), d1.serialize(sd));
        let mut a = Fnv::default();
        coupled(&c1, &d1, &v, 50, 50, &mut a);
        let (c2, d2) = (Slave::new(car, "churn-c2", false), Slave::new(damper, "churn-d2", false));
        let (mut rc, mut rd) = (std::ptr::null_mut(), std::ptr::null_mut());
        c2.ok(c2.deserialize(&bc, &mut rc), "fmi2DeSerializeFMUstate car");
        d2.ok(d2.deserialize(&bd, &mut rd), "fmi2DeSerializeFMUstate damper");
        c2.set_state(rc);
        d2.set_state(rd);
        let mut b = Fnv::default();
        coupled(&c2, &d2, &v, 50, 50, &mut b);
        // States are freed with their instances (sc, sd, rc, rd are not freed explicitly).
        (a, b)
    };
    let expected: Vec<Fnv> = (0..threads).map(|k| round(k).0).collect();
    let barrier = Barrier::new(threads);
    std::thread::scope(|s| {
        for k in 0..threads {
            let (barrier, round, expected) = (&barrier, &round, &expected);
            s.spawn(move || {
                barrier.wait();
                for r in 0..rounds {
                    let (a, b) = round(k);
                    assert_eq!(a, expected[k], "thread {k} round {r}: run differs");
                    assert_eq!(b, a, "thread {k} round {r}: the restored run differs");
                }
            });
        }
    });
    figure(&format!("threads: {threads} threads x {rounds} rounds of instantiate/step/serialize/restore/free, all bit-identical"));
}

#[test]
fn both_fmus_loaded_twice_from_two_paths() {
    let v = vrs();
    let steps = 20_000;
    let (car_a, damper_a) = (lib("quarter_car"), lib("mr_damper"));
    let reference = run_config(car_a, damper_a, 3, steps, "path-a");
    let (car_b, damper_b) = (Lib::open("quarter_car"), Lib::open("mr_damper"));
    for (a, b) in [(car_a, &car_b), (damper_a, &damper_b)] {
        assert_ne!(a.so_path, b.so_path);
        assert_eq!(a.guid, b.guid);
        assert_ne!(a.api.fmi2DoStep as usize, b.api.fmi2DoStep as usize, "{}: the second path did not load a second copy", a.name);
    }
    // Both copies at once, in two threads.
    let (ra, rb) = std::thread::scope(|s| {
        let ha = s.spawn(|| run_config(car_a, damper_a, 3, steps, "path-a2"));
        let hb = s.spawn(|| run_config(&car_b, &damper_b, 3, steps, "path-b"));
        (ha.join().unwrap(), hb.join().unwrap())
    });
    assert_eq!(ra, reference, "copy A, concurrently with copy B");
    assert_eq!(rb, reference, "copy B");
    // A state of copy A restores in copy B and continues bit-identically.
    let (ca, da) = pair(car_a, damper_a, 5, "xfer-a");
    let mut h = Fnv::default();
    coupled(&ca, &da, &v, 0, 500, &mut h);
    let (bc, bd) = (ca.state_bytes(), da.state_bytes());
    let mut cont_a = Fnv::default();
    coupled(&ca, &da, &v, 500, 1500, &mut cont_a);
    let (cb, db) = (Slave::new(&car_b, "xfer-b-car", false), Slave::new(&damper_b, "xfer-b-damper", false));
    let (mut sc, mut sd) = (std::ptr::null_mut(), std::ptr::null_mut());
    cb.ok(cb.deserialize(&bc, &mut sc), "deserialize car state of copy A in copy B");
    db.ok(db.deserialize(&bd, &mut sd), "deserialize damper state of copy A in copy B");
    cb.set_state(sc);
    db.set_state(sd);
    let mut cont_b = Fnv::default();
    coupled(&cb, &db, &v, 500, 1500, &mut cont_b);
    assert_eq!(cont_a, cont_b, "state of copy A continued in copy B");
    drop((cb, db));
    // Unload copy B, load a fresh copy again, 20 times; each run identical.
    car_b.close();
    damper_b.close();
    let cycles = 20;
    for i in 0..cycles {
        let (c, d) = (Lib::open("quarter_car"), Lib::open("mr_damper"));
        let r = run_config(&c, &d, 3, 2000, &format!("reload-{i}"));
        assert_eq!(r.hash, run_config(car_a, damper_a, 3, 2000, "reload-ref").hash, "reload {i}");
        c.close();
        d.close();
    }
    figure(&format!(
        "two paths: both FMUs loaded twice (two extractions, two dlopen), {steps} coupled steps in each copy concurrently bit-identical, state moved between copies, {cycles} unload/reload cycles"
    ));
}
