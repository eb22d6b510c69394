"""Sweep runs on ``fmu-master``, each turned into a row of metrics.

:func:`execute_chunk` is what a Dask task (or the serial loop) calls: it runs each
``(run_id, params)`` of the chunk with the same :class:`Job` and returns one row per run. A run
that fails (the master rejects a parameter, an FMU reports a non-finite state, a metric fails,
the process dies) becomes a row with ``status = "failed"`` and the error text; it never raises,
so one bad run does not stop a sweep. Nothing here depends on where or in which order runs
execute: a row is a pure function of the job and the run's parameters.

Two paths give the same rows, bit for bit (tests/python/test_sweep.py):

* **batch** (the default): one long-lived ``fmu-master batch`` per worker thread
  (:class:`BatchMaster`) loads each system once; each run is a request with the arguments of a
  ``simulate``, on fresh FMU instances, and its answer carries the master's check for
  non-finite values and the master's metrics (``--metric``), plus, only when this process needs
  them (a kept series, a metric of numpy's), the recorded columns in binary ``float64``, column
  by column (the values the CSV holds, without printing and parsing them). If that process dies
  (a crash inside an FMU, a timeout), the chunk's unanswered runs are retried one per process
  and their rows marked ``retried``;
* **per process** (``Job.batch = False``, ``python -m mrfmu.sweeps --per-process``): one
  ``fmu-master simulate`` per run writing CSV to a pipe and its check and metrics to stderr
  (``--metrics -``), the reference the tests compare to.

Either way :func:`finish_row` makes the row, from the same check, the same master's metrics and
the same float64 columns: one implementation of each metric (python/mrfmu/sweeps/metrics.py
lists them: the simple ones in master/src/metrics.rs, the ride study's in numpy).
"""
from __future__ import annotations

import atexit
import io
import math
import multiprocessing.util
import os
import struct
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import metrics as metric_registry


@dataclass(frozen=True)
class Job:
    master: str                       # path of the fmu-master binary
    system_args: tuple[str, ...]
    start: float
    stop: float
    step: float
    interpolation: str
    parameters: tuple[tuple[str, object], ...]
    record: tuple[str, ...]
    metrics: tuple[tuple[str, tuple[tuple[str, object], ...]], ...]   # (name, ((option, value), ...))
    timeseries: bool | tuple
    timeout_s: float = 600.0
    # `fmu-master --fmu-cache`: "auto" = a folder in the worker's own temporary directory (each
    # FMU unzipped once per machine, not once per run), None = a temporary folder per run
    fmu_cache: str | None = "auto"
    # ``[cases]``: (name, system_args, parameters, record) per variant of the system; a run's
    # ``case`` parameter picks one (its own FMUs, connections, parameters, recorded columns)
    cases: tuple = ()
    # recorded columns no metric reads: left out of a run whose series is not kept
    series_only: tuple[str, ...] = ()
    # the batch path (fmu-master batch), else one fmu-master simulate per run
    batch: bool = True

    @staticmethod
    def from_spec(spec, master: str, batch: bool = True) -> "Job":
        return Job(master=str(master), system_args=tuple(spec.system_args), start=spec.start, stop=spec.stop,
                   step=spec.step, interpolation=spec.interpolation, parameters=tuple(spec.parameters.items()),
                   record=tuple(spec.record), metrics=tuple((n, tuple(m.items())) for n, m in spec.metrics.items()),
                   timeseries=spec.timeseries if isinstance(spec.timeseries, bool)
                   else tuple(tuple(f.items()) for f in spec.timeseries),
                   cases=tuple((c.name, tuple(c.system_args), tuple(c.parameters.items()), tuple(c.record))
                               for c in spec.cases),
                   series_only=tuple(spec.series_only), batch=batch)

    def variant(self, params: dict) -> tuple[tuple[str, ...], tuple, tuple[str, ...], dict]:
        """``(system_args, parameters, record, the run's own parameters)`` of this run: its
        case's, else the spec's."""
        if not self.cases:
            return self.system_args, self.parameters, self.record, params
        name = params.get("case")
        for c, args, fixed, record in self.cases:
            if c == name:
                return args, fixed, record, {k: v for k, v in params.items() if k != "case"}
        raise KeyError(f"no case {name!r} in this sweep")

    def keeps_series(self, params: dict) -> bool:
        if isinstance(self.timeseries, bool):
            return self.timeseries
        return any(all(params.get(k) == v for k, v in f) for f in self.timeseries)


