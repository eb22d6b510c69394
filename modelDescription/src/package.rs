//! Packaging of a `.fmu` archive, and the `main` of the tiny packaging binaries.
//!
//! An FMU is a zip archive with `modelDescription.xml` at the root, the shared library in
//! `binaries/<platform>/<modelIdentifier>.<ext>`, `documentation/index.html` (generated, see
//! [`crate::docs`]) and optional extras (further documentation, plots, the icon `model.png`).
//! The archive is reproducible: entries sorted by path, fixed timestamps (1980-01-01 00:00,
//! the zip epoch), fixed permissions, deflate compression.
//!
//! The archive holds the binary of [`platform_folder`] of the packaging build (`--lib`) and,
//! with `--binary PLATFORM=FILE`, the binaries of further platforms built elsewhere (the
//! Windows DLL cross-compiled by `scripts/build`, docs/platforms.md). [`package_cli`] refuses
//! a shared library whose format is not its platform's ([`check_library`]), so an FMU never
//! claims a platform whose binary it does not hold.

use std::collections::BTreeMap;
use std::io::{Cursor, Write as _};
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, System, ZipWriter};

use crate::docs::{DocContent, INDEX_ENTRY};
use crate::error::DescriptionError;
use crate::guid::guid;
use crate::variables::{ModelInfo, Variable};
use crate::xml::render_xml;

/// The FMI 2.0 platform folder of this build (`binaries/<platform>/`).
pub const fn platform_folder() -> &'static str {
    if cfg!(target_os = "windows") {
        if cfg!(target_pointer_width = "64") {
            "win64"
        } else {
            "win32"
        }
    } else if cfg!(target_os = "macos") {
        "darwin64"
    } else if cfg!(target_pointer_width = "64") {
        "linux64"
    } else {
        "linux32"
    }
}

/// The shared-library file extension of this platform.
pub const fn library_extension() -> &'static str {
    if cfg!(target_os = "windows") {
        "dll"
    } else if cfg!(target_os = "macos") {
        "dylib"
    } else {
        "so"
    }
}

/// The shared-library file extension of the FMI 2.0 platform folder `platform` (`None` for a
/// folder name FMI 2.0 does not define).
pub fn platform_library_extension(platform: &str) -> Option<&'static str> {
    match platform {
        "win64" | "win32" => Some("dll"),
        "linux64" | "linux32" => Some("so"),
        "darwin64" | "darwin32" => Some("dylib"),
        "x86_64-linux" | "x86-linux" | "aarch64-linux" => Some("so"),
        "x86_64-windows" | "x86-windows" => Some("dll"),
        "x86_64-darwin" | "aarch64-darwin" => Some("dylib"),
        _ => None,
    }
}

/// Path of the shared library inside the archive, e.g. `binaries/linux64/mr_damper.so`.
pub fn binary_entry(model_identifier: &str) -> String {
    format!(
        "binaries/{}/{model_identifier}.{}",
        platform_folder(),
        library_extension()
    )
}

/// Path of the shared library of `platform` inside the archive, e.g.
/// `binaries/win64/mr_damper.dll`.
pub fn platform_binary_entry(model_identifier: &str, platform: &str) -> Result<String, DescriptionError> {
    let ext = platform_library_extension(platform).ok_or_else(|| DescriptionError::InvalidArchivePath {
        path: format!("binaries/{platform}/"),
        reason: format!("unknown platform {platform:?}"),
    })?;
    Ok(format!("binaries/{platform}/{model_identifier}.{ext}"))
}

/// Checks a path inside the archive: relative, `/`-separated, no `.`/`..`/empty segments.
fn check_entry_path(path: &str) -> Result<(), DescriptionError> {
    let bad = |reason: &str| DescriptionError::InvalidArchivePath {
        path: path.to_string(),
        reason: reason.to_string(),
    };
    if path.contains('\\') {
        return Err(bad("use '/' as separator"));
    }
    if path.starts_with('/') {
        return Err(bad("must be relative"));
    }
    if path
        .split('/')
        .any(|seg| seg.is_empty() || seg == "." || seg == "..")
    {
        return Err(bad("must not have empty, '.' or '..' segments"));
    }
    Ok(())
}

