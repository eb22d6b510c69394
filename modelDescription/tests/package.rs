//! The .fmu archive: entries, contents, reproducibility, the documentation page, the CLI.
mod common;

use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use common::{INFO, table};
use model_description::docs::documentation_html;
use model_description::package::{PackageArgs, binary_entry, package_cli, parse_args};
use model_description::*;

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("model-description")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A stand-in for the shared library: the archive only copies its bytes, and the CLI only
/// reads the ELF header (a 64-bit little-endian x86-64 shared object, as `check_library`
/// wants for linux64).
fn fake_library(dir: &Path) -> PathBuf {
    let path = dir.join("libdummy_model.so");
    std::fs::write(&path, fake_elf()).unwrap();
    path
}

/// The first 64 bytes of an x86-64 ELF shared object (e_type = ET_DYN, e_machine = 62).
fn fake_elf() -> Vec<u8> {
    let mut h = vec![0u8; 64];
    h[..4].copy_from_slice(b"\x7fELF");
    h[4] = 2; // ELFCLASS64
    h[5] = 1; // little endian
    h[6] = 1; // EV_CURRENT
    h[16..18].copy_from_slice(&3u16.to_le_bytes());
    h[18..20].copy_from_slice(&62u16.to_le_bytes());
    h.extend_from_slice(b"not really a library");
    h
}

fn read_zip(path: &Path) -> Vec<(String, Vec<u8>, zip::DateTime, zip::CompressionMethod)> {
    let bytes = std::fs::read(path).unwrap();
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
    (0..archive.len())
        .map(|i| {
            let mut file = archive.by_index(i).unwrap();
            let mut content = Vec::new();
            file.read_to_end(&mut content).unwrap();
            (
                file.name().unwrap().to_string(),
                content,
                file.last_modified().unwrap(),
                file.compression(),
            )
        })
        .collect()
}

#[test]
fn archive_has_the_expected_entries() {
    let dir = scratch("entries");
    let lib = fake_library(&dir);
    let extra = vec![(
        "documentation/contract.md".to_string(),
        b"# contract".to_vec(),
    )];
    let fmu = write_fmu(&INFO, &table(), &lib, &extra, &dir.join("out")).unwrap();
    assert_eq!(fmu, dir.join("out").join("dummy_model.fmu"));
    let entries = read_zip(&fmu);
    let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
    assert_eq!(
        names,
        [
            binary_entry("dummy_model").as_str(),
            "documentation/contract.md",
            "documentation/index.html",
            "modelDescription.xml",
        ]
    );
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    assert_eq!(
        binary_entry("dummy_model"),
        "binaries/linux64/dummy_model.so"
    );
    let content = |name: &str| entries.iter().find(|e| e.0 == name).unwrap().1.clone();
    assert_eq!(
        content("modelDescription.xml"),
        model_description_xml(&INFO, &table()).unwrap().into_bytes()
    );
    assert_eq!(
        content(&binary_entry("dummy_model")),
        std::fs::read(&lib).unwrap()
    );
    assert_eq!(content("documentation/contract.md"), b"# contract");
    for (name, _, time, method) in &entries {
        assert_eq!(*time, zip::DateTime::default(), "{name}: fixed timestamp");
        assert_eq!(*method, zip::CompressionMethod::Deflated, "{name}");
    }
}

#[test]
fn archive_is_reproducible() {
    let dir = scratch("reproducible");
    let lib = fake_library(&dir);
    let a = std::fs::read(write_fmu(&INFO, &table(), &lib, &[], &dir.join("a")).unwrap()).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let b = std::fs::read(write_fmu(&INFO, &table(), &lib, &[], &dir.join("b")).unwrap()).unwrap();
    assert_eq!(a, b, "byte-identical archives");
}

#[test]
fn bad_extra_paths_are_rejected() {
    let dir = scratch("bad-extra");
    let lib = fake_library(&dir);
    for path in [
        "../escape",
        "/absolute",
        "back\\slash",
        "a//b",
        "./a",
        "",
        "modelDescription.xml",
        "documentation/index.html",
    ] {
        let extra = vec![(path.to_string(), Vec::new())];
        let err = write_fmu(&INFO, &table(), &lib, &extra, &dir).unwrap_err();
        assert!(
            matches!(err, DescriptionError::InvalidArchivePath { .. }),
            "{path:?}: {err:?}"
        );
    }
    let twice = vec![
        ("a.txt".to_string(), Vec::new()),
        ("a.txt".to_string(), Vec::new()),
    ];
    assert!(matches!(
        write_fmu(&INFO, &table(), &lib, &twice, &dir).unwrap_err(),
        DescriptionError::InvalidArchivePath { .. }
    ));
}

#[test]
fn missing_library_and_bad_table_are_errors() {
    let dir = scratch("missing");
    let err = write_fmu(&INFO, &table(), &dir.join("nope.so"), &[], &dir).unwrap_err();
    assert!(matches!(err, DescriptionError::Io { .. }), "{err:?}");
    let lib = fake_library(&dir);
    let mut vars = table();
    vars[0].unit = Some("furlong");
    let err = write_fmu(&INFO, &vars, &lib, &[], &dir).unwrap_err();
    assert!(
        matches!(err, DescriptionError::UnknownUnit { .. }),
        "{err:?}"
    );
    assert!(
        !dir.join("dummy_model.fmu").exists(),
        "nothing written for a bad table"
    );
}

