"""Windows binaries under Wine for the tests (tests/python/test_win64.py).

* A private prefix ``$TARGET/win64/wineprefix`` (``$TARGET`` = ``CARGO_TARGET_DIR`` or
  ``target``), created once with ``wineboot -i``; nothing in ``~/.wine`` is touched.
* ``wine64`` on ``PATH`` through the symlink ``$TARGET/win64/bin/wine64`` (Debian installs the
  launcher off ``PATH``, as ``/usr/lib/wine/wine64``; fmpy's remoting looks ``wine64`` up on
  ``PATH``).
* Wine 8.0 has no ``bcryptprimitives.dll`` (Windows 10 and later have it; Rust's standard
  library imports ``ProcessPrng`` from it). A minimal stand-in, ``tests/win64/
  bcryptprimitives.c``, is compiled with MinGW into ``$TARGET/win64/test-dlls`` and copied into
  the prefix's ``system32``: test prefix only, never into an FMU.
* fmpy's remoting client starts ``wine64 server_tcp.exe <dll> <lockfile>`` and holds a POSIX
  lock on ``<lockfile>``; the server polls that file and exits as soon as it can open it,
  taking that as "the client is gone". Wine does not see POSIX locks, so the server quits on its
  first poll and the client then waits forever (the "hang after a run" seen with plain
  ``wine64``). For remoting runs (``env(remoting=True)``) ``wine64`` on ``PATH`` is therefore
  ``$TARGET/win64/remoting-bin/wine64``, a two-line wrapper that starts ``server_tcp.exe``
  without the lock-file argument; the client still terminates the server's process group at
  the end, and :func:`run`'s timeout plus :func:`stop` bound it in any case.
* :func:`run` runs one command in its own process group with a timeout (on timeout the group
  is killed), holding an exclusive lock on the prefix, and then kills the prefix's
  ``wineserver`` (and every Wine process of the prefix with it), so nothing is left running;
  :func:`stop` does the same on its own.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = Path("/usr/lib/wine/wine64")
WINESERVER = Path("/usr/lib/wine/wineserver64")
TRIPLE = "x86_64-pc-windows-gnu"


def target_dir() -> Path:
    t = os.environ.get("CARGO_TARGET_DIR", "target")
    return Path(t) if os.path.isabs(t) else ROOT / t


WIN64 = target_dir() / "win64"
PREFIX = WIN64 / "wineprefix"
BIN = WIN64 / "bin"
REMOTING_BIN = WIN64 / "remoting-bin"
REMOTING_WRAPPER = f"""#!/bin/sh
# written by tests/python/wine.py: fmpy's server_tcp.exe without its lock-file argument (Wine
# does not see the client's POSIX lock, so the server would quit on its first check)
case "$1" in
    *server_tcp.exe) exec {LAUNCHER} "$1" "$2" ;;
esac
exec {LAUNCHER} "$@"
"""
#: where scripts/win64.sh's cargo puts fmu-master.exe and the DLLs (its cross_target_dir)
RELEASE = target_dir() / "cross" / TRIPLE / "release"
STANDIN_SRC = ROOT / "tests" / "win64" / "bcryptprimitives.c"


def mingw_cc() -> str | None:
    return shutil.which("x86_64-w64-mingw32-gcc-win32") or shutil.which("x86_64-w64-mingw32-gcc")


def env(remoting: bool = False) -> dict[str, str]:
    e = dict(os.environ)
    e["WINEPREFIX"] = str(PREFIX)
    e["WINEDEBUG"] = "-all"
    e["WINEDLLOVERRIDES"] = "mscoree,mshtml="  # no Mono / Gecko installer dialogs
    e["PATH"] = f"{REMOTING_BIN if remoting else BIN}{os.pathsep}{e.get('PATH', '')}"
    e.pop("DISPLAY", None)  # no windows
    return e


def winpath(p: Path | str) -> str:
    """The Wine path of a Unix path (drive Z: is the Unix root)."""
    return "Z:" + str(Path(p).resolve()).replace("/", "\\")


@contextlib.contextmanager
def _prefix_lock():
    """Exclusive use of the prefix: two test sessions on the same target dir (e.g. a developer
    running one test while ./scripts/test runs) would otherwise kill each other's processes
    with :func:`stop`."""
    WIN64.mkdir(parents=True, exist_ok=True)
    with open(WIN64 / "wine.lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def stop() -> None:
    """Kill the wineserver of the test prefix and every process it runs."""
    with _prefix_lock():
        _stop()


def _stop() -> None:
    if WINESERVER.exists() and PREFIX.exists():
        subprocess.run([str(WINESERVER), "-k"], env=env(), capture_output=True, timeout=60,
                       check=False)
        subprocess.run([str(WINESERVER), "-w"], env=env(), capture_output=True, timeout=60,
                       check=False)


def run(cmd: list[str], timeout: float, **kw) -> subprocess.CompletedProcess:
    """``cmd`` in its own process group, output captured, holding the prefix alone; killed
    (group and wineserver) after ``timeout`` seconds, then ``subprocess.TimeoutExpired`` is
    raised. The prefix's wineserver is stopped afterwards in any case."""
    with _prefix_lock():
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=kw.pop("env", env()), start_new_session=True, **kw)
        try:
            out, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
            raise
        finally:
            _stop()
    return subprocess.CompletedProcess(cmd, p.returncode, out, err)