/// All archive entries, sorted by path: the generated XML and documentation, the library,
/// and `extra`. Fails on an invalid table, a bad extra path, or a path given twice.
pub fn fmu_entries<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    library: Vec<u8>,
    extra: &[(String, Vec<u8>)],
) -> Result<Vec<(String, Vec<u8>)>, DescriptionError> {
    fmu_entries_with(info, vars, library, extra, &DocContent::default())
}

/// [`fmu_entries`] with the FMU's own documentation content (sections, figures) in
/// `documentation/index.html`.
pub fn fmu_entries_with<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    library: Vec<u8>,
    extra: &[(String, Vec<u8>)],
    doc: &DocContent,
) -> Result<Vec<(String, Vec<u8>)>, DescriptionError> {
    fmu_entries_edition(info, vars, Edition::Fmi2, library, extra, doc)
}

/// Which FMI version an archive is packaged for: the same table, library and documentation,
/// a different `modelDescription.xml` and platform folder names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edition {
    /// `dist/<id>.fmu`: FMI 2.0 ([`crate::xml`]), platform folders `linux64`, `win64`.
    Fmi2,
    /// `dist/fmi3/<id>.fmu`: FMI 3.0 ([`crate::fmi3`]), platform folders `x86_64-linux`,
    /// `x86_64-windows`, `aarch64-linux`; `terminalsAndIcons/` ([`crate::terminals`]); the
    /// icon `model.png` goes to `terminalsAndIcons/icon.png`.
    Fmi3,
}

impl Edition {
    /// The platform folder of this build in this edition.
    pub fn native_platform(self) -> &'static str {
        match self {
            Edition::Fmi2 => platform_folder(),
            Edition::Fmi3 => fmi3_platform(platform_folder()).unwrap_or("unknown-platform"),
        }
    }
    /// The identification string (GUID or instantiation token) and the XML.
    pub fn description<M>(self, info: &ModelInfo, vars: &[Variable<M>]) -> Result<(String, String), DescriptionError> {
        match self {
            Edition::Fmi2 => {
                let g = guid(info, vars)?;
                let xml = render_xml(info, vars, &g)?;
                Ok((g, xml))
            }
            Edition::Fmi3 => {
                let token = crate::fmi3::instantiation_token(info, vars)?;
                let xml = crate::fmi3::render_fmi3_xml(info, vars, &token)?;
                Ok((token, xml))
            }
        }
    }
}

/// The FMI 3.0 platform tuple of an FMI 2.0 platform folder (`linux64` -> `x86_64-linux`).
pub fn fmi3_platform(fmi2_folder: &str) -> Option<&'static str> {
    match fmi2_folder {
        "linux64" => Some("x86_64-linux"),
        "linux32" => Some("x86-linux"),
        "win64" => Some("x86_64-windows"),
        "win32" => Some("x86-windows"),
        "darwin64" => Some("x86_64-darwin"),
        _ => None,
    }
}

/// The platform tuples the FMI 3.0 packager accepts for `--binary` besides the native one.
pub const FMI3_PLATFORMS: &[&str] = &["x86_64-linux", "x86_64-windows", "aarch64-linux", "x86_64-darwin", "aarch64-darwin"];

/// [`fmu_entries_with`] for `edition`.
pub fn fmu_entries_edition<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    edition: Edition,
    library: Vec<u8>,
    extra: &[(String, Vec<u8>)],
    doc: &DocContent,
) -> Result<Vec<(String, Vec<u8>)>, DescriptionError> {
    let (guid, xml) = edition.description(info, vars)?;
    let mut entries = BTreeMap::new();
    entries.insert("modelDescription.xml".to_string(), xml.into_bytes());
    entries.insert(platform_binary_entry(info.model_identifier, edition.native_platform())?, library);
    // reserved until the page is rendered, so an extra cannot take its path
    entries.insert(INDEX_ENTRY.to_string(), Vec::new());
    let mut has_icon = false;
    for (path, bytes) in extra {
        check_entry_path(path)?;
        let path = if edition == Edition::Fmi3 && path == "model.png" {
            has_icon = true;
            crate::terminals::ICON_ENTRY.to_string()
        } else {
            path.clone()
        };
        if entries.insert(path.clone(), bytes.clone()).is_some() {
            return Err(DescriptionError::InvalidArchivePath {
                path: path.clone(),
                reason: "given twice (or clashes with a generated entry)".to_string(),
            });
        }
    }
    if edition == Edition::Fmi3 {
        if let Some(t) = crate::terminals::terminals_and_icons_xml(vars, has_icon)? {
            entries.insert(crate::terminals::TERMINALS_ENTRY.to_string(), t.into_bytes());
        }
    }
    let others: Vec<&str> = entries
        .keys()
        .map(String::as_str)
        .filter(|p| *p != INDEX_ENTRY)
        .collect();
    let page = match edition {
        Edition::Fmi2 => &crate::docs::FMI2_PAGE,
        Edition::Fmi3 => &crate::docs::FMI3_PAGE,
    };
    let html = crate::docs::documentation_page_for(info, vars, &guid, doc, &others, page)?;
    entries.insert(INDEX_ENTRY.to_string(), html.into_bytes());
    Ok(entries.into_iter().collect())
}

