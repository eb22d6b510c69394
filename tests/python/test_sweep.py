"""Parameter sweeps on Dask (python/mrfmu/sweeps/__main__.py, python/mrfmu/sweeps/, docs/sweeps.md).

* the spec is validated before anything runs, each message naming the bad field;
* a failed run (a parameter the FMU rejects, a non-finite state) is recorded with its error and
  the sweep goes on;
* a 200-run sweep on a LocalCluster of 2 workers gives the serial run's results.parquet, bit
  for bit (same file bytes);
* an interrupted sweep (SIGINT of the CLI) resumes without redoing a finished run;
* a SIGINT at any moment (while a part file is saved, during the last runs, while the Parquet
  is assembled, after it is in place) gives a finished sweep or exit 130 with every finished
  run saved, never a half-written file;
* a worker killed (SIGKILL) mid-sweep loses and duplicates nothing.

Nothing races the machine: the interrupts and the kill happen at exact points of the sweep
(the engine's test hook, python/mrfmu/sweeps/__main__.py's ``SWEEP_TEST_SIGINT``), after exactly K saved
runs with the rest still outstanding, however fast the runs are. Nothing is timed.
Short runs (0.5 s at 1 ms) keep this file at about 30 s on 2 cores.
"""
from __future__ import annotations

import copy
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import ROOT

from mrfmu.sweeps import engine, runner
from mrfmu.sweeps.spec import SpecError, load, validate

SSP = ROOT / "dist" / "quarter_car_mr_damper.ssp"
SWEEP = ("-m", "mrfmu.sweeps")  # the sweep command line (python -m mrfmu.sweeps)

# 10 x 20 = 200 runs: a grid over the coil voltage, a seeded random sample of damper parameters
BASE = {
    "name": "t200",
    "seed": 7,
    "system": {"ssp": str(SSP)},
    "simulation": {"stop": 0.5, "step": 1e-3},
    "parameters": {"car.road": 1, "car.bump_start": 0.05},
    "grid": {"damper.u": [0.2 * k for k in range(10)]},
    "random": {"samples": 20, "damper.rho": {"uniform": [500.0, 2000.0]}, "car.m_b": {"normal": [342.0, 20.0]}},
    "metrics": {"z_b_peak": {"kind": "peak", "column": "car.z_b"}, "a_b_rms": {"kind": "rms", "column": "car.a_b"},
                "z_b_settling": {"kind": "settling_time", "column": "car.z_b"}},
}


def _write(tmp_path: Path, raw: dict, name="spec.toml") -> Path:
    """A spec file (TOML written by hand: the stdlib reads TOML but does not write it)."""
    def val(x):
        if isinstance(x, bool):
            return "true" if x else "false"
        if isinstance(x, str):
            return json.dumps(x)
        if isinstance(x, float):
            return repr(x)
        if isinstance(x, list):
            return "[" + ", ".join(val(v) for v in x) + "]"
        if isinstance(x, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {val(v)}" for k, v in x.items()) + " }"
        return str(x)
    lines = [f"{k} = {val(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for k, v in raw.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{json.dumps(kk)} = {val(vv)}" for kk, vv in v.items()]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.fixture(scope="module")