def prepare() -> None:
    """Symlink, prefix and stand-in DLL (each only when missing or stale). Raises
    ``RuntimeError`` naming what is missing."""
    if not LAUNCHER.exists():
        raise RuntimeError(f"{LAUNCHER} not found: install wine64 (./scripts/setup)")
    BIN.mkdir(parents=True, exist_ok=True)
    link = BIN / "wine64"
    if not link.is_symlink() or os.readlink(link) != str(LAUNCHER):
        link.unlink(missing_ok=True)
        link.symlink_to(LAUNCHER)
    REMOTING_BIN.mkdir(parents=True, exist_ok=True)
    wrapper = REMOTING_BIN / "wine64"
    if not wrapper.is_file() or wrapper.read_text() != REMOTING_WRAPPER:
        wrapper.write_text(REMOTING_WRAPPER)
        wrapper.chmod(0o755)
    if not (PREFIX / "system.reg").exists():
        r = run([str(link), "wineboot", "-i"], timeout=300)
        if not (PREFIX / "system.reg").exists():
            raise RuntimeError(f"wineboot -i did not create {PREFIX}:\n{r.stderr[-2000:]}")
    cc = mingw_cc()
    if cc is None:
        raise RuntimeError("x86_64-w64-mingw32-gcc not found: install gcc-mingw-w64-x86-64")
    dll = WIN64 / "test-dlls" / "bcryptprimitives.dll"
    if not dll.exists() or dll.stat().st_mtime < STANDIN_SRC.stat().st_mtime:
        dll.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([cc, "-O2", "-shared", "-s", "-o", str(dll), str(STANDIN_SRC),
                        str(STANDIN_SRC.with_suffix(".def")), "-ladvapi32"],
                       check=True, capture_output=True, timeout=120)
    installed = PREFIX / "drive_c" / "windows" / "system32" / "bcryptprimitives.dll"
    if not installed.exists() or installed.read_bytes() != dll.read_bytes():
        shutil.copyfile(dll, installed)


_READY: list[bool] = []


def build_windows_binaries() -> None:
    """The test-only Windows binaries (scripts/win64.sh's win64_build_tests: fmu-master.exe,
    the Windows builds of the reliability tests; the release build ships the DLLs only), in
    the release build's target dir, so its std and dependencies are reused. Raises
    ``RuntimeError``."""
    cmd = "source scripts/lib.sh && source scripts/win64.sh && win64_build_tests"
    r = subprocess.run(["bash", "-c", cmd], cwd=ROOT, capture_output=True, text=True,
                       timeout=1800, check=False)
    if r.returncode != 0:
        raise RuntimeError(f"the Windows build (scripts/win64.sh) failed:\n{r.stderr[-3000:]}")


def ensure_ready() -> None:
    """:func:`prepare` and :func:`build_windows_binaries`, once per process."""
    if not _READY:
        prepare()
        build_windows_binaries()
        _READY.append(True)