/// Checks that `library` is a shared library of `platform` (a folder name of
/// [`platform_folder`]): for `linux64` a 64-bit little-endian x86-64 ELF shared object, for
/// `linux32` a 32-bit x86 ELF, for `win64`/`win32` a PE DLL for x86-64/x86, for
/// `x86_64-darwin`/`aarch64-darwin` a Mach-O dylib of that CPU, for `darwin64` such a dylib or
/// the universal file of both. It only reads the headers; it is a guard against packaging the wrong file.
pub fn check_library(library: &[u8], platform: &str) -> Result<(), DescriptionError> {
    let bad = |reason: String| DescriptionError::InvalidArchivePath {
        path: format!("binaries/{platform}/"),
        reason,
    };
    let u16_at = |i: usize| library.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    // FMI 3.0 platform tuples: the same checks as their FMI 2.0 folders; aarch64-linux is a
    // 64-bit little-endian AArch64 (EM_AARCH64 = 183) ELF shared object.
    let platform = match platform {
        "x86_64-linux" => "linux64",
        "x86-linux" => "linux32",
        "x86_64-windows" => "win64",
        "x86-windows" => "win32",
        // macOS (docs/platforms.md): the FMI 3.0 tuples a thin Mach-O dylib of their CPU
        // (cputype x86_64 0x01000007, arm64 0x0100000c), FMI 2.0's darwin64 also a universal file
        "x86_64-darwin" | "aarch64-darwin" => {
            let cpu = if platform == "x86_64-darwin" { 0x0100_0007 } else { 0x0100_000c };
            return check_macho(library, &[cpu]).map_err(bad);
        }
        "darwin64" => return check_macho(library, &[0x0100_0007, 0x0100_000c]).map_err(bad),
        "aarch64-linux" => {
            if library.len() < 20 || &library[..4] != b"\x7fELF" {
                return Err(bad("the library is not an ELF file".to_string()));
            }
            if library[4] != 2 || library[5] != 1 || u16_at(16) != Some(3) || u16_at(18) != Some(183) {
                return Err(bad(format!(
                    "not a 64-bit little-endian AArch64 ELF shared object (class {}, data {}, type {:?}, machine {:?})",
                    library[4], library[5], u16_at(16), u16_at(18)
                )));
            }
            return Ok(());
        }
        other => other,
    };
    match platform {
        "linux64" | "linux32" => {
            let (class, machine) = if platform == "linux64" { (2, 62) } else { (1, 3) };
            if library.len() < 20 || &library[..4] != b"\x7fELF" {
                return Err(bad("the library is not an ELF file".to_string()));
            }
            if library[4] != class || library[5] != 1 {
                return Err(bad(format!(
                    "ELF class/data {}/{} is not {}-bit little-endian",
                    library[4],
                    library[5],
                    if class == 2 { 64 } else { 32 }
                )));
            }
            if u16_at(16) != Some(3) {
                return Err(bad("the ELF file is not a shared object (ET_DYN)".to_string()));
            }
            if u16_at(18) != Some(machine) {
                return Err(bad(format!(
                    "ELF machine {:?} is not {} ({machine})",
                    u16_at(18),
                    if machine == 62 { "x86-64" } else { "x86" }
                )));
            }
            Ok(())
        }
        "win64" | "win32" => {
            if library.len() < 64 || &library[..2] != b"MZ" {
                return Err(bad("the library is not a PE (MZ) file".to_string()));
            }
            // e_lfanew -> "PE\0\0", then the COFF header: Machine (+4), Characteristics (+22)
            let pe = u32::from_le_bytes([library[60], library[61], library[62], library[63]]) as usize;
            if library.get(pe..pe + 4) != Some(&b"PE\0\0"[..]) || library.len() < pe + 24 {
                return Err(bad("the MZ file has no PE header".to_string()));
            }
            let (machine, name) = if platform == "win64" { (0x8664, "x86-64") } else { (0x14c, "x86") };
            if u16_at(pe + 4) != Some(machine) {
                return Err(bad(format!("PE machine {:#x?} is not {name} ({machine:#x})", u16_at(pe + 4))));
            }
            if u16_at(pe + 22).is_none_or(|c| c & 0x2000 == 0) {
                return Err(bad("the PE file is not a DLL (IMAGE_FILE_DLL not set)".to_string()));
            }
            Ok(())
        }
        other => Err(bad(format!("unknown platform {other:?}"))),
    }
}

