//! The packaged archives: layout, and the dynamic symbols of the shared libraries inside.
//!
//! * the host-only archive (`dist/`) holds exactly `modelDescription.xml`,
//!   `binaries/linux64/<modelIdentifier>.so` and optionally `model.png`, `documentation/...`;
//!   the release archive (`dist/release/`) also `binaries/win64/<modelIdentifier>.dll` (its
//!   import and export tables and runs under Wine: tests/python/test_win64.py) and
//!   `binaries/darwin64/<modelIdentifier>.dylib` (macOS, tests/python/test_macos.py), and fails
//!   when either is missing (directory entries of those allowed);
//! * `<modelIdentifier>` is the one of `<CoSimulation>` and of `<ModelExchange>` in the XML
//!   (both interfaces, one library), `fmiVersion="2.0"`;
//! * `nm -D --defined-only` lists every FMI 2.0 function of both interfaces (the groups
//!   `common`, `cs` and `me` of `tests/fmi-functions.txt`) and every FMI 3.0 function (group
//!   `fmi3`) as a text symbol (`T`), and no other `fmi2*`/`fmi3*` symbol: the exact union;
//! * the library needs nothing beyond the C runtime (`readelf -d` NEEDED entries).

use integration_tests::{extract, fmu, fmu_names, xml_attr};
use std::collections::BTreeSet;
use std::process::Command;

/// Every function an FMU of this project exports (fmi2Functions.h), from the one shared list.
const FUNCTIONS: &str = include_str!("../fmi-functions.txt");

/// `(group, name)` of every function in `tests/fmi-functions.txt`.
fn listed_functions() -> Vec<(&'static str, &'static str)> {
    FUNCTIONS
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split_once(' ').unwrap_or_else(|| panic!("tests/fmi-functions.txt: bad line {l:?}")))
        .collect()
}

/// Shared objects a portable linux64 FMU may depend on (glibc and the GCC runtime).
const ALLOWED_NEEDED: &[&str] =
    &["libc.so.6", "libm.so.6", "libgcc_s.so.1", "libpthread.so.0", "libdl.so.2", "librt.so.1", "libutil.so.1", "ld-linux-x86-64.so.2"];

/// `(symbol type, name)` of every defined dynamic symbol.
fn defined_dynamic_symbols(so: &std::path::Path) -> Vec<(String, String)> {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(so)
        .output()
        .unwrap_or_else(|e| panic!("cannot run `nm` (binutils) on {}: {e}", so.display()));
    assert!(out.status.success(), "nm -D --defined-only {} failed: {}", so.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            match f.as_slice() {
                [_addr, ty, name] => Some((ty.to_string(), name.to_string())),
                [ty, name] => Some((ty.to_string(), name.to_string())),
                _ => None,
            }
        })
        .collect()
}

fn check_symbols(name: &str) {
    let ex = extract(&fmu(name));
    let id = xml_attr(&ex.model_description, "CoSimulation", "modelIdentifier").expect("modelIdentifier");
    let so = ex.shared_library(&id);
    let syms = defined_dynamic_symbols(&so);
    let fmi2: Vec<&(String, String)> = syms.iter().filter(|(_, n)| n.starts_with("fmi2") || n.starts_with("fmi3")).collect();
    let exported: BTreeSet<&str> = fmi2.iter().map(|(_, n)| n.as_str()).collect();
    let listed = listed_functions();
    for group in ["common", "cs", "me", "fmi3"] {
        assert!(listed.iter().any(|&(g, _)| g == group), "tests/fmi-functions.txt lists no function of group `{group}`");
    }
    assert_eq!(listed.iter().filter(|&&(g, _)| g == "me").count(), 10, "FMI 2.0 Model Exchange has ten functions of its own");
    assert_eq!(listed.iter().filter(|&&(g, _)| g == "fmi3").count(), 75, "fmi3Functions.h declares 75 functions");
    let required: BTreeSet<&str> = listed.iter().map(|&(_, n)| n).collect();
    let missing: Vec<_> = required.difference(&exported).collect();
    let extra: Vec<_> = exported.difference(&required).collect();
    assert!(missing.is_empty(), "{name}: {} does not export {missing:?}", so.display());
    assert!(extra.is_empty(), "{name}: {} exports fmi2/fmi3 symbols that are not FMI functions: {extra:?}", so.display());
    for (ty, n) in &fmi2 {
        assert_eq!(ty, "T", "{name}: {n} is a `{ty}` symbol, expected a global function in .text (`T`)");
    }
    assert_eq!(fmi2.len(), required.len(), "{name}: some fmi2/fmi3 symbol is defined more than once: {fmi2:?}");
}

/// Every FMU of `fmus.txt` (the one list).
#[test]
fn every_fmu_exports_exactly_the_fmi2_and_fmi3_functions() {
    for name in fmu_names() {
        check_symbols(name);
    }
}

/// The release FMU `dist/release/<name>.fmu` (`./scripts/build --all-platforms`, which
/// `./scripts/test` runs): a missing one fails, it is never skipped or built here.
fn release_fmu(name: &str) -> std::path::PathBuf {
    let path = integration_tests::dist_dir().join("release").join(format!("{name}.fmu"));
    assert!(path.is_file(), "{} is missing: run ./scripts/build --all-platforms", path.display());
    path
}

