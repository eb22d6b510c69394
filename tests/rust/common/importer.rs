//! The `fmi` crate (0.8) as an independent importer. Imports are extracted once per process.
//!
//! Note: `fmi::traits::FmiInstance` and `fmi::fmi2::instance::Common` both define
//! `enter_initialization_mode`, `exit_initialization_mode`, `terminate`, `reset` and
//! `set_debug_logging`: call them by trait path.

use crate::logcap;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// The `fmi` import of `dist/<name>.fmu`, once per process.
pub fn import(name: &str) -> &'static Fmi2Import {
    static CACHE: OnceLock<Mutex<HashMap<String, &'static Fmi2Import>>> = OnceLock::new();
    logcap::install();
    let map = CACHE.get_or_init(Default::default);
    let mut m = map.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = m.get(name) {
        return i;
    }
    let imp: Fmi2Import = fmi::import::new(std::io::Cursor::new(crate::fmu_bytes(name)))
        .unwrap_or_else(|e| panic!("fmi crate cannot import {name}.fmu: {e}"));
    let imp: &'static Fmi2Import = Box::leak(Box::new(imp));
    m.insert(name.to_string(), imp);
    imp
}

/// A new Co-Simulation instance with a unique name (returned too: the log target).
pub fn instantiate(name: &str, label: &str) -> (InstanceCS, String) {
    let inst_name = crate::unique_name(label);
    let inst = import(name).instantiate_cs(&inst_name, false, false).unwrap_or_else(|e| {
        panic!("fmi crate: instantiate_cs({name}) failed: {e}; log:\n{}", logcap::render(&logcap::messages_for(&inst_name)))
    });
    (inst, inst_name)
}

/// setup (no tolerance) + enter + exit Initialization Mode, by trait path.
pub fn init(inst: &mut InstanceCS, start: f64, stop: Option<f64>) {
    Common::setup_experiment(inst, None, start, stop).expect("fmi2SetupExperiment");
    Common::enter_initialization_mode(inst).expect("fmi2EnterInitializationMode");
    Common::exit_initialization_mode(inst).expect("fmi2ExitInitializationMode");
}

/// `fmi2GetReal` of one value reference.
pub fn real(inst: &mut InstanceCS, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    Common::get_real(inst, &[vr], &mut v).unwrap_or_else(|e| panic!("fmi2GetReal({vr}): {e}"));
    v[0]
}

/// `fmi2GetReal` of several value references.
pub fn reals(inst: &mut InstanceCS, vrs: &[u32]) -> Vec<f64> {
    let mut v = vec![f64::NAN; vrs.len()];
    Common::get_real(inst, vrs, &mut v).unwrap_or_else(|e| panic!("fmi2GetReal({vrs:?}): {e}"));
    v
}

/// `fmi2SetReal`, asserted OK.
pub fn set(inst: &mut InstanceCS, vrs: &[u32], values: &[f64]) {
    Common::set_real(inst, vrs, values).unwrap_or_else(|e| panic!("fmi2SetReal({vrs:?}, {values:?}): {e}"));
}

/// The declared start value of `var` in the XML the `fmi` crate extracted.
pub fn start_value(name: &str, var: &str) -> f64 {
    use fmi::traits::FmiImport;
    let xml = std::fs::read_to_string(import(name).archive_path().join("modelDescription.xml")).expect("modelDescription.xml");
    crate::xml_start(&xml, var).unwrap_or_else(|| panic!("{name}: no start value for `{var}`"))
}