/// A 64-bit little-endian Mach-O dylib (MH_DYLIB) of one of the CPU types `cpus`, or a
/// universal (fat) file whose every slice is one, each CPU type at most once.
fn check_macho(library: &[u8], cpus: &[u32]) -> Result<(), String> {
    let be = |i: usize| library.get(i..i + 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
    let thin = |b: &[u8]| -> Result<u32, String> {
        let le = |i: usize| b.get(i..i + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        if le(0) != Some(0xfeed_facf) {
            return Err("the library is not a 64-bit little-endian Mach-O file".to_string());
        }
        let (cpu, filetype) = (le(4).unwrap_or(0), le(12).unwrap_or(0));
        if !cpus.contains(&cpu) {
            return Err(format!("Mach-O cputype {cpu:#x} is not one of {cpus:#x?}"));
        }
        if filetype != 6 {
            return Err(format!("Mach-O filetype {filetype} is not a dylib (MH_DYLIB, 6)"));
        }
        Ok(cpu)
    };
    if be(0) == Some(0xcafe_babe) && cpus.len() > 1 {
        let n = be(4).unwrap_or(0) as usize;
        if n == 0 || n > cpus.len() {
            return Err(format!("universal file with {n} slices"));
        }
        let mut seen = Vec::new();
        for i in 0..n {
            let (off, size) = match (be(8 + 20 * i + 8), be(8 + 20 * i + 12)) {
                (Some(o), Some(s)) if (o as usize).saturating_add(s as usize) <= library.len() => (o as usize, s as usize),
                _ => return Err(format!("universal file: slice {i} lies outside the file")),
            };
            let cpu = thin(&library[off..off + size])?;
            if seen.contains(&cpu) {
                return Err(format!("universal file: two slices of cputype {cpu:#x}"));
            }
            seen.push(cpu);
        }
        return Ok(());
    }
    thin(library).map(|_| ())
}

/// A reproducible zip archive of `entries`, in the given order.
pub fn zip_bytes(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, DescriptionError> {
    let zip_err = |e: &dyn std::fmt::Display| DescriptionError::Zip {
        message: e.to_string(),
    };
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .system(System::Unix)
        .unix_permissions(0o644);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    for (path, bytes) in entries {
        zip.start_file(path.as_str(), options)
            .map_err(|e| zip_err(&e))?;
        zip.write_all(bytes).map_err(|e| zip_err(&e))?;
    }
    Ok(zip.finish().map_err(|e| zip_err(&e))?.into_inner())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), DescriptionError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| DescriptionError::io(dir, &e))?;
    }
    std::fs::write(path, bytes).map_err(|e| DescriptionError::io(path, &e))
}

/// Writes `<out>/<modelIdentifier>.fmu` and returns its path. `shared_library` is the built
/// library (e.g. `target/release/libmr_damper.so`); `extra` are additional `(path in archive,
/// bytes)` entries.
pub fn write_fmu<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    shared_library: &Path,
    extra: &[(String, Vec<u8>)],
    out: &Path,
) -> Result<PathBuf, DescriptionError> {
    write_fmu_with(info, vars, shared_library, extra, &DocContent::default(), out)
}

