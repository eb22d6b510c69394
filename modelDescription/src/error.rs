//! The one error type of this crate: everything that can be wrong with a variable table, a
//! [`ModelInfo`](crate::ModelInfo), or the files written from them.
//!
//! Every check returns one of these instead of panicking, so a bad table fails the packaging
//! binary (and the FMU's `fmi2Instantiate`) with a message that names the culprit.

use std::fmt;
use std::path::PathBuf;

use crate::variables::{Causality, Initial, Variability};

/// Why a model description could not be produced.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DescriptionError {
    /// The table has no variables (`ModelVariables` must not be empty), or more than `u32::MAX`.
    TableSize { len: usize },
    /// A field of [`ModelInfo`](crate::ModelInfo) is unusable (e.g. `model_identifier` is not
    /// a C identifier, a default experiment with `stop_time <= start_time`).
    InvalidModelInfo { field: &'static str, reason: String },
    /// A text cannot be written to XML 1.0 (control characters) or breaks a naming rule
    /// (empty name, line breaks in a `flat` name).
    InvalidText { context: String, reason: String },
    /// Two variables (or two log categories) share one name.
    DuplicateName { name: String },
    /// A `depends_on` entry names no variable of the table.
    UnknownDependency {
        variable: String,
        dependency: String,
    },
    /// A `depends_on` entry names a variable that is not a known of the FMI 2.0 model
    /// structure: an input (or a continuous state, or the independent variable).
    DependencyNotInput {
        variable: String,
        dependency: String,
        causality: Causality,
    },
    /// A `depends_on` entry is listed twice, names the variable itself, or `depends_on` is used
    /// on a variable that is neither an output nor a state derivative.
    InvalidDependencies { variable: String, reason: String },
    /// `derivative_of` names no variable, or one that cannot be a continuous state.
    InvalidDerivative { variable: String, reason: String },
    /// A causality/variability/initial combination that FMI 2.0 (section 2.2.7) forbids.
    IllegalCombination {
        variable: String,
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
        reason: String,
    },
    /// The base type does not fit the declaration (e.g. a continuous Integer, a unit on a
    /// Boolean, a range on a Boolean).
    TypeMismatch { variable: String, reason: String },
    /// FMI 2.0 requires a start value here (inputs, parameters, `initial` exact/approx).
    MissingStart { variable: String },
    /// FMI 2.0 forbids a start value here (`initial = calculated`, independent variables).
    UnexpectedStart { variable: String },
    /// The start value violates the variable's [`Range`](crate::Range).
    StartOutOfRange {
        variable: String,
        start: f64,
        reason: String,
    },
    /// The start value cannot be represented in the base type (non-integral Integer, Boolean
    /// other than 0/1).
    InvalidStart {
        variable: String,
        start: f64,
        reason: String,
    },
    /// The range is inconsistent (`min > max`) or not representable in the base type.
    InvalidRange { variable: String, reason: String },
    /// The unit is not in [`crate::units::UNITS`].
    UnknownUnit { variable: String, unit: String },
    /// Whether the variable has a setter does not match its causality: outputs, calculated
    /// parameters and the independent variable must not have one; inputs and parameters must.
    SetterMismatch {
        variable: String,
        causality: Causality,
        settable: bool,
    },
    /// A number that must go into the XML is NaN or infinite.
    NonFinite { context: String, value: f64 },
    /// An extra archive entry has an unusable path.
    InvalidArchivePath { path: String, reason: String },
    /// Reading or writing a file failed.
    Io { path: PathBuf, message: String },
    /// The zip writer failed.
    Zip { message: String },
    /// The XML writer failed.
    Xml { message: String },
    /// Bad command line of a packaging binary.
    Usage { message: String },
}

impl DescriptionError {
    /// An [`DescriptionError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, err: &std::io::Error) -> Self {
        DescriptionError::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}

fn initial_name(initial: Option<Initial>) -> &'static str {
    match initial {
        None => "(none)",
        Some(Initial::Exact) => "exact",
        Some(Initial::Approx) => "approx",
        Some(Initial::Calculated) => "calculated",
    }
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use DescriptionError::*;
        match self {
            TableSize { len } => {
                write!(
                    f,
                    "the variable table has {len} entries (need 1 ..= {})",
                    u32::MAX
                )
            }
            InvalidModelInfo { field, reason } => write!(f, "ModelInfo.{field}: {reason}"),
            InvalidText { context, reason } => write!(f, "{context}: {reason}"),
            DuplicateName { name } => write!(f, "the name {name:?} is used twice"),
            UnknownDependency {
                variable,
                dependency,
            } => write!(
                f,
                "variable {variable:?}: depends_on names {dependency:?}, which is not in the table"
            ),
            DependencyNotInput {
                variable,
                dependency,
                causality,
            } => write!(
                f,
                "variable {variable:?}: depends_on names {dependency:?} (causality {causality:?}); \
                 only inputs, continuous states and the independent variable can be dependencies"
            ),
            InvalidDependencies { variable, reason } => {
                write!(f, "variable {variable:?}: depends_on: {reason}")
            }
            InvalidDerivative { variable, reason } => {
                write!(f, "variable {variable:?}: derivative_of: {reason}")
            }
            IllegalCombination {
                variable,
                causality,
                variability,
                initial,
                reason,
            } => write!(
                f,
                "variable {variable:?}: causality {causality:?}, variability {variability:?}, \
                 initial {} is not allowed by FMI 2.0: {reason}",
                initial_name(*initial)
            ),
            TypeMismatch { variable, reason } => write!(f, "variable {variable:?}: {reason}"),
            MissingStart { variable } => {
                write!(f, "variable {variable:?}: FMI 2.0 requires a start value")
            }
            UnexpectedStart { variable } => write!(
                f,
                "variable {variable:?}: FMI 2.0 forbids a start value here \
                 (initial = calculated, or causality independent)"
            ),
            StartOutOfRange {
                variable,
                start,
                reason,
            } => {
                write!(f, "variable {variable:?}: start value {start} {reason}")
            }
            InvalidStart {
                variable,
                start,
                reason,
            } => {
                write!(f, "variable {variable:?}: start value {start}: {reason}")
            }
            InvalidRange { variable, reason } => {
                write!(f, "variable {variable:?}: range: {reason}")
            }
            UnknownUnit { variable, unit } => write!(
                f,
                "variable {variable:?}: unit {unit:?} is not in model_description::units::UNITS"
            ),
            SetterMismatch {
                variable,
                causality,
                settable: true,
            } => write!(
                f,
                "variable {variable:?}: causality {causality:?} must not have a setter"
            ),
            SetterMismatch {
                variable,
                causality,
                settable: false,
            } => {
                write!(
                    f,
                    "variable {variable:?}: causality {causality:?} needs a setter"
                )
            }
            NonFinite { context, value } => {
                write!(
                    f,
                    "{context}: {value} cannot be written to the XML (must be finite)"
                )
            }
            InvalidArchivePath { path, reason } => write!(f, "archive entry {path:?}: {reason}"),
            Io { path, message } => write!(f, "{}: {message}", path.display()),
            Zip { message } => write!(f, "writing the zip archive: {message}"),
            Xml { message } => write!(f, "writing the XML: {message}"),
            Usage { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for DescriptionError {}

impl From<std::io::Error> for DescriptionError {
    /// I/O errors without a path come from writing into memory buffers (the XML writer).
    fn from(err: std::io::Error) -> Self {
        DescriptionError::Xml {
            message: err.to_string(),
        }
    }
}
