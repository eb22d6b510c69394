//! The FMU's own documentation content (sections, figures, icon), `--extra` files, and the
//! platform check of the packaged library.
mod common;

use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use common::{INFO, table};
use model_description::docs::{DocContent, Figure, check_fragment, documentation_page};
use model_description::package::{
    PackageArgs, check_library, fmu_entries_with, package_cli_with, parse_args, platform_folder,
};
use model_description::*;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("model-description-docs")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The first 64 bytes of an ELF shared object of the given class and machine.
fn elf(class: u8, e_type: u16, machine: u16) -> Vec<u8> {
    let mut h = vec![0u8; 64];
    h[..4].copy_from_slice(b"\x7fELF");
    h[4] = class;
    h[5] = 1;
    h[6] = 1;
    h[16..18].copy_from_slice(&e_type.to_le_bytes());
    h[18..20].copy_from_slice(&machine.to_le_bytes());
    h
}

/// A minimal PE image header: MZ, e_lfanew = 64, "PE\0\0", COFF Machine and Characteristics.
fn pe_header(machine: u16, characteristics: u16) -> Vec<u8> {
    let mut b = vec![0u8; 128];
    b[..2].copy_from_slice(b"MZ");
    b[60..64].copy_from_slice(&64u32.to_le_bytes());
    b[64..68].copy_from_slice(b"PE\0\0");
    b[68..70].copy_from_slice(&machine.to_le_bytes());
    b[86..88].copy_from_slice(&characteristics.to_le_bytes());
    b
}

/// An x86-64 DLL header (IMAGE_FILE_DLL | IMAGE_FILE_EXECUTABLE_IMAGE).
fn x86_64_dll() -> Vec<u8> {
    pe_header(0x8664, 0x2022)
}

fn x86_64_so() -> Vec<u8> {
    elf(2, 3, 62)
}

const SECTIONS: &str = "<h2 id=\"equations\">Equations</h2>\n<pre class=\"eq\">force = gain*v</pre>\n\
                        <p>The output <var>force</var> grows with <var>gain</var>.</p>\n";

const FIGURES: &[Figure] = &[
    Figure { path: "documentation/plot.png", caption: "a <plot> & more" },
    Figure { path: "documentation/other.png", caption: "never packaged" },
];

fn doc() -> DocContent<'static> {
    DocContent { sections: SECTIONS, figures: FIGURES }
}

#[test]
fn sections_are_placed_and_var_references_linked_to_table_rows() {
    let html = documentation_page(&INFO, &table(), "{g}", &doc(), &[]).unwrap();
    assert!(html.contains("<h2 id=\"equations\">Equations</h2>"));
    assert!(html.contains("<pre class=\"eq\">force = gain*v</pre>"));
    assert!(html.contains("<a href=\"#var-force\"><var>force</var></a>"), "{html}");
    assert!(html.contains("<a href=\"#var-gain\"><var>gain</var></a>"));
    assert!(html.contains("<tr id=\"var-force\">"));
    assert!(html.contains("<tr id=\"var-gain\">"));
    // the sections come before the variable table
    assert!(html.find("Equations").unwrap() < html.find("<h2 id=\"variables\">").unwrap());
    // no figure and no icon without the images in the archive
    assert!(!html.contains("<figure>") && !html.contains("<img"), "{html}");
}

#[test]
fn figures_icon_and_further_documents_follow_the_archive() {
    let archive = [
        "model.png",
        "documentation/plot.png",
        "documentation/contract.md",
        "modelDescription.xml",
    ];
    let html = documentation_page(&INFO, &table(), "{g}", &doc(), &archive).unwrap();
    assert!(html.contains("<img class=\"icon\" src=\"../model.png\""), "{html}");
    assert!(html.contains(
        "<figure><img src=\"plot.png\" alt=\"a &lt;plot&gt; &amp; more\"><figcaption>a &lt;plot&gt; &amp; more</figcaption></figure>"
    ));
    assert!(!html.contains("other.png"), "a figure not in the archive is left out");
    assert!(html.contains("<a href=\"contract.md\">contract.md</a>"));
    assert!(!html.contains("<a href=\"plot.png\">"), "figures are not listed as documents");
}

#[test]
fn fragment_errors_name_the_problem() {
    let vars = table();
    for (fragment, needle) in [
        ("<p><var>nope</var></p>", "nope"),
        ("<p><var>force</p>", "</var>"),
        ("<script>alert(1)</script>", "<script"),
        ("<BODY>", "<body"),
        ("<!DOCTYPE html>", "<!doctype"),
        ("bell \u{7}", "U+0007"),
    ] {
        let err = check_fragment(fragment, &vars).unwrap_err();
        assert!(
            matches!(err, DescriptionError::InvalidText { .. }) && err.to_string().contains(needle),
            "{fragment:?}: {err}"
        );
        let content = DocContent { sections: fragment, figures: &[] };
        assert!(documentation_page(&INFO, &vars, "{g}", &content, &[]).is_err());
    }
    let outside = DocContent { sections: "", figures: &[Figure { path: "plot.png", caption: "" }] };
    assert!(documentation_page(&INFO, &vars, "{g}", &outside, &["plot.png"]).is_err());
    check_fragment(SECTIONS, &vars).unwrap();
}