/// [`write_fmu`] with the FMU's own documentation content.
pub fn write_fmu_with<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    shared_library: &Path,
    extra: &[(String, Vec<u8>)],
    doc: &DocContent,
    out: &Path,
) -> Result<PathBuf, DescriptionError> {
    let library =
        std::fs::read(shared_library).map_err(|e| DescriptionError::io(shared_library, &e))?;
    let entries = fmu_entries_with(info, vars, library, extra, doc)?;
    let path = out.join(format!("{}.fmu", info.model_identifier));
    write_file(&path, &zip_bytes(&entries)?)?;
    Ok(path)
}

/// Command line of a packaging binary.
#[derive(Clone, Debug, PartialEq)]
pub struct PackageArgs {
    /// `--out DIR` (default `dist`).
    pub out: PathBuf,
    /// `--lib FILE`: the shared library, instead of searching next to the executable.
    pub library: Option<PathBuf>,
    /// `--extra ARCHIVE_PATH=FILE` (repeatable): further archive entries read from files, e.g.
    /// `model.png=target/assets/model.png`.
    pub extra: Vec<(String, PathBuf)>,
    /// `--binary PLATFORM=FILE` (repeatable): the shared library of another platform, stored
    /// as `binaries/PLATFORM/<modelIdentifier>.<ext>`, e.g. `win64=target/win64/.../x.dll`.
    pub binaries: Vec<(String, PathBuf)>,
    /// `--fmi3`: package the FMI 3.0 edition ([`Edition::Fmi3`]); `--binary` then takes FMI
    /// 3.0 platform tuples ([`FMI3_PLATFORMS`]).
    pub edition: Edition,
    /// `--help` was given.
    pub help: bool,
}

impl Default for PackageArgs {
    /// The defaults of an empty command line.
    fn default() -> Self {
        PackageArgs {
            out: PathBuf::from("dist"),
            library: None,
            extra: Vec::new(),
            binaries: Vec::new(),
            edition: Edition::Fmi2,
            help: false,
        }
    }
}

/// Usage text of the packaging binaries.
pub const USAGE: &str = "usage: [--fmi3] [--out DIR] [--lib SHARED_LIBRARY] [--binary PLATFORM=FILE]... [--extra ARCHIVE_PATH=FILE]...\n  \
    --fmi3      package the FMI 3.0 edition (platform tuples x86_64-linux, x86_64-windows, aarch64-linux;\n              \
    terminalsAndIcons/; model.png becomes terminalsAndIcons/icon.png)\n  \
    --out DIR   where to write <modelIdentifier>.fmu and <modelIdentifier>/modelDescription.xml (default: dist)\n  \
    --lib FILE  the shared library to package (default: found next to this executable)\n  \
    --binary PLATFORM=FILE  also package FILE as the binary of PLATFORM (repeatable), e.g.\n              \
    win64=mr_damper.dll\n  \
    --extra ARCHIVE_PATH=FILE  add FILE to the archive as ARCHIVE_PATH (repeatable), e.g.\n              \
    model.png=icon.png (the icon) or documentation/plot.png=plot.png";

