"""fmi-sim 0.7.0 (rust-fmi's simulator) for the importer tests: found or built once.

The binary: ``$FMI_SIM``, else the cache ``~/.cache/mr-damper-fmu/fmi-sim-0.7.0`` (outside
the work tree, so CI's fresh clones on the same machine reuse it), else fmi-sim on PATH if it
is 0.7.0; when none exists :func:`ensure` builds it once into the cache with
``cargo install --locked --debug fmi-sim --version 0.7.0`` (docs/importers.md gives the
times). The session fixture ``fmi_sim`` (tests/python/importers/conftest.py) calls it, so every
test that runs fmi-sim (FMI 2.0 in test_importer_fmisim.py, FMI 3.0 in
test_importer_fmi3.py) has it whatever the order the tests run in: a cold run and a warm run
give the same verdicts.
"""
from __future__ import annotations

import fcntl
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

FMI_SIM_VERSION = "0.7.0"
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "mr-damper-fmu" / \
    f"fmi-sim-{FMI_SIM_VERSION}"
BUILD_TIMEOUT = 40 * 60


def _version_of(binary: Path) -> str | None:
    try:
        p = subprocess.run([str(binary), "--version"], capture_output=True, text=True,
                           timeout=30)
    except OSError:
        return None
    m = re.search(r"fmi-sim (\d+\.\d+\.\d+)", p.stdout + p.stderr)
    return m.group(1) if m else None


def find_fmi_sim() -> Path | None:
    env = os.environ.get("FMI_SIM")
    if env:
        return Path(env)
    for cand in (CACHE / "bin" / "fmi-sim", shutil.which("fmi-sim")):
        if cand and Path(cand).is_file() and _version_of(Path(cand)) == FMI_SIM_VERSION:
            return Path(cand)
    return None


def ensure() -> Path:
    """The fmi-sim 0.7.0 binary, built into the cache when none exists (a test failure if the
    build fails)."""
    binary = find_fmi_sim()
    if binary is not None:
        return binary
    cargo = shutil.which("cargo")
    if not cargo:
        pytest.fail("fmi-sim is not installed and cargo is not on PATH", pytrace=False)
    CACHE.mkdir(parents=True, exist_ok=True)
    with open(CACHE / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)           # another session may be building it
        binary = find_fmi_sim()
        if binary is not None:
            return binary
        t0 = time.perf_counter()
        print(f"\nbuilding fmi-sim {FMI_SIM_VERSION} once into {CACHE} (cargo install, "
              "several minutes) ...", flush=True)
        target = CACHE / "target"
        p = subprocess.run([cargo, "install", "--locked", "--debug", "--quiet", "fmi-sim",
                            "--version", FMI_SIM_VERSION, "--root", str(CACHE),
                            "--target-dir", str(target)],
                           capture_output=True, text=True, timeout=BUILD_TIMEOUT,
                           # no debug info: a smaller binary, a shorter build
                           env={**os.environ, "CARGO_PROFILE_DEV_DEBUG": "0"})
        shutil.rmtree(target, ignore_errors=True)
        dt = time.perf_counter() - t0
        (CACHE / "build-seconds.txt").write_text(f"{dt:.0f}\n")
        if p.returncode != 0:
            pytest.fail(f"cargo install fmi-sim {FMI_SIM_VERSION} failed after {dt:.0f} s:\n"
                        f"{p.stderr[-3000:]}", pytrace=False)
        print(f"built fmi-sim in {dt:.0f} s", flush=True)
    binary = find_fmi_sim()
    assert binary is not None, f"cargo install succeeded but {CACHE}/bin/fmi-sim is missing"
    return binary
