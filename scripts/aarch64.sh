# Linux AArch64 (FMI 3.0 platform tuple aarch64-linux) helpers for scripts/build and
# tests/python/test_aarch64.py. Source it after scripts/lib.sh and scripts/win64.sh (its
# win64_tool finds Debian's cargo and rustc); do not execute it.
# docs/platforms.md explains the choices.
#
#   aarch64_cargo ARGS...  cargo-zigbuild (.venv) driving Debian's cargo and rustc (packages
#                          cargo-web, rustc-web: Rust 1.96) with the standard library's source
#                          (rust-web-src): rustup cannot download an AArch64 std here, so std is
#                          built from source (-Zbuild-std), like the Windows one, and zig links
#                          against its glibc 2.17 stubs (target suffix .2.17), like linux64.
#                          Target dir: $TARGET/cross, shared with the Windows build (same
#                          rustc: the host build scripts and proc macros are compiled once).
#   aarch64_build          the .so of every FMU of fmus.txt (what the release FMUs ship) in ONE
#                          cargo invocation (std is built once); prints the output directory.
#   aarch64_build_tests    fmu-master and the AArch64 builds of the test binaries
#                          reliability_fuzz, reliability_bad_inputs and reliability_state, for
#                          the qemu tests only (tests/python/test_aarch64.py builds them).
#   aarch64_versions       compiler and linker versions (for the build notes).
# The binaries run here under Debian's qemu-aarch64 (package qemu-user) with Debian's AArch64
# glibc (package libc6-arm64-cross, sysroot AARCH64_SYSROOT); tests/python/test_aarch64.py.
# shellcheck shell=bash

AARCH64_TRIPLE="aarch64-unknown-linux-gnu"
AARCH64_GLIBC_FLOOR="2.17"
AARCH64_ZIG_TARGET="$AARCH64_TRIPLE.$AARCH64_GLIBC_FLOOR"
# the FMI 3.0 platform tuple of these binaries (binaries/aarch64-linux/<id>.so)
AARCH64_PLATFORM="aarch64-linux"
# loader and glibc of libc6-arm64-cross, for qemu-aarch64 -L
AARCH64_SYSROOT="/usr/aarch64-linux-gnu"

aarch64_target_dir() { cross_target_dir; }

aarch64_cargo() { zig_cargo_in "$(aarch64_target_dir)" "$@"; }

# zig_cargo_in DIR SUBCOMMAND ARGS...: cargo-zigbuild SUBCOMMAND with Debian's cargo and rustc
# and target directory DIR (also used by scripts/macos.sh, which adds its own environment).
zig_cargo_in() {
    local dir="$1" sub="$2" bin zigbuild
    shift 2
    zigbuild="$VENV_DIR/bin/cargo-zigbuild"
    [ -x "$zigbuild" ] || die "cargo-zigbuild not found at $zigbuild: run ./scripts/setup"
    bin="$(cross_bin_dir)" || exit 1
    # Run from the target directory, with --manifest-path: cargo-zigbuild hands bindgen (fmi-sys)
    # the include directories `zig cc` reports, and zig reports them relative to the working
    # directory when they lie under it (.venv/...); build scripts run elsewhere, so from the
    # repository root bindgen would not find <stddef.h> for the target. --manifest-path comes
    # right after SUBCOMMAND, so that ARGS may end with `-- RUSTC_ARGS` (cargo rustc).
    mkdir -p "$dir"
    (cd "$dir" && exec env -u RUSTUP_TOOLCHAIN -u RUSTUP_HOME_OVERRIDE \
        PATH="$bin:$PATH" CARGO="$bin/cargo" \
        RUSTC="$bin/rustc" RUSTDOC="$bin/rustdoc" RUSTC_BOOTSTRAP=1 \
        CARGO_TARGET_DIR="$dir" \
        CARGO_ZIGBUILD_PYTHON_PATH="$VENV_PY" \
        "$zigbuild" "$sub" --manifest-path "$REPO_ROOT/Cargo.toml" "$@")
}

aarch64_versions() {
    local rustc
    rustc="$(win64_tool rustc-web rustc)" && "$rustc" --version
    printf 'zig %s\n' "$("$VENV_PY" -m ziglang version)"
}

aarch64_build() {
    cross_build aarch64 aarch64_cargo zigbuild "$AARCH64_ZIG_TARGET" "$AARCH64_TRIPLE" "$(aarch64_target_dir)" libs "$@"
}

aarch64_build_tests() {
    cross_build aarch64 aarch64_cargo zigbuild "$AARCH64_ZIG_TARGET" "$AARCH64_TRIPLE" "$(aarch64_target_dir)" tests "$@"
}