def text(x) -> str:
    """A parameter value as the master parses it: shortest round-trip for Reals (the same bits)."""
    if type(x) is float:   # the usual case first: a sweep's drawn Reals (5 per run)
        return repr(x)
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def command(job: Job, params: dict, csv: Path) -> list[str]:
    """The run's ``fmu-master simulate`` command line."""
    plan, own = _plan(job, params, str(csv))
    return [*plan.head, *own]


@dataclass(frozen=True)
class Plan:
    """What every run of one case and series choice of a job shares (made once per job)."""
    head: list                   # the ``simulate`` command line before the run's own --params
    # per metric of the spec, in order: (name, numpy function or None = the master's,
    # its recorded columns, options, index among the master's metrics or None = a column this
    # case does not record: the metric is None)
    metrics: tuple
    values: bool                 # the recorded columns are needed here (a kept series, numpy's metrics)
    keep: bool                   # the series is kept


def _plan(job: Job, params: dict, output: str, _cache: dict = {}) -> tuple[Plan, list[str]]:
    """(the :class:`Plan` of the run's case and series choice, cached; the run's own
    ``--param``s)."""
    keep = job.keeps_series(params)
    key = (id(job), params.get("case"), keep, output)
    system_args, fixed, record, params = job.variant(params)
    plan = _cache.get(key)
    if plan is None or plan[0] is not job:
        if not keep:
            record = tuple(c for c in record if c not in job.series_only) or record
        cmd = [job.master, "simulate", *system_args, "--start", text(job.start), "--stop", text(job.stop),
               "--step", text(job.step), "--interpolation", job.interpolation, "--record", ",".join(record),
               "--output", output, "--quiet"]
        if job.fmu_cache:
            cache = job.fmu_cache if job.fmu_cache != "auto" else os.path.join(tempfile.gettempdir(), f"fmu-master-cache-{os.getuid()}")
            cmd += ["--fmu-cache", cache]
        for n, v in fixed:
            cmd += ["--param", f"{n}={text(v)}"]
        steps, native = [], 0
        for name, opts in job.metrics:
            opts = dict(opts)
            m = metric_registry.REGISTRY[opts.pop("kind")]
            columns = tuple(opts[c] for c in m.columns)
            index = None
            if all(c in record for c in columns):
                if m.fn is None:   # the master's: --metric NAME=KIND:COLUMN[:OPTION=VALUE]...
                    cmd += ["--metric", ":".join([f"m{native}={m.name}", *columns, *(f"{o}={text(opts[o])}" for o in m.options if o in opts)])]
                    index, native = native, native + 1
                else:
                    index = -1
            steps.append((name, m.fn, columns, opts, index))
        values = keep or any(fn is not None and index is not None for _, fn, _, _, index in steps)
        if len(_cache) > 64:
            _cache.clear()
        plan = _cache[key] = (job, Plan(cmd, tuple(steps), values, keep))
    own = []
    for n, v in params.items():
        own += ["--param", f"{n}={text(v)}"]
    return plan[1], own


def _error_text(stderr: str, rc: int) -> str:
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    keep = [ln for ln in lines if "ERROR" in ln or "error:" in ln] or lines[-3:]
    return " | ".join(keep) if keep else f"fmu-master exited with status {rc} and no message"


