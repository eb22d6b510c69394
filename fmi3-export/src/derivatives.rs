//! `fmi3GetDirectionalDerivative` (`sensitivity = J seed`) and `fmi3GetAdjointDerivative`
//! (`sensitivity = J^T seed`), from the same exact partials ([`Model::partial_derivative`]) and
//! the same checks as FMI 2.0 (`fmi2_export::directional`): unknowns are Float64 outputs and
//! state derivatives, knowns the Float64 inputs and, in Model Exchange, the continuous states.

use crate::types::*;
use fmi2_export::directional::{adjoint, directional, provided};
use fmi2_export::instance::{c_slice, c_slice_mut, guard, reject};
use fmi2_export::model::Model;
use fmi2_export::state::allowed;

#[derive(Clone, Copy, PartialEq)]
enum Product {
    Directional,
    Adjoint,
}

#[allow(clippy::too_many_arguments)]
unsafe fn product<M: Model>(
    which: Product,
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> fmi3Status {
    let (func, seed_len, out_len, seed_of, out_of) = match which {
        Product::Directional => ("fmi3GetDirectionalDerivative", n_knowns, n_unknowns, "nKnowns", "nUnknowns"),
        Product::Adjoint => ("fmi3GetAdjointDerivative", n_unknowns, n_knowns, "nUnknowns", "nKnowns"),
    };
    guard::<M>(c, func, allowed::GET_DIRECTIONAL_DERIVATIVE, |inst| {
        if n_seed != seed_len {
            return reject(format!("nSeed = {n_seed} but {seed_of} = {seed_len} (every variable of this FMU is a scalar)"));
        }
        if n_sensitivity != out_len {
            return reject(format!("nSensitivity = {n_sensitivity} but {out_of} = {out_len} (every variable of this FMU is a scalar)"));
        }
        let u = c_slice(unknowns, n_unknowns, "unknowns")?;
        let k = c_slice(knowns, n_knowns, "knowns")?;
        let s = c_slice(seed, n_seed, "seed")?;
        let out = c_slice_mut(sensitivity, n_sensitivity, "sensitivity")?;
        inst.log_call(|| format!("{func}(unknowns={u:?}, knowns={k:?}, seed={s:?})"));
        let interface = inst.interface;
        if !provided::<M>(interface) && n_unknowns > 0 && n_knowns > 0 {
            return reject(format!("not provided (providesDirectionalDerivatives = false in {})", interface.name()));
        }
        match which {
            Product::Directional => directional(&inst.model, interface, u, k, s, out)?,
            Product::Adjoint => adjoint(&inst.model, interface, u, k, s, out)?,
        }
        Ok(fmi3OK)
    })
}

/// `fmi3GetDirectionalDerivative`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(c: fmi3Instance, unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) -> fmi3Status {
    unsafe { product::<M>(Product::Directional, c, unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity) }
}

/// `fmi3GetAdjointDerivative`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Model>(c: fmi3Instance, unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) -> fmi3Status {
    unsafe { product::<M>(Product::Adjoint, c, unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity) }
}