/// Parses the arguments (without the program name).
pub fn parse_args(args: impl IntoIterator<Item = String>) -> Result<PackageArgs, DescriptionError> {
    let usage = |message: String| DescriptionError::Usage {
        message: format!("{message}\n{USAGE}"),
    };
    let mut parsed = PackageArgs::default();
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_string(), Some(v.to_string())),
            _ => (arg.clone(), None),
        };
        let mut value = || {
            inline
                .clone()
                .or_else(|| args.next())
                .ok_or_else(|| usage(format!("{flag} needs a value")))
        };
        match flag.as_str() {
            "--out" | "-o" => parsed.out = PathBuf::from(value()?),
            "--lib" => parsed.library = Some(PathBuf::from(value()?)),
            "--extra" => {
                let spec = value()?;
                match spec.split_once('=') {
                    Some((path, file)) if !path.is_empty() && !file.is_empty() => {
                        parsed.extra.push((path.to_string(), PathBuf::from(file)));
                    }
                    _ => {
                        return Err(usage(format!(
                            "--extra needs ARCHIVE_PATH=FILE, got {spec:?}"
                        )));
                    }
                }
            }
            "--binary" => {
                let spec = value()?;
                match spec.split_once('=') {
                    Some((platform, file)) if !platform.is_empty() && !file.is_empty() => {
                        parsed.binaries.push((platform.to_string(), PathBuf::from(file)));
                    }
                    _ => return Err(usage(format!("--binary needs PLATFORM=FILE, got {spec:?}"))),
                }
            }
            "--fmi3" => parsed.edition = Edition::Fmi3,
            "--help" | "-h" => parsed.help = true,
            _ => return Err(usage(format!("unknown argument {arg:?}"))),
        }
    }
    // the platform names depend on the edition (--fmi3 may come after --binary)
    let native = parsed.edition.native_platform();
    for (i, (platform, file)) in parsed.binaries.iter().enumerate() {
        let known = match parsed.edition {
            Edition::Fmi2 => platform_library_extension(platform).is_some() && fmi3_platform(platform).is_some(),
            Edition::Fmi3 => FMI3_PLATFORMS.contains(&platform.as_str()),
        };
        if !known {
            return Err(usage(match parsed.edition {
                Edition::Fmi2 => format!(
                    "--binary needs PLATFORM=FILE with an FMI 2.0 platform folder (win64, linux64, ...), got {:?}",
                    format!("{platform}={}", file.display())
                ),
                Edition::Fmi3 => format!(
                    "--fmi3 --binary needs PLATFORM=FILE with an FMI 3.0 platform tuple ({}), got {:?}",
                    FMI3_PLATFORMS.join(", "),
                    format!("{platform}={}", file.display())
                ),
            }));
        }
        if platform == native || parsed.binaries[..i].iter().any(|(p, _)| p == platform) {
            return Err(usage(format!("--binary {platform}: that platform's binary is given twice")));
        }
    }
    Ok(parsed)
}

/// Finds `library_file_name` next to the running executable (cargo puts `lib<name>.so` in the
/// target directory of the binary; for `examples/` or `deps/` binaries, one level up).
pub fn find_library_next_to_exe(library_file_name: &str) -> Result<PathBuf, DescriptionError> {
    let exe =
        std::env::current_exe().map_err(|e| DescriptionError::io("current executable", &e))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let candidates = [Some(dir), dir.parent()];
    let candidates: Vec<PathBuf> = candidates
        .into_iter()
        .flatten()
        .map(|d| d.join(library_file_name))
        .collect();
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| DescriptionError::Io {
            path: candidates[0].clone(),
            message: format!(
                "shared library not found (looked in {}); build the library first, with the same \
             profile as this binary, or pass --lib",
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
}

/// The work of [`package_main`], testable: writes the `.fmu` and the unzipped
/// `modelDescription.xml`, returns the written paths.
pub fn package_cli<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    library_file_name: &str,
    extra: &[(String, Vec<u8>)],
    args: &PackageArgs,
) -> Result<Vec<PathBuf>, DescriptionError> {
    package_cli_with(info, vars, library_file_name, extra, &DocContent::default(), args)
}

/// [`package_cli`] with the FMU's own documentation content. The archive gets `extra`, the
/// files of `args.extra` and the binaries of `args.binaries`; the library must pass
/// [`check_library`] for [`platform_folder`], each further binary for its platform.
pub fn package_cli_with<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    library_file_name: &str,
    extra: &[(String, Vec<u8>)],
    doc: &DocContent,
    args: &PackageArgs,
) -> Result<Vec<PathBuf>, DescriptionError> {
    let library = match &args.library {
        Some(path) => path.clone(),
        None => find_library_next_to_exe(library_file_name)?,
    };
    let read_checked = |library: &Path, platform: &str| -> Result<Vec<u8>, DescriptionError> {
        let bytes = std::fs::read(library).map_err(|e| DescriptionError::io(library, &e))?;
        check_library(&bytes, platform).map_err(|err| match err {
            DescriptionError::InvalidArchivePath { path, reason } => {
                DescriptionError::InvalidArchivePath {
                    path,
                    reason: format!("{}: {reason}", library.display()),
                }
            }
            other => other,
        })?;
        Ok(bytes)
    };
    let edition = args.edition;
    let library_bytes = read_checked(&library, edition.native_platform())?;
    let mut all_extra = extra.to_vec();
    for (platform, file) in &args.binaries {
        all_extra.push((platform_binary_entry(info.model_identifier, platform)?, read_checked(file, platform)?));
    }
    for (path, file) in &args.extra {
        let bytes = std::fs::read(file).map_err(|e| DescriptionError::io(file, &e))?;
        all_extra.push((path.clone(), bytes));
    }
    let entries = fmu_entries_edition(info, vars, edition, library_bytes, &all_extra, doc)?;
    let fmu = args.out.join(format!("{}.fmu", info.model_identifier));
    write_file(&fmu, &zip_bytes(&entries)?)?;
    let (_, xml) = edition.description(info, vars)?;
    let xml_path = args
        .out
        .join(info.model_identifier)
        .join("modelDescription.xml");
    write_file(&xml_path, xml.as_bytes())?;
    Ok(vec![fmu, xml_path])
}