def parse_csv(data: bytes) -> tuple[list[str], np.ndarray]:
    """The master's CSV (header, then shortest round-trip decimals) as float64 columns, exactly
    (Arrow's parser is correctly rounded: tests/python/test_sweep.py checks it against
    Python's ``float``)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    header = data[:data.index(b"\n")].decode().strip().split(",")
    t = pacsv.read_csv(io.BytesIO(data), read_options=pacsv.ReadOptions(use_threads=False),
                       convert_options=pacsv.ConvertOptions(column_types={h: pa.float64() for h in header}))
    if t.column_names != header:
        raise ValueError(f"unexpected CSV header {t.column_names}")
    return header, np.column_stack([t.column(h).to_numpy() for h in header]) if t.num_rows else np.empty((0, len(header)))


def _row(run_id: int) -> dict:
    return {"run": int(run_id), "status": "ok", "error": None, "metrics": {}, "series": None}


def execute(job: Job, run_id: int, params: dict) -> dict:
    """Run one simulation in its own ``fmu-master simulate`` process; the row: ``run``,
    ``status``, ``error``, metrics, optional series."""
    row = _row(run_id)
    plan, own = _plan(job, params, "-")
    try:  # the CSV comes on stdout, the check and the master's metrics on stderr (no files)
        r = subprocess.run([*plan.head, *own, "--metrics", "-"], capture_output=True, timeout=job.timeout_s,
                           stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return {**row, "status": "failed", "error": f"fmu-master did not finish within {job.timeout_s} s"}
    except OSError as e:
        return {**row, "status": "failed", "error": f"cannot start {job.master}: {e}"}
    err = r.stderr.decode(errors="replace")
    if r.returncode != 0:
        return {**row, "status": "failed", "error": _error_text(err, r.returncode)}
    try:
        nrows, bad, native = _metrics_lines(err)
    except ValueError as e:
        return {**row, "status": "failed", "error": f"cannot read the master's metrics: {e}"}
    header, data = (), None
    if plan.values and nrows and not bad:
        try:
            header, data = parse_csv(r.stdout)
        except (ValueError, IndexError, OSError) as e:  # pyarrow's errors derive from ValueError/OSError
            return {**row, "status": "failed", "error": f"cannot read the master's CSV: {type(e).__name__}: {e}"}
        # column by column, as the batch path's answers: each column contiguous
        data = np.ascontiguousarray(data.T)
    return finish_row(row, plan, nrows, bad, native, header, data)


def _metrics_lines(text: str) -> tuple[int, tuple | None, list[float]]:
    """The ``--metrics -`` lines (the last ``rows N`` and what follows it) of a ``simulate``'s
    stderr: (rows, (column, value, time) of the first non-finite value or None, the master's
    metrics in --metric order)."""
    lines = text.splitlines()
    at = max((k for k, ln in enumerate(lines) if ln.startswith("rows ")), default=None)
    if at is None:
        raise ValueError("no `rows` line")
    nrows, bad, native = int(lines[at].split()[1]), None, []
    for ln in lines[at + 1:]:
        f = ln.split(" ")
        if f[0] == "non-finite" and len(f) == 4:
            bad = (f[1], float(f[2]), float(f[3]))
        elif f[0] == "metric" and len(f) == 3:
            native.append(float(f[2]))
    return nrows, bad, native


def finish_row(row: dict, plan: Plan, nrows: int, bad: tuple | None, native, header, data) -> dict:
    """The row of a run whose master finished with ``nrows`` recorded rows: failed if the
    master found a non-finite value (``bad``: column, value, time); else the metrics in the
    spec's order: the master's (``native``, in its order) and numpy's, computed from ``data``
    (columns x rows, C order, float64: each column contiguous; the recorded ``header``
    columns, given when ``plan.values``); then the kept series."""
    if nrows == 0:
        return {**row, "status": "failed", "error": "the master's CSV has no rows"}
    if bad is not None:
        return {**row, "status": "failed", "error": f"non-finite {bad[0]} = {bad[1]} at t = {bad[2]}"}
    cols = dict(zip(header, data)) if data is not None else {}
    t = cols.get("time")
    for name, fn, columns, opts, index in plan.metrics:
        if index is None:  # a case without that variable (e.g. no coil)
            row["metrics"][name] = None
            continue
        if fn is None:
            value = native[index]
        else:
            try:
                value = float(fn(t, cols, **opts))
            except Exception as e:  # a metric's failure is this run's failure, not the sweep's
                return {**row, "metrics": {}, "status": "failed", "error": f"metric {name}: {type(e).__name__}: {e}"}
        if not math.isfinite(value):
            return {**row, "metrics": {}, "status": "failed", "error": f"metric {name} is not finite ({value})"}
        row["metrics"][name] = value
    if plan.keep:
        row["series"] = {h: cols[h] for h in header}
    return row


def execute_chunk(job: Job, runs: list[tuple[int, dict]]) -> list[dict]:
    """What one task does: every run of the chunk, in order; one row each, with its ``wall_s``
    (and ``retried``: why, for a run of the batch path that had to be rerun in its own process)."""
    rows: list[dict] = []
    lost = None
    if job.batch and runs:
        rows, lost = _batch_master(job).run_chunk(job, runs)
    for i, p in runs[len(rows):]:   # the per-process path, or what a dead batch master left
        t = time.perf_counter()
        row = execute(job, i, p)
        row["wall_s"] = time.perf_counter() - t
        if lost:
            row["retried"] = lost
        rows.append(row)
    return rows


def request(job: Job, params: dict, extra: tuple[str, ...] = ()) -> tuple[bytes, Plan]:
    """A batch request: the run's ``simulate`` arguments (and ``extra`` ones of the batch, e.g.
    ``--values FILE``, used only if the run's plan needs the values; else ``--no-values``),
    NUL-separated, length-prefixed; and the run's plan."""
    plan, own = _plan(job, params, "-")
    body = "\0".join(plan.head[1:] + own + (list(extra) if plan.values else ["--no-values"])).encode()
    return struct.pack("<I", len(body)) + body, plan


