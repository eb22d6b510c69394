//! A minimal FMI 2.0 importer on `libloading`, typed with `fmi2_export::types`, for the calls an
//! importer library will not make: NULL arguments, calls in the wrong state, FMU-state byte
//! manipulation, Model Exchange / wrong-GUID instantiation.
//!
//! The logger handed to the FMU is `fmi_sys`'s C `callback_logger_handler` (a real C variadic
//! function that formats with `vsnprintf`), which forwards to the `log` crate, so messages land
//! in [`crate::logcap`] with the instance name as target.

#![allow(non_snake_case)]

use crate::fmi2_export::types::*;
use crate::logcap::{self, Captured};
use std::cell::Cell;
use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

type GetStr = unsafe extern "C" fn() -> fmi2String;
type SetDebugLogging = unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type FreeInstance = unsafe extern "C" fn(fmi2Component);
type SetupExperiment = unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type GetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
type GetBoolean = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
type GetString = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
type SetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type SetBoolean = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
type SetString = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
type GetFMUstate = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
type SetFMUstate = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
type FreeFMUstate = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
type SerializedSize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
type Serialize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
type DeSerialize = unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
type DirectionalDerivative = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;
type SetInputDerivatives =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
type GetOutputDerivatives =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
type GetStatus = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
type GetRealStatus = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
type GetIntegerStatus = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
type GetBooleanStatus = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
type GetStringStatus = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;
type NewDiscreteStates = unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
type CompletedIntegratorStep = unsafe extern "C" fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
type SetTime = unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status;
type SetArray = unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
pub type GetArray = unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;

/// Every FMI 2.0 function (Co-Simulation and Model Exchange) of one loaded shared library.
pub struct Api {
    pub fmi2GetTypesPlatform: GetStr,
    pub fmi2GetVersion: GetStr,
    pub fmi2SetDebugLogging: SetDebugLogging,
    pub fmi2Instantiate: Instantiate,
    pub fmi2FreeInstance: FreeInstance,
    pub fmi2SetupExperiment: SetupExperiment,
    pub fmi2EnterInitializationMode: Simple,
    pub fmi2ExitInitializationMode: Simple,
    pub fmi2Terminate: Simple,
    pub fmi2Reset: Simple,
    pub fmi2GetReal: GetReal,
    pub fmi2GetInteger: GetInteger,
    pub fmi2GetBoolean: GetBoolean,
    pub fmi2GetString: GetString,
    pub fmi2SetReal: SetReal,
    pub fmi2SetInteger: SetInteger,
    pub fmi2SetBoolean: SetBoolean,
    pub fmi2SetString: SetString,
    pub fmi2GetFMUstate: GetFMUstate,
    pub fmi2SetFMUstate: SetFMUstate,
    pub fmi2FreeFMUstate: FreeFMUstate,
    pub fmi2SerializedFMUstateSize: SerializedSize,
    pub fmi2SerializeFMUstate: Serialize,
    pub fmi2DeSerializeFMUstate: DeSerialize,
    pub fmi2GetDirectionalDerivative: DirectionalDerivative,
    pub fmi2SetRealInputDerivatives: SetInputDerivatives,
    pub fmi2GetRealOutputDerivatives: GetOutputDerivatives,
    pub fmi2DoStep: DoStep,
    pub fmi2CancelStep: Simple,
    pub fmi2GetStatus: GetStatus,
    pub fmi2GetRealStatus: GetRealStatus,
    pub fmi2GetIntegerStatus: GetIntegerStatus,
    pub fmi2GetBooleanStatus: GetBooleanStatus,
    pub fmi2GetStringStatus: GetStringStatus,
    pub fmi2EnterEventMode: Simple,
    pub fmi2NewDiscreteStates: NewDiscreteStates,
    pub fmi2EnterContinuousTimeMode: Simple,
    pub fmi2CompletedIntegratorStep: CompletedIntegratorStep,
    pub fmi2SetTime: SetTime,
    pub fmi2SetContinuousStates: SetArray,
    pub fmi2GetDerivatives: GetArray,
    pub fmi2GetEventIndicators: GetArray,
    pub fmi2GetContinuousStates: GetArray,
    pub fmi2GetNominalsOfContinuousStates: GetArray,
}

/// A loaded FMU: extracted archive, its model description and the library (never unloaded).
pub struct Fmu {
    pub name: String,
    pub model_identifier: String,
    pub guid: String,
    pub resource_uri: CString,
    pub model_description: String,
    pub so_path: PathBuf,
    pub api: Api,
    _extracted: crate::Extracted,
    _lib: libloading::Library,
}

// SAFETY: the library handle and plain function pointers are usable from any thread (the FMU
// instances are not shared between threads by these tests).
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