def master() -> Path:
    r = subprocess.run(["cargo", "build", "--release", "-p", "fmu-master", "--bin", "fmu-master"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    exe = runner.default_master(ROOT)
    assert exe.is_file()
    return exe


@pytest.fixture(scope="module")
def spec200(tmp_path_factory):
    if not SSP.is_file():
        pytest.fail(f"{SSP} is missing: ./scripts/build")
    return _write(tmp_path_factory.mktemp("spec"), BASE)


@pytest.fixture(scope="module")
def serial200(spec200, master, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    s = engine.run(load(spec200), out, master=master, serial=True, progress=False, log=lambda m: None)
    assert s["executed"] == 200 and s["failed"] == 0
    return out / "results.parquet"


def _same_results(a: Path, b: Path):
    ta, tb = pq.read_table(a), pq.read_table(b)
    assert ta.column_names == tb.column_names
    assert ta.num_rows == tb.num_rows == 200
    assert ta.column("run").to_pylist() == list(range(200))
    for c in ta.column_names:
        x, y = ta.column(c).to_numpy(zero_copy_only=False), tb.column(c).to_numpy(zero_copy_only=False)
        if x.dtype == np.float64:
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), c   # bit for bit
        else:
            assert list(x) == list(y), c
    assert a.read_bytes() == b.read_bytes()


# --- validation ----------------------------------------------------------------------------------

def _mutate(path, value):
    raw = copy.deepcopy(BASE)
    d = raw
    for k in path[:-1]:
        d = d[k]
    if value is KeyError:
        del d[path[-1]]
    else:
        d[path[-1]] = value
    return raw


BAD = [
    (("grid", "damper.uu"), [1.0], 'grid."damper.uu"', "no variable `uu`"),
    (("grid", "brake.u"), [1.0], 'grid."brake.u"', "no instance `brake`"),
    (("grid", "damper.F"), [1.0], 'grid."damper.F"', "not a parameter or input"),
    (("grid", "damper.u"), [], 'grid."damper.u"', "non-empty list"),
    (("grid", "damper.u"), [1.0, "x"], 'grid."damper.u"[1]', "finite number"),
    (("parameters", "car.road"), 1.5, 'parameters."car.road"', "Integer"),
    (("random", "damper.rho"), {"uniform": [2.0, 1.0]}, 'random."damper.rho".uniform', "a < b"),
    (("random", "damper.rho"), {"gauss": [2.0, 1.0]}, 'random."damper.rho"', "one of"),
    (("random", "samples"), 0, "random.samples", ">= 1"),
    (("seed",), KeyError, "seed", "missing"),
    (("simulation", "step"), -1e-3, "simulation.step", "> 0"),
    (("simulation", "stop"), KeyError, "simulation.stop", "missing"),
    (("simulation", "interpolation"), "cubic", "simulation.interpolation", "zoh or ramp"),
    (("metrics", "z_b_peak"), {"kind": "peek", "column": "car.z_b"}, "metrics.z_b_peak.kind", "unknown metric `peek`"),
    (("metrics", "z_b_peak"), {"kind": "peak", "column": "car.zz"}, "metrics.z_b_peak.column", "no variable `zz`"),
    (("metrics", "z_b_peak"), {"kind": "peak", "colum": "car.z_b"}, "metrics.z_b_peak.colum", "unknown field"),
    (("system", "ssp"), "dist/nothing.ssp", "system.ssp", "not found"),
    (("simulaton",), {}, "simulaton", "unknown field"),
]


@pytest.mark.parametrize("path,value,field,words", BAD, ids=[b[2] + ":" + b[3] for b in BAD])
def test_a_bad_spec_is_rejected_naming_the_field(tmp_path, path, value, field, words):
    with pytest.raises(SpecError) as e:
        validate(_mutate(path, value), tmp_path / "s.toml")
    msg = str(e.value)
    assert msg.startswith(field + ":"), msg
    assert words in msg, msg


def test_the_cli_validates_before_running_anything(tmp_path):
    p = _write(tmp_path, _mutate(("grid", "damper.uu"), [1.0]))
    r = subprocess.run([sys.executable, *SWEEP, str(p), "--out", str(tmp_path / "o"), "--serial"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert 'grid."damper.uu": instance `damper` has no variable `uu`' in r.stderr
    assert not (tmp_path / "o").exists()


def test_the_shipped_example_is_valid():
    s = load(ROOT / "studies" / "sweeps" / "example.toml")
    assert 50 <= s.n_runs <= 200


def test_runs_are_a_pure_function_of_seed_and_index(spec200):
    s = load(spec200)
    runs = dict(s.runs())
    assert len(runs) == 200 and len({json.dumps(p, sort_keys=True) for p in runs.values()}) == 200
    again = dict(load(spec200).runs())
    assert runs == again
    raw = copy.deepcopy(BASE)
    raw["seed"] = 8
    other = dict(validate(raw, spec200).runs())
    assert other[0]["damper.u"] == runs[0]["damper.u"] and other[0]["damper.rho"] != runs[0]["damper.rho"]


# --- failures --------------------------------------------------------------------------------------

def test_a_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path, master):
    raw = copy.deepcopy(BASE)
    del raw["random"]
    raw["grid"] = {"damper.rho": [1000.0, -1.0, 500.0], "car.k": [12500.0, 1e308]}
    s = engine.run(validate(raw, tmp_path / "s.toml"), tmp_path / "o", master=master, serial=True, progress=False,
                   log=lambda m: None)
    assert s["executed"] == 6 and s["failed"] == 4   # rho = -1 (2 runs), k = 1e308 (2 more)
    t = pq.read_table(tmp_path / "o" / "results.parquet").to_pylist()
    by = {(r["damper.rho"], r["car.k"]): r for r in t}
    assert by[(-1.0, 12500.0)]["status"] == "failed"
    assert "rho" in by[(-1.0, 12500.0)]["error"] and "-1" in by[(-1.0, 12500.0)]["error"]
    assert by[(1000.0, 1e308)]["status"] == "failed" and "non-finite state" in by[(1000.0, 1e308)]["error"]
    for key in [(1000.0, 12500.0), (500.0, 12500.0)]:
        r = by[key]
        assert r["status"] == "ok" and r["error"] is None and r["z_b_peak"] > 0.01
    assert by[(-1.0, 12500.0)]["z_b_peak"] is None


# --- Dask --------------------------------------------------------------------------------------------

def test_two_workers_give_the_serial_results_bit_for_bit(spec200, serial200, master, tmp_path):
    s = engine.run(load(spec200), tmp_path / "o", master=master, workers=2, progress=False, log=lambda m: None)
    assert s["executed"] == 200 and s["workers"] == 2 and s["lost_tasks"] == 0
    _same_results(serial200, tmp_path / "o" / "results.parquet")


def test_the_rows_kept_in_memory_assemble_what_the_part_files_hold(spec200, serial200, tmp_path):
    """A session assembles results.parquet from the rows it kept of the parts it wrote; a
    store that parses every part file back (a resumed session's) gives the same bytes."""
    from mrfmu.sweeps.store import Store
    out = tmp_path / "copy"
    shutil.copytree(serial200.parent, out)
    (out / "results.parquet").unlink()
    store = Store(out, load(spec200), resume=True)
    assert not store._written
    store.assemble(dict(load(spec200).runs()))
    _same_results(serial200, out / "results.parquet")


def test_a_dask_sweep_leaves_this_process_s_package_alone(spec200, master, tmp_path):
    """The package zip goes to the workers only: this process's mrfmu modules stay the installed
    ones, and a module not imported yet still imports after the cluster is gone."""
    import importlib
    mine = lambda: {n: getattr(m, "__file__", None) for n, m in list(sys.modules.items())
                    if n == "mrfmu" or n.startswith("mrfmu.")}
    before = mine()
    engine.run(load(spec200), tmp_path / "o", master=master, workers=2, progress=False, log=lambda m: None)
    after = mine()
    assert {n: after.get(n) for n in before} == before
    assert all(f is None or "mrfmu.zip" not in f for f in after.values()), after
    assert importlib.import_module("mrfmu.api").__file__.startswith(str(ROOT / "python" / "mrfmu"))


def _sweep_cli(spec, out, master, *extra, sigint=None):
    env = {k: v for k, v in os.environ.items() if k != "SWEEP_TEST_SIGINT"}
    if sigint:
        env["SWEEP_TEST_SIGINT"] = sigint
    cmd = [sys.executable, *SWEEP, str(spec), "--out", str(out), "--master", str(master), "--no-progress", *extra]
    # the sweep starts with SIGINT at its default action, whatever this process has: a child
    # inherits an ignored SIGINT (an in-process importer library of an earlier test may ignore
    # it), and Python then keeps it ignored, so the hook's SIGINT would do nothing
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=600,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _saved_parts(out: Path) -> dict[int, str]:
    """run id -> part file name of every saved run (a run saved twice fails here)."""
    ids: dict[int, str] = {}
    for q in (out / "parts").glob("*.json"):
        for r in json.loads(q.read_text()):
            assert r["run"] not in ids, f"run {r['run']} saved twice"
            ids[r["run"]] = q.name
    return ids


def _no_temporary_files(out: Path):
    left = [str(q.relative_to(out)) for q in out.rglob("*") if q.name.startswith(".") or q.suffix == ".tmp"]
    assert not left, f"temporary files left behind: {left}"


def test_an_interrupted_sweep_resumes_without_redoing_finished_runs(spec200, serial200, master, tmp_path):
    """SIGINT after exactly 32 saved runs (8 tasks of 4), 168 outstanding, on 2 Dask workers."""
    out = tmp_path / "o"
    args = ("--workers", "2", "--chunk", "4")
    r = _sweep_cli(spec200, out, master, *args, sigint="saved:32")
    assert r.returncode == 130, r.stderr[-2000:]
    assert "--resume" in r.stderr
    assert not (out / "results.parquet").exists()
    _no_temporary_files(out)
    first = json.loads((out / "sweep.json").read_text())
    assert first["interrupted"] and first["executed"] == 32
    saved = _saved_parts(out)
    assert len(saved) == 32
    before = {q.name: (q.stat().st_ino, q.stat().st_mtime_ns) for q in (out / "parts").glob("*.json")}
    # without --resume the output directory is refused
    r = _sweep_cli(spec200, out, master, *args)
    assert r.returncode == 2 and "--resume" in r.stderr
    r = _sweep_cli(spec200, out, master, *args, "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    second = json.loads((out / "sweep.json").read_text())
    assert second["finished_before"] == 32 and second["executed"] == 168 and not second["interrupted"]  # nothing redone
    after = {q.name: (q.stat().st_ino, q.stat().st_mtime_ns) for q in (out / "parts").glob("*.json")}
    assert all(after[k] == v for k, v in before.items())                              # parts untouched
    assert sorted(_saved_parts(out)) == list(range(200))
    _same_results(serial200, out / "results.parquet")


# (SWEEP_TEST_SIGINT point, sweep options, the outcome): 130 = interrupted, every finished run
# saved, no results.parquet; 0 = finished with its results (the SIGINT came after they were in place)
MOMENTS = [
    ("saved:8", ("--serial", "--chunk", "8"), 130),            # while the first part file is saved
    ("saved:192", ("--serial", "--chunk", "8"), 130),          # during the last runs: one task outstanding
    ("saved:200", ("--serial", "--chunk", "8"), 130),          # while the last part file is saved
    ("saved:200", ("--workers", "2", "--chunk", "8"), 130),    # the same on Dask
    ("assembling", ("--serial", "--chunk", "8"), 130),         # results.parquet written, not yet renamed
    ("assembling", ("--workers", "2", "--chunk", "8"), 130),
    ("assembled", ("--serial", "--chunk", "8"), 0),            # results.parquet in place
]


@pytest.mark.parametrize("moment,args,status", MOMENTS, ids=[f"{m[0]}-{m[1][0][2:]}" for m in MOMENTS])
def test_a_sigint_at_any_moment_leaves_a_finished_or_a_resumable_sweep(spec200, serial200, master, tmp_path,
                                                                        moment, args, status):
    out = tmp_path / "o"
    r = _sweep_cli(spec200, out, master, *args, sigint=moment)
    assert r.returncode == status, r.stderr[-2000:]
    _no_temporary_files(out)
    first = json.loads((out / "sweep.json").read_text())
    saved = _saved_parts(out)
    assert first["executed"] == len(saved)                   # the summary counts exactly what is on disk
    if moment.startswith("saved:"):
        assert len(saved) == int(moment.split(":")[1])
    if status == 0:
        assert not first["interrupted"] and first["results"] and len(saved) == 200
        _same_results(serial200, out / "results.parquet")
        return
    assert first["interrupted"] and "--resume" in r.stderr
    assert not (out / "results.parquet").exists()
    r = _sweep_cli(spec200, out, master, *args, "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    second = json.loads((out / "sweep.json").read_text())
    assert second["finished_before"] == len(saved) and second["executed"] == 200 - len(saved)
    assert all(_saved_parts(out)[i] == name for i, name in saved.items())    # finished runs not redone
    _no_temporary_files(out)
    _same_results(serial200, out / "results.parquet")


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(spec200, serial200, master, tmp_path):
    """One of 2 workers SIGKILLed when exactly 30 runs (tasks of 1) are saved, 170 outstanding."""
    from distributed import Client, LocalCluster
    import logging
    out = tmp_path / "o"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)
        victim = sorted(pids.values())[0]
        killed = []

        def hook(event, saved):
            if event == "saved" and saved == 30:
                os.kill(victim, signal.SIGKILL)
                killed.append(saved)

        result = {}

        def sweep():   # in a thread, as a client program would (the engine holds no signal there)
            try:
                result["summary"] = engine.run(load(spec200), out, master=master, client=client, progress=False,
                                               log=lambda m: None, hook=hook)
            except BaseException as e:  # reported below
                result["error"] = e

        th = threading.Thread(target=sweep)
        th.start()
        th.join(timeout=600)
        assert not th.is_alive(), "the sweep did not finish within 600 s"
        assert "error" not in result, result.get("error")
        assert killed == [30]
        assert victim not in client.run(os.getpid).values()       # the worker did die (the nanny restarted it)
    s = result["summary"]
    assert s["executed"] == 200 and s["lost_tasks"] == 0 and s["failed"] == 0
    assert sorted(_saved_parts(out)) == list(range(200))          # every run exactly once
    _same_results(serial200, out / "results.parquet")


def test_the_chunk_size_changes_no_bit(spec200, serial200, master, tmp_path):
    s = engine.run(load(spec200), tmp_path / "o", master=master, serial=True, chunk=7, progress=False, log=lambda m: None)
    assert s["executed"] == 200
    assert len(list((tmp_path / "o" / "parts").glob("*.json"))) == 29          # ceil(200 / 7) tasks
    _same_results(serial200, tmp_path / "o" / "results.parquet")


def test_the_csv_is_read_exactly(master, tmp_path):
    """The master's CSV read by the sweep (Arrow) gives the bits Python's float() gives."""
    s = load(ROOT / "studies" / "sweeps" / "example.toml")
    job = runner.Job.from_spec(s, str(master))
    r = subprocess.run(runner.command(job, dict(s.runs())[7], Path("-")), capture_output=True, check=True)
    header, data = runner.parse_csv(r.stdout)
    lines = r.stdout.decode().splitlines()
    assert header == lines[0].split(",")
    exact = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    assert data.shape == exact.shape and data.shape[0] > 1000
    assert np.array_equal(data.view(np.uint64), exact.view(np.uint64))


# --- the ride study's figures as sweep metrics ---------------------------------------------------

# the car on the road FMU with the MR damper under the semi-active controller (FMUs + connections)
CLOSED_LOOP = {
    "fmus": {"car": str(ROOT / "dist/quarter_car.fmu"), "road": str(ROOT / "dist/road.fmu"),
             "damper": str(ROOT / "dist/mr_damper.fmu"), "ctrl": str(ROOT / "dist/semi_active_controller.fmu")},
    "connections": ["road.z_r -> car.z_r", "car.v_rel -> damper.v_rel", "damper.F -> car.F_d",
                    "car.v_b -> ctrl.v_b", "car.v_w -> ctrl.v_w", "car.v_rel -> ctrl.v_rel",
                    "damper.w -> ctrl.w", "ctrl.u -> damper.u"]}

def test_the_shipped_semi_active_example_is_valid():
    s = load(ROOT / "studies" / "sweeps" / "semi_active.toml")
    runs = dict(s.runs())
    assert s.n_runs == 180 == len(runs)
    assert {p["ctrl.law"] for p in runs.values()} == {0, 1, 2, 3, 4}
    assert {p["road.iso_class"] for p in runs.values()} == {2, 3, 4}


def test_ride_metrics_of_a_sweep_equal_the_ride_study(tmp_path, master):
    """Two closed-loop runs (skyhook, groundhook) on a class C road through the sweep, against
    the ride study's own command line and paper.ride_metrics.run_metrics on the same system:
    equal to the last bit (same master, same arithmetic; tolerance 0)."""
    from mrfmu.paper import ride

    raw = {
        "name": "ride2", "seed": 1,
        "system": copy.deepcopy(CLOSED_LOOP),
        "simulation": {"stop": 4.0, "step": 1e-3, "interpolation": "ramp"},
        "parameters": {"car.road": 0, "road.kind": 5, "road.iso_class": 3, "road.speed": 20.0, "road.seed": 7},
        "grid": {"ctrl.law": [2, 3]},
        "metrics": {"a_w": {"kind": "rms_wk", "column": "car.a_b", "warmup": 1.0},
                    "tyre": {"kind": "rms_relative", "column": "car.F_tyre", "reference": ride.static_load(),
                             "warmup": 1.0},
                    "p_coil": {"kind": "mean", "column": "damper.P_coil", "warmup": 1.0}},
    }
    s = engine.run(validate(raw, tmp_path / "s.toml"), tmp_path / "o", master=master, serial=True,
                   progress=False, log=lambda m: None)
    assert s["executed"] == 2 and s["failed"] == 0
    got = {r["ctrl.law"]: r for r in pq.read_table(tmp_path / "o" / "results.parquet").to_pylist()}
    road = {"kind": 5, "iso_class": 3, "speed": 20.0, "seed": 7}
    for law in (2, 3):
        cfg = next(c for c in ride.configs() if c.law == law)
        run = ride.simulate(cfg, road, 4.0, 1e-3)
        want = ride.metrics(run, ride.static_load(), warmup=1.0)
        assert got[law]["a_w"] == want["rms_a_w"], (law, got[law]["a_w"], want["rms_a_w"])
        assert got[law]["tyre"] == want["rms_tyre_rel"], (law, got[law]["tyre"], want["rms_tyre_rel"])
        assert got[law]["p_coil"] == want["mean_p_coil"], (law, got[law]["p_coil"], want["mean_p_coil"])
    assert got[2]["a_w"] != got[3]["a_w"]   # the law reached the controller


# --- the batch path (fmu-master batch) against the per-process reference ---------------------------

def _files(out: Path) -> dict[str, bytes]:
    """results.parquet and every kept time series, by name."""
    got = {"results.parquet": (out / "results.parquet").read_bytes()}
    for q in sorted((out / "timeseries").glob("*.parquet")) if (out / "timeseries").is_dir() else []:
        got[q.name] = q.read_bytes()
    return got


def test_the_per_process_path_gives_the_batch_rows_bit_for_bit(spec200, serial200, master, tmp_path):
    """The 200-run spec: serial200 is the batch path (the default); one simulate per run gives
    the same results.parquet, byte for byte."""
    s = engine.run(load(spec200), tmp_path / "o", master=master, serial=True, per_process=True, progress=False,
                   log=lambda m: None)
    assert s["executed"] == 200 and s["path"] == "per-process" and s["retried_per_process"] == 0
    _same_results(serial200, tmp_path / "o" / "results.parquet")


def test_the_pipe_gives_the_shared_files_rows_bit_for_bit(spec200, serial200, master, tmp_path, monkeypatch,
                                                        fresh_masters):
    """Where no RAM folder is writable (runner.SHM; not Linux), the batch master sends the
    values through its pipe (``K`` answers) instead of shared files (``V``): the same
    results.parquet, byte for byte; a time series too."""
    monkeypatch.setattr(runner, "SHM", str(tmp_path / "no-such-folder"))
    s = engine.run(load(spec200), tmp_path / "o", master=master, serial=True, chunk=50, progress=False,
                   log=lambda m: None)
    assert s["executed"] == 200 and s["path"] == "batch" and s["retried_per_process"] == 0
    assert all(not m._slots for m in runner._MASTERS.values())   # the pipe was used
    _same_results(serial200, tmp_path / "o" / "results.parquet")
    raw = copy.deepcopy(BASE)
    del raw["random"]
    raw["grid"] = {"damper.u": [0.0, 2.0]}
    raw["output"] = {"timeseries": True}
    spec = _write(tmp_path, raw)
    got = {}
    for name, shm in (("pipe", str(tmp_path / "no-such-folder")), ("files", "/dev/shm")):
        runner.close_masters()
        monkeypatch.setattr(runner, "SHM", shm)
        engine.run(load(spec), tmp_path / name, master=master, serial=True, chunk=2, progress=False, log=lambda m: None)
        got[name] = _files(tmp_path / name)
    assert got["pipe"] == got["files"] and len(got["pipe"]) == 3   # results + 2 series


def _reference_settling(t, x, tolerance):
    """settling_time by its definition, one sample at a time (the test's own reading)."""
    dev = [abs(v - x[-1]) for v in x]
    band = tolerance * (float("nan") if any(d != d for d in dev) else max(dev))   # a NaN: no band
    outside = [k for k, d in enumerate(dev) if d > band]
    if not outside:
        return 0.0
    return float(t[min(outside[-1] + 1, len(t) - 1)] - t[0])


def test_the_masters_metrics_are_numpys_formulas_bit_for_bit(master, fresh_masters):
    """peak, max, min, rms, final and settling_time, computed by fmu-master (--metric,
    master/src/metrics.rs), equal numpy's max|x|, max, min, sqrt(mean(x^2)), x[-1] and the
    settling definition (one sample at a time) on the same run's recorded series, to the bit:
    runs of 5 to 20001 samples (numpy's pairwise sum of the squares changes its blocking at
    8, 128 and every halving), on both paths."""
    import dataclasses
    job = runner.Job.from_spec(load(ROOT / "studies" / "sweeps" / "example.toml"), str(master))
    extra = []
    for c in ("car.z_b", "car.a_b", "car.F_tyre"):
        for kind in ("peak", "max", "min", "rms", "final"):
            extra.append((f"{c}:{kind}", (("kind", kind), ("column", c))))
        for tol in (0.02, 0.5):
            extra.append((f"{c}:settling:{tol}", (("kind", "settling_time"), ("column", c), ("tolerance", tol))))
    reference = {"peak": lambda t, x: np.max(np.abs(x)), "max": lambda t, x: np.max(x), "min": lambda t, x: np.min(x),
                 "rms": lambda t, x: np.sqrt(np.mean(x * x)), "final": lambda t, x: x[-1]}
    bits = lambda v: np.float64(v).tobytes()
    checked = set()
    for stop, step in ((0.004, 1e-3), (0.6, 0.005), (0.64, 0.005), (0.645, 0.005), (2.0, 1e-2), (2.0, 1e-3), (2.0, 1e-4)):
        base = dataclasses.replace(job, stop=stop, step=step, metrics=tuple(extra), timeseries=True)
        for batch in (True, False):
            j = dataclasses.replace(base, batch=batch)
            rows = runner.execute_chunk(j, [(0, {"damper.u": 1.0, "car.m_b": 342.0, "damper.rho": 900.0}),
                                            (1, {"damper.u": 0.0, "car.m_b": 400.0, "damper.k_d": 300.0})])
            for row in rows:
                assert row["status"] == "ok", row["error"]
                t = row["series"]["time"]
                checked.add(t.size)
                for name, value in row["metrics"].items():
                    col, kind, *tol = name.split(":")
                    if col not in row["series"]:
                        continue
                    x = row["series"][col]
                    want = _reference_settling(t, x, float(tol[0])) if kind == "settling" else reference[kind](t, x)
                    assert bits(value) == bits(want), (stop, step, batch, name, value, want)
    assert checked == {5, 121, 129, 130, 201, 2001, 20001}


def test_the_masters_check_and_metrics_make_the_row():
    """A non-finite value the master found fails the run, naming the column, value and time
    (the text of both paths); a metric that is not finite fails it too; a case without a
    metric's column gives None; the master's metrics and numpy's keep the spec's order."""
    job = runner.Job.from_spec(load(ROOT / "studies" / "sweeps" / "example.toml"), "fmu-master")
    plan, _ = runner._plan(job, {}, "-")
    assert [m[1] is None for m in plan.metrics] == [True] * 6 and not plan.values
    assert [a for a in plan.head if a.startswith("m5=")] == ["m5=settling_time:car.z_b:tolerance=0.05"]
    for bad in (np.nan, np.inf, -np.inf):
        row = runner.finish_row(runner._row(1), plan, 3, ("car.x_rel", bad, 0.002), (), (), None)
        assert row["status"] == "failed" and row["error"] == f"non-finite car.x_rel = {bad} at t = 0.002"
    native = (1e308, 0.5, 1.0, 2.0, 3.0, 0.25)
    row = runner.finish_row(runner._row(1), plan, 3, None, native, (), None)
    assert row["status"] == "ok" and list(row["metrics"].items()) == list(zip([n for n, _ in job.metrics], native))
    row = runner.finish_row(runner._row(1), plan, 3, None, (1.0, np.inf, 1.0, 1.0, 1.0, 1.0), (), None)
    assert row["status"] == "failed" and row["error"] == "metric a_b_rms is not finite (inf)" and row["metrics"] == {}
    assert runner.finish_row(runner._row(1), plan, 0, None, (), (), None)["error"] == "the master's CSV has no rows"


@pytest.fixture
def failing_metric():
    """A metric that raises for about half of the runs, by a bit of their data (registered for
    this test only; a serial sweep runs in this process, so its runs see it)."""
    from mrfmu.sweeps import metrics

    @metrics.register("test_odd_fails", columns=("column",))
    def odd_fails(t, cols, column):
        if int(np.asarray(cols[column]).view(np.uint64)[-1]) >> 20 & 1:
            raise ArithmeticError("odd final value")
        return float(cols[column][-1])
    yield "test_odd_fails"
    del metrics.REGISTRY["test_odd_fails"]


def _both_paths(spec: Path, master: Path, tmp_path: Path, chunk=1):
    outs = {}
    for name, pp in (("batch", False), ("per-process", True)):
        s = engine.run(load(spec), tmp_path / name, master=master, serial=True, per_process=pp, chunk=chunk,
                       progress=False, log=lambda m: None)
        outs[name] = (s, tmp_path / name)
    return outs


def test_failed_runs_are_the_same_rows_on_both_paths(tmp_path, master, failing_metric):
    """A rejected parameter, a non-finite state and a metric that raises: the same rows (error
    texts included) from one batch master for the whole chunk as from one process per run, and
    the bad runs do not stop the good ones of their chunk."""
    raw = copy.deepcopy(BASE)
    del raw["random"]
    raw["grid"] = {"damper.rho": [1000.0, -1.0, 500.0], "car.k": [12500.0, 1e308], "car.m_b": [300.0, 330.0, 360.0, 400.0]}
    raw["metrics"] = dict(BASE["metrics"], odd={"kind": failing_metric, "column": "car.z_b"})
    spec = _write(tmp_path, raw)
    outs = _both_paths(spec, master, tmp_path, chunk=24)
    sb, ob = outs["batch"]
    sp, op = outs["per-process"]
    assert sb["executed"] == sp["executed"] == 24 and sb["failed"] == sp["failed"]
    assert sb["retried_per_process"] == 0
    assert _files(ob) == _files(op)
    rows = pq.read_table(ob / "results.parquet").to_pylist()
    errors = {r["error"] for r in rows if r["status"] == "failed"}
    assert any("rho" in e and "-1" in e for e in errors)
    assert any("non-finite state" in e for e in errors)
    assert any("metric odd" in e and "odd final value" in e for e in errors)
    assert any(r["status"] == "ok" for r in rows)


@pytest.fixture
def fresh_masters():
    """No batch master left over from an earlier test (each is kept for its thread's life)."""
    runner.close_masters()
    yield
    runner.close_masters()


def test_a_crashed_batch_master_loses_only_its_chunks_unfinished_runs(tmp_path, master, monkeypatch, fresh_masters):
    """Every batch master aborts (SIGABRT, as a crash inside an FMU would end it) when its 3rd
    request arrives: with chunks of 3, each chunk's first two runs come from the batch master and
    the third is retried in its own process, reported as such; the rows are the per-process
    reference's, bit for bit."""
    raw = copy.deepcopy(BASE)
    del raw["random"]
    raw["grid"] = {"damper.rho": [1000.0, -1.0, 500.0], "car.k": [12500.0, 1e308]}
    spec = _write(tmp_path, raw)
    ref = engine.run(load(spec), tmp_path / "ref", master=master, serial=True, per_process=True, chunk=3,
                     progress=False, log=lambda m: None)
    monkeypatch.setenv("FMU_MASTER_BATCH_TEST_ABORT", "3")
    logged = []
    s = engine.run(load(spec), tmp_path / "o", master=master, serial=True, chunk=3, progress=False, log=logged.append)
    assert s["executed"] == ref["executed"] == 6 and s["failed"] == ref["failed"] == 4
    assert s["retried_per_process"] == 2
    assert _files(tmp_path / "o") == _files(tmp_path / "ref")
    parts = {r["run"]: r for q in (tmp_path / "o" / "parts").glob("*.json") for r in json.loads(q.read_text())}
    assert sorted(i for i, r in parts.items() if r.get("retried")) == [2, 5]
    assert all("fmu-master batch exited with status" in parts[i]["retried"] for i in (2, 5))
    assert sum("retried one per process" in m for m in logged) == 2


def test_cases_and_filtered_series_are_the_same_on_both_paths(tmp_path, master):
    """[cases] (one replacing an FMU and dropping an instance) and the time series of some runs
    only: the batch master loads each variant's FMUs once and gives the per-process files."""
    raw = {
        "name": "cases", "seed": 1,
        "system": copy.deepcopy(CLOSED_LOOP),
        "cases": {"passive": {"fmus": {"damper": str(ROOT / "dist/passive_damper.fmu")}, "drop": ["ctrl"]},
                  "MR 1 V": {"drop": ["ctrl"], "parameters": {"damper.u": 1.0}},
                  "skyhook": {"parameters": {"ctrl.law": 2}}},
        "simulation": {"stop": 1.0, "step": 1e-3, "interpolation": "ramp"},
        "parameters": {"car.road": 0, "road.kind": 5, "road.iso_class": 3, "road.speed": 20.0},
        "grid": {"road.seed": [1, 2]},
        "metrics": {"a_w": {"kind": "rms_wk", "column": "car.a_b", "warmup": 0.2},
                    "p_coil": {"kind": "mean", "column": "damper.P_coil", "warmup": 0.2},
                    "p_coil_peak": {"kind": "peak", "column": "damper.P_coil"}},
        "output": {"record": ["car.z_b", "road.z_r"], "timeseries": [{"road.seed": 1}]},
    }
    spec = _write(tmp_path, raw)
    outs = _both_paths(spec, master, tmp_path, chunk=6)
    assert outs["batch"][0]["executed"] == 6 and outs["batch"][0]["failed"] == 0
    got, want = _files(outs["batch"][1]), _files(outs["per-process"][1])
    assert len(got) == 1 + 3      # results and the series of the three seed-1 runs
    assert got == want
    # the master's metric of a column the passive case does not have is null, numpy's too
    rows = pq.read_table(outs["batch"][1] / "results.parquet").to_pylist()
    by_case = {r["case"]: r for r in rows}
    assert by_case["passive"]["p_coil_peak"] is None and by_case["passive"]["p_coil"] is None
    assert by_case["MR 1 V"]["p_coil_peak"] >= by_case["MR 1 V"]["p_coil"] > 0   # 1 V held: u^2 / R


def test_the_default_chunk_gives_about_64_tasks_of_8_to_250_runs():
    assert [engine.auto_chunk(n) for n in (1, 120, 512, 9000, 16000, 10**6)] == [8, 8, 8, 141, 250, 250]
