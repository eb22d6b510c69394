//! FMI overhead of the quarter car: `cargo bench -p fmu-master --bench overhead_car [-- --out FILE] [--quick]`.
//! See benches/common.rs. Input: damper force 200 N * sin(2 pi t) sampled at 1 ms, road = the
//! default square bump (its edges fall in the first repetition only); output: v_rel.
mod common;
use common::*;
use fmi2_export::Model;
use fmi2_export::instance::model_with_start_values;
use fmu_master::bench::{emit, quick, time_per_iter};
use quarter_car::QuarterCar;
use std::f64::consts::TAU;
use std::hint::black_box;

fn main() {
    let (iters, reps) = if quick() { (100_000, 3) } else { (1_000_000, 9) };
    let inputs: Vec<f64> = (0..N_IN).map(|i| 200.0 * (TAU * i as f64 * H).sin()).collect();
    let rates: Vec<f64> = (0..N_IN).map(|i| 200.0 * TAU * (TAU * i as f64 * H).cos()).collect();
    let mut m = model_with_start_values::<QuarterCar>();
    m.initialize(0.0);
    let mut k = 0u64;
    let native = time_per_iter(
        |n| {
            for _ in 0..n {
                m.f_d = inputs[(k as usize) & (N_IN - 1)];
                m.do_step(k as f64 * H, H).unwrap();
                black_box(m.x[1] - m.x[3]);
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
                m.f_d = inputs[j];
                m.f_d_der = rates[j];
                m.do_step(k as f64 * H, H).unwrap();
                black_box(m.x[1] - m.x[3]);
                let r = m.state_rates();
                black_box(r[1] - r[3]);
                k += 1;
            }
        },
        iters,
        reps,
    );
    let (_fmu, s) = instance("quarter_car.fmu", &[]);
    let mut rows = vec![
        Row { name: "native_cycle", what: "in-process: set F_d, QuarterCar::do_step, read v_rel", t: native },
        Row { name: "native_cycle_ramp", what: "in-process: set F_d and dF_d/dt, do_step (ramp), read v_rel and dv_rel/dt", t: native_ramp },
    ];
    rows.extend(c_abi_rows(&s, "F_d", "v_rel", &inputs, &rates, iters, reps));
    emit(&report("quarter_car", rows));
}