macro_rules! load_api {
    ($lib:expr; $($f:ident),* $(,)?) => {
        Api { $(
            $f: *unsafe { $lib.get(stringify!($f)) }
                .unwrap_or_else(|e| panic!("the shared library does not export {}: {e}", stringify!($f))),
        )* }
    };
}

/// Every function of [`Api`] from a loaded FMU library (panics naming a missing symbol). The one
/// symbol list of the Rust importers (the reliability tests open their copies through it too).
pub fn api_of(lib: &libloading::Library) -> Api {
    load_api!(lib;
        fmi2GetTypesPlatform, fmi2GetVersion, fmi2SetDebugLogging, fmi2Instantiate, fmi2FreeInstance,
        fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset,
        fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString, fmi2SetReal, fmi2SetInteger, fmi2SetBoolean,
        fmi2SetString, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate, fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate, fmi2DeSerializeFMUstate, fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives,
        fmi2GetRealOutputDerivatives, fmi2DoStep, fmi2CancelStep, fmi2GetStatus, fmi2GetRealStatus,
        fmi2GetIntegerStatus, fmi2GetBooleanStatus, fmi2GetStringStatus,
        fmi2EnterEventMode, fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode, fmi2CompletedIntegratorStep,
        fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates,
        fmi2GetNominalsOfContinuousStates,
    )
}

fn open(name: &str) -> Fmu {
    let extracted = crate::extract_fmu(name);
    let md = extracted.model_description.clone();
    let model_identifier = crate::xml_attr(&md, "CoSimulation", "modelIdentifier")
        .unwrap_or_else(|| panic!("{name}: modelDescription.xml has no <CoSimulation modelIdentifier=...>"));
    let guid = crate::xml_attr(&md, "fmiModelDescription", "guid").unwrap_or_else(|| panic!("{name}: modelDescription.xml has no guid"));
    let so_path = extracted.shared_library(&model_identifier);
    let resource_uri = CString::new(format!("file://{}/resources", extracted.dir.path().display())).unwrap();
    // SAFETY: loading the FMU's shared library runs no user code besides its initializers.
    let lib = unsafe { libloading::Library::new(&so_path) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", so_path.display()));
    let api = api_of(&lib);
    Fmu { name: name.into(), model_identifier, guid, resource_uri, model_description: md, so_path, api, _extracted: extracted, _lib: lib }
}

/// The FMU `name` (`mr_damper` / `quarter_car`), extracted and loaded once per process.
pub fn load(name: &str) -> &'static Fmu {
    static CACHE: OnceLock<Mutex<HashMap<String, &'static Fmu>>> = OnceLock::new();
    logcap::install();
    let map = CACHE.get_or_init(Default::default);
    let mut m = map.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(f) = m.get(name) {
        return f;
    }
    let f: &'static Fmu = Box::leak(Box::new(open(name)));
    m.insert(name.to_string(), f);
    f
}

/// The callbacks given to every raw instance: `fmi_sys`'s C logger, calloc/free.
pub fn callbacks() -> Box<fmi2CallbackFunctions> {
    unsafe extern "C" fn alloc(n: usize, size: usize) -> *mut std::os::raw::c_void {
        unsafe { libc_calloc(n, size) }
    }
    unsafe extern "C" fn free(p: *mut std::os::raw::c_void) {
        unsafe { libc_free(p) }
    }
    Box::new(fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: Some(alloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    })
}

unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut std::os::raw::c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut std::os::raw::c_void);
}

/// Messages logged for an instance name, with a read mark.
pub struct LogView {
    pub name: String,
    mark: Cell<usize>,
}

