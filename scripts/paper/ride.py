"""The ride-comfort study of semi-active control (issue 12): the quarter car on ISO 8608
random roads with the passive damper, the MR damper at constant voltages and the MR damper
under each control law of the ``semi_active_controller`` FMU.

Every run is a coupled system of the packaged FMUs co-simulated by the Rust master
(``fmu-master simulate``, Jacobi, first-order extrapolation of the coupling signals
``--interpolation ramp`` where an FMU provides output derivatives; the controller's voltage is
held): ``road.z_r -> car.z_r`` (the car's ``road = 0``), ``car.v_rel -> damper.v_rel``,
``damper.F -> car.F_d``, and for a controlled run ``car.v_b, car.v_w, car.v_rel, damper.w ->
controller`` and ``controller.u -> damper.u``. Runs go in parallel (``workers``), each writes
its CSV in a temporary directory; metrics come from :mod:`paper.ride_metrics`.

The road of a (class, speed) pair is the same for every damper (same seed): the seed of a
pair is ``seed + 100*class + speed`` (the study's reproducibility: one seed gives the study bit
for bit; the master and the FMUs are deterministic).
"""

from __future__ import annotations

import itertools
import os
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import common, ride_metrics

CLASSES = ((2, "B"), (3, "C"), (4, "D"))
SPEEDS = (10.0, 20.0, 30.0)
VOLTAGES = (0.0, 1.0, 2.0)
#: controller laws of the study (code, name); law 0 (constant) is the MR damper at fixed u
LAWS = ((1, "skyhook on-off"), (2, "skyhook"), (3, "groundhook"), (4, "hybrid"))
#: first seconds of a run left out of the metrics (the start from rest on a road that is not
#: at 0 under the wheel)
WARMUP = 3.0
RECORD = ("car.a_b", "car.z_b", "car.x_rel", "car.F_tyre", "car.v_rel", "road.z_r",
          "damper.F")


@dataclass(frozen=True)
class Config:
    """One damper configuration: passive, MR at a constant voltage, or MR under a law."""
    label: str
    damper: str  # model identifier
    u: float | None = None  # constant voltage (MR, open loop)
    law: int | None = None  # controller law code (MR, closed loop)


def configs() -> list[Config]:
    out = [Config("passive", "passive_damper")]
    out += [Config(f"MR {u:g} V", "mr_damper", u=u) for u in VOLTAGES]
    out += [Config(name, "mr_damper", law=code) for code, name in LAWS]
    return out


