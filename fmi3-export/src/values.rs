//! `fmi3Get*` / `fmi3Set*`: Float64, Int32 and Boolean through the same table, checks and
//! atomic sets as FMI 2.0 (`fmi2_export::values`), plus what FMI 3.0 adds:
//! * `nValues` must equal `nValueReferences` (every variable is a scalar);
//! * the independent variable `time` (value reference `vars.len()`, see
//!   `model_description::fmi3::independent_time`) reads as the instance's time and cannot be set;
//! * the other types (Float32, Int8 ... UInt64, Binary, Clock) and String: the FMUs have no
//!   such variable, so any value reference is an error naming it and its actual type.

use crate::types::*;
use fmi2_export::instance::{Fail, c_slice, c_slice_mut, guard, reject};
use fmi2_export::model::Model;
use fmi2_export::state::{Mask, allowed};
use fmi2_export::types::{fmi2Boolean, fmi2Component};
use model_description::BaseType;

/// The value reference of the independent variable `time` of the FMI 3.0 description.
pub fn time_vr<M: Model>() -> Option<u32> {
    model_description::fmi3::independent_time(M::variables()).map(|(_, vr)| vr)
}

fn check_counts(n_vr: usize, n_values: usize) -> Result<(), Fail> {
    if n_values != n_vr {
        return reject(format!("nValues = {n_values} but nValueReferences = {n_vr} (every variable of this FMU is a scalar)"));
    }
    Ok(())
}

/// `Err` for a value reference that is neither a row nor `time` (the FMI 3.0 range).
fn check_known_vr<M: Model>(vr: u32, shown: Option<&dyn std::fmt::Display>) -> Result<(), Fail> {
    let n = M::variables().len();
    let last = if time_vr::<M>().is_some() { n } else { n.saturating_sub(1) };
    if vr as usize > last {
        let tail = shown.map(|x| format!("; value {x} not set")).unwrap_or_default();
        return reject(format!("unknown value reference {vr} (`{}` has value references 0..={last}){tail}", M::info().model_identifier));
    }
    Ok(())
}

fn time_not_settable<M: Model>(vr: u32, x: &dyn std::fmt::Display) -> Result<(), Fail> {
    if Some(vr) == time_vr::<M>() {
        return reject(format!("value reference {vr} is `time`, the independent variable: it advances with fmi3DoStep or is set with fmi3SetTime, never with fmi3SetFloat64; value {x} not set"));
    }
    Ok(())
}

/// `fmi3GetFloat64`.
pub unsafe fn get_float64<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *mut f64, n_values: usize) -> fmi3Status {
    guard::<M>(c, "fmi3GetFloat64", allowed::GET_VARIABLE, |inst| {
        check_counts(n, n_values)?;
        let vrs = c_slice(vr, n, "valueReferences")?;
        let out = c_slice_mut(values, n, "values")?;
        let vars = M::variables();
        let time = time_vr::<M>();
        for &r in vrs {
            check_known_vr::<M>(r, None)?;
            if Some(r) != time {
                fmi2_export::values::lookup::<M>(r, BaseType::Real)?;
                fmi2_export::values::finite_real(&inst.model, r, &vars[r as usize])?;
            }
        }
        for (o, &r) in out.iter_mut().zip(vrs) {
            *o = if Some(r) == time { inst.time } else { fmi2_export::values::finite_real(&inst.model, r, &vars[r as usize])? };
        }
        Ok(fmi3OK)
    })
}

/// The FMI 3.0 checks of a set (counts, value reference range, `time`) before the FMI 2.0
/// set runs; `fmi3OK` when the call may go on.
unsafe fn precheck_set<M: Model, T: std::fmt::Display + Copy>(c: fmi3Instance, func: &'static str, mask: Mask, vr: *const u32, n: usize, values: *const T, n_values: usize) -> fmi3Status {
    guard::<M>(c, func, mask, |_| {
        check_counts(n, n_values)?;
        let vrs = c_slice(vr, n, "valueReferences")?;
        let xs = c_slice(values, n, "values")?;
        for (&r, x) in vrs.iter().zip(xs) {
            check_known_vr::<M>(r, Some(x))?;
            time_not_settable::<M>(r, x)?;
        }
        Ok(fmi3OK)
    })
}

