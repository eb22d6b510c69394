//! FMI 2.0 model descriptions from one declarative variable table.
//!
//! Each FMU crate declares a `static` table of [`Variable`]s plus one [`ModelInfo`].
//! That table is the single source of truth:
//! * the value reference of a variable is its index in the table ([`Variable::value_reference`]
//!   is never typed by hand, so two variables can never share one);
//! * the FMI runtime (`fmi2-export`) uses the table's accessors for every get/set and its
//!   ranges for input validation;
//! * this crate renders `modelDescription.xml` from the same table, and derives the GUID from the
//!   rendered content, so the XML can never drift from the binary.

pub mod variables;
pub use variables::*;
