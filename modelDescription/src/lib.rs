//! FMI 2.0 model descriptions from one declarative variable table.
//!
//! Each FMU crate declares a `static` table of [`Variable`]s plus one [`ModelInfo`].
//! That table is the single source of truth:
//! * the value reference of a variable is its index in the table ([`value_reference`]
//!   is never typed by hand, so two variables can never share one);
//! * the FMI runtime (`fmi2-export`) uses the table's accessors for every get/set and its
//!   ranges for input validation;
//! * this crate renders `modelDescription.xml` from the same table, and derives the GUID from the
//!   rendered content, so the XML can never drift from the binary.

pub mod variables;
pub use variables::*;

pub mod docs;
pub mod fmi3;
pub mod terminals;
pub mod error;
pub mod guid;
pub mod package;
pub mod units;
pub mod validate;
pub mod xml;

pub use error::DescriptionError;
pub use guid::{GuidCache, guid, model_description_xml};
pub use package::{package_main, write_fmu};
pub use validate::check_table;
pub use xml::render_xml;
