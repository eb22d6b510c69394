//! Helpers shared by the `reliability_*` test binaries (included with `#[path]`, not a test
//! target of its own):
//!
//! * [`Lib`]: one FMU shared library opened from its own extraction directory, so a process
//!   can hold several copies of the same FMU (two paths) and unload them again; the function
//!   table is [`raw::Api`] of the common importer;
//! * [`Recorder`] + [`callbacks`]: an `fmi2CallbackLogger` that records per instance (through
//!   `componentEnvironment`, no global state, no lock shared between instances) and checks the
//!   shape of every call (`"%s"` format, declared category, instance name);
//! * [`Slave`]: one instance with its own recorder, freed on drop;
//! * [`heap_in_use`], [`rss_bytes`]: memory figures of this process;
//! * [`SplitMix`], [`Fnv`]: a deterministic generator and a running hash of `f64` bits.
#![allow(dead_code, non_upper_case_globals, clippy::missing_safety_doc)]

use integration_tests::fmi2_export::types::*;
use integration_tests::raw;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

// x86-64 Linux loads the linux64 binaries; the Windows build of reliability_fuzz and
// reliability_bad_inputs (scripts/win64.sh, run under Wine by tests/python/test_win64.py)
// loads the win64 DLLs; the AArch64 Linux build (scripts/aarch64.sh, run under qemu by
// tests/python/test_aarch64.py) loads `binaries/linux64` of FMU copies that hold the AArch64
// libraries there (FMI 2.0's folder for 64-bit Linux, as fmpy reads it on Arm).
#[cfg(not(any(
    all(target_arch = "x86_64", any(target_os = "linux", windows)),
    all(target_arch = "aarch64", target_os = "linux")
)))]
compile_error!("the reliability tests load the linux64 or win64 binaries of the FMUs (x86-64 Linux or Windows, AArch64 Linux)");

// --------------------------------------------------------------------------------------------
// Loading
// --------------------------------------------------------------------------------------------

/// One opened copy of an FMU's shared library.
pub struct Lib {
    /// `mr_damper` / `quarter_car`.
    pub name: String,
    pub guid: String,
    pub model_description: String,
    /// The `.so` this copy was opened from.
    pub so_path: PathBuf,
    /// `file://<extraction>/resources`.
    pub resource_uri: CString,
    pub api: raw::Api,
    // Field order matters: the library is closed before its directory is removed.
    lib: Option<libloading::Library>,
    _dir: tempfile::TempDir,
}

impl Lib {
    /// Extract `dist/<name>.fmu` into a new temporary directory and `dlopen` its binary. Every
    /// call gives a copy at a different path, i.e. a separately loaded library with its own
    /// code and statics (glibc identifies loaded objects by path and inode).
    pub fn open(name: &str) -> Lib {
        let ex = integration_tests::extract_fmu(name);
        let md = ex.model_description.clone();
        let id = integration_tests::xml_attr(&md, "CoSimulation", "modelIdentifier").expect("modelIdentifier");
        let guid = integration_tests::xml_attr(&md, "fmiModelDescription", "guid").expect("guid");
        let so_path = ex.shared_library(&id);
        let resource_uri = CString::new(format!("file://{}/resources", ex.dir.path().display())).unwrap();
        // SAFETY: loading the FMU's shared library runs no user code besides its initializers.
        let lib = unsafe { libloading::Library::new(&so_path) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", so_path.display()));
        let api = raw::api_of(&lib);
        Lib { name: name.to_string(), guid, model_description: md, so_path, resource_uri, api, lib: Some(lib), _dir: ex.dir }
    }

    /// A copy that lives for the rest of the process.
    pub fn leak(name: &str) -> &'static Lib {
        Box::leak(Box::new(Lib::open(name)))
    }

    /// `dlclose` the library now (the caller guarantees no instance of it is alive).
    pub fn close(mut self) {
        if let Some(l) = self.lib.take() {
            l.close().unwrap_or_else(|e| panic!("dlclose of {}: {e}", self.so_path.display()));
        }
    }

