//! Compile-time check of every function exported by `mr_damper` against the official FMI 2.0
//! headers (`fmi-sys` bindgen types), plus a few calls through those types. Links the
//! `mr_damper` rlib: no other test binary may link `quarter_car` together with it (their
//! `#[no_mangle]` symbols would collide), hence one target per FMU crate.
integration_tests::fmi2_signature_tests!(mr_damper);
