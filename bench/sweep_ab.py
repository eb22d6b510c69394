"""The sweep engine of another checkout against this one, side by side (docs/sweeps.md).

    .venv/bin/python bench/sweep_ab.py OLD_TREE [--old-master OLD_TREE/target/release/fmu-master]
                                       [--rounds 8] [--samples 600] [--stop 2] [--workers 2] [--serial]

``OLD_TREE`` is a checkout of another commit (``git worktree add /tmp/old REV``); only its
``python/`` is used, with ``--old-master`` where the batch protocol changed in between (default:
this tree's ``fmu-master``). Both engines run this tree's FMUs on this tree's example
spec (studies/sweeps/example.toml scaled as in bench/sweep.py: ``samples = 600``, 9000 runs of
2 s), each sweep in its own process on a fresh LocalCluster, the two trees alternating (ABBA
order) for ``--rounds`` rounds. Each sweep is rated against the physics limit measured right
before it (bench/sweep.py's ``step_cpu_s``), because the speed of a shared host drifts within
minutes (and right after it: the ratio is on the mean of the two, and their difference is
saved as ``physics_drift``); the paired ratio new / old of each round is the figure to read.

``--serial``: no Dask; each round runs the sweep's runs in one process through one batch master
(``runner.execute_chunk``, as a worker's task does) and reports the CPU per run of the Python
side (this process: requests, answers, rows) and of its ``fmu-master batch`` (psutil) apart,
the paired ratios of each (out/bench/sweep_ab_serial.json). Writes
out/bench/sweep_ab.json; nothing is asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import common as C

ONE = r"""
import copy, json, os, sys, tempfile
from pathlib import Path
from mrfmu.sweeps import engine
from mrfmu.sweeps.spec import load, validate

def warm_up():   # as bench/sweep.py's: the worker imports the engine before it is measured
    import mrfmu.sweeps.engine, mrfmu.sweeps.metrics  # noqa: F401

def main():
    path = Path({spec!r})
    raw = copy.deepcopy(load(path).raw)
    raw["random"]["samples"], raw["simulation"]["stop"] = {samples}, {stop}
    spec = validate(raw, path)
    with engine.dask_client({workers}, None) as client:
        client.run(warm_up)
        s = engine.run(spec, Path(tempfile.mkdtemp()) / "o", master=os.environ["FMU_MASTER"], client=client,
                       chunk={chunk}, progress=False, log=lambda m: None)
    print(json.dumps({{"engine": engine.__file__, "runs": s["executed"], "wall_s": s["wall_s"]}}))

if __name__ == "__main__":
    main()
"""

SERIAL = r"""
import copy, json, os, time
from pathlib import Path
import psutil
from mrfmu.sweeps import runner
from mrfmu.sweeps.spec import load, validate

def main():
    path = Path({spec!r})
    raw = copy.deepcopy(load(path).raw)
    raw["random"]["samples"], raw["simulation"]["stop"] = {samples}, {stop}
    spec = validate(raw, path)
    job = runner.Job.from_spec(spec, os.environ["FMU_MASTER"])
    runs = list(spec.runs())
    runner.execute_chunk(job, runs[:20])   # the master started, the system loaded
    master = psutil.Process(next(iter(runner._MASTERS.values())).proc.pid)
    py, m = time.process_time(), sum(master.cpu_times()[:2])
    rows = runner.execute_chunk(job, runs)
    py, m = time.process_time() - py, sum(master.cpu_times()[:2]) - m
    assert all(r["status"] == "ok" for r in rows)
    print(json.dumps({{"engine": runner.__file__, "runs": len(runs), "python_s_per_run": py / len(runs),
                      "master_s_per_run": m / len(runs)}}))

if __name__ == "__main__":
    main()
