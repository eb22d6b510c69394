"""Sweep throughput against the physics (docs/sweeps.md, docs/performance.md; issue 22).

The shipped example sweep (studies/sweeps/example.toml: the quarter car with the MR damper on
the bump, 6 metrics of 4 recorded columns) scaled up, on Dask LocalClusters of 1 and 2 workers
(one process, one thread each, a fresh cluster per measurement), with both paths of the engine:

* **per process** (``--per-process``, the path before issue 22): one ``fmu-master simulate`` per
  run writing CSV to a pipe, parsed in Python; 8 runs per task (the CLI's default);
* **batch** (the default): one long-lived ``fmu-master batch`` per worker, the metrics computed
  by the master (no columns sent back); ``CHUNK`` runs per task.

For runs of 2 s (``samples = 600``: 9000 runs; 900 runs too, for the memory) and of 60 s
(``samples = 20``: 300 runs). The **physics limit** is steps per run x CPU time of one coupled
step (``fmu-master simulate --record none --summary``: the stepping loop's thread CPU time over
a 60 s run, the best of 3), divided by the workers. It is measured again right before and right
after every row, and the row is rated against the mean of the two: on a shared host the speed
of the same code drifts by tens of percent within minutes (and at times flips by 2x within
seconds), so a limit taken once at the start rates later rows against a different machine (the
recorded references are measured before each row too: ``simulate`` recording, best of 3, and
the warm batch master recording, best of 3). The batch path on 2 workers, the row of the
targets, is measured ``REPEATS`` times; the median and the range of its wall / limit are
printed and saved (``repeats``), and the same for the repeats whose physics before and after
agree to ``STEADY`` (``steady_repeats``): the ones whose machine did not change under them.

That is not enough on a host whose speed flips within seconds: a 3 s sweep may run in another
speed than the 50 ms probes around it. So each batch row is also rated against **the physics
measured in the sweep itself**: every batch answer carries the CPU time of that run's stepping
loop (recording the sweep's columns), the workers sum them (``runner.STEPPING``), and the
unrecorded limit follows through the recorded / unrecorded ratio of the warm batch master
measured before the rows (``wall_over_in_sweep_limit``, with the median of those ratios over the
whole run: ``recording_factor``; ``wall_over_in_sweep_recorded`` without it): the same machine
as the sweep's, whatever it did meanwhile.

Each worker imports the engine before the measurement starts (``_warm_up``, its CPU reported
apart); the batch master's start is measured, on the worker's first task.
The machine may be shared: besides wall-clock runs/s, every row has the CPU time per run of
the workers and their ``fmu-master`` processes (psutil, children included), which a loaded
machine does not inflate the way it inflates wall time, and the 1-minute load average before
and after. ``cpu_over_physics`` = CPU per run / physics per run: the cost of a run in units of
its physics (1 = no overhead at all); ``cpu_over_recorded_physics`` the same in units of the
stepping loop *with* the sweep's recorded columns (``simulate --summary`` with them, best of
3): what is left once the recording a run needs is counted as physics; and
``cpu_over_warm_recorded_physics`` in units of the same recorded stepping in a warm
``fmu-master batch`` (``batch_step_cpu_s``: unrecorded and recorded runs alternating in one
batch master, the recorded-over-unrecorded ratio of the same run is the least a sweep that
records every step can cost). Peak memory: the largest worker's peak RSS and the largest
``fmu-master batch``'s. Writes out/bench/sweep.json; nothing is asserted.
"""
from __future__ import annotations

import copy
import json
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common as C

from mrfmu.sweeps import engine, runner
from mrfmu.sweeps.spec import load, validate

SPEC = C.REPO / "studies" / "sweeps" / "example.toml"
CHUNK = 250
REPEATS = 7
#: a row whose physics measured before and after it differ by at most this is "steady"
STEADY = 0.10


def scaled(spec, samples: int, stop: float):
    raw = copy.deepcopy(spec.raw)
    raw["random"]["samples"] = samples
    raw["simulation"]["stop"] = stop
    return validate(raw, SPEC)


def _unrecorded(cmd: list[str]) -> list[str]:
    """A run's command line recording nothing: ``--record none``, without the ``--metric``s
    (which read recorded columns)."""
    out, skip = [], False
    for a in cmd:
        if skip:
            skip = False
        elif a == "--metric":
            skip = True
        else:
            out.append(a)
    return out + ["--record", "none"]


