"""Sweep throughput (docs/sweeps.md): the shipped example sweep (studies/sweeps/example.toml,
120 runs of 2 s at 1 ms) run four ways on this machine, one after the other:

* bare: each run's ``fmu-master simulate`` command in a plain loop (no Python parsing, no
  metrics): what the Rust master alone costs per run;
* serial: ``scripts/sweep.py --serial`` (the engine without Dask: master + CSV + metrics);
* Dask LocalCluster with 1 worker and with 2 workers (one process each, one thread), and 2
  workers with 8 runs per task (``--chunk 8``).

Reported: runs per second, worker-seconds per run, the engine's overhead per run (worker
time beyond the runs themselves: scheduling, transfer, idle), CPU per run of the master, peak
memory of a master process and of a Dask worker, the Parquet bytes per run (results, and the
optional time series). Writes out/bench/sweep.json. Nothing is asserted.
"""
from __future__ import annotations

import copy
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common as C

from sweeps import engine, runner  # scripts/ is on sys.path (common)
from sweeps.spec import load, validate

SPEC = C.REPO / "studies" / "sweeps" / "example.toml"


def bare(spec, master: Path, tmp: Path) -> dict:
    job = runner.Job.from_spec(spec, str(master))
    runs = list(spec.runs())
    cpu = 0.0
    t0 = time.perf_counter()
    for i, p in runs:
        proc = subprocess.Popen(runner.command(job, p, tmp / "bare.csv"), stdin=subprocess.DEVNULL)
        _, status, ru = os.wait4(proc.pid, 0)   # this child's own CPU time and peak memory
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise RuntimeError(f"run {i}: fmu-master exited with {proc.returncode}")
        cpu += ru.ru_utime + ru.ru_stime
    wall = time.perf_counter() - t0
    # ru_maxrss of a child forked from this (large) Python process counts its pages before the
    # exec too: the master's own peak comes from GNU time, when installed, on one run
    rss = None
    if shutil.which("time") or Path("/usr/bin/time").is_file():
        r = subprocess.run(["/usr/bin/time", "-f", "%M", *runner.command(job, runs[0][1], tmp / "bare.csv")],
                           capture_output=True, text=True, stdin=subprocess.DEVNULL)
        rss = int(r.stderr.strip().splitlines()[-1]) if r.returncode == 0 else None
    return {"mode": "bare fmu-master loop", "runs": len(runs), "wall_s": wall, "runs_per_s": len(runs) / wall,
            "cpu_s_per_run": cpu / len(runs), "peak_rss_kib": rss, "csv_bytes_per_run": (tmp / "bare.csv").stat().st_size}


def main() -> int:
    master = C.MASTER
    if not master.is_file():
        subprocess.run(["cargo", "build", "--release", "-p", "fmu-master", "--bin", "fmu-master"], check=True, cwd=C.REPO)
    spec = load(SPEC)
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    rows = []
    try:
        C.progress(f"sweep: {spec.n_runs} runs of {spec.stop} s at {spec.step * 1e3:g} ms, bare fmu-master loop")
        rows.append(bare(spec, master, tmp))
        quiet = dict(progress=False, log=lambda m: None)
        C.progress("sweep: serial engine")
        s = engine.run(spec, tmp / "serial", master=master, serial=True, **quiet)
        rows.append({**s, "mode": "serial"})
        from distributed import Client, LocalCluster
        import psutil
        for n, chunk in ((1, 1), (2, 1), (2, 8)):
            C.progress(f"sweep: Dask LocalCluster, {n} worker(s), {chunk} run(s) per task")
            with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                              silence_logs=logging.ERROR) as cl, Client(cl) as client:
                s = engine.run(spec, tmp / f"w{n}c{chunk}", master=master, client=client, chunk=chunk, **quiet)
                rss = client.run(lambda: psutil.Process().memory_info().rss)
            rows.append({**s, "mode": f"LocalCluster, {n} worker{'s' if n > 1 else ''}" + (f", --chunk {chunk}" if chunk > 1 else ""),
                         "worker_rss_mib": max(rss.values()) / 2**20})
        same = all((tmp / d / "results.parquet").read_bytes() == (tmp / "serial" / "results.parquet").read_bytes()
                   for d in ("w1c1", "w2c1", "w2c8"))
        size = (tmp / "serial" / "results.parquet").stat().st_size
        # the optional time series: 10 runs with output.timeseries = true, every output recorded
        raw = copy.deepcopy(spec.raw)
        raw["grid"] = {"damper.u": [0.0, 2.0]}
        raw["random"]["samples"] = 5
        raw["output"] = {"timeseries": True}
        ts = validate(raw, SPEC)
        engine.run(ts, tmp / "ts", master=master, serial=True, **quiet)
        files = list((tmp / "ts" / "timeseries").glob("*.parquet"))
        ts_bytes = sum(f.stat().st_size for f in files) / len(files)
        out = {"spec": str(SPEC.relative_to(C.REPO)), "runs": spec.n_runs, "stop": spec.stop, "step": spec.step,
               "steps_per_run": round((spec.stop - spec.start) / spec.step), "columns_recorded": len(spec.record),
               "metrics": len(spec.metrics), "rows": rows, "parquet_bytes_per_run": size / spec.n_runs,
               "timeseries_bytes_per_run": ts_bytes, "timeseries_columns": len(ts.record) + 1,
               "dask_equals_serial_bytes": same, "cpus": os.cpu_count(), "load_average": os.getloadavg()[0]}
        p = C.save_json("sweep.json", out)
        for r in rows:
            C.progress(f"  {r['mode']}: {r['runs_per_s']:.1f} runs/s"
                       + (f", engine overhead {r['engine_overhead_s_per_run'] * 1e3:.1f} ms/run" if r.get("engine_overhead_s_per_run") is not None else ""))
        C.progress(f"wrote {p.relative_to(C.REPO)}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