/// `main` of a packaging binary: `--out DIR` (default `dist`), `--lib FILE`,
/// `--extra ARCHIVE_PATH=FILE`. Prints what it wrote; on any error prints it and exits with
/// status 1.
///
/// `extra`: further archive entries (path inside the archive, bytes), e.g. documentation.
pub fn package_main<M>(info: &ModelInfo, vars: &[Variable<M>], library_file_name: &str, extra: &[(&str, &[u8])]) {
    package_main_with(info, vars, library_file_name, extra, &DocContent::default());
}

/// [`package_main`] with the FMU's own documentation content (sections and figures of
/// `documentation/index.html`).
pub fn package_main_with<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    library_file_name: &str,
    extra: &[(&str, &[u8])],
    doc: &DocContent,
) {
    let extra: Vec<(String, Vec<u8>)> = extra.iter().map(|(p, b)| (p.to_string(), b.to_vec())).collect();
    let result = parse_args(std::env::args().skip(1)).and_then(|args| {
        if args.help {
            println!("{USAGE}");
            return Ok(Vec::new());
        }
        package_cli_with(info, vars, library_file_name, &extra, doc, &args)
    });
    match result {
        Ok(paths) => {
            for path in paths {
                println!("wrote {}", path.display());
            }
        }
        Err(err) => {
            eprintln!("error: packaging {}: {err}", info.model_identifier);
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod macho_tests {
    use super::check_library;

    fn dylib(cpu: u32, filetype: u32) -> Vec<u8> {
        let mut b = vec![0u8; 64];
        b[..4].copy_from_slice(&0xfeed_facfu32.to_le_bytes());
        b[4..8].copy_from_slice(&cpu.to_le_bytes());
        b[12..16].copy_from_slice(&filetype.to_le_bytes());
        b
    }

    fn fat(slices: &[Vec<u8>]) -> Vec<u8> {
        let mut b = vec![0u8; 4096];
        b[..4].copy_from_slice(&0xcafe_babeu32.to_be_bytes());
        b[4..8].copy_from_slice(&(slices.len() as u32).to_be_bytes());
        for (i, s) in slices.iter().enumerate() {
            let at = 8 + 20 * i;
            let cpu: Vec<u8> = s[4..8].iter().rev().copied().collect();
            b[at..at + 4].copy_from_slice(&cpu);
            let off = b.len() as u32;
            b[at + 8..at + 12].copy_from_slice(&off.to_be_bytes());
            b[at + 12..at + 16].copy_from_slice(&(s.len() as u32).to_be_bytes());
            b.extend_from_slice(s);
        }
        b
    }

    #[test]
    fn macos_platforms_take_only_their_mach_o_files() {
        let (x86, arm) = (dylib(0x0100_0007, 6), dylib(0x0100_000c, 6));
        assert!(check_library(&x86, "x86_64-darwin").is_ok());
        assert!(check_library(&arm, "aarch64-darwin").is_ok());
        assert!(check_library(&arm, "x86_64-darwin").is_err());
        assert!(check_library(&x86, "aarch64-darwin").is_err());
        assert!(check_library(&dylib(0x0100_000c, 2), "aarch64-darwin").is_err(), "an executable is no dylib");
        assert!(check_library(&fat(&[x86.clone(), arm.clone()]), "darwin64").is_ok());
        assert!(check_library(&x86, "darwin64").is_ok());
        assert!(check_library(&fat(&[x86.clone(), arm.clone()]), "aarch64-darwin").is_err(), "FMI 3.0 tuples are thin");
        assert!(check_library(&fat(&[arm.clone(), arm]), "darwin64").is_err(), "one slice per CPU");
        assert!(check_library(b"\x7fELF\x02\x01", "darwin64").is_err());
    }
}