/// `archive`: `dist/<name>.fmu` (host-only: `binaries/linux64` only) or `dist/release/<name>.fmu`
/// (release: `linux64`, `win64` and the universal macOS `darwin64`, issue 24,
/// tests/python/test_macos.py). Every platform folder of the build is required, any other refused.
fn check_layout(name: &str, archive: &std::path::Path, release: bool) {
    let ex = extract(archive);
    let md = &ex.model_description;
    assert_eq!(xml_attr(md, "fmiModelDescription", "fmiVersion").as_deref(), Some("2.0"), "{name}: fmiVersion");
    let id = xml_attr(md, "CoSimulation", "modelIdentifier").unwrap_or_else(|| panic!("{name}: no <CoSimulation modelIdentifier>"));
    assert_eq!(id, name, "{name}: modelIdentifier");
    let me_id = xml_attr(md, "ModelExchange", "modelIdentifier").unwrap_or_else(|| panic!("{name}: no <ModelExchange modelIdentifier>"));
    assert_eq!(me_id, id, "{name}: <ModelExchange> and <CoSimulation> name different libraries");
    let so_entry = format!("binaries/linux64/{id}.so");
    let mut binaries = vec![so_entry.clone()];
    if release {
        binaries.push(format!("binaries/win64/{id}.dll"));
        binaries.push(format!("binaries/darwin64/{id}.dylib"));
    }
    let folders: Vec<String> = binaries.iter().map(|b| format!("{}/", b.rsplit_once('/').unwrap().0)).collect();
    let mut found = vec![false; binaries.len()];
    let mut has_md = false;
    for e in &ex.entries {
        match e.as_str() {
            "modelDescription.xml" => has_md = true,
            "binaries/" => {}
            s if folders.iter().any(|f| f == s) => {}
            s if binaries.iter().any(|b| b == s) => found[binaries.iter().position(|b| b == s).unwrap()] = true,
            s if s.starts_with("documentation/") => {}
            // FMI 2.0: the icon tools show is model.png at the archive root.
            "model.png" => {}
            other => panic!("{}: unexpected archive entry `{other}` (layout: modelDescription.xml, model.png, {binaries:?}, documentation/)", archive.display()),
        }
    }
    assert!(has_md, "{name}: no modelDescription.xml at the archive root; entries: {:?}", ex.entries);
    for (b, f) in binaries.iter().zip(&found) {
        assert!(f, "{}: no {b}; entries: {:?}", archive.display(), ex.entries);
    }
    // documentation/build.txt names the build the archive comes from (host-only: linux64 only;
    // release: every platform), and the archive holds exactly that build's platforms (above;
    // tests/python/test_binaries.py checks the note's folder list for both builds and editions).
    let note = std::fs::read_to_string(ex.dir.path().join("documentation").join("build.txt"))
        .unwrap_or_else(|e| panic!("{name}: no documentation/build.txt: {e}"));
    let says_release = note.contains("Release build (./scripts/build --all-platforms)");
    assert!(says_release || note.contains("Host-only build (./scripts/build)"), "{name}: build.txt names no build:
{note}");
    assert_eq!(says_release, release, "{}: build.txt says a {} build", archive.display(), if says_release { "release" } else { "host-only" });
    let mut uniq = ex.entries.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq.len(), ex.entries.len(), "{name}: duplicate archive entries: {:?}", ex.entries);
    // The library is an ELF shared object for x86-64.
    let bytes = std::fs::read(ex.shared_library(&id)).unwrap();
    assert_eq!(&bytes[..4], b"\x7fELF", "{name}: {so_entry} is not an ELF file");
    assert_eq!(bytes[4], 2, "{name}: {so_entry} is not 64-bit ELF");
    assert_eq!(u16::from_le_bytes([bytes[16], bytes[17]]), 3, "{name}: {so_entry} is not a shared object (ET_DYN)");
    assert_eq!(u16::from_le_bytes([bytes[18], bytes[19]]), 62, "{name}: {so_entry} is not x86-64");
}

/// The host-only FMUs of `./scripts/build`: linux64 only.
#[test]
fn every_fmu_archive_layout() {
    for name in fmu_names() {
        check_layout(name, &fmu(name), false);
    }
}

/// The release FMUs of `./scripts/build --all-platforms`: linux64, win64 and darwin64.
#[test]
fn every_release_fmu_archive_layout() {
    for name in fmu_names() {
        check_layout(name, &release_fmu(name), true);
    }
}

fn check_needed(name: &str) {
    let ex = extract(&fmu(name));
    let so = ex.shared_library(name);
    let out = Command::new("readelf").arg("-d").arg(&so).output().unwrap_or_else(|e| panic!("cannot run readelf: {e}"));
    assert!(out.status.success(), "readelf -d failed");
    let text = String::from_utf8_lossy(&out.stdout);
    let needed: Vec<String> = text
        .lines()
        .filter(|l| l.contains("(NEEDED)"))
        .filter_map(|l| l.split('[').nth(1).and_then(|s| s.split(']').next()).map(str::to_string))
        .collect();
    assert!(!needed.is_empty(), "{name}: no NEEDED entries parsed from:\n{text}");
    for n in &needed {
        assert!(
            ALLOWED_NEEDED.contains(&n.as_str()),
            "{name}: the shared library needs `{n}`, not part of the C runtime (NEEDED: {needed:?})"
        );
    }
    // No RPATH/RUNPATH pointing into the build machine.
    assert!(!text.contains("(RPATH)") && !text.contains("(RUNPATH)"), "{name}: the shared library has an RPATH/RUNPATH:\n{text}");
}

#[test]
fn every_fmu_needs_only_the_c_runtime() {
    for name in fmu_names() {
        check_needed(name);
    }
}
