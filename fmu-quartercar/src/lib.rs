//! The quarter-car FMU: eq. (3) of the paper, with the dissipative damper sign (see
//! `docs/contract.md`).
//!
//! * [`jacobian`]: the exact (constant) partial derivatives of eq. (3) (directional derivatives);
//! * [`suspension`]: the equations and their exact propagator (plain Rust, no FFI);
//! * [`road`]: the built-in road profiles and their discontinuities;
//! * [`variables`]: the one declarative variable table;
//! * [`model`]: the state struct and its `fmi2_export::Model` implementation.
pub mod jacobian;
pub mod model;
pub mod road;
pub mod suspension;
pub mod variables;

pub use model::QuarterCar;

fmi2_export::export_fmi2!(QuarterCar);
fmi3_export::export_fmi3!(QuarterCar);