impl LogView {
    pub fn new(name: &str) -> Self {
        LogView { name: name.into(), mark: Cell::new(0) }
    }
    /// Every message so far.
    pub fn all(&self) -> Vec<Captured> {
        logcap::messages_for(&self.name)
    }
    /// Messages since the previous call to `new_messages`/`expect_*` (advances the mark).
    pub fn new_messages(&self) -> Vec<Captured> {
        let all = self.all();
        let from = self.mark.get().min(all.len());
        self.mark.set(all.len());
        all[from..].to_vec()
    }
    /// Assert `status == fmi2Error` and that a message logged by this call (since the mark)
    /// mentions every one of `needles` (case-insensitive, whole tokens; see
    /// [`logcap::mentions`]) and is logged at error level.
    #[track_caller]
    pub fn expect_error(&self, status: fmi2Status, what: &str, needles: &[&str]) {
        let msgs = self.new_messages();
        assert_eq!(
            status,
        fmi2Error,
            "{what}: expected fmi2Error, got {} ({status}); log:\n{}",
            status_name(status),
            logcap::render(&msgs)
        );
        let hit = msgs.iter().any(|m| m.level == log::Level::Error && needles.iter().all(|n| logcap::mentions(&m.message, n)));
        assert!(
            hit,
            "{what}: returned fmi2Error but no error message mentions all of {needles:?}; messages of this call:\n{}",
            logcap::render(&msgs)
        );
    }
    /// Assert `status == fmi2OK` and that no error was logged since the mark.
    #[track_caller]
    pub fn expect_ok(&self, status: fmi2Status, what: &str) {
        let msgs = self.new_messages();
        assert_eq!(status, fmi2OK, "{what}: expected fmi2OK, got {} ({status}); log:\n{}", status_name(status), logcap::render(&msgs));
        let errors: Vec<_> = msgs.iter().filter(|m| m.level <= log::Level::Warn).cloned().collect();
        assert!(errors.is_empty(), "{what}: returned fmi2OK but logged:\n{}", logcap::render(&errors));
    }
}

/// One FMU instance through the raw API. Freed on drop.
pub struct Inst {
    pub fmu: &'static Fmu,
    pub c: fmi2Component,
    pub log: LogView,
    /// See [`Inst::recovering`].
    recover: Cell<bool>,
    _name: CString,
    _callbacks: Box<fmi2CallbackFunctions>,
}

/// Result of [`instantiate`]: the component (maybe NULL) and the messages logged meanwhile.
pub struct Instantiated {
    pub c: fmi2Component,
    pub log: LogView,
    pub name: CString,
    pub callbacks: Box<fmi2CallbackFunctions>,
}

/// Call `fmi2Instantiate` with the given type and GUID (NULL when `None`).
pub fn instantiate(fmu: &'static Fmu, label: &str, fmu_type: fmi2Type, guid: Option<&str>, logging_on: bool) -> Instantiated {
    let name_s = crate::unique_name(label);
    let name = CString::new(name_s.clone()).unwrap();
    let guid_c = guid.map(|g| CString::new(g).unwrap());
    let callbacks = callbacks();
    // SAFETY: valid strings and callbacks outliving the call (and the instance).
    let c = unsafe {
        (fmu.api.fmi2Instantiate)(
            name.as_ptr(),
            fmu_type,
            guid_c.as_ref().map_or(std::ptr::null(), |g| g.as_ptr()),
            fmu.resource_uri.as_ptr(),
            &*callbacks,
        fmi2False,
            if logging_on { fmi2True } else { fmi2False },
    )
    };
    Instantiated { c, log: LogView::new(&name_s), name, callbacks }
}

impl Inst {
    /// A Co-Simulation instance with the FMU's own GUID, debug logging off.
    pub fn new(fmu: &'static Fmu, label: &str) -> Inst {
        Self::with_logging(fmu, label, false)
    }

    pub fn with_logging(fmu: &'static Fmu, label: &str, logging_on: bool) -> Inst {
        Self::of_type(fmu, label, fmi2CoSimulation, logging_on)
    }

    /// A Model Exchange instance with the FMU's own GUID, debug logging off.
    pub fn model_exchange(fmu: &'static Fmu, label: &str) -> Inst {
        Self::of_type(fmu, label, fmi2ModelExchange, false)
    }

    /// An instance of `fmu_type` (fmi2ModelExchange / fmi2CoSimulation) with the FMU's GUID.
    pub fn of_type(fmu: &'static Fmu, label: &str, fmu_type: fmi2Type, logging_on: bool) -> Inst {
        let r = instantiate(fmu, label, fmu_type, Some(&fmu.guid), logging_on);
        assert!(!r.c.is_null(), "fmi2Instantiate of {} returned NULL; log:\n{}", fmu.name, logcap::render(&r.log.all()));
        r.log.new_messages();
        Inst { fmu, c: r.c, log: r.log, recover: Cell::new(false), _name: r.name, _callbacks: r.callbacks }
    }

    /// This instance, recovering from every `fmi2Error` of the wrappers below: each call is
    /// preceded by `fmi2GetFMUstate`, and when it returns `fmi2Error` (which puts the instance
    /// in the Error state, FMI 2.0.4 sections 3.2.3 and 4.2.4, docs/design.md) that state is
    /// restored with `fmi2SetFMUstate` (asserted OK) before the wrapper returns. For tests of
    /// error *messages* that go on with the same instance (tests/rust/errors.rs); the transition
    /// itself is tested without this (tests/rust/lifecycle.rs).
    pub fn recovering(self) -> Inst {
        self.recover.set(true);
        self
    }

