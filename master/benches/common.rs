//! Shared by the overhead benches: one `fmi2SetReal + fmi2DoStep + fmi2GetReal` cycle through
//! the C ABI (the packaged .fmu loaded with libloading) against the same physics step called
//! in-process (the model struct linked as an rlib: set the input field, `Model::do_step`, read
//! the output), both driven by the same precomputed input signal.

#![allow(dead_code)]

use fmu_master::bench::{Json, Timing, time_per_iter};
use fmu_master::fmu::{Fmu, Slave};
use std::hint::black_box;
use std::sync::Arc;

pub const H: f64 = 1e-3;
pub const N_IN: usize = 1024; // power of two: the input index is a mask, not a division

/// One measured configuration.
pub struct Row {
    pub name: &'static str,
    pub what: &'static str,
    pub t: Timing,
}

impl Row {
    pub fn json(&self) -> Json {
        Json::obj(vec![("name", self.name.into()), ("what", self.what.into()), ("timing", (&self.t).into())])
    }
}

/// An initialized instance of `dist/<fmu>` with `params` set.
pub fn instance(fmu: &str, params: &[(&str, &str)]) -> (Arc<Fmu>, Slave) {
    fmu_master::init_logging(false);
    let f = Fmu::load(fmu_master::bench::dist().join(fmu)).unwrap_or_else(|e| panic!("{e} (run ./scripts/build)"));
    let s = Slave::instantiate(&f, "bench").unwrap();
    s.setup_experiment(0.0, None).unwrap();
    for (k, v) in params {
        s.set_by_name(k, v).unwrap();
    }
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    (f, s)
}

pub fn vr(s: &Slave, name: &str) -> u32 {
    s.md().variable(name).unwrap().value_reference
}

/// The C-ABI cycles on `s`: full cycle (set input, step, get output), and each call alone;
/// with `ramp`, also the cycle with input/output derivatives.
pub fn c_abi_rows(s: &Slave, input: &str, output: &str, inputs: &[f64], rates: &[f64], iters: u64, reps: usize) -> Vec<Row> {
    let api = s.api();
    let c = s.component();
    let (vin, vout) = ([vr(s, input)], [vr(s, output)]);
    let order = [1i32];
    let mut k: u64 = 0; // steps taken, so t = k h stays on the FMU's clock across repetitions
    let mut out = [0.0f64];
    let mut bad = 0u32;
    let mut rows = Vec::new();
    let cycle = time_per_iter(
        |n| {
            for _ in 0..n {
                let x = inputs[(k as usize) & (N_IN - 1)];
                unsafe {
                    bad |= (api.fmi2SetReal)(c, vin.as_ptr(), 1, &x);
                    bad |= (api.fmi2DoStep)(c, k as f64 * H, H, 1);
                    bad |= (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr());
                }
                black_box(out[0]);
                k += 1;
            }
        },
        iters,
        reps,
    );
    rows.push(Row { name: "c_abi_cycle", what: "fmi2SetReal + fmi2DoStep + fmi2GetReal through the C ABI", t: cycle });
    let set = time_per_iter(
        |n| {
            for i in 0..n {
                let x = inputs[(i as usize) & (N_IN - 1)];
                unsafe { bad |= (api.fmi2SetReal)(c, vin.as_ptr(), 1, &x) };
            }
        },
        iters,
        reps,
    );
    rows.push(Row { name: "c_abi_set_real", what: "fmi2SetReal of one input alone", t: set });
    let get = time_per_iter(
        |n| {
            for _ in 0..n {
                unsafe { bad |= (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr()) };
                black_box(out[0]);
            }
        },
        iters,
        reps,
    );
    rows.push(Row { name: "c_abi_get_real", what: "fmi2GetReal of one output alone", t: get });
    let step = time_per_iter(
        |n| {
            for _ in 0..n {
                unsafe { bad |= (api.fmi2DoStep)(c, k as f64 * H, H, 1) };
                k += 1;
            }
        },
        iters,
        reps,
    );
    rows.push(Row { name: "c_abi_do_step", what: "fmi2DoStep alone (input unchanged)", t: step });
    let ramp = time_per_iter(
        |n| {
            for _ in 0..n {
                let j = (k as usize) & (N_IN - 1);
                unsafe {
                    bad |= (api.fmi2SetReal)(c, vin.as_ptr(), 1, &inputs[j]);
                    bad |= (api.fmi2SetRealInputDerivatives)(c, vin.as_ptr(), 1, order.as_ptr(), &rates[j]);
                    bad |= (api.fmi2DoStep)(c, k as f64 * H, H, 1);
                    bad |= (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr());
                    bad |= (api.fmi2GetRealOutputDerivatives)(c, vout.as_ptr(), 1, order.as_ptr(), out.as_mut_ptr());
                }
                black_box(out[0]);
                k += 1;
            }
        },
        iters,
        reps,
    );
    rows.push(Row {
        name: "c_abi_cycle_ramp",
        what: "fmi2SetReal + fmi2SetRealInputDerivatives + fmi2DoStep + fmi2GetReal + fmi2GetRealOutputDerivatives",
        t: ramp,
    });
    assert_eq!(bad, 0, "an FMI call failed during the benchmark");
    rows
}

/// The report: rows, the ratios C-ABI / in-process (zero-order hold and ramp).
pub fn report(fmu: &str, rows: Vec<Row>) -> Json {
    let get = |n: &str| rows.iter().find(|r| r.name == n).map(|r| r.t.median_ns).unwrap_or(f64::NAN);
    let ratio = get("c_abi_cycle") / get("native_cycle");
    let ratio_ramp = get("c_abi_cycle_ramp") / get("native_cycle_ramp");
    eprintln!("{fmu}: in-process {:.1} ns/step, C ABI {:.1} ns/step, ratio {ratio:.2} (ramp: {:.1} vs {:.1} ns, ratio {ratio_ramp:.2})", get("native_cycle"), get("c_abi_cycle"), get("native_cycle_ramp"), get("c_abi_cycle_ramp"));
    Json::obj(vec![
        ("fmu", fmu.into()),
        ("ratio", ratio.into()),
        ("ratio_ramp", ratio_ramp.into()),
        ("overhead_ns", (get("c_abi_cycle") - get("native_cycle")).into()),
        ("rows", Json::Arr(rows.iter().map(Row::json).collect())),
    ])
}
