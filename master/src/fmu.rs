//! Loading an FMI 2.0 Co-Simulation `.fmu` with `libloading` and driving its instances
//! through the C ABI.
//!
//! [`Fmu::load`] unzips the archive into a temporary directory (removed on drop), parses
//! `modelDescription.xml`, opens `binaries/<platform>/<modelIdentifier>.<ext>` ([`BINARY_DIR`],
//! [`BINARY_EXT`]: `linux64`/`so`, or `win64`/`dll` in the Windows build) and resolves the
//! functions a master calls. [`Slave`] is one instance: `fmi2Instantiate` with a logger that
//! prints warnings and errors to stderr (fmi-sys's C `callback_logger_handler`, which formats
//! the printf-style message, forwarding to the `log` crate) and calloc/free for the memory
//! callbacks; every call's status is checked and turned into an [`Error`] naming the function.

#![allow(non_snake_case)]

use crate::md::{ModelDescription, VarType};
use crate::{Error, err};
use fmi2_export::types::*;
use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::sync::Arc;

type Instantiate = unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
type FreeInstance = unsafe extern "C" fn(fmi2Component);
type SetupExperiment = unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
type SetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type SetBoolean = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
type SetInputDerivatives = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
type GetOutputDerivatives = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;

/// The FMI functions of one shared library that a master calls.
pub struct Api {
    pub fmi2Instantiate: Instantiate,
    pub fmi2FreeInstance: FreeInstance,
    pub fmi2SetupExperiment: SetupExperiment,
    pub fmi2EnterInitializationMode: Simple,
    pub fmi2ExitInitializationMode: Simple,
    pub fmi2Terminate: Simple,
    pub fmi2GetReal: GetReal,
    pub fmi2SetReal: SetReal,
    pub fmi2SetInteger: SetInteger,
    pub fmi2SetBoolean: SetBoolean,
    pub fmi2SetRealInputDerivatives: SetInputDerivatives,
    pub fmi2GetRealOutputDerivatives: GetOutputDerivatives,
    pub fmi2DoStep: DoStep,
}

/// A loaded FMU: extracted archive, model description, shared library (kept open while any
/// of its instances lives).
pub struct Fmu {
    pub path: PathBuf,
    pub md: ModelDescription,
    pub api: Api,
    resource_uri: CString,
    guid: CString,
    _lib: libloading::Library,
    /// the extraction, removed on drop; `None` for a shared one in the extraction cache
    _dir: Option<tempfile::TempDir>,
}

// SAFETY: plain function pointers and a library handle; instances are not shared between
// threads by this master (each Slave is used from one thread at a time).
unsafe impl Send for Fmu {}
unsafe impl Sync for Fmu {}

/// Unzip `archive` into `dir`.
pub fn unzip(archive: &Path, dir: &Path) -> Result<(), Error> {
    let f = std::fs::File::open(archive).map_err(|e| err(format!("cannot open {}: {e}", archive.display())))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| err(format!("{} is not a zip archive: {e}", archive.display())))?;
    z.extract(dir).map_err(|e| err(format!("cannot unzip {}: {e}", archive.display())))
}

/// Unzip only the files of the zip archive `reader` (called `archive` in messages) whose entry
/// names `keep` accepts into `dir` (a master needs `modelDescription.xml`, its platform's binary
/// and `resources/`, not the other platforms' binaries or the documentation: a third of the
/// bytes, for every run of a sweep). Entry names that would leave `dir` (`..`, absolute paths)
/// are an error.
pub fn unzip_only<R: std::io::Read + std::io::Seek>(archive: &Path, reader: R, dir: &Path, keep: impl Fn(&str) -> bool) -> Result<(), Error> {
    let bad = |e: &dyn std::fmt::Display| err(format!("cannot unzip {}: {e}", archive.display()));
    let mut z = zip::ZipArchive::new(reader).map_err(|e| err(format!("{} is not a zip archive: {e}", archive.display())))?;
    for i in 0..z.len() {
        let mut e = z.by_index(i).map_err(|e| bad(&e))?;
        let name = e.name().map_err(|x| bad(&x))?.into_owned();
        if e.is_dir() || !keep(&name) {
            continue;
        }
        let rel = e.enclosed_name().ok_or_else(|| bad(&format!("entry `{name}` points outside the archive's folder")))?;
        let out = dir.join(rel);
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|e| bad(&e))?;
        }
        let mut w = std::fs::File::create(&out).map_err(|e| bad(&e))?;
        std::io::copy(&mut e, &mut w).map_err(|e| bad(&e))?;
    }
    Ok(())
}

