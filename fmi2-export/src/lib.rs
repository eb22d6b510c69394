//! FMI 2.0 runtime.
