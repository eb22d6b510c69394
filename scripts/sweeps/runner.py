"""One sweep run: ``fmu-master simulate`` in a subprocess, its CSV turned into metrics.

:func:`execute_chunk` is what a Dask task (or the serial loop) calls: it runs each
``(run_id, params)`` of the chunk with the same :class:`Job` and returns one row per run. A run
that fails (the master rejects a parameter, an FMU reports a non-finite state, a metric fails,
the process dies) becomes a row with ``status = "failed"`` and the error text; it never raises,
so one bad run does not stop a sweep. Nothing here depends on where or in which order runs
execute: a row is a pure function of the job and the run's parameters.
"""
from __future__ import annotations

import io
import os
import subprocess
import tempfile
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

    @staticmethod
    def from_spec(spec, master: str) -> "Job":
        return Job(master=str(master), system_args=tuple(spec.system_args), start=spec.start, stop=spec.stop,
                   step=spec.step, interpolation=spec.interpolation, parameters=tuple(spec.parameters.items()),
                   record=tuple(spec.record), metrics=tuple((n, tuple(m.items())) for n, m in spec.metrics.items()),
                   timeseries=spec.timeseries if isinstance(spec.timeseries, bool)
                   else tuple(tuple(f.items()) for f in spec.timeseries),
                   cases=tuple((c.name, tuple(c.system_args), tuple(c.parameters.items()), tuple(c.record))
                               for c in spec.cases),
                   series_only=tuple(spec.series_only))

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
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def command(job: Job, params: dict, csv: Path) -> list[str]:
    keep = job.keeps_series(params)
    system_args, fixed, record, params = job.variant(params)
    if not keep:
        record = tuple(c for c in record if c not in job.series_only) or record
    cmd = [job.master, "simulate", *system_args, "--start", text(job.start), "--stop", text(job.stop),
           "--step", text(job.step), "--interpolation", job.interpolation, "--record", ",".join(record),
           "--output", str(csv), "--quiet"]
    if job.fmu_cache:
        cache = job.fmu_cache if job.fmu_cache != "auto" else os.path.join(tempfile.gettempdir(), f"fmu-master-cache-{os.getuid()}")
        cmd += ["--fmu-cache", cache]
    for n, v in list(fixed) + list(params.items()):
        cmd += ["--param", f"{n}={text(v)}"]
    return cmd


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


def execute(job: Job, run_id: int, params: dict) -> dict:
    """Run one simulation; the row: ``run``, ``status``, ``error``, metrics, optional series."""
    row = {"run": int(run_id), "status": "ok", "error": None, "metrics": {}, "series": None}
    try:  # the CSV comes on stdout (no file to write, read and delete)
        r = subprocess.run(command(job, params, Path("-")), capture_output=True, timeout=job.timeout_s,
                           stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return {**row, "status": "failed", "error": f"fmu-master did not finish within {job.timeout_s} s"}
    except OSError as e:
        return {**row, "status": "failed", "error": f"cannot start {job.master}: {e}"}
    if r.returncode != 0:
        return {**row, "status": "failed", "error": _error_text(r.stderr.decode(errors="replace"), r.returncode)}
    try:
        header, data = parse_csv(r.stdout)
    except (ValueError, IndexError, OSError) as e:  # pyarrow's errors derive from ValueError/OSError
        return {**row, "status": "failed", "error": f"cannot read the master's CSV: {type(e).__name__}: {e}"}
    if data.shape[0] == 0:
        return {**row, "status": "failed", "error": "the master's CSV has no rows"}
    cols = {h: data[:, k] for k, h in enumerate(header)}
    for name in header[1:]:
        bad = np.nonzero(~np.isfinite(cols[name]))[0]
        if bad.size:
            return {**row, "status": "failed", "error": f"non-finite {name} = {cols[name][bad[0]]} at t = {cols['time'][bad[0]]}"}
    t = cols["time"]
    for name, opts in job.metrics:
        opts = dict(opts)
        m = metric_registry.REGISTRY[opts.pop("kind")]
        if any(opts[c] not in cols for c in m.columns):  # a case without that variable (e.g. no coil)
            row["metrics"][name] = None
            continue
        try:
            value = float(m.fn(t, cols, **opts))
        except Exception as e:  # a metric's failure is this run's failure, not the sweep's
            return {**row, "metrics": {}, "status": "failed", "error": f"metric {name}: {type(e).__name__}: {e}"}
        if not np.isfinite(value):
            return {**row, "metrics": {}, "status": "failed", "error": f"metric {name} is not finite ({value})"}
        row["metrics"][name] = value
    if job.keeps_series(params):
        row["series"] = {h: cols[h] for h in header}
    return row


def execute_chunk(job: Job, runs: list[tuple[int, dict]]) -> list[dict]:
    """What one task does: every run of the chunk, in order; one row each."""
    return [execute(job, i, p) for i, p in runs]


def default_master(root: Path) -> Path:
    """``$FMU_MASTER``, else ``$CARGO_TARGET_DIR`` or ``<root>/target``, then ``release/fmu-master``."""
    if os.environ.get("FMU_MASTER"):
        return Path(os.environ["FMU_MASTER"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", root / "target"))
    return target / "release" / "fmu-master"
