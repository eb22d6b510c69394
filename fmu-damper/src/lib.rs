//! The MR damper FMU: viscous Dahl model, eq. (1)-(2) of the paper.
pub mod dahl;
