#!/usr/bin/env python3
"""The main job: the paper's 5 cm square bump at constant coil voltages 0, 1, 2 V.

Co-simulates ``dist/quarter_car.fmu`` + ``dist/mr_damper.fmu`` with ``scripts/cosim.py``
(Jacobi master, zero-order hold, communication step ``--step``, default 1 ms) with the car's
square-bump road (``road = 1``; height, start and width are the car FMU's parameter defaults,
as are all other parameters of both FMUs), and reports for every voltage:

* **peak body displacement** ``max_t |z_b(t)|`` [mm] over the run;
* **reduction vs 0 V** ``100 (peak(0 V) - peak(u)) / peak(0 V)`` [%];
* **settling time** ``t_s`` [s]: time from the bump's leading edge ``t = bump_start`` until
  ``|z_b|`` enters the band ``|z_b| <= 5 % of that run's peak`` and stays in it up to the
  end of the run; i.e. ``t_s = t_last - bump_start``, ``t_last`` being the first
  communication point after the last one with ``|z_b| > 0.02 peak``.  The run counts as
  settled only if it then stays in the band for at least ``--settle-hold`` seconds (default
  1 s, about one period of the body mode, so a zero crossing near the stop time is not
  mistaken for settling); otherwise ``t_s`` is reported as ``> stop_time - bump_start``
  (``nan`` in the CSV, ``settled = False``);
* **settling-time reduction** ``t_s(0 V) - t_s(u)`` [s].

(The paper quotes a 6.25 / 11.25 % amplitude reduction and a 0.72 / 1.41 s damping-time
reduction at 1 / 2 V, without defining the damping time; the definition above may be
refined later.)

Outputs (directory ``--out``, default ``out/``):

* ``body_displacement.png`` -- z_b(t) for each voltage, plus the road z_r(t);
* ``damper_force.png``      -- damper force F(t) for each voltage;
* ``hysteresis_F_v.png``    -- F vs v_rel during the bump (thick) and in the 1.5 s after its
  trailing edge (thin);
* ``bump_results.csv``      -- the table (one row per voltage).

Progress of each run is printed to stderr at every 10 %.

Usage::

    python scripts/bump.py [--step 1e-3] [--stop-time 15] [--voltages 0 1 2] [--out out]
                           [--settle-hold 1] [--no-progress]
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cosim  # noqa: E402

SETTLING_BAND = 0.05  # fraction of the peak (the definition of docs/parameters.md)
#: the F - v_rel plot shows the bump and this many seconds after its trailing edge
HYSTERESIS_AFTER = 1.5


def settling_time(t: np.ndarray, z: np.ndarray, t_start: float, band: float,
                  hold: float = 1.0):
    """``(t_s, settled)``: see the module docstring.  ``band`` is the absolute half-width,
    ``hold`` the minimum time the signal must stay in the band before the end of the run."""
    outside = np.nonzero(np.abs(z) > band)[0]
    if outside.size == 0:
        return 0.0, True
    last = outside[-1]
    if last == len(t) - 1 or t[-1] - t[last + 1] < hold:
        return math.nan, False
    return float(t[last + 1] - t_start), True


def analyse(res: cosim.CosimResult, voltage: float, bump_start: float,
            hold: float = 1.0) -> dict:
    t = res.time
    z = res["car.z_b"]
    i_peak = int(np.argmax(np.abs(z)))
    peak = float(abs(z[i_peak]))
    t_s, settled = settling_time(t, z, bump_start, SETTLING_BAND * peak, hold)
    return {
        "voltage_V": voltage,
        "peak_body_displacement_mm": peak * 1e3,
        "t_peak_s": float(t[i_peak]),
        "settling_time_s": t_s,
        "settled": settled,
        "peak_damper_force_N": float(np.max(np.abs(res["damper.F"]))),
        "peak_body_acceleration_m_s2": float(np.max(np.abs(res["car.a_b"]))),
        "E_dissipated_J": float(res["damper.E_dissipated"][-1]),
        "coil_energy_J": float(np.sum(res["damper.P_coil"][:-1] * np.diff(t))),
        "wall_time_s": float(res.info.get("wall_time", math.nan)),
    }


def add_reductions(rows: list[dict]) -> None:
    base = next((r for r in rows if r["voltage_V"] == 0.0), None)
    for r in rows:
        if base is None:
            r["reduction_pct"] = math.nan
            r["settling_reduction_s"] = math.nan
            continue
        r["reduction_pct"] = 100.0 * (base["peak_body_displacement_mm"] -
                                      r["peak_body_displacement_mm"]) / \
            base["peak_body_displacement_mm"]
        r["settling_reduction_s"] = base["settling_time_s"] - r["settling_time_s"]


def print_table(rows, step, stop_time, bump, hold: float = 1.0, stream=sys.stdout) -> None:
    horizon = stop_time - bump["bump_start"]
    p = lambda *a: print(*a, file=stream)  # noqa: E731
    p(f"\nQuarter car + MR damper, square bump {bump['bump_height'] * 1e3:g} mm from "
      f"t = {bump['bump_start']:g} s for {bump['bump_width']:g} s; "
      f"communication step {step * 1e3:g} ms, stop time {stop_time:g} s")
    p(f"{'u [V]':>6} {'peak z_b [mm]':>14} {'reduction [%]':>14} {'settling [s]':>13} "
      f"{'reduction [s]':>14}")
    for r in rows:
        ts = f"{r['settling_time_s']:.3f}" if r["settled"] else f"> {horizon:.2f}"
        tr = r["settling_reduction_s"]
        p(f"{r['voltage_V']:6.2f} {r['peak_body_displacement_mm']:14.3f} "
          f"{r['reduction_pct']:14.2f} {ts:>13} "
          f"{('%.3f' % tr) if not math.isnan(tr) else 'n/a':>14}")
    p("legend: peak z_b = max |z_b(t)|; reduction [%] = 100 (peak(0 V) - peak(u)) / peak(0 V);")
    p(f"        settling = time from the bump's leading edge (t = {bump['bump_start']:g} s) "
      f"until |z_b| stays within {SETTLING_BAND * 100:g} % of the run's peak up to the stop")
    p(f"        time (and for >= {hold:g} s; '> x' = not settled within the run);")
    p("        reduction [s] = settling(0 V) - settling(u).")


def write_csv(rows, path: Path) -> None:
    keys = ["voltage_V", "peak_body_displacement_mm", "reduction_pct", "settling_time_s",
            "settling_reduction_s", "settled", "t_peak_s", "peak_damper_force_N",
            "peak_body_acceleration_m_s2", "E_dissipated_J", "coil_energy_J", "wall_time_s"]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})


def plot(results, rows, bump, out: Path) -> list[Path]:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use(os.environ["MPLBACKEND"])
    import matplotlib.pyplot as plt

    files = []
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    fig, ax = plt.subplots(figsize=(9, 5))
    first = next(iter(results.values()))
    ax.plot(first.time, first["car.z_r_used"] * 1e3, "k--", lw=1, label="road $z_r$")
    for i, (u, res) in enumerate(results.items()):
        r = rows[i]
        ax.plot(res.time, res["car.z_b"] * 1e3, color=colors[i % len(colors)],
                label=f"$z_b$, u = {u:g} V (peak {r['peak_body_displacement_mm']:.1f} mm)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("displacement [mm]")
    ax.set_title("Body displacement, 5 cm square bump, constant coil voltage")
    ax.grid(True, alpha=0.3)
    ax.legend()
    files.append(out / "body_displacement.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 5))
    for i, (u, res) in enumerate(results.items()):
        ax.plot(res.time, res["damper.F"], color=colors[i % len(colors)], lw=1,
                label=f"u = {u:g} V")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("damper force F [N] (positive resists extension)")
    ax.set_title("MR damper force")
    ax.grid(True, alpha=0.3)
    ax.legend()
    files.append(out / "damper_force.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 6))
    t_on = bump["bump_start"]
    t_off = bump["bump_start"] + bump["bump_width"]
    t_after = t_off + HYSTERESIS_AFTER
    for i, (u, res) in enumerate(results.items()):
        c = colors[i % len(colors)]
        during = (res.time >= t_on) & (res.time <= t_off)
        after = (res.time >= t_off) & (res.time <= t_after)
        ax.plot(res["car.v_rel"][during], res["damper.F"][during], color=c, lw=1.4,
                label=f"u = {u:g} V, on the bump")
        ax.plot(res["car.v_rel"][after], res["damper.F"][after], color=c, lw=0.6, alpha=0.6,
                label=f"u = {u:g} V, {HYSTERESIS_AFTER:g} s after it")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("piston velocity $v_{rel}$ [m/s] (extension positive)")
    ax.set_ylabel("damper force F [N]")
    ax.set_title(f"Damper F - v_rel during the bump ({t_on:g}-{t_off:g} s) and "
                 f"{HYSTERESIS_AFTER:g} s after")
    ax.grid(True, alpha=0.3)
    ax.legend()
    files.append(out / "hysteresis_F_v.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)
    return files


def parse_voltages(values) -> list[float]:
    out = []
    for v in values:
        out += [float(x) for x in str(v).replace(",", " ").split()]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Co-simulate the paper's 5 cm square bump at constant coil voltages.",
        epilog="Settling time: from the bump's leading edge until |z_b| stays within 5 % of "
               "the run's peak until the end of the run (for at least --settle-hold s).")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step [s] (1e-3)")
    ap.add_argument("--stop-time", type=float, default=None,
                    help="stop time [s] (default: the quarter-car FMU's DefaultExperiment)")
    ap.add_argument("--settle-hold", type=float, default=1.0,
                    help="minimum time [s] |z_b| must stay in the band before the end of the "
                         "run to count as settled (default 1)")
    ap.add_argument("--voltages", nargs="+", default=["0", "1", "2"],
                    help="constant coil voltages [V], e.g. --voltages 0 1 2 or 0,1,2")
    ap.add_argument("--out", type=Path, default=cosim.REPO / "out", help="output directory")
    ap.add_argument("--damper-fmu", type=Path, default=cosim.DAMPER_FMU)
    ap.add_argument("--car-fmu", type=Path, default=cosim.CAR_FMU)
    ap.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    args = ap.parse_args(argv)

    for p in (args.damper_fmu, args.car_fmu):
        if not p.is_file():
            print(f"bump.py: {p} not found: build the FMUs first (./scripts/build)",
                  file=sys.stderr)
            return 1
    voltages = parse_voltages(args.voltages)
    stop = args.stop_time
    if stop is None:
        from fmpy import read_model_description
        stop = read_model_description(str(args.car_fmu)).defaultExperiment.stopTime
        stop = float(stop)
    car_defaults = cosim.parameter_defaults(args.car_fmu)
    bump = {k: float(car_defaults[k]) for k in ("bump_height", "bump_start", "bump_width")}
    args.out.mkdir(parents=True, exist_ok=True)

    t_wall = time.perf_counter()
    results: dict[float, cosim.CosimResult] = {}
    rows = []
    for i, u in enumerate(voltages):
        print(f"[{i + 1}/{len(voltages)}] u = {u:g} V, h = {args.step:g} s, "
              f"0 -> {stop:g} s", file=sys.stderr, flush=True)
        res = cosim.cosimulate(u=u, h=args.step, t_end=stop, car_params={"road": 1},
                               damper_fmu=args.damper_fmu, car_fmu=args.car_fmu,
                               progress=not args.no_progress, label=f"  u={u:g} V")
        results[u] = res
        rows.append(analyse(res, u, bump["bump_start"], args.settle_hold))
    add_reductions(rows)
    print_table(rows, args.step, stop, bump, args.settle_hold)
    write_csv(rows, args.out / "bump_results.csv")
    files = plot(results, rows, bump, args.out)
    print(f"\nwrote {args.out / 'bump_results.csv'}")
    for f in files:
        print(f"wrote {f}")
    print(f"total wall time {time.perf_counter() - t_wall:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