/// The entries of an `.fmu` that this master uses: see [`unzip_only`].
pub fn fmu_entry_needed(name: &str) -> bool {
    name == "modelDescription.xml" || name.starts_with("resources/") || name.strip_prefix("binaries/").and_then(|r| r.strip_prefix(BINARY_DIR)).is_some_and(|r| r.starts_with('/'))
}

/// The platform folder of the FMU binaries this master loads (`binaries/<BINARY_DIR>/`).
#[cfg(windows)]
pub const BINARY_DIR: &str = "win64";
#[cfg(not(windows))]
pub const BINARY_DIR: &str = "linux64";
/// The shared-library extension of [`BINARY_DIR`].
#[cfg(windows)]
pub const BINARY_EXT: &str = "dll";
#[cfg(not(windows))]
pub const BINARY_EXT: &str = "so";

/// `file:` URI of an absolute path: `file:///tmp/x` on Linux, `file:///C:/Users/x` on Windows
/// (backslashes become `/`).
pub fn file_uri(path: &Path) -> String {
    let p = path.display().to_string().replace('\\', "/");
    if p.starts_with('/') { format!("file://{p}") } else { format!("file:///{p}") }
}

macro_rules! sym {
    ($lib:expr, $path:expr; $($f:ident),* $(,)?) => {
        Api { $(
            // SAFETY: the symbol has the FMI 2.0 signature of the type alias (fmi2Functions.h).
            $f: *unsafe { $lib.get::<_>(concat!(stringify!($f), "\0").as_bytes()) }
                .map_err(|e| err(format!("{}: the shared library does not export {}: {e}", $path.display(), stringify!($f))))?,
        )* }
    };
}

/// Where [`Fmu::load`] (and an SSP's FMUs) are extracted once and reused by later processes
/// (`fmu-master simulate --fmu-cache DIR`): a sweep of thousands of runs then unzips each FMU
/// once instead of once per run. Unset (the default): a temporary directory per load.
static EXTRACTION_CACHE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Set the extraction cache of this process (once; later calls are ignored).
pub fn set_extraction_cache(dir: PathBuf) {
    let _ = EXTRACTION_CACHE.set(dir);
}

pub fn extraction_cache() -> Option<&'static Path> {
    EXTRACTION_CACHE.get().map(|p| p.as_path())
}

/// A key for the content of an archive from its central directory alone (no decompression):
/// name, CRC-32 and size of every entry `keep` accepts, hashed with FNV-1a 64.
pub fn content_key<R: std::io::Read + std::io::Seek>(path: &Path, reader: R, keep: impl Fn(&str) -> bool) -> Result<String, Error> {
    let mut z = zip::ZipArchive::new(reader).map_err(|e| err(format!("{} is not a zip archive: {e}", path.display())))?;
    let mut h = Fnv::default();
    for i in 0..z.len() {
        let e = z.by_index_raw(i).map_err(|e| err(format!("{}: {e}", path.display())))?;
        let name = e.name().map_err(|x| err(format!("{}: {x}", path.display())))?.into_owned();
        if keep(&name) {
            h.eat(name.as_bytes());
            h.eat(&e.crc32().to_le_bytes());
            h.eat(&e.size().to_le_bytes());
        }
    }
    Ok(h.hex())
}