def step_cpu_s(spec, master: Path, tmp: Path, record: bool = False) -> float:
    """CPU seconds of one coupled step of the example's system (car + damper, zero-order hold),
    from the master's own summary of a 60 s run without recording (``record``: with the
    sweep's recorded columns and its metrics, for the breakdown); the best of 3."""
    s = scaled(spec, 1, 60.0)
    job = runner.Job.from_spec(s, str(master))
    best = float("inf")
    for _ in range(3):
        cmd = runner.command(job, dict(s.runs())[0], Path("/dev/null"))
        cmd = (cmd if record else _unrecorded(cmd)) + ["--summary", str(tmp / "s.json")]
        subprocess.run(cmd, check=True, stdin=subprocess.DEVNULL, capture_output=True)
        j = json.loads((tmp / "s.json").read_text())
        best = min(best, j["cpu_s"] / j["steps"])
    return best


def batch_step_cpu_s(spec, master: Path, tmp: Path, runs: int = 5) -> tuple[float, float]:
    """CPU seconds of one coupled step in a warm ``fmu-master batch`` (the sweep's own master,
    its buffers and the FMUs' pages already in use): ``(nothing recorded, the sweep's columns
    recorded)``, the best of ``runs`` 60 s runs each after one discarded run, the two kinds
    alternating in the same process (the stepping loop's thread CPU time from ``--summary``).
    Their difference is what recording every step costs in the batch path itself."""
    s = scaled(spec, 1, 60.0)
    job = runner.Job.from_spec(s, str(master))
    params = dict(s.runs())[0]
    reqs, kinds = b"", []
    for k in range(2 * (runs + 1)):
        rec = k % 2 == 1
        args = runner.command(job, params, Path("-"))[1:]
        args = (args if rec else _unrecorded(args)) + ["--summary", str(tmp / f"b{k}.json")]
        body = "\0".join(args).encode()
        reqs += struct.pack("<I", len(body)) + body
        kinds.append(rec)
    subprocess.run([str(master), "batch"], input=reqs, check=True, capture_output=True)
    best = {False: float("inf"), True: float("inf")}
    for k, rec in enumerate(kinds):
        if k >= 2:   # the first run of each kind touches fresh memory
            j = json.loads((tmp / f"b{k}.json").read_text())
            best[rec] = min(best[rec], j["cpu_s"] / j["steps"])
    return best[False], best[True]


