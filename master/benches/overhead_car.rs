//! FMI overhead of the quarter car: `cargo bench -p fmu-master --bench overhead_car [-- --out FILE] [--quick]`.
//! See benches/common.rs. Input: damper force 200 N * sin(2 pi t) sampled at 1 ms, road = the
//! default square bump (its edges fall in the warm-up only); output: v_rel.
mod common;
use common::*;
use fmi2_export::Model;
use fmi2_export::instance::model_with_start_values;
use fmu_master::bench::{emit, quick};
use quarter_car::QuarterCar;
use std::f64::consts::TAU;
use std::hint::black_box;

fn main() {
    let (iters, reps) = if quick() { (2_000, 21) } else { (4_000, 301) };
    let inputs: Vec<f64> = (0..N_IN).map(|i| 200.0 * (TAU * i as f64 * H).sin()).collect();
    let rates: Vec<f64> = (0..N_IN).map(|i| 200.0 * TAU * (TAU * i as f64 * H).cos()).collect();
    let mut m = model_with_start_values::<QuarterCar>();
    m.initialize(0.0);
    let mut m2 = m.clone();
    let (mut k, mut k2) = (0u64, 0u64);
    let mut native = |n: u64| {
        for _ in 0..n {
            m.f_d = inputs[(k as usize) & (N_IN - 1)];
            m.do_step(k as f64 * H, H).unwrap();
            black_box(m.x[1] - m.x[3]);
            k += 1;
        }
    };
    let mut native_ramp = |n: u64| {
        for _ in 0..n {
            let j = (k2 as usize) & (N_IN - 1);
            m2.f_d = inputs[j];
            m2.f_d_der = rates[j];
            m2.do_step(k2 as f64 * H, H).unwrap();
            black_box(m2.x[1] - m2.x[3]);
            let r = m2.state_rates();
            black_box(r[1] - r[3]);
            k2 += 1;
        }
    };
    let (_fmu, s) = instance("quarter_car.fmu", &[]);
    use quarter_car::fmi2_functions as x;
    let linked = linked_instance(quarter_car::fmu_guid().unwrap(), x::fmi2Instantiate, x::fmi2SetupExperiment, x::fmi2EnterInitializationMode, x::fmi2ExitInitializationMode, x::fmi2SetReal, x::fmi2GetReal, x::fmi2DoStep, &[]);
    emit(&run("quarter_car", &mut native, &mut native_ramp, &linked, &s, "F_d", "v_rel", &inputs, &rates, iters, reps));
}
