//! The quarter-car FMU: eq. (3) of the paper.
pub mod road;
pub mod suspension;