def _worker_usage():
    """(CPU seconds of this worker and all its children, live or waited; peak RSS of the worker
    and of its largest live child, KiB)."""
    import resource
    import psutil
    p = psutil.Process()
    t = p.cpu_times()
    cpu = t.user + t.system + t.children_user + t.children_system
    child_peak = 0
    for c in p.children(recursive=True):
        try:
            ct = c.cpu_times()
            cpu += ct.user + ct.system
            for line in Path(f"/proc/{c.pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    child_peak = max(child_peak, int(line.split()[1]))
        except (psutil.Error, OSError):
            pass
    return cpu, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, child_peak


def _warm_up():
    """What a worker does once in its life before its first task: import the sweep engine
    (numpy, scipy through the ride metrics, ...); hundreds of ms of CPU, which the measured
    runs should not carry (before 2026-12-24 they did: ~3 ms per 60 s run with 150 runs per
    worker). Reported apart as ``worker_warmup_cpu_s``."""
    import mrfmu.sweeps.engine  # noqa: F401
    import mrfmu.sweeps.metrics  # noqa: F401


def _stepping(reset: bool = False) -> dict:
    """This worker's batch masters' stepping loops so far (``runner.STEPPING``: runs, CPU s);
    ``reset``: start counting afresh."""
    s = dict(runner.STEPPING)
    if reset:
        runner.STEPPING.update(runs=0, cpu_s=0.0)
    return s


def measure(spec, master: Path, out: Path, workers: int, per_process: bool, chunk: int, physics_s: float,
            recorded_s: float, warm_recorded_s: float, recording_factor: float) -> dict:
    load0 = os.getloadavg()[0]
    with engine.dask_client(workers, None) as client:   # the engine's own LocalCluster
        start = client.run(_worker_usage)
        client.run(_warm_up)
        client.run(_stepping, True)
        before = client.run(_worker_usage)
        warm = sum(before[w][0] - start[w][0] for w in before)
        client_cpu = time.process_time()
        s = engine.run(spec, out, master=master, client=client, chunk=chunk, per_process=per_process,
                       progress=False, log=lambda m: None)
        client_cpu = time.process_time() - client_cpu
        after = client.run(_worker_usage)
        stepping = list(client.run(_stepping).values())
    cpu = sum(after[w][0] - before[w][0] for w in after)
    n = s["executed"]
    cpu_run = cpu / n
    limit = workers / physics_s
    row = {"path": "per-process" if per_process else "batch", "workers": workers, "runs": n, "stop": spec.stop,
           "chunk": chunk, "wall_s": s["wall_s"], "runs_per_s": s["runs_per_s"], "limit_runs_per_s": limit,
           "wall_over_limit": limit / s["runs_per_s"],
           "cpu_s_per_run": cpu_run, "physics_s_per_run": physics_s, "cpu_over_physics": cpu_run / physics_s,
           "recorded_physics_s_per_run": recorded_s, "cpu_over_recorded_physics": cpu_run / recorded_s,
           "warm_recorded_physics_s_per_run": warm_recorded_s, "cpu_over_warm_recorded_physics": cpu_run / warm_recorded_s,
           "client_cpu_s_per_run": client_cpu / n, "worker_warmup_cpu_s": warm,
           "worker_peak_rss_mib": max(a[1] for a in after.values()) / 1024,
           "master_peak_rss_mib": (max(a[2] for a in after.values()) / 1024) or None,
           "failed": s["failed"], "retried_per_process": s["retried_per_process"],
           "load_before": load0, "load_after": os.getloadavg()[0]}
    # the physics as the machine ran it during this sweep: the CPU time of the masters' own
    # stepping loops (recording the sweep's columns), and the unrecorded limit from it through
    # the warm batch master's recorded / unrecorded ratio measured just before
    steps = round((spec.stop - spec.start) / spec.step)
    looped = sum(x["runs"] for x in stepping)
    if looped:
        in_step = sum(x["cpu_s"] for x in stepping) / (looped * steps)
        over_rec = s["wall_s"] / (n * steps * in_step / workers)
        row.update(in_sweep_recorded_step_cpu_s=in_step, recording_factor=recording_factor,
                   wall_over_in_sweep_recorded=over_rec)
    C.progress(f"  {row['path']:11s} {workers} worker(s), {n} runs of {spec.stop:g} s: {row['runs_per_s']:8.1f} runs/s "
               f"(limit {limit:8.1f}, x{row['wall_over_limit']:.2f}); CPU {cpu_run * 1e3:.3f} ms/run = "
               f"x{row['cpu_over_physics']:.2f} the physics, x{row['cpu_over_recorded_physics']:.2f} recorded, "
               f"x{row['cpu_over_warm_recorded_physics']:.2f} recorded in a warm batch master; worker peak {row['worker_peak_rss_mib']:.0f} MiB; "
               f"load {load0:.1f}->{row['load_after']:.1f}")
    if looped:
        C.progress(f"    in the sweep: {in_step * 1e9:.1f} ns per recorded step (the masters' loops): wall x{over_rec:.2f} "
                   f"that (recording x{recording_factor:.3f} in the warm batch master just before)")
    return row


def main() -> int:
    master = C.MASTER
    if not master.is_file():
        subprocess.run(["cargo", "build", "--release", "-p", "fmu-master", "--bin", "fmu-master"], check=True, cwd=C.REPO)
    base = load(SPEC)
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    rows = []
    try:
        step = step_cpu_s(base, master, tmp)
        recorded = step_cpu_s(base, master, tmp, record=True)
        warm, warm_recorded = batch_step_cpu_s(base, master, tmp)
        C.progress(f"sweep: one coupled step of the example's system: {step * 1e9:.1f} ns CPU "
                   f"({recorded * 1e9:.1f} ns recording the sweep's {len(base.record)} columns); in a warm "
                   f"fmu-master batch {warm * 1e9:.1f} ns, {warm_recorded * 1e9:.1f} ns recording them "
                   f"(x{warm_recorded / warm:.2f})")
        same = {}
        # (per process?, workers, chunk, repetitions): the batch path on 2 workers, the targets'
        # row, is measured REPEATS times, each against the physics measured right before it
        for stop, samples, plan in (
                (2.0, 600, [(True, 1, 8, 1), (True, 2, 8, 1), (False, 1, CHUNK, 1), (False, 2, CHUNK, REPEATS)]),
                (2.0, 60, [(False, 2, CHUNK, 1)]),
                (60.0, 20, [(True, 1, 8, 1), (True, 2, 8, 1), (False, 1, 10, 1), (False, 2, 10, REPEATS)])):
            spec = scaled(base, samples, stop)
            steps = round((spec.stop - spec.start) / spec.step)
            C.progress(f"sweep: {spec.n_runs} runs of {stop:g} s (physics {steps * step * 1e3:.3f} ms CPU per run at the "
                       f"start, {steps * recorded * 1e3:.3f} ms with the sweep's recording)")
            outs = []
            for pp, w, chunk, reps in plan:
                for k in range(reps):
                    o = tmp / f"{stop:g}-{samples}-{'pp' if pp else 'b'}-{w}-{k}"
                    # the machine's speed drifts (on a shared host, by tens of percent within
                    # minutes): each row's limit is the physics measured just before it
                    now, now_rec = step_cpu_s(base, master, tmp), step_cpu_s(base, master, tmp, record=True)
                    now_warm_none, now_warm = batch_step_cpu_s(base, master, tmp, runs=3)
                    row = measure(spec, master, o, w, pp, chunk, steps * now, steps * now_rec, steps * now_warm,
                                  now_warm / now_warm_none)
                    # ... and just after it: a row whose two measurements differ ran on a host
                    # whose speed changed meanwhile; the ratios are taken on their mean
                    after = step_cpu_s(base, master, tmp)
                    mean = (now + after) / 2
                    row = {**row, "step_cpu_s": now, "step_cpu_s_after": after, "physics_drift": abs(after - now) / mean,
                           "wall_over_limit_before": row["wall_over_limit"],
                           "wall_over_limit": row["wall_over_limit"] * now / mean,
                           "cpu_over_physics": row["cpu_over_physics"] * now / mean,
                           "limit_runs_per_s": w / (steps * mean), "physics_s_per_run": steps * mean}
                    C.progress(f"    physics {now * 1e9:.1f} ns per step before, {after * 1e9:.1f} after (drift "
                               f"{row['physics_drift'] * 100:.0f} %): wall / limit x{row['wall_over_limit']:.2f} on their mean")
                    rows.append({**row, "recorded_step_cpu_s": now_rec,
                                 "batch_recorded_step_cpu_s": now_warm, "repeat": k, "repeats": reps})
                    outs.append(o)
            ref = (outs[0] / "results.parquet").read_bytes()
            same[f"{spec.n_runs} x {stop:g} s"] = all((o / "results.parquet").read_bytes() == ref for o in outs)
        size = (tmp / "2-600-b-2-0" / "results.parquet").stat().st_size / 9000
        # the optional time series: 10 runs with output.timeseries = true, every output recorded
        raw = copy.deepcopy(base.raw)
        raw["grid"] = {"damper.u": [0.0, 2.0]}
        raw["random"]["samples"] = 5
        raw["output"] = {"timeseries": True}
        ts = validate(raw, SPEC)
        engine.run(ts, tmp / "ts", master=master, serial=True, progress=False, log=lambda m: None)
        files = list((tmp / "ts" / "timeseries").glob("*.parquet"))
        ts_bytes = sum(f.stat().st_size for f in files) / len(files)
        # the recording factor is a property of the code, measured before every row on a host
        # whose speed moves: the median of all its measurements rates every row alike
        factor = statistics.median([warm_recorded / warm] + [x["recording_factor"] for x in rows if "recording_factor" in x])
        for x in rows:
            if "wall_over_in_sweep_recorded" in x:
                x["wall_over_in_sweep_limit"] = x["wall_over_in_sweep_recorded"] * factor
        C.progress(f"sweep: recording factor (recorded / unrecorded step in a warm batch master), the median of "
                   f"{sum('recording_factor' in x for x in rows) + 1} measurements: x{factor:.3f}")
        spread, steady, in_sweep = {}, {}, {}
        for x in rows:
            if x["repeats"] > 1:
                key = f"{x['runs']} x {x['stop']:g} s, {x['path']}, {x['workers']} workers"
                spread.setdefault(key, []).append(x["wall_over_limit"])
                if x["physics_drift"] <= STEADY:
                    steady.setdefault(key, []).append(x["wall_over_limit"])
                if "wall_over_in_sweep_limit" in x:
                    in_sweep.setdefault(key, []).append(x["wall_over_in_sweep_limit"])
        for k, v in spread.items():
            st = steady.get(k, [])
            C.progress(f"sweep: {k}: wall / limit over {len(v)} repeats: median x{statistics.median(v):.2f}, "
                       f"x{min(v):.2f} to x{max(v):.2f}; the {len(st)} with the physics steady to {STEADY * 100:.0f} % "
                       + (f"around them: median x{statistics.median(st):.2f}, x{min(st):.2f} to x{max(st):.2f}" if st else "around them: none"))
            if k in in_sweep:
                v = in_sweep[k]
                C.progress(f"sweep: {k}: wall / the limit measured in the sweep (its masters' loops, over the recording "
                           f"factor): median x{statistics.median(v):.2f}, x{min(v):.2f} to x{max(v):.2f}")
        out = {"spec": str(SPEC.relative_to(C.REPO)), "step_cpu_s": step, "repeats": spread, "steady_repeats": steady, "in_sweep_repeats": in_sweep,
               "recording_factor": factor,
               "steady_drift": STEADY, "recorded_step_cpu_s": recorded,
               "batch_step_cpu_s": warm, "batch_recorded_step_cpu_s": warm_recorded, "columns_recorded": len(base.record),
               "metrics": len(base.metrics), "rows": rows, "parquet_bytes_per_run": size,
               "timeseries_bytes_per_run": ts_bytes, "timeseries_columns": len(ts.record) + 1,
               "all_paths_same_results_bytes": same, "cpus": os.cpu_count()}
        p = C.save_json("sweep.json", out)
        C.progress(f"sweep: results.parquet identical on every path and worker count: {same}")
        C.progress(f"wrote {p.relative_to(C.REPO)}")
    finally:
        runner.close_masters()
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