    /// This instance without the recovery of [`Inst::recovering`].
    pub fn recovering_off(self) -> Inst {
        self.recover.set(false);
        self
    }

    /// `f` (one FMI call), with the recovery of [`Inst::recovering`] when it is on.
    #[track_caller]
    pub fn call(&self, f: impl FnOnce() -> fmi2Status) -> fmi2Status {
        if !self.recover.get() {
            return f();
        }
        let api = self.api();
        let mut before: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance, a fresh state slot.
        let got = unsafe { (api.fmi2GetFMUstate)(self.c, &mut before) } == fmi2OK;
        let s = f();
        if got {
            if s == fmi2Error {
                // SAFETY: a state of this instance.
                let r = unsafe { (api.fmi2SetFMUstate)(self.c, before) };
                assert_eq!(r, fmi2OK, "{}: fmi2SetFMUstate of the state before an fmi2Error returned {}", self.fmu.name, status_name(r));
            }
            // SAFETY: as above; freed once.
            unsafe { (api.fmi2FreeFMUstate)(self.c, &mut before) };
        }
        s
    }

    pub fn api(&self) -> &'static Api {
        &self.fmu.api
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2SetupExperiment)(self.c, fmi2False, 0.0, start, stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0)) })
    }
    pub fn enter_init(&self) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2EnterInitializationMode)(self.c) })
    }
    pub fn exit_init(&self) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2ExitInitializationMode)(self.c) })
    }
    pub fn terminate(&self) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2Terminate)(self.c) })
    }
    pub fn reset(&self) -> fmi2Status {
        unsafe { (self.api().fmi2Reset)(self.c) }
    }
    /// setup + enter + exit, each asserted OK.
    #[track_caller]
    pub fn init(&self, start: f64, stop: Option<f64>) {
        self.log.expect_ok(self.setup(start, stop), "fmi2SetupExperiment");
        self.log.expect_ok(self.enter_init(), "fmi2EnterInitializationMode");
        self.log.expect_ok(self.exit_init(), "fmi2ExitInitializationMode");
    }
    /// setup + enter, then `set` (in Initialization Mode), then exit; each asserted OK.
    #[track_caller]
    pub fn init_with(&self, start: f64, stop: Option<f64>, set: impl FnOnce(&Inst)) {
        self.log.expect_ok(self.setup(start, stop), "fmi2SetupExperiment");
        self.log.expect_ok(self.enter_init(), "fmi2EnterInitializationMode");
        set(self);
        self.log.expect_ok(self.exit_init(), "fmi2ExitInitializationMode");
    }

    pub fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), v.len());
        self.call(|| unsafe { (self.api().fmi2SetReal)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) })
    }
    pub fn get_real(&self, vr: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vr.len()];
        let s = self.call(|| unsafe { (self.api().fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) });
        (s, v)
    }
    pub fn set_integer(&self, vr: &[u32], v: &[i32]) -> fmi2Status {
        assert_eq!(vr.len(), v.len());
        self.call(|| unsafe { (self.api().fmi2SetInteger)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) })
    }
    pub fn get_integer(&self, vr: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut v = vec![i32::MIN; vr.len()];
        let s = self.call(|| unsafe { (self.api().fmi2GetInteger)(self.c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) });
        (s, v)
    }
    /// Set Reals, asserting OK.
    #[track_caller]
    pub fn set(&self, vr: &[u32], v: &[f64]) {
        let s = self.set_real(vr, v);
        self.log.expect_ok(s, &format!("fmi2SetReal({vr:?}, {v:?})"));
    }
    /// Get Reals, asserting OK.
    #[track_caller]
    pub fn reals(&self, vr: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_real(vr);
        self.log.expect_ok(s, &format!("fmi2GetReal({vr:?})"));
        v
    }
    #[track_caller]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals(&[vr])[0]
    }
    #[track_caller]
    pub fn integer(&self, vr: u32) -> i32 {
        let (s, v) = self.get_integer(&[vr]);
        self.log.expect_ok(s, &format!("fmi2GetInteger({vr})"));
        v[0]
    }
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2DoStep)(self.c, t, h, fmi2True) })
    }
    #[track_caller]
    pub fn step(&self, t: f64, h: f64) {
        let s = self.do_step(t, h);
        self.log.expect_ok(s, &format!("fmi2DoStep({t}, {h})"));
    }
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, asserted OK.
    #[track_caller]
    pub fn time(&self) -> f64 {
        let mut t = f64::NAN;
        let s = unsafe { (self.api().fmi2GetRealStatus)(self.c, fmi2LastSuccessfulTime, &mut t) };
        self.log.expect_ok(s, "fmi2GetRealStatus(fmi2LastSuccessfulTime)");
        t
    }

    // ---- Model Exchange ----
    pub fn enter_event_mode(&self) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2EnterEventMode)(self.c) })
    }
    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2EnterContinuousTimeMode)(self.c) })
    }
    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo { newDiscreteStatesNeeded: 7, terminateSimulation: 7, nominalsOfContinuousStatesChanged: 7, valuesOfContinuousStatesChanged: 7, nextEventTimeDefined: 7, nextEventTime: f64::NAN };
        let s = self.call(|| unsafe { (self.api().fmi2NewDiscreteStates)(self.c, &mut info) });
        (s, info)
    }
    /// `fmi2NewDiscreteStates`, asserted OK and converged (newDiscreteStatesNeeded false);
    /// the next time event, if any.
    #[track_caller]
    pub fn event_update(&self) -> Option<f64> {
        let (s, info) = self.new_discrete_states();
        self.log.expect_ok(s, "fmi2NewDiscreteStates");
        assert_eq!(info.newDiscreteStatesNeeded, fmi2False, "newDiscreteStatesNeeded");
        assert_eq!(info.terminateSimulation, fmi2False, "terminateSimulation");
        assert_eq!(info.valuesOfContinuousStatesChanged, fmi2False, "valuesOfContinuousStatesChanged");
        assert_eq!(info.nominalsOfContinuousStatesChanged, fmi2False, "nominalsOfContinuousStatesChanged");
        (info.nextEventTimeDefined == fmi2True).then_some(info.nextEventTime)
    }
    pub fn completed_integrator_step(&self) -> (fmi2Status, bool, bool) {
        let (mut enter, mut term) = (7, 7);
        let s = self.call(|| unsafe { (self.api().fmi2CompletedIntegratorStep)(self.c, fmi2True, &mut enter, &mut term) });
        (s, enter == fmi2True, term == fmi2True)
    }
    pub fn set_time(&self, t: f64) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2SetTime)(self.c, t) })
    }
    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) })
    }
    /// `f` (one of the ME getters taking `(c, array, n)`) into a fresh NaN-filled array of `n`.
    pub fn get_array(&self, f: GetArray, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; n];
        let s = self.call(|| unsafe { f(self.c, v.as_mut_ptr(), n) });
        (s, v)
    }
    #[track_caller]
    pub fn derivatives(&self, n: usize) -> Vec<f64> {
        let (s, v) = self.get_array(self.api().fmi2GetDerivatives, n);
        self.log.expect_ok(s, "fmi2GetDerivatives");
        v
    }
    #[track_caller]
    pub fn continuous_states(&self, n: usize) -> Vec<f64> {
        let (s, v) = self.get_array(self.api().fmi2GetContinuousStates, n);
        self.log.expect_ok(s, "fmi2GetContinuousStates");
        v
    }

    pub fn get_state_into(&self, slot: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api().fmi2GetFMUstate)(self.c, slot) }
    }
    /// A new FMU state, asserted OK.
    #[track_caller]
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = self.get_state_into(&mut s);
        self.log.expect_ok(st, "fmi2GetFMUstate");
        assert!(!s.is_null(), "fmi2GetFMUstate returned OK and a NULL state");
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2SetFMUstate)(self.c, s) })
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2FreeFMUstate)(self.c, s) })
    }
    /// Serialize, asserting OK.
    #[track_caller]
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        let st = unsafe { (self.api().fmi2SerializedFMUstateSize)(self.c, s, &mut n) };
        self.log.expect_ok(st, "fmi2SerializedFMUstateSize");
        assert!(n > 0, "fmi2SerializedFMUstateSize = 0");
        let mut buf = vec![0u8; n];
        let st = unsafe { (self.api().fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n) };
        self.log.expect_ok(st, "fmi2SerializeFMUstate");
        buf
    }
    /// `fmi2DeSerializeFMUstate` into `slot` (NULL: a new state).
    pub fn deserialize_into(&self, bytes: &[u8], slot: &mut fmi2FMUstate) -> fmi2Status {
        self.call(|| unsafe { (self.api().fmi2DeSerializeFMUstate)(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), slot) })
    }
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let cs: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ps: Vec<fmi2String> = cs.iter().map(|c| c.as_ptr()).collect();
        self.call(|| unsafe {
            (self.api().fmi2SetDebugLogging)(
                self.c,
                on as fmi2Boolean,
                ps.len(),
                if ps.is_empty() { std::ptr::null() } else { ps.as_ptr() },
            )
        })
    }
}

