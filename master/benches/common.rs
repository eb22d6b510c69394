//! Shared by the overhead benches: one `fmi2SetReal + fmi2DoStep + fmi2GetReal` cycle through
//! the C ABI (the packaged .fmu loaded with libloading) against the same physics step called
//! in-process (the model struct linked as an rlib: set the input field, `Model::do_step`, read
//! the output), both driven by the same precomputed input signal.
//!
//! All variants run round-robin (`time_interleaved`), so they see the same machine load; the
//! ratio is the median of the per-round ratios.

#![allow(dead_code)]

use fmu_master::bench::{Json, load_average, paired_ratio, time_interleaved};
use fmi2_export::types::*;
use fmu_master::fmu::{Fmu, Slave};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::Arc;

pub const H: f64 = 1e-3;
pub const N_IN: usize = 1024; // power of two: the input index is a mask, not a division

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

/// The FMI functions of the FMU crate linked into the bench (direct calls, no libloading).
pub struct Linked {
    pub set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    /// an instance created by the linked `fmi2Instantiate`, initialized
    pub c: fmi2Component,
}

/// Measure everything and build the report. `native` / `native_ramp` are the in-process
/// cycles (zero-order hold / with input derivative and output derivative); `linked` the same
/// FMI functions called directly from the linked crate.
#[allow(clippy::too_many_arguments)]
pub fn run(fmu: &str, native: &mut dyn FnMut(u64), native_ramp: &mut dyn FnMut(u64), linked: &Linked, s: &Slave, input: &str, output: &str, inputs: &[f64], rates: &[f64], iters: u64, reps: usize) -> Json {
    let api = s.api();
    let c = s.component();
    let (vin, vout) = ([vr(s, input)], [vr(s, output)]);
    let order = [1i32];
    let k = Cell::new(0u64); // steps taken by the FMU: t = k h stays on its clock
    let bad = Cell::new(0u32);
    let mut cycle = |n: u64| {
        let mut out = [0.0f64];
        for _ in 0..n {
            let kk = k.get();
            let x = inputs[(kk as usize) & (N_IN - 1)];
            unsafe {
                bad.set(bad.get() | (api.fmi2SetReal)(c, vin.as_ptr(), 1, &x));
                bad.set(bad.get() | (api.fmi2DoStep)(c, kk as f64 * H, H, 1));
                bad.set(bad.get() | (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr()));
            }
            black_box(out[0]);
            k.set(kk + 1);
        }
    };
    let mut set = |n: u64| {
        for i in 0..n {
            let x = inputs[(i as usize) & (N_IN - 1)];
            unsafe { bad.set(bad.get() | (api.fmi2SetReal)(c, vin.as_ptr(), 1, &x)) };
        }
    };
    let mut get = |n: u64| {
        let mut out = [0.0f64];
        for _ in 0..n {
            unsafe { bad.set(bad.get() | (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr())) };
            black_box(out[0]);
        }
    };
    let mut step = |n: u64| {
        for _ in 0..n {
            let kk = k.get();
            unsafe { bad.set(bad.get() | (api.fmi2DoStep)(c, kk as f64 * H, H, 1)) };
            k.set(kk + 1);
        }
    };
    let mut ramp = |n: u64| {
        let mut out = [0.0f64; 2];
        for _ in 0..n {
            let kk = k.get();
            let j = (kk as usize) & (N_IN - 1);
            unsafe {
                bad.set(bad.get() | (api.fmi2SetReal)(c, vin.as_ptr(), 1, &inputs[j]));
                bad.set(bad.get() | (api.fmi2SetRealInputDerivatives)(c, vin.as_ptr(), 1, order.as_ptr(), &rates[j]));
                bad.set(bad.get() | (api.fmi2DoStep)(c, kk as f64 * H, H, 1));
                bad.set(bad.get() | (api.fmi2GetReal)(c, vout.as_ptr(), 1, out.as_mut_ptr()));
                bad.set(bad.get() | (api.fmi2GetRealOutputDerivatives)(c, vout.as_ptr(), 1, order.as_ptr(), out[1..].as_mut_ptr()));
            }
            black_box(out);
            k.set(kk + 1);
        }
    };
    let kl = Cell::new(0u64);
    let mut linked_cycle = |n: u64| {
        let mut out = [0.0f64];
        for _ in 0..n {
            let kk = kl.get();
            let x = inputs[(kk as usize) & (N_IN - 1)];
            unsafe {
                bad.set(bad.get() | (linked.set_real)(linked.c, vin.as_ptr(), 1, &x));
                bad.set(bad.get() | (linked.do_step)(linked.c, kk as f64 * H, H, 1));
                bad.set(bad.get() | (linked.get_real)(linked.c, vout.as_ptr(), 1, out.as_mut_ptr()));
            }
            black_box(out[0]);
            kl.set(kk + 1);
        }
    };
    let mut get0 = |n: u64| {
        for _ in 0..n {
            unsafe { bad.set(bad.get() | (api.fmi2GetReal)(c, vout.as_ptr(), 0, std::ptr::null_mut())) };
        }
    };
    let names: [(&str, &str); 9] = [
        ("native_cycle", "in-process: set the input field, Model::do_step, read the output"),
        ("c_abi_cycle", "fmi2SetReal + fmi2DoStep + fmi2GetReal through the C ABI"),
        ("native_cycle_ramp", "in-process with the input derivative set and the output derivative read"),
        ("c_abi_cycle_ramp", "fmi2SetReal + fmi2SetRealInputDerivatives + fmi2DoStep + fmi2GetReal + fmi2GetRealOutputDerivatives"),
        ("c_abi_set_real", "fmi2SetReal of one input alone"),
        ("c_abi_get_real", "fmi2GetReal of one output alone"),
        ("c_abi_do_step", "fmi2DoStep alone (input unchanged)"),
        ("linked_cycle", "the same three FMI functions of the FMU crate linked into the bench (native build), called directly"),
        ("c_abi_get_real_n0", "fmi2GetReal with nvr = 0: the runtime's per-call floor (state and NULL checks, panic guard)"),
    ];
    let load_before = load_average();
    let (t, samples) = time_interleaved(&mut [native, &mut cycle, native_ramp, &mut ramp, &mut set, &mut get, &mut step, &mut linked_cycle, &mut get0], iters, reps);
    assert_eq!(bad.get(), 0, "an FMI call failed during the benchmark");
    if std::env::var_os("BENCH_SAMPLES").is_some() {
        for (n, v) in names.iter().zip(&samples) {
            eprintln!("{:20} {}", n.0, v.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(" "));
        }
    }
    let ratio = paired_ratio(&samples[1], &samples[0]);
    let ratio_ramp = paired_ratio(&samples[3], &samples[2]);
    let ratio_min = t[1].min_ns / t[0].min_ns;
    eprintln!(
        "{fmu}: in-process {:.1} ns/step, C ABI {:.1} ns/step (min of {reps} rounds), ratio {ratio:.2} (paired median; ratio of minima {ratio_min:.2}); ramp: {:.1} vs {:.1} ns, ratio {ratio_ramp:.2}; set {:.1}, get {:.1}, step {:.1}, linked cycle {:.1}, empty get {:.1} ns",
        t[0].min_ns, t[1].min_ns, t[2].min_ns, t[3].min_ns, t[4].min_ns, t[5].min_ns, t[6].min_ns, t[7].min_ns, t[8].min_ns
    );
    Json::obj(vec![
        ("fmu", fmu.into()),
        ("ratio", ratio.into()),
        ("ratio_of_minima", ratio_min.into()),
        ("ratio_ramp", ratio_ramp.into()),
        ("overhead_ns", (t[1].min_ns - t[0].min_ns).into()),
        ("ratio_linked", paired_ratio(&samples[7], &samples[0]).into()),
        ("load_average", Json::Arr(vec![load_before.into(), load_average().into()])),
        ("rows", Json::Arr(names.iter().zip(&t).map(|((n, w), t)| Json::obj(vec![("name", (*n).into()), ("what", (*w).into()), ("timing", t.into())])).collect())),
    ])
}

/// Instantiate and initialize through the linked crate's `fmi2Instantiate` etc.
#[allow(clippy::too_many_arguments)]
pub fn linked_instance(
    guid: &str,
    instantiate: unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component,
    setup: unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status,
    enter: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    exit: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    params: &[(u32, f64)],
) -> Linked {
    let cb: &'static fmi2CallbackFunctions = Box::leak(Box::new(fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }));
    let name = std::ffi::CString::new("linked").unwrap();
    let g = std::ffi::CString::new(guid).unwrap();
    unsafe {
        let c = instantiate(name.as_ptr(), fmi2CoSimulation, g.as_ptr(), c"file:///nonexistent".as_ptr(), cb, 0, 0);
        assert!(!c.is_null(), "linked fmi2Instantiate failed");
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        for (vr, x) in params {
            assert_eq!(set_real(c, vr, 1, x), fmi2OK);
        }
        assert_eq!(enter(c), fmi2OK);
        assert_eq!(exit(c), fmi2OK);
        Linked { set_real, get_real, do_step, c }
    }
}