/// `fmi3SetFloat64`: FMI 2.0's `fmi2SetReal` after the FMI 3.0 checks.
pub unsafe fn set_float64<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *const f64, n_values: usize) -> fmi3Status {
    let s = unsafe { precheck_set::<M, f64>(c, "fmi3SetFloat64", allowed::SET_REAL, vr, n, values, n_values) };
    if s != fmi3OK {
        return s;
    }
    unsafe { fmi2_export::values::set_real::<M>(c as fmi2Component, vr, n, values) }
}

/// `fmi3GetInt32`.
pub unsafe fn get_int32<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *mut i32, n_values: usize) -> fmi3Status {
    let s = guard::<M>(c, "fmi3GetInt32", allowed::GET_VARIABLE, |_| {
        check_counts(n, n_values)?;
        for &r in c_slice(vr, n, "valueReferences")? {
            check_known_vr::<M>(r, None)?;
        }
        Ok(fmi3OK)
    });
    if s != fmi3OK {
        return s;
    }
    unsafe { fmi2_export::values::get_integer::<M>(c as fmi2Component, vr, n, values) }
}

/// `fmi3SetInt32`.
pub unsafe fn set_int32<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *const i32, n_values: usize) -> fmi3Status {
    let s = unsafe { precheck_set::<M, i32>(c, "fmi3SetInt32", allowed::SET_DISCRETE, vr, n, values, n_values) };
    if s != fmi3OK {
        return s;
    }
    unsafe { fmi2_export::values::set_integer::<M>(c as fmi2Component, vr, n, values) }
}

/// `fmi3GetBoolean`: through `fmi2GetBoolean` into a scratch array, then as `bool` bytes.
pub unsafe fn get_boolean<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *mut fmi3Boolean, n_values: usize) -> fmi3Status {
    let s = guard::<M>(c, "fmi3GetBoolean", allowed::GET_VARIABLE, |_| {
        check_counts(n, n_values)?;
        for &r in c_slice(vr, n, "valueReferences")? {
            check_known_vr::<M>(r, None)?;
        }
        c_slice_mut(values, n, "values")?;
        Ok(fmi3OK)
    });
    if s != fmi3OK {
        return s;
    }
    let mut ints: Vec<fmi2Boolean> = vec![0; n];
    let s = unsafe { fmi2_export::values::get_boolean::<M>(c as fmi2Component, vr, n, ints.as_mut_ptr()) };
    if s == fmi3OK && n > 0 {
        // SAFETY: checked non-NULL with n elements above.
        let out = unsafe { std::slice::from_raw_parts_mut(values, n) };
        for (o, &i) in out.iter_mut().zip(&ints) {
            *o = boolean(i != 0);
        }
    }
    s
}

/// `fmi3SetBoolean`.
pub unsafe fn set_boolean<M: Model>(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *const fmi3Boolean, n_values: usize) -> fmi3Status {
    let s = unsafe { precheck_set::<M, u8>(c, "fmi3SetBoolean", allowed::SET_DISCRETE, vr, n, values, n_values) };
    if s != fmi3OK {
        return s;
    }
    let ints: Vec<fmi2Boolean> = if n == 0 { Vec::new() } else { unsafe { std::slice::from_raw_parts(values, n) }.iter().map(|&b| (b != 0) as fmi2Boolean).collect() };
    unsafe { fmi2_export::values::set_boolean::<M>(c as fmi2Component, vr, n, ints.as_ptr()) }
}

/// A get or set of a type this FMU has no variable of (`type_name`, e.g. `Float32`): an empty
/// call is OK, otherwise an error naming the first value reference and what it is.
pub unsafe fn no_such_type<M: Model>(c: fmi3Instance, func: &'static str, mask: Mask, type_name: &'static str, vr: *const fmi3ValueReference, n: usize) -> fmi3Status {
    guard::<M>(c, func, mask, |_| {
        let vrs = c_slice(vr, n, "valueReferences")?;
        let Some(&r) = vrs.first() else { return Ok(fmi3OK) };
        check_known_vr::<M>(r, None)?;
        let what = if Some(r) == time_vr::<M>() {
            "`time`, the independent variable (Float64)".to_string()
        } else {
            let v = &M::variables()[r as usize];
            let t = match v.base_type() {
                BaseType::Real => "Float64",
                BaseType::Integer => "Int32",
                BaseType::Boolean => "Boolean",
            };
            format!("`{}` ({t})", v.name)
        };
        reject(format!("value reference {r} is {what}, not {type_name}: `{}` has no {type_name} variables", M::info().model_identifier))
    })
}
