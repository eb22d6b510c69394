//! Exact partial derivatives of the controller's outputs `F_desired` and `u` with respect to
//! its inputs `[v_b, v_w, v_rel, w]` (what `fmi2GetDirectionalDerivative` hands out).
//!
//! The laws are piecewise (a passivity switch, the saturation): the partials are those of the
//! piece the inputs are in ([`crate::laws::Branch`]), the piece being selected by the strict
//! inequalities of [`crate::laws::command`] (on a switching surface: the piece the value comes
//! from). On a piece:
//!
//! ```text
//! F_desired = a*c_sky*v_b*[sky on] - b*c_ground*v_w*[ground on]   (a, b: 1 or alpha, 1 - alpha)
//! u         = (F_desired - k_d*v_rel - k_wa*w) / (k_wb*w)          inside (0, u_max), map 0
//! u         = (F_desired - k_d*v_rel - k_wa*s) / (k_wb*s)          inside (0, u_max), map 1, s = sign(v_rel)
//! du/dX     = (dF/dX - k_d*[X = v_rel] - k_wa*[X = w]) / (k_wb*w) - [X = w]*u/w   (map 0)
//! u         = constant (0, u_max, u_const)                        elsewhere: du/dX = 0
//! ```
//!
//! On the on-off law `u` is piecewise constant (`du/dX = 0`); its `F_desired` is the skyhook
//! request the on state stands for.

use crate::laws::{ForceMap, Inputs, Law, Parameters, Regime, command, map_w};

/// Column of a partial derivative.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Known {
    VB = 0,
    VW = 1,
    VRel = 2,
    W = 3,
}

/// Partials of one output with respect to `[v_b, v_w, v_rel, w]`, indexed by [`Known`].
pub type Row = [f64; 4];

/// The rows of `F_desired` and `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian {
    pub force: Row,
    pub u: Row,
}

pub fn jacobian(p: &Parameters, x: &Inputs) -> Jacobian {
    let c = command(p, x);
    let (ws, wg) = match p.law {
        Law::Hybrid => (p.alpha, 1.0 - p.alpha),
        _ => (1.0, 1.0),
    };
    let mut force = [0.0; 4];
    if p.law != Law::Constant {
        if c.branch.sky {
            force[Known::VB as usize] = ws * p.c_sky;
        }
        if c.branch.ground {
            force[Known::VW as usize] = -wg * p.c_ground;
        }
    }
    let mut u = [0.0; 4];
    if c.branch.voltage == Regime::Inverse {
        let w = map_w(p, x);
        let den = p.k_wb * w;
        for k in 0..4 {
            u[k] = force[k] / den;
        }
        u[Known::VRel as usize] -= p.k_d / den;
        if p.force_map == ForceMap::InverseDahl {
            u[Known::W as usize] += -p.k_wa / den - c.u / w;
        }
    }
    Jacobian { force, u }
}

#[cfg(test)]
mod tests {
    //! [`fmi2_export::Model::partial_derivative`] of [`crate::Controller`] against central
    //! differences of the table's own getters, every output by every input, every law and
    //! both maps, at points away from the switching surfaces (the pieces are rational in the
    //! inputs; tolerance of `partial_derivative_error`: `1e-7 * max(1, |J|) + 1e-14 |f| / d`).
    use crate::Controller;
    use crate::laws::{ForceMap, Law};
    use crate::variables::VARIABLES;
    use fmi2_export::instance::model_with_start_values;
    use fmi2_export::structure_check::{jacobian_unknowns_and_knowns, partial_derivative_error};
    use model_description::Access;

    #[test]
    fn every_pair_of_the_table_matches_finite_differences() {
        let (unknowns, knowns) = jacobian_unknowns_and_knowns::<Controller>();
        assert_eq!((knowns.len(), unknowns.len()), (4, 2));
        let mut inverse = 0;
        for law in Law::ALL {
            for map in [ForceMap::InverseDahl, ForceMap::SaturatedDahl] {
                for &(v_b, v_w, v_rel, w) in &[(0.12, -0.05, 0.17, 0.9), (-0.2, 0.1, -0.3, -0.8), (0.3, 0.1, 0.2, 0.95), (0.05, -0.3, 0.35, 0.7), (0.02, 0.01, 0.01, 0.5), (-0.07, 0.2, -0.27, -0.97)] {
                    let mut m = model_with_start_values::<Controller>();
                    m.params.law = law;
                    m.params.force_map = map;
                    m.inputs = crate::laws::Inputs { v_b, v_w, v_rel, w };
                    if m.command().branch.voltage == crate::laws::Regime::Inverse {
                        inverse += 1;
                    }
                    for &ui in &unknowns {
                        for &ki in &knowns {
                            let kname = VARIABLES[ki].name;
                            let (get, set) = match VARIABLES[ki].access {
                                Access::Real { get, set: Some(set) } => (get, set),
                                _ => panic!("{kname} is not a Real input"),
                            };
                            partial_derivative_error(&m, ui, ki, get(&m), false, |c: &mut Controller, x| set(c, x)).unwrap_or_else(|e| panic!("{law:?} {map:?} ({v_b},{v_w},{v_rel},{w}) d/d{kname}: {e}"));
                        }
                    }
                }
            }
        }
        assert!(inverse >= 8, "the points must reach the unsaturated inverse ({inverse})");
    }
}