"""


def run_tree(name: str, script: Path, old: Path, old_master: Path) -> dict:
    """Run ``script`` with the ``name`` tree's engine ("old": ``old`` first on the path and
    ``old_master``; "new": this tree's) and return its JSON line, checked to come from that
    engine."""
    env = {**os.environ, "FMU_MASTER": str(C.MASTER)}
    if name == "old":
        env["PYTHONPATH"], env["FMU_MASTER"] = str(old), str(old_master)
    p = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, cwd=C.REPO)
    if p.returncode:
        sys.exit(p.stderr[-3000:])
    s = json.loads(p.stdout.strip().splitlines()[-1])
    expected = str(old) if name == "old" else str(C.REPO / "python")
    if not s["engine"].startswith(expected):
        sys.exit(f"the {name} run imported {s['engine']}, not the engine under {expected}")
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("--old-master", type=Path, help="the old tree's fmu-master (default: this tree's)")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--samples", type=int, default=600)
    ap.add_argument("--stop", type=float, default=2.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--serial", action="store_true", help="no Dask: the CPU per run of the Python side and of the master")
    a = ap.parse_args()
    import sweep as B
    from mrfmu.sweeps.spec import load
    old = (a.old / "python").resolve()
    if not (old / "mrfmu" / "sweeps" / "engine.py").is_file():
        sys.exit(f"{old} holds no mrfmu/sweeps/engine.py: give the root of a checkout")
    chunk = B.CHUNK if a.stop < 10 else 10
    steps = round(a.stop / 1e-3)
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-ab-"))
    script = tmp / "one.py"
    script.write_text(ONE.format(spec=str(B.SPEC), samples=a.samples, stop=a.stop, workers=a.workers, chunk=chunk))
    old_master = (a.old_master or C.MASTER).resolve()
    if a.serial:
        return serial(a, old, old_master, tmp)
    res: dict[str, list[float]] = {"old": [], "new": []}
    drift: dict[str, list[float]] = {"old": [], "new": []}
    for r in range(a.rounds):
        for name in ("old", "new") if r % 2 == 0 else ("new", "old"):
            step = B.step_cpu_s(load(B.SPEC), C.MASTER, tmp)
            s = run_tree(name, script, old, old_master)
            after = B.step_cpu_s(load(B.SPEC), C.MASTER, tmp)
            mean = (step + after) / 2
            ratio = s["wall_s"] / (s["runs"] * steps * mean / a.workers)
            res[name].append(ratio)
            drift[name].append(abs(after - step) / mean)
            C.progress(f"sweep A/B round {r + 1}: {name}: {s['runs'] / s['wall_s']:.0f} runs/s, physics "
                       f"{step * 1e9:.1f} ns per step just before, {after * 1e9:.1f} just after, wall / limit on "
                       f"their mean x{ratio:.2f}")
    paired = [n / o for n, o in zip(res["new"], res["old"])]
    out = {"old": str(a.old), "old_master": str(old_master), "samples": a.samples, "stop": a.stop, "workers": a.workers, "chunk": chunk,
           "wall_over_limit": res, "physics_drift": drift, "paired_new_over_old": paired,
           "median": {k: statistics.median(v) for k, v in res.items()}, "paired_median": statistics.median(paired)}
    C.progress(f"sweep A/B: wall / limit, median old x{out['median']['old']:.3f} ({min(res['old']):.2f}-"
               f"{max(res['old']):.2f}), new x{out['median']['new']:.3f} ({min(res['new']):.2f}-{max(res['new']):.2f}); "
               f"paired new / old median {out['paired_median']:.3f}")
    C.progress(f"wrote {C.save_json('sweep_ab.json', out).relative_to(C.REPO)}")
    return 0


def serial(a, old: Path, old_master: Path, tmp: Path) -> int:
    import sweep as B
    script = tmp / "serial.py"
    script.write_text(SERIAL.format(spec=str(B.SPEC), samples=a.samples, stop=a.stop))
    res: dict[str, list[dict]] = {"old": [], "new": []}
    for r in range(a.rounds):
        for name in ("old", "new") if r % 2 == 0 else ("new", "old"):
            s = run_tree(name, script, old, old_master)
            res[name].append(s)
            C.progress(f"sweep A/B serial round {r + 1}: {name}: {s['runs']} runs, CPU per run: Python "
                       f"{s['python_s_per_run'] * 1e6:.1f} us, master {s['master_s_per_run'] * 1e6:.1f} us")
    out = {"old": str(a.old), "old_master": str(old_master), "samples": a.samples, "stop": a.stop, "rounds": res}
    for k in ("python_s_per_run", "master_s_per_run"):
        o, n = [x[k] for x in res["old"]], [x[k] for x in res["new"]]
        out[k] = {"old_median": statistics.median(o), "new_median": statistics.median(n),
                  "paired_new_over_old": [b / a_ for a_, b in zip(o, n)],
                  "paired_median": statistics.median([b / a_ for a_, b in zip(o, n)])}
        C.progress(f"sweep A/B serial: {k}: median old {out[k]['old_median'] * 1e6:.1f} us, new "
                   f"{out[k]['new_median'] * 1e6:.1f} us; paired new / old median {out[k]['paired_median']:.3f}")
    C.progress(f"wrote {C.save_json('sweep_ab_serial.json', out).relative_to(C.REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