    pub fn dir(&self) -> &Path {
        self._dir.path()
    }
}

/// One copy per FMU per process (the copy most tests use).
pub fn lib(name: &str) -> &'static Lib {
    use std::collections::HashMap;
    use std::sync::OnceLock;
    static CACHE: OnceLock<Mutex<HashMap<String, &'static Lib>>> = OnceLock::new();
    let mut m = CACHE.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    m.entry(name.to_string()).or_insert_with(|| Lib::leak(name))
}

// --------------------------------------------------------------------------------------------
// The recording logger
// --------------------------------------------------------------------------------------------

/// One logger call.
#[derive(Clone, Debug)]
pub struct Record {
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

/// Where the logger of one instance writes (pointed to by `componentEnvironment`).
pub struct Recorder {
    /// The instance name given to `fmi2Instantiate` (what the logger must be called with).
    pub expected_name: Option<String>,
    pub records: Mutex<Vec<Record>>,
    /// Calls of the logger that break the contract (format, category, name, status).
    pub violations: Mutex<Vec<String>>,
}

/// The categories every FMU of this project declares (fmi2-export/src/logging.rs); checked
/// against modelDescription.xml by [`declared_categories`].
pub const CATEGORIES: [&str; 4] = ["logStatusError", "logStatusWarning", "logEvents", "logCalls"];

impl Recorder {
    pub fn new(expected_name: Option<&str>) -> Box<Recorder> {
        Box::new(Recorder { expected_name: expected_name.map(str::to_string), records: Mutex::new(Vec::new()), violations: Mutex::new(Vec::new()) })
    }
    pub fn len(&self) -> usize {
        self.records.lock().unwrap().len()
    }
    pub fn since(&self, from: usize) -> Vec<Record> {
        let r = self.records.lock().unwrap();
        r[from.min(r.len())..].to_vec()
    }
    pub fn all(&self) -> Vec<Record> {
        self.records.lock().unwrap().clone()
    }
    pub fn clear(&self) {
        self.records.lock().unwrap().clear();
    }
    pub fn take_violations(&self) -> Vec<String> {
        std::mem::take(&mut *self.violations.lock().unwrap())
    }
    pub fn errors_since(&self, from: usize) -> Vec<String> {
        self.since(from).into_iter().filter(|r| r.status == fmi2Error).map(|r| r.message).collect()
    }
}

/// The logger handed to the FMUs.
///
/// `fmi2CallbackLogger` is a C variadic function. The FMUs call it as
/// `logger(env, name, status, category, "%s", message)` (docs/design.md): on x86-64 System V a
/// variadic call passes its first six integer/pointer arguments in the same registers as a
/// non-variadic call (rdi, rsi, rdx, rcx, r8, r9), so this six-parameter function receives
/// exactly those arguments. The format is checked to be `"%s"` *before* the sixth argument is
/// read, so a call of any other shape is reported as a violation and never dereferenced.
unsafe extern "C" fn record_logger(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    if env.is_null() {
        return; // not one of ours (cannot happen: every instance gets its recorder)
    }
    // SAFETY: `env` is the `Box<Recorder>` given as componentEnvironment, alive while the
    // instance is.
    let rec = unsafe { &*(env as *const Recorder) };
    let text = |p: *const c_char| -> Option<String> {
        if p.is_null() { None } else { Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()) }
    };
    let mut bad = Vec::new();
    let fmt = text(format);
    if fmt.as_deref() != Some("%s") {
        bad.push(format!("logger called with format {fmt:?} instead of \"%s\""));
    }
    let cat = text(category).unwrap_or_else(|| {
        bad.push("logger called with a NULL category".into());
        String::new()
    });
    if !cat.is_empty() && !CATEGORIES.contains(&cat.as_str()) {
        bad.push(format!("logger called with undeclared category `{cat}`"));
    }
    let name = text(instance_name);
    if let Some(want) = &rec.expected_name {
        if name.as_deref() != Some(want.as_str()) {
            bad.push(format!("logger called with instance name {name:?}, the instance is {want:?}"));
        }
    }
    if status > fmi2Fatal {
        bad.push(format!("logger called with status {status} (fmi2Pending or unknown)"));
    }
    let message = if fmt.as_deref() == Some("%s") {
        // SAFETY: the format consumes exactly one `char*`, the sixth argument.
        text(arg).unwrap_or_else(|| {
            bad.push("logger called with a NULL message".into());
            String::new()
        })
    } else {
        fmt.unwrap_or_default()
    };
    if matches!(status, fmi2Error | fmi2Fatal) && cat != "logStatusError" {
        bad.push(format!("error logged under category `{cat}`: {message}"));
    }
    if !bad.is_empty() {
        rec.violations.lock().unwrap().extend(bad);
    }
    rec.records.lock().unwrap().push(Record { status, category: cat, message });
}