#[test]
fn entries_with_content_render_the_figures_that_are_packaged() {
    let extra = vec![
        ("documentation/plot.png".to_string(), b"png".to_vec()),
        ("model.png".to_string(), b"icon".to_vec()),
    ];
    let entries = fmu_entries_with(&INFO, &table(), x86_64_so(), &extra, &doc()).unwrap();
    let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
    assert!(names.contains(&"model.png") && names.contains(&"documentation/plot.png"));
    let html = String::from_utf8(
        entries.iter().find(|e| e.0 == "documentation/index.html").unwrap().1.clone(),
    )
    .unwrap();
    assert!(html.contains("src=\"plot.png\"") && html.contains("src=\"../model.png\""));
    // an extra cannot replace the generated page
    let clash = vec![("documentation/index.html".to_string(), Vec::new())];
    assert!(matches!(
        fmu_entries_with(&INFO, &table(), x86_64_so(), &clash, &doc()).unwrap_err(),
        DescriptionError::InvalidArchivePath { .. }
    ));
}

#[test]
fn library_format_must_match_the_platform() {
    check_library(&x86_64_so(), "linux64").unwrap();
    check_library(&elf(1, 3, 3), "linux32").unwrap();
    let pe = x86_64_dll();
    check_library(&pe, "win64").unwrap();
    check_library(&pe_header(0x14c, 0x2102), "win32").unwrap();
    let mut mz_only = vec![0u8; 128];
    mz_only[..2].copy_from_slice(b"MZ");
    let mut macho = vec![0u8; 64];
    macho[..4].copy_from_slice(&[0xcf, 0xfa, 0xed, 0xfe]);
    // a header with no CPU and no file type is refused: darwin64 holds an x86_64/arm64 dylib
    assert!(check_library(&macho, "darwin64").unwrap_err().to_string().contains("cputype"));
    macho[4..8].copy_from_slice(&0x0100_0007u32.to_le_bytes()); // CPU_TYPE_X86_64
    macho[12..16].copy_from_slice(&6u32.to_le_bytes()); // MH_DYLIB
    check_library(&macho, "darwin64").unwrap();
    for (bytes, platform, what) in [
        (pe.clone(), "linux64", "not an ELF"),
        (macho.clone(), "linux64", "not an ELF"),
        (b"dummy".to_vec(), "linux64", "not an ELF"),
        (elf(1, 3, 3), "linux64", "64-bit"),
        (elf(2, 2, 62), "linux64", "ET_DYN"),
        (elf(2, 3, 183), "linux64", "x86-64"),
        (x86_64_so(), "win64", "PE"),
        (mz_only, "win64", "no PE header"),
        (pe_header(0x14c, 0x2102), "win64", "x86-64"),
        (pe_header(0x8664, 0x0022), "win64", "not a DLL"),
        (x86_64_so(), "darwin64", "Mach-O"),
        (x86_64_so(), "beos", "unknown platform"),
    ] {
        let err = check_library(&bytes, platform).unwrap_err();
        assert!(err.to_string().contains(what), "{platform}: {err}");
    }
}

#[test]
fn extra_arguments_are_parsed() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    assert_eq!(
        args(&["--extra", "model.png=/tmp/icon.png", "--extra=documentation/plot.png=p=q.png"])
            .unwrap()
            .extra,
        vec![
            ("model.png".to_string(), PathBuf::from("/tmp/icon.png")),
            ("documentation/plot.png".to_string(), PathBuf::from("p=q.png")),
        ]
    );
    for bad in [&["--extra"][..], &["--extra", "nofile"], &["--extra", "=f"], &["--extra", "p="]] {
        assert!(matches!(args(bad).unwrap_err(), DescriptionError::Usage { .. }), "{bad:?}");
    }
}

fn zip_names_and(path: &Path, entry: &str) -> (Vec<String>, Vec<u8>) {
    let mut archive = zip::ZipArchive::new(Cursor::new(std::fs::read(path).unwrap())).unwrap();
    let names = archive.file_names().map(|n| n.unwrap().to_string()).collect();
    let mut content = Vec::new();
    archive.by_name(entry).unwrap().read_to_end(&mut content).unwrap();
    (names, content)
}

