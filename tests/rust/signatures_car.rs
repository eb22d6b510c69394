//! Compile-time check of every function exported by `quarter_car` against the official FMI 2.0
//! headers (`fmi-sys` bindgen types), plus a few calls through those types. Links the
//! `quarter_car` rlib only (see signatures_damper.rs).
integration_tests::fmi2_signature_tests!(quarter_car);