/// [`record_logger`] as the FMI type.
pub fn logger() -> fmi2CallbackLogger {
    type Six = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, *const c_char);
    type Variadic = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    // SAFETY: see record_logger (same registers for these six arguments on x86-64 SysV).
    Some(unsafe { std::mem::transmute::<Six, Variadic>(record_logger as Six) })
}

/// Callbacks writing to `rec` (no memory callbacks: the FMUs declare
/// canNotUseMemoryManagementFunctions and must never call them; they are set to functions that
/// abort so a call would be noticed).
pub fn callbacks(rec: &Recorder) -> Box<fmi2CallbackFunctions> {
    unsafe extern "C" fn no_alloc(_: usize, _: usize) -> *mut c_void {
        eprintln!("the FMU called allocateMemory although it declares canNotUseMemoryManagementFunctions");
        std::process::abort()
    }
    unsafe extern "C" fn no_free(_: *mut c_void) {
        eprintln!("the FMU called freeMemory although it declares canNotUseMemoryManagementFunctions");
        std::process::abort()
    }
    Box::new(fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: Some(no_alloc),
        freeMemory: Some(no_free),
        stepFinished: None,
        componentEnvironment: rec as *const Recorder as *mut c_void,
    })
}

/// The log categories declared in a modelDescription.xml, in order.
pub fn declared_categories(md: &str) -> Vec<String> {
    md.split("<Category ").skip(1).filter_map(|c| integration_tests::xml_attr(&format!("<x {c}"), "x", "name")).collect()
}

// --------------------------------------------------------------------------------------------
// One instance
// --------------------------------------------------------------------------------------------

/// One Co-Simulation instance with its own recorder; freed on drop.
pub struct Slave<'a> {
    pub lib: &'a Lib,
    pub c: fmi2Component,
    pub rec: Box<Recorder>,
    pub name: CString,
    _cb: Box<fmi2CallbackFunctions>,
}

// SAFETY: an instance is used by one thread at a time (moved, never shared); the FMU keeps no
// thread affinity (canBeInstantiatedOnlyOncePerProcess = false, no global mutable state).
unsafe impl Send for Slave<'_> {}