impl Fmu {
    /// The declared start value of `var` (modelDescription.xml).
    #[track_caller]
    pub fn start(&self, var: &str) -> f64 {
        crate::xml_start(&self.model_description, var)
            .unwrap_or_else(|| panic!("{}: no start value for `{var}` in modelDescription.xml", self.name))
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed once.
        unsafe { (self.fmu.api.fmi2FreeInstance)(self.c) };
    }
}

/// `fmi2GetTypesPlatform()` / `fmi2GetVersion()` as Rust strings.
pub fn c_string(p: fmi2String) -> String {
    assert!(!p.is_null(), "NULL string");
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The FMI 3.0 side of this loader: the packaged `dist/fmi3/<name>.fmu`, the functions the
/// FMI 3.0 tests call (typed as in `fmi3Functions.h`; `fmi3Boolean` as `u8`), and an
/// `fmi3LogMessageCallback` that forwards into [`crate::logcap`] with the instance name (passed
/// as the instance environment) as target, so [`LogView`] reads FMI 3.0 messages too.
pub mod fmi3 {
    use super::*;
    use std::os::raw::{c_char, c_uint, c_void};

    pub type Status = c_uint;
    pub type Instance = *mut c_void;
    type Simple3 = unsafe extern "C" fn(Instance) -> Status;
    type Log3 = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
    type InstantiateCS = unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        u8,
        u8,
        u8,
        u8,
        *const u32,
        usize,
        *mut c_void,
        Option<Log3>,
        *const c_void,
    ) -> Instance;
    type InstantiateME = unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, u8, u8, *mut c_void, Option<Log3>) -> Instance;
    type EnterInit = unsafe extern "C" fn(Instance, u8, f64, f64, u8, f64) -> Status;
    type GetF64 = unsafe extern "C" fn(Instance, *const u32, usize, *mut f64, usize) -> Status;
    type SetF64 = unsafe extern "C" fn(Instance, *const u32, usize, *const f64, usize) -> Status;
    type GetI32 = unsafe extern "C" fn(Instance, *const u32, usize, *mut i32, usize) -> Status;
    type SetI32 = unsafe extern "C" fn(Instance, *const u32, usize, *const i32, usize) -> Status;
    type GetF32 = unsafe extern "C" fn(Instance, *const u32, usize, *mut f32, usize) -> Status;
    type GetClock = unsafe extern "C" fn(Instance, *const u32, usize, *mut u8) -> Status;
    type DoStep3 = unsafe extern "C" fn(Instance, f64, f64, u8, *mut u8, *mut u8, *mut u8, *mut f64) -> Status;
    type GetState = unsafe extern "C" fn(Instance, *mut *mut c_void) -> Status;
    type SetState = unsafe extern "C" fn(Instance, *mut c_void) -> Status;
    type Size = unsafe extern "C" fn(Instance, *mut c_void, *mut usize) -> Status;
    type Ser = unsafe extern "C" fn(Instance, *mut c_void, *mut u8, usize) -> Status;
    type De = unsafe extern "C" fn(Instance, *const u8, usize, *mut *mut c_void) -> Status;
    type Deriv = unsafe extern "C" fn(Instance, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> Status;
    type Update = unsafe extern "C" fn(Instance, *mut u8, *mut u8, *mut u8, *mut u8, *mut u8, *mut f64) -> Status;
    type Completed = unsafe extern "C" fn(Instance, u8, *mut u8, *mut u8) -> Status;
    type SetTime3 = unsafe extern "C" fn(Instance, f64) -> Status;
    type SetArr = unsafe extern "C" fn(Instance, *const f64, usize) -> Status;
    type GetArr = unsafe extern "C" fn(Instance, *mut f64, usize) -> Status;
    type Count = unsafe extern "C" fn(Instance, *mut usize) -> Status;

    /// The FMI 3.0 functions the tests call.
    pub struct Api3 {
        pub fmi3InstantiateCoSimulation: InstantiateCS,
        pub fmi3InstantiateModelExchange: InstantiateME,
        pub fmi3FreeInstance: unsafe extern "C" fn(Instance),
        pub fmi3EnterInitializationMode: EnterInit,
        pub fmi3ExitInitializationMode: Simple3,
        pub fmi3Terminate: Simple3,
        pub fmi3Reset: Simple3,
        pub fmi3GetFloat64: GetF64,
        pub fmi3SetFloat64: SetF64,
        pub fmi3GetInt32: GetI32,
        pub fmi3SetInt32: SetI32,
        pub fmi3GetFloat32: GetF32,
        pub fmi3GetClock: GetClock,
        pub fmi3DoStep: DoStep3,
        pub fmi3EnterStepMode: Simple3,
        pub fmi3EnterConfigurationMode: Simple3,
        pub fmi3EvaluateDiscreteStates: Simple3,
        pub fmi3GetFMUState: GetState,
        pub fmi3SetFMUState: SetState,
        pub fmi3FreeFMUState: GetState,
        pub fmi3SerializedFMUStateSize: Size,
        pub fmi3SerializeFMUState: Ser,
        pub fmi3DeserializeFMUState: De,
        pub fmi3GetDirectionalDerivative: Deriv,
        pub fmi3GetAdjointDerivative: Deriv,
        pub fmi3EnterEventMode: Simple3,
        pub fmi3UpdateDiscreteStates: Update,
        pub fmi3EnterContinuousTimeMode: Simple3,
        pub fmi3CompletedIntegratorStep: Completed,
        pub fmi3SetTime: SetTime3,
        pub fmi3SetContinuousStates: SetArr,
        pub fmi3GetContinuousStateDerivatives: GetArr,
        pub fmi3GetContinuousStates: GetArr,
        pub fmi3GetNumberOfContinuousStates: Count,
    }

    macro_rules! load3 {
        ($lib:expr; $($f:ident),* $(,)?) => {
            Api3 { $(
                $f: *unsafe { $lib.get(stringify!($f)) }
                    .unwrap_or_else(|e| panic!("the shared library does not export {}: {e}", stringify!($f))),
            )* }
        };
    }

    /// A loaded FMI 3.0 edition (never unloaded).
    pub struct Fmu3 {
        pub name: String,
        pub token: CString,
        pub model_description: String,
        pub api: Api3,
        _extracted: crate::Extracted,
        _lib: libloading::Library,
    }
    // SAFETY: as for `Fmu`.
    unsafe impl Sync for Fmu3 {}
    unsafe impl Send for Fmu3 {}

    /// `dist/fmi3/<name>.fmu` (run `./scripts/build` first), extracted and loaded once per process.
    pub fn load(name: &str) -> &'static Fmu3 {
        static CACHE: OnceLock<Mutex<HashMap<String, &'static Fmu3>>> = OnceLock::new();
        logcap::install();
        let mut m = CACHE.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = m.get(name) {
            return f;
        }
        let path = crate::dist_dir().join("fmi3").join(format!("{name}.fmu"));
        assert!(path.is_file(), "{} is missing: run ./scripts/build (it packages the FMI 3.0 editions into dist/fmi3/)", path.display());
        let ex = crate::extract(&path);
        let md = ex.model_description.clone();
        let token = crate::xml_attr(&md, "fmiModelDescription", "instantiationToken").unwrap_or_else(|| panic!("{name}: no instantiationToken"));
        // the Windows build of the tests (under Wine, tests/python/test_win64.py) loads the DLL
        let (platform, ext) = if cfg!(windows) { ("x86_64-windows", "dll") } else { ("x86_64-linux", "so") };
        let so = ex.dir.path().join("binaries").join(platform).join(format!("{name}.{ext}"));
        // SAFETY: loading the FMU's shared library runs no user code besides its initializers.
        let lib = unsafe { libloading::Library::new(&so) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", so.display()));
        let api = load3!(lib;
            fmi3InstantiateCoSimulation, fmi3InstantiateModelExchange, fmi3FreeInstance, fmi3EnterInitializationMode,
            fmi3ExitInitializationMode, fmi3Terminate, fmi3Reset, fmi3GetFloat64, fmi3SetFloat64, fmi3GetInt32,
            fmi3SetInt32, fmi3GetFloat32, fmi3GetClock, fmi3DoStep, fmi3EnterStepMode, fmi3EnterConfigurationMode,
            fmi3EvaluateDiscreteStates, fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState, fmi3SerializedFMUStateSize,
            fmi3SerializeFMUState, fmi3DeserializeFMUState, fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative,
            fmi3EnterEventMode, fmi3UpdateDiscreteStates, fmi3EnterContinuousTimeMode, fmi3CompletedIntegratorStep,
            fmi3SetTime, fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives, fmi3GetContinuousStates,
            fmi3GetNumberOfContinuousStates,
        );
        let f: &'static Fmu3 =
            Box::leak(Box::new(Fmu3 { name: name.into(), token: CString::new(token).unwrap(), model_description: md, api, _extracted: ex, _lib: lib }));
        m.insert(name.to_string(), f);
        f
    }

    /// The `fmi3LogMessageCallback` of every instance: the environment is the instance's
    /// name (a NUL-terminated string owned by [`Inst3`]).
    unsafe extern "C" fn log_message(env: *mut c_void, status: Status, _category: *const c_char, message: *const c_char) {
        // SAFETY: `env` is the CString of the instance name, `message` a C string (FMI contract).
        let target = unsafe { CStr::from_ptr(env as *const c_char) }.to_string_lossy().to_string();
        let msg = unsafe { CStr::from_ptr(message) }.to_string_lossy().to_string();
        let level = match status {
            0 => log::Level::Info,
            1 | 2 => log::Level::Warn,
            _ => log::Level::Error,
        };
        log::log!(target: &target, level, "{msg}");
    }

    /// One FMI 3.0 instance (NULL when instantiation failed). Freed on drop.
    pub struct Inst3 {
        pub fmu: &'static Fmu3,
        pub c: Instance,
        pub log: LogView,
        _name: Box<CString>,
    }

    impl Inst3 {
        /// `fmi3InstantiateCoSimulation` (`me = false`) or `fmi3InstantiateModelExchange`.
        pub fn new(fmu: &'static Fmu3, label: &str, me: bool) -> Inst3 {
            let name = Box::new(CString::new(crate::unique_name(label)).unwrap());
            let env = name.as_ptr() as *mut c_void;
            // SAFETY: valid strings; the name (the environment) outlives the instance.
            let c = unsafe {
                if me {
                    (fmu.api.fmi3InstantiateModelExchange)(name.as_ptr(), fmu.token.as_ptr(), c"".as_ptr(), 0, 1, env, Some(log_message))
                } else {
                    // loggingOn = true: with it off an FMI 3.0 FMU logs nothing at all
                    (fmu.api.fmi3InstantiateCoSimulation)(
                        name.as_ptr(),
                        fmu.token.as_ptr(),
                        c"".as_ptr(),
                        0,
                        1,
                        0,
                        0,
                        std::ptr::null(),
                        0,
                        env,
                        Some(log_message),
                        std::ptr::null(),
                    )
                }
            };
            let log = LogView::new(&name.to_string_lossy());
            Inst3 { fmu, c, log, _name: name }
        }
        pub fn api(&self) -> &'static Api3 {
            &self.fmu.api
        }
        pub fn get_f64(&self, vr: &[u32]) -> (Status, Vec<f64>) {
            let mut v = vec![0.0; vr.len()];
            let s = unsafe { (self.api().fmi3GetFloat64)(self.c, vr.as_ptr(), vr.len(), v.as_mut_ptr(), v.len()) };
            (s, v)
        }
        pub fn set_f64(&self, vr: &[u32], v: &[f64]) -> Status {
            unsafe { (self.api().fmi3SetFloat64)(self.c, vr.as_ptr(), vr.len(), v.as_ptr(), v.len()) }
        }
        pub fn set_i32(&self, vr: &[u32], v: &[i32]) -> Status {
            unsafe { (self.api().fmi3SetInt32)(self.c, vr.as_ptr(), vr.len(), v.as_ptr(), v.len()) }
        }
        pub fn enter_init(&self, start: f64) -> Status {
            unsafe { (self.api().fmi3EnterInitializationMode)(self.c, 0, 0.0, start, 0, 0.0) }
        }
        /// `fmi3DoStep`; the out-parameters (`eventHandlingNeeded`, `terminateSimulation`,
        /// `earlyReturn`, `lastSuccessfulTime`).
        pub fn do_step(&self, t: f64, h: f64) -> (Status, [u8; 3], f64) {
            let (mut e, mut term, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
            let s = unsafe { (self.api().fmi3DoStep)(self.c, t, h, 0, &mut e, &mut term, &mut early, &mut last) };
            (s, [e, term, early], last)
        }
        pub fn directional(&self, adjoint: bool, u: &[u32], k: &[u32], seed: &[f64], n_out: usize) -> (Status, Vec<f64>) {
            let mut out = vec![0.0; n_out];
            let f = if adjoint { self.api().fmi3GetAdjointDerivative } else { self.api().fmi3GetDirectionalDerivative };
            let s = unsafe { f(self.c, u.as_ptr(), u.len(), k.as_ptr(), k.len(), seed.as_ptr(), seed.len(), out.as_mut_ptr(), out.len()) };
            (s, out)
        }
        /// `fmi3UpdateDiscreteStates`: status, the five flags, `nextEventTime`.
        pub fn update_discrete_states(&self) -> (Status, [u8; 5], f64) {
            let mut f = [9u8; 5];
            let mut next = f64::NAN;
            let [a, b, c, d, e] = &mut f;
            let s = unsafe { (self.api().fmi3UpdateDiscreteStates)(self.c, a, b, c, d, e, &mut next) };
            (s, f, next)
        }
    }

    impl Drop for Inst3 {
        fn drop(&mut self) {
            if !self.c.is_null() {
                // SAFETY: a live instance of this library, freed once.
                unsafe { (self.fmu.api.fmi3FreeInstance)(self.c) };
            }
        }
    }
}