/// FNV-1a, 64 bit: a stable hash for cache keys.
#[derive(Clone, Copy)]
pub struct Fnv(u64);
impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}
impl Fnv {
    pub fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
        // separate fields: ("ab", "c") and ("a", "bc") differ
        self.0 = (self.0 ^ 0xff).wrapping_mul(0x0000_0100_0000_01b3);
    }
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// `cache/key`, extracted by this call unless a complete extraction is already there. Written
/// into a private temporary folder first and renamed into place (atomic), so concurrent
/// processes never see a half-written one; whoever renames first wins.
fn cached_extraction<R: std::io::Read + std::io::Seek>(cache: &Path, key: &str, path: &Path, open: impl FnOnce() -> Result<R, Error>) -> Result<PathBuf, Error> {
    let dir = cache.join(key);
    if dir.join(".complete").is_file() {
        return Ok(dir);
    }
    std::fs::create_dir_all(cache).map_err(|e| err(format!("cannot create the FMU cache {}: {e}", cache.display())))?;
    let tmp = tempfile::Builder::new().prefix(".extracting-").tempdir_in(cache).map_err(|e| err(format!("cannot create a folder in {}: {e}", cache.display())))?;
    unzip_only(path, open()?, tmp.path(), fmu_entry_needed)?;
    std::fs::write(tmp.path().join(".complete"), key).map_err(|e| err(format!("{}: {e}", tmp.path().display())))?;
    let t = tmp.keep();
    if std::fs::rename(&t, &dir).is_err() {
        // another process was first: use its extraction
        let _ = std::fs::remove_dir_all(&t);
        if !dir.join(".complete").is_file() {
            return Err(err(format!("cannot move the extraction of {} into {}", path.display(), dir.display())));
        }
    }
    Ok(dir)
}

impl Fmu {
    /// Extract and open the `.fmu` at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Arc<Fmu>, Error> {
        let path = path.as_ref().to_path_buf();
        let open = || -> Result<_, Error> {
            let f = std::fs::File::open(&path).map_err(|e| err(format!("cannot open {}: {e}", path.display())))?;
            Ok(std::io::BufReader::new(f))
        };
        let key = match extraction_cache() {
            Some(_) => Some(content_key(&path, open()?, |n| fmu_entry_needed(n))?),
            None => None,
        };
        Self::load_keyed(path.clone(), key, open)
    }

    /// Extract and open the `.fmu` read from `archive` (e.g. the bytes of an FMU inside an
    /// `.ssp`, without writing the `.fmu` itself to disk); `path` names it in messages.
    pub fn load_archive(path: PathBuf, archive: impl std::io::Read + std::io::Seek) -> Result<Arc<Fmu>, Error> {
        Self::load_keyed(path, None, move || Ok(archive))
    }

    /// Like [`Fmu::load_archive`]; with an [`extraction_cache`] and a `key` that identifies the
    /// archive's content, the extraction is shared: `open` is called only when the cache has
    /// no complete extraction under `key`.
    pub fn load_keyed<R: std::io::Read + std::io::Seek>(path: PathBuf, key: Option<String>, open: impl FnOnce() -> Result<R, Error>) -> Result<Arc<Fmu>, Error> {
        let (dir, tmp) = match (extraction_cache(), key) {
            (Some(cache), Some(key)) => (cached_extraction(cache, &key, &path, open)?, None),
            _ => {
                let t = tempfile::Builder::new().prefix("fmu-master-").tempdir().map_err(|e| err(format!("cannot create a temporary directory: {e}")))?;
                unzip_only(&path, open()?, t.path(), fmu_entry_needed)?;
                (t.path().to_path_buf(), Some(t))
            }
        };
        Self::open_extracted(path, &dir, tmp)
    }

    fn open_extracted(path: PathBuf, dir: &Path, tmp: Option<tempfile::TempDir>) -> Result<Arc<Fmu>, Error> {
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| err(format!("{}: no modelDescription.xml: {e}", path.display())))?;
        let md = ModelDescription::parse(&xml).map_err(|e| err(format!("{}: {e}", path.display())))?;
        let so = dir.join("binaries").join(BINARY_DIR).join(format!("{}.{BINARY_EXT}", md.model_identifier));
        // SAFETY: loading the FMU's library runs its initializers, the FMI contract.
        let lib = unsafe { libloading::Library::new(&so) }.map_err(|e| err(format!("cannot load {}: {e}", so.display())))?;
        let api = sym!(lib, so;
            fmi2Instantiate, fmi2FreeInstance, fmi2SetupExperiment, fmi2EnterInitializationMode,
            fmi2ExitInitializationMode, fmi2Terminate, fmi2GetReal, fmi2SetReal, fmi2SetInteger,
            fmi2SetBoolean, fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives, fmi2DoStep,
        );
        let resource_uri = CString::new(file_uri(&dir.join("resources"))).map_err(|_| err("bad path"))?;
        let guid = CString::new(md.guid.clone()).map_err(|_| err("GUID contains NUL"))?;
        Ok(Arc::new(Fmu { path, md, api, resource_uri, guid, _lib: lib, _dir: tmp }))
    }
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}
unsafe extern "C" fn fmi_calloc(n: usize, size: usize) -> *mut c_void {
    unsafe { calloc(n, size) }
}
unsafe extern "C" fn fmi_free(p: *mut c_void) {
    unsafe { free(p) }
}

