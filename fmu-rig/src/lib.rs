//! The damper test-rig FMU: the paper's bench (Fig. 5) as a plant for any damper FMU.
//!
//! * [`motion`]: the prescribed piston motion `x = A sin(2 pi f_p t)` (plain Rust);
//! * [`waveform`]: the coil-voltage forms of the paper's Table 2 and their edges;
//! * [`jacobian`]: the exact partial derivatives (directional derivatives);
//! * [`variables`]: the one declarative variable table;
//! * [`model`]: the state struct and its `fmi2_export::Model` implementation.
pub mod jacobian;
pub mod model;
pub mod motion;
pub mod variables;
pub mod waveform;

pub use model::DamperRig;

fmi2_export::export_fmi2!(DamperRig);
fmi3_export::export_fmi3!(DamperRig);
