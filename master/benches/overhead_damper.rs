//! FMI overhead of the damper: `cargo bench -p fmu-master --bench overhead_damper [-- --out FILE] [--quick]`.
//! See benches/common.rs. Input: piston velocity 0.1 m/s * sin(2 pi t) sampled at 1 ms,
//! coil voltage 1 V; output: F.
mod common;
use common::*;
use fmi2_export::Model;
use fmi2_export::instance::model_with_start_values;
use fmu_master::bench::{emit, quick};
use mr_damper::MrDamper;
use std::f64::consts::TAU;
use std::hint::black_box;

fn main() {
    let (iters, reps) = if quick() { (2_000, 21) } else { (4_000, 301) };
    let inputs: Vec<f64> = (0..N_IN).map(|i| 0.1 * (TAU * i as f64 * H).sin()).collect();
    let rates: Vec<f64> = (0..N_IN).map(|i| 0.1 * TAU * (TAU * i as f64 * H).cos()).collect();
    let mut m = model_with_start_values::<MrDamper>();
    m.u = 1.0;
    m.initialize(0.0);
    let mut m2 = m.clone();
    let (mut k, mut k2) = (0u64, 0u64);
    let mut native = |n: u64| {
        for _ in 0..n {
            m.v_rel = inputs[(k as usize) & (N_IN - 1)];
            m.do_step(k as f64 * H, H).unwrap();
            black_box(m.force());
            k += 1;
        }
    };
    let mut native_ramp = |n: u64| {
        for _ in 0..n {
            let j = (k2 as usize) & (N_IN - 1);
            m2.v_rel = inputs[j];
            m2.v_rel_der = rates[j];
            m2.do_step(k2 as f64 * H, H).unwrap();
            black_box(m2.force());
            black_box(m2.force_rate());
            k2 += 1;
        }
    };
    let (_fmu, s) = instance("mr_damper.fmu", &[("u", "1")]);
    use mr_damper::fmi2_functions as x;
    let linked = linked_instance(mr_damper::fmu_guid().unwrap(), x::fmi2Instantiate, x::fmi2SetupExperiment, x::fmi2EnterInitializationMode, x::fmi2ExitInitializationMode, x::fmi2SetReal, x::fmi2GetReal, x::fmi2DoStep, &[(vr(&s, "u"), 1.0)]);
    emit(&run("mr_damper", &mut native, &mut native_ramp, &linked, &s, "v_rel", "F", &inputs, &rates, iters, reps));
}