/// The callbacks handed to every instance. `fmi_sys`'s handler formats the message and passes
/// it to the `log` crate (target = instance name); see [`crate::StderrLog`].
fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: Some(fmi_calloc),
        freeMemory: Some(fmi_free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

fn check(status: fmi2Status, what: &str, name: &str) -> Result<(), Error> {
    if status == fmi2OK || status == fmi2Warning {
        Ok(())
    } else {
        Err(err(format!("{name}: {what} returned {} (see the FMU's log above)", status_name(status))))
    }
}

/// One instance of an [`Fmu`].
pub struct Slave {
    pub fmu: Arc<Fmu>,
    pub name: String,
    c: fmi2Component,
    callbacks: Box<fmi2CallbackFunctions>,
    _cname: CString,
    initialized: std::cell::Cell<bool>,
}

// SAFETY: see Fmu; an instance is used from one thread at a time.
unsafe impl Send for Slave {}

impl Slave {
    /// `fmi2Instantiate` (Co-Simulation, not visible, debug logging off).
    pub fn instantiate(fmu: &Arc<Fmu>, name: &str) -> Result<Slave, Error> {
        let cname = CString::new(name).map_err(|_| err("instance name contains NUL"))?;
        let callbacks = Box::new(callbacks());
        // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance (boxed,
        // owned by the Slave).
        let c = unsafe {
            (fmu.api.fmi2Instantiate)(cname.as_ptr(), fmi2CoSimulation, fmu.guid.as_ptr(), fmu.resource_uri.as_ptr(), &*callbacks, fmi2False, fmi2False)
        };
        if c.is_null() {
            return Err(err(format!("{name}: fmi2Instantiate of {} failed (see the FMU's log above)", fmu.path.display())));
        }
        Ok(Slave { fmu: fmu.clone(), name: name.to_string(), c, callbacks, _cname: cname, initialized: std::cell::Cell::new(false) })
    }

    /// The raw component, for benchmarks that call the C API directly.
    pub fn component(&self) -> fmi2Component {
        self.c
    }
    pub fn api(&self) -> &Api {
        &self.fmu.api
    }
    pub fn md(&self) -> &ModelDescription {
        &self.fmu.md
    }

    pub fn setup_experiment(&self, t0: f64, stop: Option<f64>) -> Result<(), Error> {
        let s = unsafe { (self.api().fmi2SetupExperiment)(self.c, fmi2False, 0.0, t0, stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0)) };
        check(s, "fmi2SetupExperiment", &self.name)
    }
    pub fn enter_initialization_mode(&self) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2EnterInitializationMode)(self.c) }, "fmi2EnterInitializationMode", &self.name)
    }
    pub fn exit_initialization_mode(&self) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2ExitInitializationMode)(self.c) }, "fmi2ExitInitializationMode", &self.name)?;
        self.initialized.set(true);
        Ok(())
    }
    /// Set a variable by name from its text value (`1`, `0.05`, `true`), by its type.
    pub fn set_by_name(&self, var: &str, value: &str) -> Result<(), Error> {
        let v = self.md().variable(var).map_err(|e| err(format!("{}: {e}", self.name)))?;
        let bad = |t: &str| err(format!("{}.{var}: `{value}` is not a valid {t}", self.name));
        let vr = [v.value_reference];
        match v.var_type {
            VarType::Real => self.set_real(&vr, &[value.trim().parse::<f64>().map_err(|_| bad("Real"))?]),
            VarType::Integer | VarType::Enumeration => {
                let x = [value.trim().parse::<i32>().map_err(|_| bad("Integer"))?];
                check(unsafe { (self.api().fmi2SetInteger)(self.c, vr.as_ptr(), 1, x.as_ptr()) }, "fmi2SetInteger", &self.name)
            }
            VarType::Boolean => {
                let x = match value.trim() {
                    "true" | "1" => [fmi2True],
                    "false" | "0" => [fmi2False],
                    _ => return Err(bad("Boolean")),
                };
                check(unsafe { (self.api().fmi2SetBoolean)(self.c, vr.as_ptr(), 1, x.as_ptr()) }, "fmi2SetBoolean", &self.name)
            }
            VarType::String => Err(err(format!("{}.{var}: String variables are not supported by this master", self.name))),
        }
    }
    #[inline]
    pub fn set_real(&self, vr: &[u32], values: &[f64]) -> Result<(), Error> {
        debug_assert_eq!(vr.len(), values.len());
        check(unsafe { (self.api().fmi2SetReal)(self.c, vr.as_ptr(), vr.len(), values.as_ptr()) }, "fmi2SetReal", &self.name)
    }
    #[inline]
    pub fn get_real(&self, vr: &[u32], out: &mut [f64]) -> Result<(), Error> {
        debug_assert_eq!(vr.len(), out.len());
        check(unsafe { (self.api().fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }, "fmi2GetReal", &self.name)
    }
    /// [`Slave::get_real`] writing the `vr.len()` values at `out`.
    ///
    /// # Safety
    /// `out` is valid for writes of `vr.len()` `f64`s (it may point to uninitialized memory, e.g.
    /// a `Vec`'s spare capacity: the FMU writes every value before `fmi2OK`/`fmi2Warning`).
    #[inline]
    pub unsafe fn get_real_into(&self, vr: &[u32], out: *mut f64) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), out) }, "fmi2GetReal", &self.name)
    }
    #[inline]
    pub fn set_real_input_derivatives(&self, vr: &[u32], order: &[i32], values: &[f64]) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2SetRealInputDerivatives)(self.c, vr.as_ptr(), vr.len(), order.as_ptr(), values.as_ptr()) }, "fmi2SetRealInputDerivatives", &self.name)
    }
    #[inline]
    pub fn get_real_output_derivatives(&self, vr: &[u32], order: &[i32], out: &mut [f64]) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2GetRealOutputDerivatives)(self.c, vr.as_ptr(), vr.len(), order.as_ptr(), out.as_mut_ptr()) }, "fmi2GetRealOutputDerivatives", &self.name)
    }
    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> Result<(), Error> {
        check(unsafe { (self.api().fmi2DoStep)(self.c, t, h, fmi2True) }, "fmi2DoStep", &self.name)
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        // SAFETY: a live instance of this library, freed once; terminated only after
        // initialization (a failed step leaves it in Error, where terminate logs and fails: ignored).
        unsafe {
            if self.initialized.get() {
                (self.fmu.api.fmi2Terminate)(self.c);
            }
            (self.fmu.api.fmi2FreeInstance)(self.c);
        }
        let _ = &self.callbacks;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn archive(files: &[(&str, &[u8])]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        for (name, data) in files {
            w.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
            w.write_all(data).unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn only_the_needed_entries_are_extracted_and_none_outside_the_folder() {
        let z = archive(&[("modelDescription.xml", b"<x/>"), ("binaries/linux64/a.so", b"so"), ("binaries/linux64x/b.so", b"no"), ("binaries/win64/a.dll", b"dll"), ("documentation/index.html", b"doc"), ("resources/r.txt", b"r")]);
        let d = tempfile::tempdir().unwrap();
        unzip_only(Path::new("t.fmu"), std::io::Cursor::new(z), d.path(), fmu_entry_needed).unwrap();
        let mut got: Vec<String> = walk(d.path());
        got.sort();
        let so = format!("binaries/{BINARY_DIR}/a.{BINARY_EXT}");
        let mut want = vec!["modelDescription.xml".to_string(), "resources/r.txt".to_string()];
        if BINARY_DIR == "linux64" {
            want.push(so);
        } else {
            want.push("binaries/win64/a.dll".into());
        }
        want.sort();
        assert_eq!(got, want);
        let evil = archive(&[("resources/../../evil.txt", b"x")]);
        let e = unzip_only(Path::new("e.fmu"), std::io::Cursor::new(evil), d.path(), |_| true).unwrap_err();
        assert!(e.0.contains("outside"), "{e}");
    }

    fn walk(root: &Path) -> Vec<String> {
        let mut out = Vec::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).unwrap() {
                let e = e.unwrap().path();
                if e.is_dir() {
                    stack.push(e);
                } else {
                    out.push(e.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/"));
                }
            }
        }
        out
    }

    /// The second request for the same key reuses the extraction without opening the archive;
    /// a change of any needed entry changes the key.
    #[test]
    fn the_extraction_cache_extracts_once_per_content() {
        let z = archive(&[("modelDescription.xml", b"<x/>"), ("resources/r.txt", b"r1")]);
        let cache = tempfile::tempdir().unwrap();
        let key = content_key(Path::new("a.fmu"), std::io::Cursor::new(z.clone()), fmu_entry_needed).unwrap();
        let opened = std::cell::Cell::new(0);
        let open = || {
            opened.set(opened.get() + 1);
            Ok(std::io::Cursor::new(z.clone()))
        };
        let d1 = cached_extraction(cache.path(), &key, Path::new("a.fmu"), open).unwrap();
        let d2 = cached_extraction(cache.path(), &key, Path::new("a.fmu"), open).unwrap();
        assert_eq!(d1, d2);
        assert_eq!(opened.get(), 1);
        assert_eq!(std::fs::read(d1.join("resources/r.txt")).unwrap(), b"r1");
        let z2 = archive(&[("modelDescription.xml", b"<x/>"), ("resources/r.txt", b"r2")]);
        let key2 = content_key(Path::new("a.fmu"), std::io::Cursor::new(z2), fmu_entry_needed).unwrap();
        assert_ne!(key, key2);
        // an entry the master does not use does not change the key
        let z3 = archive(&[("modelDescription.xml", b"<x/>"), ("resources/r.txt", b"r1"), ("documentation/x", b"d")]);
        assert_eq!(key, content_key(Path::new("a.fmu"), std::io::Cursor::new(z3), fmu_entry_needed).unwrap());
    }
}
