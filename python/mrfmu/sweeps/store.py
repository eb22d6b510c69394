"""Where a sweep keeps its results: one part file per finished task, the final Parquet.

``OUT/manifest.json``   the spec's digest, the number of runs, axes and metrics
``OUT/parts/*.json``    the rows of one finished task (written atomically: temp + rename), the
                        unit of resume: a restarted sweep skips every run found here
``OUT/timeseries/run_<id>.parquet``  with ``output.timeseries``: the run's recorded columns
``OUT/sweep.json``      the last session's summary (python/mrfmu/sweeps/engine.py)
``OUT/results.parquet`` every run, sorted by run id, once all are finished: ``run``,
                        ``status`` ("ok" / "failed"), ``error``, the axes, the metrics (null
                        for a failed run). Built from the parts alone (those written in this
                        session from the rows kept in memory, not parsed back), so it is
                        the same bits however the runs were scheduled or resumed.
"""
from __future__ import annotations

import io
import json
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq


class StoreError(RuntimeError):
    pass


ARROW = {"Real": pa.float64(), "Integer": pa.int64(), "Enumeration": pa.int64(), "Boolean": pa.bool_()}


class Store:
    def __init__(self, out: Path, spec, resume: bool):
        self.out = Path(out)
        self.spec = spec
        self.parts = self.out / "parts"
        self.series = self.out / "timeseries"
        manifest = {"name": spec.name, "digest": spec.digest(), "runs": spec.n_runs, "axes": spec.axes(),
                    "metrics": list(spec.metrics), "spec": str(spec.path)}
        mpath = self.out / "manifest.json"
        if mpath.exists():
            old = json.loads(mpath.read_text())
            if not resume:
                raise StoreError(f"{self.out} already holds a sweep ({old.get('name')}): give --resume to continue it, "
                                 f"or another --out")
            if old.get("digest") != manifest["digest"]:
                raise StoreError(f"{self.out}: the spec or the system files changed since this sweep started "
                                 f"(digest {old.get('digest')} -> {manifest['digest']}): cannot resume, use another --out")
        # the rows of the parts this session wrote, by part file: assemble uses them instead
        # of parsing those files back (the same values: JSON holds each float's shortest
        # round-trip text; tests/python/test_sweep.py compares the Parquet with a resumed one)
        self._written: dict[Path, list[dict]] = {}
        self.parts.mkdir(parents=True, exist_ok=True)
        if spec.timeseries:
            self.series.mkdir(exist_ok=True)
        _atomic_write(mpath, json.dumps(manifest, indent=1) + "\n")

    def finished(self) -> set[int]:
        done: set[int] = set()
        for p in sorted(self.parts.glob("*.json")):
            for row in json.loads(p.read_text()):
                if row["run"] in done:
                    raise StoreError(f"run {row['run']} appears twice in {self.parts}")
                done.add(row["run"])
        return done

    def write(self, rows: list[dict]) -> None:
        """Save one finished task's rows (and time series); refuses to save a run twice."""
        first, last = rows[0]["run"], rows[-1]["run"]
        path = self.parts / f"runs_{first:09d}-{last:09d}.json"
        for row in rows:
            if row.get("series") is not None:
                t = pa.table({k: pa.array(v) for k, v in row["series"].items()})
                tmp = self.series / f".run_{row['run']:09d}.parquet.tmp"
                pq.write_table(t, tmp)
                os.replace(tmp, self.series / f"run_{row['run']:09d}.parquet")
        clean = [{k: v for k, v in r.items() if k != "series"} for r in rows]
        if path.exists():
            raise StoreError(f"{path} exists: runs {first}..{last} finished twice")
        _atomic_write(path, json.dumps(clean, allow_nan=True))
        self._written[path] = clean

    def write_summary(self, text: str) -> None:
        _atomic_write(self.out / "sweep.json", text)

    def assemble(self, params: dict[int, dict], publish=lambda rename: rename()) -> Path:
        """Write ``results.parquet`` from the parts (every run exactly once): under a temporary
        name, then ``publish(rename)`` renames it into place (the engine holds SIGINT there);
        if anything stops it before, no ``results.parquet`` and no temporary file remain."""
        rows: dict[int, dict] = {}
        for p in sorted(self.parts.glob("*.json")):
            part = self._written.get(p)
            for row in (part if part is not None else json.loads(p.read_text())):
                if row["run"] in rows:
                    raise StoreError(f"run {row['run']} appears twice in {self.parts}")
                rows[row["run"]] = row
        missing = sorted(set(params) - set(rows))
        if missing:
            raise StoreError(f"{len(missing)} runs not finished (first: {missing[:5]}): run again with --resume")
        ids = sorted(rows)
        spec = self.spec
        ordered = [rows[i] for i in ids]
        cols = {"run": pa.array(ids, pa.int64()),
                "status": pa.array([r["status"] for r in ordered], pa.string()),
                "error": pa.array([r["error"] for r in ordered], pa.string())}
        ordered_params = [params[i] for i in ids]
        for a in spec.axes():
            if a == "case":
                cols[a] = pa.array([p[a] for p in ordered_params], pa.string())
                continue
            inst, var = a.split(".", 1)
            typ = ARROW[spec.instances[inst][var].type]
            cols[a] = pa.array([p[a] for p in ordered_params], typ)
        metrics = [r["metrics"] for r in ordered]
        for m in spec.metrics:
            cols[m] = pa.array([d.get(m) for d in metrics], pa.float64())
        table = pa.table(cols)
        out = self.out / "results.parquet"
        tmp = self.out / ".results.parquet.tmp"
        try:
            pq.write_table(table, tmp, compression="zstd")
            publish(lambda: os.replace(tmp, out))
        finally:
            tmp.unlink(missing_ok=True)   # gone after the rename
        return out


def warm_up(rows: int, floats: int) -> None:
    """Build and write (to memory) a table like :meth:`Store.assemble`'s: ``rows`` rows, a
    run, status and error column and ``floats`` float64 columns with nulls, zstd Parquet. The
    first such table of a process costs some 40-90 ms more than the next (measured in the
    engine's client at the end of 9000-run sweeps: 59-137 ms cold, 36-43 ms after this), time in
    which the sweep's workers are idle; the engine runs this in a thread while it waits for
    them at the start. Only a cost moved: no state is kept, errors are ignored."""
    try:
        ids = list(range(rows))
        nulls = [None if k % 7 == 0 else float(k) for k in ids]
        cols = {"run": pa.array(ids, pa.int64()), "status": pa.array(["ok"] * rows, pa.string()),
                "error": pa.array([None] * rows, pa.string())}
        cols.update({f"m{j}": pa.array(nulls, pa.float64()) for j in range(floats)})
        pq.write_table(pa.table(cols), io.BytesIO(), compression="zstd")
    except Exception:  # noqa: BLE001 (an optimisation only)
        pass


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)   # gone after the rename