#[test]
fn package_cli_with_extra_files_and_one_platform() {
    let dir = scratch("cli-extra");
    let lib = dir.join("libdummy_model.so");
    std::fs::write(&lib, x86_64_so()).unwrap();
    let icon = dir.join("icon.png");
    std::fs::write(&icon, b"icon bytes").unwrap();
    let args = PackageArgs {
        out: dir.join("dist"),
        library: Some(lib.clone()),
        extra: vec![("model.png".to_string(), icon.clone())],
        binaries: Vec::new(),
        edition: model_description::package::Edition::Fmi2,
        help: false,
    };
    let builtin = vec![("documentation/notes.md".to_string(), b"# notes".to_vec())];
    let written = package_cli_with(&INFO, &table(), "libdummy_model.so", &builtin, &doc(), &args).unwrap();
    let (names, icon_bytes) = zip_names_and(&written[0], "model.png");
    assert_eq!(icon_bytes, b"icon bytes");
    assert!(names.contains(&"documentation/notes.md".to_string()));
    let platforms: Vec<&String> = names.iter().filter(|n| n.starts_with("binaries/")).collect();
    assert_eq!(platforms.len(), 1, "{names:?}");
    assert!(platforms[0].starts_with(&format!("binaries/{}/", platform_folder())));
    let (_, html) = zip_names_and(&written[0], "documentation/index.html");
    let html = String::from_utf8(html).unwrap();
    assert!(html.contains("../model.png") && html.contains("Equations"));
    assert!(!html.contains("<figure>"), "plot not given: no figure");

    // reproducible
    let first = std::fs::read(&written[0]).unwrap();
    package_cli_with(&INFO, &table(), "libdummy_model.so", &builtin, &doc(), &args).unwrap();
    assert_eq!(first, std::fs::read(&written[0]).unwrap());

    // a missing --extra file, a clash with a built-in extra, a library of another platform
    let missing = PackageArgs {
        extra: vec![("model.png".to_string(), dir.join("nope.png"))],
        ..args.clone()
    };
    let err = package_cli_with(&INFO, &table(), "x", &builtin, &doc(), &missing).unwrap_err();
    assert!(matches!(err, DescriptionError::Io { .. }), "{err}");
    let clash = PackageArgs {
        extra: vec![("documentation/notes.md".to_string(), icon.clone())],
        ..args.clone()
    };
    let err = package_cli_with(&INFO, &table(), "x", &builtin, &doc(), &clash).unwrap_err();
    assert!(matches!(err, DescriptionError::InvalidArchivePath { .. }), "{err}");
    let dll = dir.join("dummy_model.dll");
    std::fs::write(&dll, x86_64_dll()).unwrap();
    let wrong = PackageArgs { library: Some(dll), ..args.clone() };
    let err = package_cli_with(&INFO, &table(), "x", &builtin, &doc(), &wrong).unwrap_err();
    if platform_folder() != "win64" {
        assert!(err.to_string().contains("dummy_model.dll"), "{err}");
    }
}

#[test]
fn binary_arguments_are_parsed() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    assert_eq!(
        args(&["--binary", "win64=a/b.dll", "--binary=darwin64=c.dylib"]).unwrap().binaries,
        vec![("win64".to_string(), PathBuf::from("a/b.dll")), ("darwin64".to_string(), PathBuf::from("c.dylib"))]
    );
    let own = format!("{}=x", platform_folder());
    for bad in [&["--binary"][..], &["--binary", "win64"], &["--binary", "beos=x"], &["--binary", "win64="],
        &["--binary", "win64=a", "--binary", "win64=b"], &["--binary", own.as_str()]]
    {
        assert!(matches!(args(bad).unwrap_err(), DescriptionError::Usage { .. }), "{bad:?}");
    }
}

#[test]
fn package_cli_adds_the_binaries_of_other_platforms() {
    let dir = scratch("cli-binaries");
    let lib = dir.join("libdummy_model.so");
    std::fs::write(&lib, x86_64_so()).unwrap();
    let dll = dir.join("dummy_model.dll");
    std::fs::write(&dll, x86_64_dll()).unwrap();
    let other = if platform_folder() == "win64" { ("linux64", lib.clone()) } else { ("win64", dll.clone()) };
    let own = if platform_folder() == "win64" { dll.clone() } else { lib.clone() };
    let args = PackageArgs {
        out: dir.join("dist"),
        library: Some(own),
        binaries: vec![(other.0.to_string(), other.1.clone())],
        ..PackageArgs::default()
    };
    let written = package_cli_with(&INFO, &table(), "x", &[], &doc(), &args).unwrap();
    let (names, bytes) = zip_names_and(&written[0], &format!("binaries/{}/dummy_model.{}", other.0,
        if other.0 == "win64" { "dll" } else { "so" }));
    assert_eq!(bytes, std::fs::read(&other.1).unwrap());
    let mut platforms: Vec<&str> = names.iter().filter_map(|n| n.strip_prefix("binaries/")).collect();
    platforms.sort();
    assert_eq!(platforms, ["linux64/dummy_model.so", "win64/dummy_model.dll"], "{names:?}");
    // a binary of the wrong format for its platform is refused, naming the file
    let wrong = PackageArgs { binaries: vec![(other.0.to_string(), args.library.clone().unwrap())], ..args.clone() };
    let err = package_cli_with(&INFO, &table(), "x", &[], &doc(), &wrong).unwrap_err();
    assert!(err.to_string().contains(&args.library.clone().unwrap().display().to_string()), "{err}");
}