def _keep_freed_heap(_done: list = []) -> None:
    """Under a fixed ``MALLOC_TRIM_THRESHOLD_`` (Dask's workers), let glibc serve blocks up to
    16 MiB from the heap and keep up to 64 MiB of it freed, so the per-run temporaries of the
    metrics reuse memory instead of faulting in fresh pages (once per process; nothing
    elsewhere: not glibc, or no such variable)."""
    if _done or "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        return
    _done.append(True)
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 64 << 20)   # M_TRIM_THRESHOLD
        libc.mallopt(-3, 16 << 20)   # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass


#: what this process's batch masters report of their stepping loops (runs answered, their
#: loops' CPU seconds): bench/sweep.py rates a sweep against the physics measured in it, on the
#: machine as it was during the sweep; nothing here reads it
STEPPING = {"runs": 0, "cpu_s": 0.0}

#: requests of a chunk outstanding at a time (and values files of a batch master)
WINDOW = 3
#: where the values files live: a RAM file system (Linux), else the answers carry the values
SHM = "/dev/shm"


class BatchMaster:
    """One ``fmu-master batch`` process, kept for the worker's life (a Dask worker runs many
    tasks with it; one per thread). Each answer is turned into its row at once, and the next
    request sent (a few outstanding: :data:`WINDOW`).

    Where :data:`SHM` is a writable folder, the recorded values do not go through the pipe:
    each request names one of ``WINDOW`` files there (``--values``), which the master
    overwrites with the run's columns and this process reads through a shared mapping, without
    a copy. The files are unlinked at once and reach the master as inherited descriptors
    (``/dev/fd/N``), so nothing is left behind however either process ends."""

    def __init__(self, master: str):
        self.master = master
        self.stderr = tempfile.TemporaryFile()
        # its own process group: a Ctrl-C meant for the sweep reaches Python (which drops a
        # master caught mid-chunk), not the master; it exits on its own when stdin closes
        # Dask's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which also fixes
        # glibc's mmap threshold at 128 KiB: every larger block (the master's 2.4 MB result
        # buffer of a 60 s run, this process's column temporaries) is then a fresh mmap, its
        # pages faulted in on every run (~3 ms per 60 s run in the master, ~2.5 ms here).
        # The master does not inherit it; this process keeps up to 64 MiB of freed heap.
        env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
        _keep_freed_heap()
        # [descriptor, the master's name for it, this process's mapping (made on first use)]
        self._slots: list[list] = []
        if os.path.isdir(SHM) and os.access(SHM, os.W_OK) and os.path.isdir("/dev/fd"):
            for _ in range(WINDOW):
                fd, path = tempfile.mkstemp(prefix="fmu-master-values-", dir=SHM)
                os.unlink(path)
                self._slots.append([fd, f"/dev/fd/{fd}", None])
        self.proc = subprocess.Popen([master, "batch"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.stderr, process_group=0, env=env,
                                     pass_fds=tuple(sl[0] for sl in self._slots))
        # a 60 s run answers 2.4 MB: a 1 MiB pipe (Linux's default limit for an unprivileged
        # process) instead of 64 KiB passes it in 3 wake-ups of each side instead of ~40
        try:
            import fcntl
            fcntl.fcntl(self.proc.stdout.fileno(), fcntl.F_SETPIPE_SZ, 1 << 20)
        except (ImportError, AttributeError, OSError):
            pass   # not Linux, or a lower limit: the default pipe works, only slower
        # the answers' columns, read into this buffer (grown, never shrunk): no allocation and
        # no first touch of fresh pages per run; a kept series is copied out of it
        self._buf = np.empty(0, dtype=np.uint8)
        # the last answer's column names, as sent and as read (the runs of a sweep send the
        # same ones: compared as bytes instead of parsed again)
        self._names = (b"", [])

    def alive(self) -> bool:
        return self.proc.poll() is None

    def close(self):
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()
        self.stderr.close()
        self._close_slots()

    def _close_slots(self):
        for sl in self._slots:
            sl[2] = None   # the mapping goes with the last array viewing it
            os.close(sl[0])
        self._slots = []

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                f.close()
            except (OSError, ValueError):
                pass   # a pipe that broke

    def _why(self) -> str:
        rc = self.proc.wait()
        self.stderr.seek(0)
        tail = [ln.strip() for ln in self.stderr.read()[-2000:].decode(errors="replace").splitlines() if ln.strip()]
        return f"fmu-master batch exited with status {rc}" + (f": {tail[-1]}" if tail else "")

    def run_chunk(self, job: Job, runs: list[tuple[int, dict]]) -> tuple[list[dict], str | None]:
        """``(rows, None)``: a row for every run; or, if the process died, the rows of the runs
        it answered and why it died (the caller runs the rest one per process).

        At most ``WINDOW`` requests are outstanding: run ``j + WINDOW`` is requested once the
        answer of run ``j`` is a row, so the master always has the next run to work on while
        this thread computes metrics, and the values file of run ``j``'s slot is not written
        again before its row is made."""
        inp, out = self.proc.stdin, self.proc.stdout
        slots = self._slots
        progress = [time.monotonic()]
        done = threading.Event()
        plans: list = [None] * len(runs)

        def send(j):
            extra = ("--values", slots[j % WINDOW][1]) if slots else ()
            req, plans[j] = request(job, runs[j][1], extra)
            try:
                inp.write(req)
                inp.flush()
            except (BrokenPipeError, OSError, ValueError):
                pass   # the process died: the reader sees EOF

        def watchdog():   # one run longer than the timeout: kill, as `subprocess.run(timeout=)` does
            while not done.wait(min(1.0, job.timeout_s)):
                if time.monotonic() - progress[0] > job.timeout_s:
                    self.proc.kill()
                    return
        dog = threading.Thread(target=watchdog, daemon=True)
        dog.start()
        rows: list[dict] = []
        lost = None
        try:
            for j in range(min(WINDOW, len(runs))):
                send(j)
            for j, (run_id, params) in enumerate(runs):
                t = time.perf_counter()
                tag = out.read(1)
                if tag in (b"K", b"V", b"M"):
                    ncols, nrows, n = struct.unpack("<IQI", _exact(out, 16))
                    raw = _exact(out, n + 40)
                    header = self._header(raw[:n], ncols)
                    col, _, value, when, cpu, m = struct.unpack_from("<IQdddI", raw, n)
                    STEPPING["runs"] += 1
                    STEPPING["cpu_s"] += cpu
                    native = struct.unpack(f"<{m}d", _exact(out, 8 * m)) if m else ()
                    data = None
                    if tag == b"K":
                        data = self._read_columns(out, nrows, ncols)
                    elif tag == b"V" and nrows and not col:
                        data = self._mapped(slots[j % WINDOW], nrows, ncols)
                    row = finish_row(_row(run_id), plans[j], nrows, (header[col], value, when) if col else None,
                                     native, header, data)
                    del data
                    if row["series"] is not None:   # views of a reused buffer: the row keeps copies
                        row["series"] = {h: np.array(v) for h, v in row["series"].items()}
                elif tag == b"E":
                    n, = struct.unpack("<I", _exact(out, 4))
                    row = {**_row(run_id), "status": "failed", "error": _error_text(_exact(out, n).decode(errors="replace"), 2)}
                else:
                    raise EOFError
                progress[0] = time.monotonic()
                row["wall_s"] = time.perf_counter() - t
                rows.append(row)
                if j + WINDOW < len(runs):
                    send(j + WINDOW)
        except EOFError:
            why = self._why() if time.monotonic() - progress[0] <= job.timeout_s else \
                f"fmu-master batch did not answer within {job.timeout_s} s"
            lost = why
            _drop_master(self)
        except BaseException:   # e.g. KeyboardInterrupt: the stream is mid-chunk, start afresh next time
            _drop_master(self)
            raise
        finally:
            done.set()
        return rows, lost

    def _mapped(self, slot: list, nrows: int, ncols: int) -> np.ndarray:
        """A ``V`` answer's ``ncols x nrows`` float64, in the slot's values file as the master
        wrote them (column by column): a view of the file's shared mapping, no copy (mapped
        again only when the file has grown)."""
        n = 8 * nrows * ncols
        if slot[2] is None or len(slot[2]) < n:
            import mmap
            # a mapping still viewed by an earlier row's arrays is unmapped when they go
            slot[2] = mmap.mmap(slot[0], os.fstat(slot[0]).st_size)
        return np.frombuffer(slot[2], dtype="<f8", count=nrows * ncols).reshape(ncols, nrows)

    def _header(self, raw: bytes, ncols: int) -> list[str]:
        """The column names of an answer (``raw``: per column u32 length + UTF-8)."""
        if raw == self._names[0]:
            return self._names[1]
        header, k = [], 0
        for _ in range(ncols):
            n, = struct.unpack_from("<I", raw, k)
            header.append(raw[k + 4:k + 4 + n].decode())
            k += 4 + n
        if k != len(raw):
            raise ValueError(f"fmu-master batch: column names of {len(raw)} bytes, {k} read")
        self._names = (raw, header)
        return header

    def _read_columns(self, f, nrows: int, ncols: int) -> np.ndarray:
        """The answer's ``ncols x nrows`` little-endian float64 (column by column), read
        straight into the reused buffer (writable: a metric may work on its columns in place,
        as it may on the per-process path's arrays; valid until the next answer)."""
        n = 8 * nrows * ncols
        if self._buf.size < n:
            self._buf = np.empty(max(n, 2 * self._buf.size), dtype=np.uint8)
        view, got = memoryview(self._buf)[:n], 0
        while got < n:
            k = f.readinto(view[got:])
            if not k:
                raise EOFError
            got += k
        return self._buf[:n].view("<f8").reshape(ncols, nrows)


def _exact(f, n: int) -> bytes:
    b = f.read(n)
    if len(b) != n:
        raise EOFError
    return b


_MASTERS: dict[tuple[int, str], BatchMaster] = {}
_MASTERS_LOCK = threading.Lock()


def _batch_master(job: Job) -> BatchMaster:
    key = (threading.get_ident(), job.master)
    with _MASTERS_LOCK:
        m = _MASTERS.get(key)
        if m is None or not m.alive():
            if m is not None:
                m.close()
            m = _MASTERS[key] = BatchMaster(job.master)
        return m


def _drop_master(m: BatchMaster) -> None:
    with _MASTERS_LOCK:
        for k, v in list(_MASTERS.items()):
            if v is m:
                del _MASTERS[k]
    m.kill()
    m.stderr.close()
    m._close_slots()


@atexit.register
def close_masters() -> None:
    """End every batch master of this process (their stdin closed: they exit at EOF) and reap
    them. Run at exit, and in a multiprocessing child (a Dask worker), which skips atexit, by
    multiprocessing's own exit finalizers."""
    with _MASTERS_LOCK:
        ms = list(_MASTERS.values())
        _MASTERS.clear()
    for m in ms:
        m.close()


multiprocessing.util.Finalize(None, close_masters, exitpriority=10)


def default_master(root: Path) -> Path:
    """``$FMU_MASTER``, else ``$CARGO_TARGET_DIR`` or ``<root>/target``, then ``release/fmu-master``."""
    if os.environ.get("FMU_MASTER"):
        return Path(os.environ["FMU_MASTER"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", root / "target"))
    return target / "release" / "fmu-master"
