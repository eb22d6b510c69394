//! FMI overhead of the damper: `cargo bench -p fmu-master --bench overhead_damper [-- --out FILE] [--quick]`.
//! See benches/common.rs. Input: piston velocity 0.1 m/s * sin(2 pi t) sampled at 1 ms,
//! coil voltage 1 V; output: F.
mod common;
use common::*;
use fmi2_export::Model;
use fmi2_export::instance::model_with_start_values;
use fmu_master::bench::{emit, quick, time_per_iter};
use mr_damper::MrDamper;
use std::f64::consts::TAU;
use std::hint::black_box;

fn main() {
    let (iters, reps) = if quick() { (100_000, 3) } else { (1_000_000, 9) };
    let inputs: Vec<f64> = (0..N_IN).map(|i| 0.1 * (TAU * i as f64 * H).sin()).collect();
    let rates: Vec<f64> = (0..N_IN).map(|i| 0.1 * TAU * (TAU * i as f64 * H).cos()).collect();
    let mut m = model_with_start_values::<MrDamper>();
    m.u = 1.0;
    m.initialize(0.0);
    let mut k = 0u64;
    let native = time_per_iter(
        |n| {
            for _ in 0..n {
                m.v_rel = inputs[(k as usize) & (N_IN - 1)];
                m.do_step(k as f64 * H, H).unwrap();
                black_box(m.force());
                k += 1;
            }
        },
        iters,
        reps,
    );
    let native_ramp = time_per_iter(
        |n| {
            for _ in 0..n {
                let j = (k as usize) & (N_IN - 1);
                m.v_rel = inputs[j];
                m.v_rel_der = rates[j];
                m.do_step(k as f64 * H, H).unwrap();
                black_box(m.force());
                black_box(m.force_rate());
                k += 1;
            }
        },
        iters,
        reps,
    );
    let (_fmu, s) = instance("mr_damper.fmu", &[("u", "1")]);
    let mut rows = vec![
        Row { name: "native_cycle", what: "in-process: set v_rel, MrDamper::do_step, read F", t: native },
        Row { name: "native_cycle_ramp", what: "in-process: set v_rel and dv_rel/dt, do_step (ramp), read F and dF/dt", t: native_ramp },
    ];
    rows.extend(c_abi_rows(&s, "v_rel", "F", &inputs, &rates, iters, reps));
    emit(&report("mr_damper", rows));
}