def master_binary() -> Path:
    """``target/release/fmu-master`` (built by ``cargo build --release -p fmu-master``)."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", common.REPO / "target"))
    exe = target / "release" / "fmu-master"
    if not exe.is_file():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "fmu-master", "--bin",
                        "fmu-master"], cwd=common.REPO, check=True)
    return exe


def fmu_path(model: str) -> Path:
    return common.REPO / "dist" / f"{model}.fmu"


def static_load() -> float:
    car = common.car_defaults()
    return (float(car["m_b"]) + float(car["m_w"])) * ride_metrics.G


def command(cfg: Config, road: dict, t_end: float, h: float, out_csv: Path,
            interpolation: str = "ramp", controller: dict | None = None) -> list[str]:
    """The ``fmu-master simulate`` command line of one run. ``road``: the road FMU's
    parameters (e.g. ``{"kind": 5, "iso_class": 3, "speed": 20, "seed": 7}``)."""
    cmd = [str(master_binary()), "simulate",
           "--fmu", f"car={fmu_path('quarter_car')}",
           "--fmu", f"road={fmu_path('road')}",
           "--fmu", f"damper={fmu_path(cfg.damper)}",
           "--connect", "road.z_r=car.z_r",
           "--connect", "car.v_rel=damper.v_rel",
           "--connect", "damper.F=car.F_d",
           "--param", "car.road=0"]
    record = list(RECORD)
    if cfg.damper == "mr_damper":
        record.append("damper.P_coil")
    if cfg.law is not None:
        cmd += ["--fmu", f"ctrl={fmu_path('semi_active_controller')}",
                "--connect", "car.v_b=ctrl.v_b", "--connect", "car.v_w=ctrl.v_w",
                "--connect", "car.v_rel=ctrl.v_rel", "--connect", "damper.w=ctrl.w",
                "--connect", "ctrl.u=damper.u", "--param", f"ctrl.law={cfg.law}"]
        for k, v in (controller or {}).items():
            cmd += ["--param", f"ctrl.{k}={v}"]
        record.append("ctrl.u")
    elif cfg.u is not None:
        cmd += ["--param", f"damper.u={cfg.u!r}"]
    for k, v in road.items():
        cmd += ["--param", f"road.{k}={v!r}"]
    cmd += ["--start", "0", "--stop", repr(t_end), "--step", repr(h),
            "--interpolation", interpolation, "--record", ",".join(record),
            "--output", str(out_csv), "--quiet"]
    return cmd


def load_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def simulate(cfg: Config, road: dict, t_end: float, h: float, **kw) -> dict[str, np.ndarray]:
    """One run: its recorded columns (``time`` and ``COMP.VAR``)."""
    with tempfile.TemporaryDirectory(prefix="ride-") as tmp:
        out = Path(tmp) / "run.csv"
        res = subprocess.run(command(cfg, road, t_end, h, out, **kw), capture_output=True,
                             text=True)
        if res.returncode != 0:
            raise RuntimeError(f"fmu-master failed for {cfg.label} on {road}: "
                               f"{res.stderr.strip()[-2000:]}")
        return load_csv(out)


def metrics(run: dict, static: float, warmup: float = WARMUP) -> dict:
    return ride_metrics.run_metrics(run["time"], run["car.a_b"], run["car.F_tyre"],
                                    run["car.x_rel"], run.get("damper.P_coil"), static, warmup)


def road_params(iso_class: int, speed: float, seed: int) -> dict:
    return {"kind": 5, "iso_class": iso_class, "speed": speed,
            "seed": seed + 100 * iso_class + int(speed)}


def study(seed: int = 1, t_end: float = 20.0, h: float = 1e-3, workers: int = 2,
          classes=CLASSES, speeds=SPEEDS, cfgs=None, log=common.QUIET, keep_runs=True):
    """Every (class, speed, configuration). Returns ``(rows, runs)``: one metrics row per run
    and, if ``keep_runs``, ``{(letter, speed, label): run}`` (for the PSDs)."""
    cfgs = cfgs or configs()
    jobs = list(itertools.product(classes, speeds, cfgs))
    static = static_load()
    rows, runs = [], {}
    t0 = time.monotonic()

    def one(job):
        (code, letter), speed, cfg = job
        run = simulate(cfg, road_params(code, speed, seed), t_end, h)
        return job, run

    done = 0
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        for ((code, letter), speed, cfg), run in pool.map(one, jobs):
            done += 1
            m = metrics(run, static)
            rows.append({"class": letter, "speed_m_s": speed, "config": cfg.label, **m})
            if keep_runs:
                runs[(letter, speed, cfg.label)] = run
            el = time.monotonic() - t0
            log(f"ride: {done}/{len(jobs)} class {letter} {speed:g} m/s {cfg.label}: "
                f"a_w {m['rms_a_w']:.3f} m/s2, tyre {m['rms_tyre_rel']:.3f} "
                f"({el:.0f} s elapsed, ~{el / done * (len(jobs) - done):.0f} s left)")
    return rows, runs


def change_pct(rows, metric: str) -> dict:
    """``{(class, speed, config): 100*(metric/passive - 1)}``."""
    base = {(r["class"], r["speed_m_s"]): r[metric] for r in rows if r["config"] == "passive"}
    return {(r["class"], r["speed_m_s"], r["config"]):
            100.0 * (r[metric] / base[(r["class"], r["speed_m_s"])] - 1.0) for r in rows}


#: the closed-loop laws' labels (the headline's candidates)
LAW_LABELS = tuple(name for _, name in LAWS)


def headline(rows) -> list[dict]:
    """Per class and speed: the control law (of :data:`LAWS`) with the lowest W_k-weighted RMS
    body acceleration and its changes against passive; and the configuration that is lowest
    over every non-passive one (the constant voltages included)."""
    da = change_pct(rows, "rms_a_w")
    dr = change_pct(rows, "rms_a_b")
    dt = change_pct(rows, "rms_tyre_rel")
    out = []
    for (code, letter), speed in itertools.product(CLASSES, SPEEDS):
        here = [r for r in rows if r["class"] == letter and r["speed_m_s"] == speed]
        laws = [r for r in here if r["config"] in LAW_LABELS]
        others = [r for r in here if r["config"] != "passive"]
        if not laws:
            continue
        best = min(laws, key=lambda r: r["rms_a_w"])
        overall = min(others, key=lambda r: r["rms_a_w"])
        k, ko = (letter, speed, best["config"]), (letter, speed, overall["config"])
        out.append({"class": letter, "speed_m_s": speed, "best": best["config"],
                    "d_rms_a_w_pct": da[k], "d_rms_a_b_pct": dr[k], "d_rms_tyre_pct": dt[k],
                    "best_overall": overall["config"], "overall_d_rms_a_w_pct": da[ko],
                    "overall_d_rms_tyre_pct": dt[ko]})
    return out


# --- figures ---------------------------------------------------------------------------------

def plot_scatter(rows, path: Path, title: str) -> Path:
    import matplotlib.pyplot as plt

    labels = list(dict.fromkeys(r["config"] for r in rows))
    markers = dict(zip(labels, "osD^v<>ph*"))
    colors = {"B": "#1f77b4", "C": "#ff7f0e", "D": "#2ca02c"}
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.3), layout="constrained")
    for ax, speed in zip(axes, SPEEDS):
        for r in rows:
            if r["speed_m_s"] != speed:
                continue
            ax.scatter(r["rms_tyre_rel"], r["rms_a_w"], marker=markers[r["config"]],
                       color=colors[r["class"]], s=36, edgecolor="k", linewidth=0.4)
        ax.set(xscale="log", yscale="log", xlabel="RMS dynamic tyre load / static load",
               ylabel="RMS W_k body acceleration [m/s$^2$]", title=f"{speed:g} m/s")
        ax.grid(True, which="both", alpha=0.3)
    for lab in labels:
        axes[0].scatter([], [], marker=markers[lab], color="w", edgecolor="k", label=lab)
    for c, col in colors.items():
        axes[0].plot([], [], color=col, lw=6, label=f"class {c}")
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    return path


def plot_psd(runs, letter: str, speed: float, path: Path, title: str, warmup=WARMUP) -> Path:
    import matplotlib.pyplot as plt

    fig, (ax_p, ax_t) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for (c, s, label), run in runs.items():
        if c != letter or s != speed:
            continue
        t = run["time"]
        fs = 1.0 / (t[1] - t[0])
        keep = t >= warmup
        f, p = ride_metrics.psd(run["car.a_b"][keep], fs)
        ax_p.loglog(f[1:], p[1:], lw=0.9, label=label)
        f, tr = ride_metrics.transmissibility(run["road.z_r"][keep], run["car.z_b"][keep], fs)
        ax_t.loglog(f[1:], tr[1:], lw=0.9, label=label)
    ax_p.set(xlim=(0.3, 50), ylim=(1e-6, 3), xlabel="f [Hz]", ylabel="PSD of a_b [(m/s$^2$)$^2$/Hz]",
             title="body acceleration PSD")
    ax_t.set(xlim=(0.3, 50), ylim=(1e-3, 5), xlabel="f [Hz]", ylabel="|z_b / z_r| (H1)",
             title="transmissibility road -> body")
    for ax in (ax_p, ax_t):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    return path