impl<'a> Slave<'a> {
    pub fn new(lib: &'a Lib, name: &str, logging_on: bool) -> Slave<'a> {
        Self::of_type(lib, name, fmi2CoSimulation, logging_on)
    }
    /// An instance of `fmu_type` (fmi2CoSimulation or fmi2ModelExchange).
    pub fn of_type(lib: &'a Lib, name: &str, fmu_type: fmi2Type, logging_on: bool) -> Slave<'a> {
        let rec = Recorder::new(Some(name));
        let cb = callbacks(&rec);
        let cname = CString::new(name).unwrap();
        let guid = CString::new(lib.guid.clone()).unwrap();
        // SAFETY: valid strings and callbacks outliving the instance.
        let c = unsafe {
            (lib.api.fmi2Instantiate)(cname.as_ptr(), fmu_type, guid.as_ptr(), lib.resource_uri.as_ptr(), &*cb, fmi2False, logging_on as fmi2Boolean)
        };
        assert!(!c.is_null(), "{}: fmi2Instantiate returned NULL: {:?}", lib.name, rec.all());
        Slave { lib, c, rec, name: cname, _cb: cb }
    }
    fn api(&self) -> &raw::Api {
        &self.lib.api
    }
    #[track_caller]
    pub fn ok(&self, s: fmi2Status, what: &str) {
        assert_eq!(s, fmi2OK, "{} {}: {what} returned {}; log: {:?}", self.lib.name, self.name.to_string_lossy(), status_name(s), self.rec.all());
    }
    /// setup(start, no stop) + enter + exit, each asserted OK.
    #[track_caller]
    pub fn init(&self, start: f64) {
        self.init_with(start, |_| {});
    }
    /// setup + enter, `f` (Initialization Mode), exit; each asserted OK.
    #[track_caller]
    pub fn init_with(&self, start: f64, f: impl FnOnce(&Slave)) {
        unsafe {
            self.ok((self.api().fmi2SetupExperiment)(self.c, fmi2False, 0.0, start, fmi2False, 0.0), "fmi2SetupExperiment");
            self.ok((self.api().fmi2EnterInitializationMode)(self.c), "fmi2EnterInitializationMode");
        }
        f(self);
        unsafe { self.ok((self.api().fmi2ExitInitializationMode)(self.c), "fmi2ExitInitializationMode") };
    }
    #[inline]
    pub fn set_reals(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        debug_assert_eq!(vr.len(), v.len());
        unsafe { (self.api().fmi2SetReal)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    #[inline]
    pub fn get_reals(&self, vr: &[u32], out: &mut [f64]) -> fmi2Status {
        debug_assert_eq!(vr.len(), out.len());
        unsafe { (self.api().fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }
    }
    #[track_caller]
    pub fn set(&self, vr: &[u32], v: &[f64]) {
        self.ok(self.set_reals(vr, v), "fmi2SetReal");
    }
    #[track_caller]
    pub fn reals(&self, vr: &[u32]) -> Vec<f64> {
        let mut v = vec![f64::NAN; vr.len()];
        self.ok(self.get_reals(vr, &mut v), "fmi2GetReal");
        v
    }
    #[track_caller]
    pub fn set_int(&self, vr: u32, v: i32) {
        self.ok(unsafe { (self.api().fmi2SetInteger)(self.c, &vr, 1, &v) }, "fmi2SetInteger");
    }
    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, fmi2True) }
    }
    /// fmi2LastSuccessfulTime.
    #[track_caller]
    pub fn time(&self) -> f64 {
        let mut t = f64::NAN;
        self.ok(unsafe { (self.api().fmi2GetRealStatus)(self.c, fmi2LastSuccessfulTime, &mut t) }, "fmi2GetRealStatus");
        t
    }
    #[track_caller]
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        self.ok(unsafe { (self.api().fmi2GetFMUstate)(self.c, &mut s) }, "fmi2GetFMUstate");
        s
    }
    #[track_caller]
    pub fn get_state_into(&self, s: &mut fmi2FMUstate) {
        self.ok(unsafe { (self.api().fmi2GetFMUstate)(self.c, s) }, "fmi2GetFMUstate (in place)");
    }
    #[track_caller]
    pub fn set_state(&self, s: fmi2FMUstate) {
        self.ok(unsafe { (self.api().fmi2SetFMUstate)(self.c, s) }, "fmi2SetFMUstate");
    }
    #[track_caller]
    pub fn free_state(&self, s: &mut fmi2FMUstate) {
        self.ok(unsafe { (self.api().fmi2FreeFMUstate)(self.c, s) }, "fmi2FreeFMUstate");
    }
    #[track_caller]
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        self.ok(unsafe { (self.api().fmi2SerializedFMUstateSize)(self.c, s, &mut n) }, "fmi2SerializedFMUstateSize");
        let mut b = vec![0u8; n];
        self.ok(unsafe { (self.api().fmi2SerializeFMUstate)(self.c, s, b.as_mut_ptr() as *mut fmi2Byte, n) }, "fmi2SerializeFMUstate");
        b
    }
    pub fn deserialize(&self, bytes: &[u8], slot: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api().fmi2DeSerializeFMUstate)(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), slot) }
    }
    /// The whole simulation state as bytes (a temporary FMU state, serialized and freed).
    #[track_caller]
    pub fn state_bytes(&self) -> Vec<u8> {
        let mut s = self.get_state();
        let b = self.serialize(s);
        self.free_state(&mut s);
        b
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { (self.api().fmi2Terminate)(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        unsafe { (self.api().fmi2Reset)(self.c) }
    }
    /// Free now (also done on drop).
    pub fn free(mut self) {
        self.free_now();
    }
    fn free_now(&mut self) {
        if !self.c.is_null() {
            unsafe { (self.api().fmi2FreeInstance)(self.c) };
            self.c = std::ptr::null_mut();
        }
        let v = self.rec.take_violations();
        assert!(v.is_empty() || std::thread::panicking(), "{}: logger contract violations: {v:?}", self.lib.name);
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        self.free_now();
    }
}

/// The serialized FMU state `b` without its state-machine word and checksum, and that word:
/// the byte layout of fmi2-export/src/snapshot.rs (header: magic 8, version 4, identifier and
/// GUID 2+n each, payload length 8; payload (bincode, fixed-width little endian): interface
/// u32, event time f64, state u32, ...; checksum 8 at the end). Two probes that differ only in
/// the state word are the same simulation state in another state-machine state.
pub fn split_state_word(b: &[u8]) -> (Vec<u8>, u32) {
    let str_len = |at: usize| u16::from_le_bytes([b[at], b[at + 1]]) as usize;
    let mut at = 8 + 4;
    at += 2 + str_len(at);
    at += 2 + str_len(at);
    at += 8; // payload length
    let word = at + 4 + 8;
    let state = u32::from_le_bytes(b[word..word + 4].try_into().unwrap());
    let mut rest = b[..word].to_vec();
    rest.extend_from_slice(&b[word + 4..b.len() - 8]);
    (rest, state)
}

/// The state word of the Error state in those bytes (`FmuState::Error`).
pub const ERROR_STATE_WORD: u32 = 6;

/// Value reference of `var` in `fmu` (from the packaged modelDescription.xml).
pub fn vr(fmu: &str, var: &str) -> u32 {
    integration_tests::vr::vr(fmu, var)
}

// --------------------------------------------------------------------------------------------
// Memory
// --------------------------------------------------------------------------------------------

/// Heap in use (glibc `mallinfo2`) and resident set size: the same measurement the benchmarks
/// use, from the master crate.
#[allow(unused_imports)] // each test binary uses what it needs
#[cfg(target_os = "linux")]
pub use fmu_master::bench::{heap_in_use, rss_bytes};

// --------------------------------------------------------------------------------------------
// Deterministic numbers and hashes
// --------------------------------------------------------------------------------------------

/// SplitMix64: a small deterministic generator (no dependency, same sequence everywhere).
#[derive(Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// FNV-1a 64 over the bits of a stream of `f64`s: two runs hash equal iff (barring a collision)
/// every value was bit-identical.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    #[inline]
    pub fn add(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub fn add_all(&mut self, xs: &[f64]) {
        for &x in xs {
            self.add(x);
        }
    }
}

/// Environment variable `name` parsed, or `default`.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.replace('_', "").parse().ok()).unwrap_or(default)
}

/// Print a figure line that shows up in `cargo test` output even for passing tests (libtest
/// captures `print!`/`eprint!` only, not writes to the stderr handle).
pub fn figure(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "[reliability] {line}");
}