#[test]
fn documentation_page_lists_every_variable_escaped() {
    let html = documentation_html(&INFO, &table(), "{g}").unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    for var in table() {
        assert!(
            html.contains(&format!("<code>{}</code>", var.name)),
            "{}",
            var.name
        );
    }
    assert!(
        html.contains("dummy &lt;test&gt; &amp; &quot;model&quot;"),
        "model name escaped"
    );
    assert!(
        html.contains("it&apos;s &lt;b&gt;bold&lt;/b&gt;"),
        "description escaped"
    );
    assert!(!html.contains("<b>bold</b>"));
    assert!(html.contains("N.s/m"));
    assert!(
        html.contains("> 0") || html.contains("&gt; 0"),
        "exclusive range shown"
    );
    assert!(html.contains("[0, 10]"));
    assert!(html.contains("calculatedParameter"));
}

#[test]
fn command_line_parsing() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    assert_eq!(
        args(&[]).unwrap(),
        PackageArgs {
            out: "dist".into(),
            library: None,
            extra: Vec::new(),
            binaries: Vec::new(),
            edition: model_description::package::Edition::Fmi2,
            help: false
        }
    );
    assert_eq!(args(&[]).unwrap(), PackageArgs::default());
    assert_eq!(args(&["--out", "x"]).unwrap().out, PathBuf::from("x"));
    assert_eq!(args(&["--out=y"]).unwrap().out, PathBuf::from("y"));
    assert_eq!(
        args(&["-o", "z", "--lib", "l.so"]).unwrap().library,
        Some("l.so".into())
    );
    assert!(args(&["--help"]).unwrap().help);
    assert!(matches!(
        args(&["--out"]).unwrap_err(),
        DescriptionError::Usage { .. }
    ));
    assert!(matches!(
        args(&["--bogus"]).unwrap_err(),
        DescriptionError::Usage { .. }
    ));
}

#[test]
fn package_cli_writes_fmu_and_unzipped_xml() {
    let dir = scratch("cli");
    let lib = fake_library(&dir);
    let args = PackageArgs {
        out: dir.join("dist"),
        library: Some(lib),
        ..PackageArgs::default()
    };
    let written = package_cli(&INFO, &table(), "libdummy_model.so", &[], &args).unwrap();
    let xml_path = dir
        .join("dist")
        .join("dummy_model")
        .join("modelDescription.xml");
    assert_eq!(
        written,
        [dir.join("dist").join("dummy_model.fmu"), xml_path.clone()]
    );
    assert_eq!(
        std::fs::read_to_string(xml_path).unwrap(),
        model_description_xml(&INFO, &table()).unwrap()
    );
}

#[test]
fn package_cli_reports_a_missing_library_clearly() {
    let dir = scratch("cli-missing");
    let args = PackageArgs {
        out: dir.join("dist"),
        library: None,
        ..PackageArgs::default()
    };
    let err = package_cli(&INFO, &table(), "libdoes_not_exist_anywhere.so", &[], &args).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("libdoes_not_exist_anywhere.so") && message.contains("not found"),
        "{message}"
    );
}

/// A 20-byte ELF header: 64-bit little-endian shared object for `machine`.
fn elf_header(machine: u16) -> Vec<u8> {
    let mut b = vec![0u8; 64];
    b[..4].copy_from_slice(b"\x7fELF");
    b[4] = 2;
    b[5] = 1;
    b[16..18].copy_from_slice(&3u16.to_le_bytes());
    b[18..20].copy_from_slice(&machine.to_le_bytes());
    b
}

#[test]
fn fmi3_edition_accepts_the_fmi3_platform_tuples_and_aarch64() {
    use model_description::package::{Edition, check_library};
    let a = parse_args(["--fmi3", "--binary", "aarch64-linux=a.so", "--binary=x86_64-windows=w.dll"].map(String::from)).unwrap();
    assert_eq!(a.edition, Edition::Fmi3);
    assert_eq!(a.binaries, vec![("aarch64-linux".to_string(), PathBuf::from("a.so")), ("x86_64-windows".to_string(), PathBuf::from("w.dll"))]);
    // --fmi3 may come after --binary; FMI 2.0 folder names are refused in the FMI 3.0 edition and vice versa
    assert_eq!(parse_args(["--binary", "aarch64-linux=a.so", "--fmi3"].map(String::from)).unwrap().edition, Edition::Fmi3);
    let e = parse_args(["--fmi3", "--binary", "win64=w.dll"].map(String::from)).unwrap_err().to_string();
    assert!(e.contains("FMI 3.0 platform tuple") && e.contains("win64"), "{e}");
    let e = parse_args(["--binary", "aarch64-linux=a.so"].map(String::from)).unwrap_err().to_string();
    assert!(e.contains("FMI 2.0 platform folder"), "{e}");
    // the native platform twice
    let e = parse_args(["--fmi3", "--binary", "x86_64-linux=x.so"].map(String::from)).unwrap_err().to_string();
    assert!(e.contains("given twice"), "{e}");
    assert!(check_library(&elf_header(183), "aarch64-linux").is_ok());
    let e = check_library(&elf_header(62), "aarch64-linux").unwrap_err().to_string();
    assert!(e.contains("AArch64") && e.contains("62"), "{e}");
    assert!(check_library(&elf_header(62), "x86_64-linux").is_ok());
    assert!(check_library(&elf_header(183), "x86_64-linux").is_err());
}
