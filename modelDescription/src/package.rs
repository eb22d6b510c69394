//! Packaging of a `.fmu` archive, and the `main` of the tiny packaging binaries.
//!
//! An FMU is a zip archive with `modelDescription.xml` at the root, the shared library in
//! `binaries/<platform>/<modelIdentifier>.<ext>`, and (optionally) `documentation/index.html`.
//! The archive is reproducible: entries sorted by path, fixed timestamps (1980-01-01 00:00,
//! the zip epoch), fixed permissions, deflate compression.

use std::collections::BTreeMap;
use std::io::{Cursor, Write as _};
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, System, ZipWriter};

use crate::docs::documentation_html;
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

/// Path of the shared library inside the archive, e.g. `binaries/linux64/mr_damper.so`.
pub fn binary_entry(model_identifier: &str) -> String {
    format!(
        "binaries/{}/{model_identifier}.{}",
        platform_folder(),
        library_extension()
    )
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
    let guid = guid(info, vars)?;
    let xml = render_xml(info, vars, &guid)?;
    let html = documentation_html(info, vars, &guid)?;
    let mut entries = BTreeMap::new();
    entries.insert("modelDescription.xml".to_string(), xml.into_bytes());
    entries.insert(binary_entry(info.model_identifier), library);
    entries.insert("documentation/index.html".to_string(), html.into_bytes());
    for (path, bytes) in extra {
        check_entry_path(path)?;
        if entries.insert(path.clone(), bytes.clone()).is_some() {
            return Err(DescriptionError::InvalidArchivePath {
                path: path.clone(),
                reason: "given twice (or clashes with a generated entry)".to_string(),
            });
        }
    }
    Ok(entries.into_iter().collect())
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
    let library =
        std::fs::read(shared_library).map_err(|e| DescriptionError::io(shared_library, &e))?;
    let entries = fmu_entries(info, vars, library, extra)?;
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
    /// `--help` was given.
    pub help: bool,
}

/// Usage text of the packaging binaries.
pub const USAGE: &str = "usage: [--out DIR] [--lib SHARED_LIBRARY]\n  \
    --out DIR   where to write <modelIdentifier>.fmu and <modelIdentifier>/modelDescription.xml (default: dist)\n  \
    --lib FILE  the shared library to package (default: found next to this executable)";

/// Parses the arguments (without the program name).
pub fn parse_args(args: impl IntoIterator<Item = String>) -> Result<PackageArgs, DescriptionError> {
    let usage = |message: String| DescriptionError::Usage {
        message: format!("{message}\n{USAGE}"),
    };
    let mut parsed = PackageArgs {
        out: PathBuf::from("dist"),
        library: None,
        help: false,
    };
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
            "--help" | "-h" => parsed.help = true,
            _ => return Err(usage(format!("unknown argument {arg:?}"))),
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
    let library = match &args.library {
        Some(path) => path.clone(),
        None => find_library_next_to_exe(library_file_name)?,
    };
    let fmu = write_fmu(info, vars, &library, extra, &args.out)?;
    let xml = render_xml(info, vars, &guid(info, vars)?)?;
    let xml_path = args
        .out
        .join(info.model_identifier)
        .join("modelDescription.xml");
    write_file(&xml_path, xml.as_bytes())?;
    Ok(vec![fmu, xml_path])
}

/// `main` of a packaging binary: `--out DIR` (default `dist`), `--lib FILE`. Prints what it
/// wrote; on any error prints it and exits with status 1.
///
/// `extra`: further archive entries (path inside the archive, bytes), e.g. documentation.
pub fn package_main<M>(info: &ModelInfo, vars: &[Variable<M>], library_file_name: &str, extra: &[(&str, &[u8])]) {
    let extra: Vec<(String, Vec<u8>)> = extra.iter().map(|(p, b)| (p.to_string(), b.to_vec())).collect();
    let result = parse_args(std::env::args().skip(1)).and_then(|args| {
        if args.help {
            println!("{USAGE}");
            return Ok(Vec::new());
        }
        package_cli(info, vars, library_file_name, &extra, &args)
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
