"""Assemble out/bench.md from the JSON files scripts/bench wrote into out/bench/.

Tables for the five benchmarks of docs/performance.md, the plots (accuracy.png, scale.png),
the machine, and a closing summary with every ratio.
"""

from __future__ import annotations

import datetime
import json
import statistics
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

import common as C

MD = C.REPO / "out" / "bench.md"


def load(name):
    p = C.OUT / name
    return json.loads(p.read_text()) if p.is_file() else None


def sh(*cmd) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return "?"


def machine() -> list[str]:
    cpu = next((line.split(":", 1)[1].strip() for line in sh("lscpu").splitlines() if line.startswith("Model name")), platform.processor())
    mem = next((line.split()[1] for line in Path("/proc/meminfo").read_text().splitlines() if line.startswith("MemTotal")), "?")
    osname = next((line.split("=", 1)[1].strip('"') for line in Path("/etc/os-release").read_text().splitlines() if line.startswith("PRETTY_NAME")), "?")
    virt = next((line.split(":", 1)[1].strip() for line in sh("lscpu").splitlines() if line.startswith("Hypervisor vendor")), "none")
    import fmpy
    import numpy
    import scipy
    try:
        import pythonfmu
        pfmu = pythonfmu.__version__
    except ImportError:
        pfmu = "not installed"
    commit = sh("git", "-C", str(C.REPO), "rev-parse", "--short", "HEAD")
    dirty = " (with uncommitted changes)" if sh("git", "-C", str(C.REPO), "status", "--porcelain", "--untracked-files=no") else ""
    return [
        f"* CPU: {cpu}, {os.cpu_count()} logical cores, hypervisor: {virt}; RAM {int(mem) / 2**20:.1f} GiB",
        f"* OS: {osname}, kernel {platform.release()}",
        f"* {sh('rustc', '-V')}; Python {platform.python_version()}, numpy {numpy.__version__}, scipy {scipy.__version__}, fmpy {fmpy.__version__}, pythonfmu {pfmu}",
        f"* FMUs: dist/ as built by ./scripts/build (cargo-zigbuild, glibc 2.17 floor); git {commit}{dirty}",
    ]


def fmt(x, spec=".3g"):
    return "—" if x is None else format(x, spec)


def main() -> None:
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    ov = [load("overhead_damper.json"), load("overhead_car.json")]
    tp = load("throughput.json")
    cmp_ = load("compare.json")
    acc = load("accuracy.json")
    fl = load("fleet.json")
    me = load("model_exchange.json")
    ei = load("event_indicator.json")
    sc = load("step_cost.json")
    sw = load("sweep.json")
    loads = [x for j in (*ov, tp, fl) if j for x in j.get("load_average", [])]
    L = [f"# Benchmarks: `./scripts/bench` ({now})", "",
         "Written by `./scripts/bench` (bench/report.py); methods and interpretation: "
         "[docs/performance.md](../docs/performance.md). Rerun with `./scripts/bench`.", "",
         "## Machine", "", *machine(),
         f"* 1-minute load average during the Rust benchmarks: {min(loads):.1f} to {max(loads):.1f} "
         f"(other jobs were running; times are thread CPU time, which excludes waiting for a core)" if loads else "",
         ""]
    summary = []

    # 1 ------------------------------------------------------------------------------------
    if all(ov):
        L += ["## 1. FMI overhead per step", "",
              "One `fmi2SetReal + fmi2DoStep + fmi2GetReal` cycle through the C ABI (the packaged `.fmu`, "
              "loaded with libloading) against the same physics step in-process (the model struct: set the input "
              "field, `Model::do_step`, read the output). Thread CPU time per step, minimum over rounds of "
              "interleaved measurements; ratio = median of the per-round ratios. Goal: ratio <= 1.2.", "",
              "| FMU | in-process [ns] | C ABI [ns] | ratio | with input/output derivatives: in-process [ns] | C ABI [ns] | ratio |",
              "|---|---:|---:|---:|---:|---:|---:|"]
        for o in ov:
            r = {x["name"]: x["timing"] for x in o["rows"]}
            L.append(f"| {o['fmu']} | {r['native_cycle']['min_ns']:.1f} | {r['c_abi_cycle']['min_ns']:.1f} | **{o['ratio']:.2f}** | "
                     f"{r['native_cycle_ramp']['min_ns']:.1f} | {r['c_abi_cycle_ramp']['min_ns']:.1f} | {o['ratio_ramp']:.2f} |")
            summary.append(f"FMI overhead {o['fmu']}: C ABI {r['c_abi_cycle']['min_ns']:.0f} ns vs in-process "
                           f"{r['native_cycle']['min_ns']:.0f} ns per step, ratio {o['ratio']:.2f} (goal 1.2)")
        L += ["", "Where the C-ABI time goes (each call alone, ns):", "",
              "| FMU | fmi2SetReal (1 value) | fmi2GetReal (1 value) | fmi2DoStep | fmi2GetReal, nvr = 0 (per-call floor) | the 3 calls of the linked crate (no libloading, native build) |",
              "|---|---:|---:|---:|---:|---:|"]
        for o in ov:
            r = {x["name"]: x["timing"] for x in o["rows"]}
            L.append(f"| {o['fmu']} | {r['c_abi_set_real']['min_ns']:.1f} | {r['c_abi_get_real']['min_ns']:.1f} | {r['c_abi_do_step']['min_ns']:.1f} | "
                     f"{r['c_abi_get_real_n0']['min_ns']:.1f} | {r['linked_cycle']['min_ns']:.1f} |")
        L.append("")

    # 2 ------------------------------------------------------------------------------------
    if tp:
        floor = None
        if all(ov):
            floor = sum({x["name"]: x["timing"] for x in o["rows"]}["native_cycle"]["min_ns"] for o in ov)
        L += ["## 2. Rust master: simulated seconds per second", "",
              f"`fmu-master simulate` (Jacobi) on the bump scenario, t_end = {tp['t_end']} s, u = 2 V; stepping loop "
              f"only (exchange, record, doStep), median of {int(tp['reps'])} runs. Goal: > 1e5 at 1 ms.", "",
              "| h | coupling | recorded | ns per step | simulated s per CPU s | best | simulated s per wall s |",
              "|---:|---|---|---:|---:|---:|---:|"]
        for r in tp["rows"]:
            L.append(f"| {r['h'] * 1e3:g} ms | {r['interpolation']} | {r['record']} | {r['ns_per_step_median']:.0f} | "
                     f"**{r['sim_per_cpu_median']:.3g}** | {r['sim_per_cpu_best']:.3g} | {r['sim_per_wall_median']:.3g} |")
        if floor:
            L += ["", f"Bare physics of one coupled step (damper + car in-process, section 1): {floor:.0f} ns, so even a "
                  f"master with zero overhead would reach at most {1e-3 / (floor * 1e-9):.3g} simulated s per s at 1 ms "
                  f"and {1e-4 / (floor * 1e-9):.3g} at 0.1 ms on this machine."]
        z = next(r for r in tp["rows"] if r["h"] == 1e-3 and r["interpolation"] == "zoh" and r["record"] == "none")
        z2 = next(r for r in tp["rows"] if r["h"] == 1e-4 and r["interpolation"] == "zoh" and r["record"] == "none")
        rr = next(r for r in tp["rows"] if r["h"] == 1e-3 and r["interpolation"] == "ramp" and r["record"] == "none")
        summary.append(f"Rust master: {z['sim_per_cpu_median']:.3g} simulated s per s at 1 ms ({rr['sim_per_cpu_median']:.3g} with ramp), "
                       f"{z2['sim_per_cpu_median']:.3g} at 0.1 ms (goal 1e5 at 1 ms; physics-only ceiling "
                       f"{1e-3 / (floor * 1e-9):.3g})" if floor else "")
        L.append("")

    # 3 ------------------------------------------------------------------------------------
    if cmp_:
        L += ["## 3. Against what a user would pick instead", "",
              f"Same scenario (bump, u = {cmp_['u']:g} V, t_end = {cmp_['t_end']} s), same step h = {cmp_['h'] * 1e3:g} ms, "
              f"same machine, one run; wall time = median of {cmp_['reps']} runs, end to end (load, instantiate, simulate, "
              f"free; the Rust master as a process writing its CSV of all outputs) and the stepping loop alone. Error = max "
              "abs error of z_b(t) relative to max |z_b| against the tight monolithic reference. Ratios to ours "
              "= (c) our FMUs in our Rust master, zero-order hold / ramp.", "",
              "| run | wall [s] | loop [s] | z_b error | peak error | wall / (c) | loop / (c) | error / (c) | wall / (c ramp) | error / (c ramp) |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in cmp_["rows"]:
            if r["key"] == "d_tight":  # the reference itself: its error is 0 by construction
                r["error_ratio_c"] = r["error_ratio_c_ramp"] = None
            L.append(f"| ({r['key']}) {r['label']} | {r['wall_s']:.4f} | {fmt(r['loop_s'], '.4f')} | {r['traj']:.2e} | {r['peak']:.2e} | "
                     f"{r['wall_ratio_c']:.2f} | {fmt(r['loop_ratio_c'], '.1f')} | {fmt(r['error_ratio_c'], '.3g')} | "
                     f"{r['wall_ratio_c_ramp']:.2f} | {fmt(r['error_ratio_c_ramp'], '.3g')} |")
        rows = {r["key"]: r for r in cmp_["rows"]}
        if "a_rust" in rows:
            steps = cmp_["t_end"] / cmp_["h"]
            per = (rows["a_rust"]["loop_s"] - rows["c"]["loop_s"]) / steps
            L += ["", f"The pythonfmu damper costs about {per * 1e6:.0f} us per step in the Rust master (its loop minus ours, "
                  f"over {steps:.0f} steps), against tens of ns for ours (section 1)."]
            summary.append(f"pythonfmu damper: about {per * 1e6:.0f} us per step even in the Rust master")
        for k in ("a", "a_rust", "b", "b_ramp", "d_default", "d_user", "d_tight"):
            if k in rows:
                r = rows[k]
                summary.append(f"({k}) {r['label']}: wall x{r['wall_ratio_c']:.2f} (loop x{fmt(r['loop_ratio_c'], '.1f')}) "
                               f"and error x{fmt(r['error_ratio_c'], '.3g')} of ours (c, zero-order hold); "
                               f"wall x{r['wall_ratio_c_ramp']:.2f}, error x{fmt(r['error_ratio_c_ramp'], '.3g')} of ours with ramp")
        L.append("")

    # 4 ------------------------------------------------------------------------------------
    if acc:
        steps = acc["steps"]
        L += ["## 4. Accuracy against the monolithic reference", "",
              "Rust master, bump scenario; reference: the coupled 5-state ODE, scipy DOP853 rtol 1e-11 atol 1e-13 "
              "(python/mrfmu/reference.py). *traj* = max_n |z_b(t_n) - z_b,ref(t_n)| / max |z_b,ref| over the communication "
              "points; *peak* = |max z_b - max z_b,ref| / max z_b,ref. zoh = zero-order hold (no derivatives); ramp = "
              "first-order extrapolation with the FMUs' exact output derivatives (`fmi2GetRealOutputDerivatives` -> "
              "`fmi2SetRealInputDerivatives`).", "",
              "| u | coupling | measure | " + " | ".join(f"{h * 1e3:g} ms" for h in steps) + " | order (fit) | local orders |",
              "|---|---|---|" + "---:|" * len(steps) + "---:|---|"]
        for u in acc["voltages"]:
            for mode in ("zoh", "ramp"):
                for key in ("traj", "peak"):
                    e = [r[key] for r in acc["runs"] if r["u"] == u and r["mode"] == mode]
                    o = next(x for x in acc["orders"] if x["u"] == u and x["mode"] == mode and x["measure"] == key)
                    L.append(f"| {u:g} V | {mode} | {key} | " + " | ".join(f"{x:.2e}" for x in e) +
                             f" | {o['fit']:.2f} | {', '.join(f'{x:.2f}' for x in o['local'])} |")
        L += ["", "![error against step](bench/accuracy.png)", "",
              "Gain of the coupling improvement at 1 ms (error zoh / error ramp):", ""]
        for u in acc["voltages"]:
            z = next(r for r in acc["runs"] if r["u"] == u and r["h"] == 1e-3 and r["mode"] == "zoh")
            r = next(r for r in acc["runs"] if r["u"] == u and r["h"] == 1e-3 and r["mode"] == "ramp")
            L.append(f"* {u:g} V: traj {z['traj']:.2e} -> {r['traj']:.2e} (x{z['traj'] / r['traj']:.1f}), "
                     f"peak {z['peak']:.2e} -> {r['peak']:.2e} (x{z['peak'] / r['peak']:.1f})")
            summary.append(f"accuracy at 1 ms, {u:g} V: z_b error {z['traj']:.2e} (zoh) -> {r['traj']:.2e} (ramp), gain x{z['traj'] / r['traj']:.1f}")
        of = [o for o in acc["orders"] if o["measure"] == "traj"]
        summary.append("observed order (z_b trajectory, fit over 10..0.1 ms): " + ", ".join(f"{o['u']:g} V {o['mode']} {o['fit']:.2f}" for o in of))
        chk = acc.get("fmpy_check", [])
        if chk:
            worst = max(abs(c["fmpy_traj"] - c["rust_traj"]) / c["rust_traj"] for c in chk)
            L += ["", f"The fmpy master (python/mrfmu/cosim.py, both modes) gives the same errors at 1 ms to {worst:.1e} relative."]
        L.append("")

    # 5 ------------------------------------------------------------------------------------
    if fl:
        L += ["## 5. Scale: a fleet of quarter cars in one process", "",
              "Each pair = one quarter-car FMU instance + one damper FMU instance, coupled; all pairs one system of the "
              "Rust master, stepped together at 1 ms (zero-order hold, nothing recorded), bump scenario, coil voltage "
              "0..2 V across the fleet. Thread CPU time of the stepping loop.", "",
              "Memory per instance (1000 instances; glibc heap in use, which counts the FMUs' allocations, and RSS):", "",
              "| FMU | heap after init [B] | heap after first steps [B] | RSS after init [B] | RSS after first steps [B] |",
              "|---|---:|---:|---:|---:|"]
        for m in fl["memory"]:
            L.append(f"| {m['fmu']} | {m['heap_bytes_per_instance_initialized']:.0f} | {m['heap_bytes_per_instance_stepped']:.0f} | "
                     f"{m['rss_bytes_per_instance_initialized']:.0f} | {m['rss_bytes_per_instance_stepped']:.0f} |")
        L += ["", "| pairs | simulated time [s] | CPU [s] | ns per pair-step |", "|---:|---:|---:|---:|"]
        for r in fl["by_instances"] + fl["by_time"]:
            L.append(f"| {int(r['pairs'])} | {r['t_end']:g} | {r['cpu_median_s']:.4f} | {r['ns_per_pair_step']:.0f} |")
        n = np.array([r["pairs"] for r in fl["by_instances"]])
        c = np.array([r["cpu_median_s"] for r in fl["by_instances"]])
        t = np.array([r["t_end"] for r in fl["by_time"]])
        ct = np.array([r["cpu_median_s"] for r in fl["by_time"]])
        sn = np.polyfit(np.log(n), np.log(c), 1)[0]
        st = np.polyfit(np.log(t), np.log(ct), 1)[0]
        k1000 = next(r for r in fl["by_instances"] if r["pairs"] == 1000)
        L += ["", f"Log-log slope of cost against number of pairs: {sn:.3f}; against simulated time: {st:.3f} (1 = linear). "
              f"1000 pairs: {k1000['cpu_median_s']:.3f} s CPU per simulated second, {k1000['ns_per_pair_step']:.0f} ns per pair-step.",
              "", "![scale](bench/scale.png)", ""]
        summary.append(f"scale: {k1000['ns_per_pair_step']:.0f} ns per car+damper pair-step for 1000 pairs "
                       f"({k1000['cpu_median_s']:.2f} s CPU per simulated s); slopes {sn:.3f} (instances), {st:.3f} (time); "
                       + "; ".join(f"{m['fmu']} {m['heap_bytes_per_instance_stepped']:.0f} B heap per instance" for m in fl["memory"]))
        plot_scale(fl)

    # 6 ------------------------------------------------------------------------------------
    if me:
        L += ["## 6. Model Exchange against co-simulation", "",
              "The two FMUs as Model Exchange, their states integrated together by one SciPy solver "
              "(python/mrfmu/me_master.py; the bump edges are time events), against the co-simulation at 1 ms and "
              "0.1 ms. Error: relative peak error of the whole z_b(t) trajectory against the monolithic reference "
              f"(DOP853 rtol 1e-11). Wall time of the whole run (load, initialise, simulate, record), median of {me['reps']} runs.", "",
              "| u [V] | run | error of z_b | wall [s] | steps | rhs evaluations | Jacobians | time events |",
              "|---:|---|---:|---:|---:|---:|---:|---:|"]
        for r in me["me_vs_cs"]:
            L.append(f"| {r['u']:g} | {r['label']} | {r['traj']:.2e} | {r['wall_s']:.3f} | {r['steps']} | "
                     f"{r.get('rhs', '')} | {r.get('jacobians', '')} | {r.get('time_events', '')} |")
        me_rows = [r for r in me["me_vs_cs"] if r["kind"] == "me"]
        worst = max(me_rows, key=lambda r: r["traj"])
        cs1 = next((r for r in me["me_vs_cs"] if r["label"].startswith("CS, Rust master, h = 1 ms, zero")), None)
        L += ["", f"Largest Model Exchange error: {worst['traj']:.1e} ({worst['label']}, {worst['u']:g} V; required: 1e-6)."]
        summary.append(f"model exchange: largest z_b error {worst['traj']:.1e} at {worst['u']:g} V ({worst['label']})"
                       + (f", against {cs1['traj']:.1e} for the Rust co-simulation at 1 ms" if cs1 else ""))
        L += ["", "Is an event indicator at v_rel = 0 (the kink of |v_rel| in eq. (2)) worth declaring? The monolithic "
              "ODE solved by DOP853 as it is, and restarted at every zero crossing of v_rel (what a solver locating "
              "that indicator does, here with the root location for free):", "",
              "| u [V] | rtol | crossings | error, no restart | error, restart at crossings | rhs evaluations, no restart | with restarts |",
              "|---:|---:|---:|---:|---:|---:|---:|"]
        ke = me["kink_events"]
        for r in (x for x in ke if not x["restart_at_kinks"]):
            w = next(x for x in ke if x["restart_at_kinks"] and x["u"] == r["u"] and x["rtol"] == r["rtol"])
            L.append(f"| {r['u']:g} | {r['rtol']:g} | {r['crossings']} | {r['error']:.2e} | {w['error']:.2e} | "
                     f"{r['nfev']} | {w['nfev']} |")
        L.append("")
    if ei:
        L += ["The same question through the FMUs (bench/event_indicator.py): the coupled Model Exchange run with the "
              "shipped damper (no indicator) and with a variant declaring `z = v_rel` (cargo feature `event-indicator`, "
              "never shipped), the root of every sign change located on the solver's dense output:", "",
              "| u [V] | solver | rtol | error, no indicator | error, indicator | rhs, no indicator | rhs, indicator | state events |",
              "|---:|---|---:|---:|---:|---:|---:|---:|"]
        rows = ei["rows"]
        for r in (x for x in rows if x["indicator"] == "none"):
            w = next(x for x in rows if x["indicator"] == "v_rel" and x["u"] == r["u"] and x["method"] == r["method"]
                     and x["rtol"] == r["rtol"])
            L.append(f"| {r['u']:g} | {r['method']} | {r['rtol']:g} | {r['error']:.2e} | {w['error']:.2e} | {r['rhs']} | "
                     f"{w['rhs']} | {w['state_events']} |")
        L.append("")

    # 7 ------------------------------------------------------------------------------------
    if sc:
        r = {x["what"]: x["ns_median"] for x in sc["rows"]}
        phys = None
        if all(ov):
            n = {o["fmu"]: {x["name"]: x["timing"] for x in o["rows"]}["native_cycle"]["median_ns"] for o in ov}
            phys = (n.get("mr_damper"), n.get("quarter_car"))
        share = sc["master_share_median"]
        L += ["## 7. Where a coupled step goes", "",
              "Car + MR damper, bump, 2 V, h = 1 ms, zero-order hold, nothing recorded; thread CPU ns per coupled step, "
              f"median of {int(sc['reps'])} interleaved rounds of {int(sc['steps_per_round'])} steps "
              "(master/benches/step_cost.rs). *FMI calls* = the master's 2 fmi2GetReal + 2 fmi2SetReal + 2 fmi2DoStep "
              "issued by a bare loop; the master's share is the rest of its loop.", "",
              "| what | ns per coupled step |", "|---|---:|",
              f"| the master's stepping loop (`System::simulate`) | {r['master']:.1f} |",
              f"| the same FMI calls, bare loop | {r['fmu_calls']:.1f} |",
              f"| **the master's share** (loop - calls) | **{r['master'] - r['fmu_calls']:.1f} ({100 * share:.1f} %)** |",
              f"| 6 checked calls doing nothing (fmi2GetReal, nvr = 0): the runtime's floor | {r['call_floor']:.1f} |"]
        if phys and None not in phys:
            L += [f"| physics in-process (section 1): damper + car | {phys[0]:.1f} + {phys[1]:.1f} = {sum(phys):.1f} |",
                  f"| FMI runtime beyond the physics (calls - physics) | {r['fmu_calls'] - sum(phys):.1f} |"]
        L += [f"| arithmetic: one 4x8 transition product (car) | {r['product_4x8']:.1f} |",
              f"| arithmetic: one `libm::expm1` (damper, portable bits) / glibc `exp` | {r['libm_expm1']:.1f} / {r['glibc_exp']:.1f} |"]
        if phys and None not in phys:
            L += ["", f"Physics against its arithmetic: damper {phys[0] / r['libm_expm1']:.1f}x one expm1, car "
                  f"{phys[1] / r['product_4x8']:.1f}x one 4x8 product, together {sum(phys) / (r['libm_expm1'] + r['product_4x8']):.1f}x "
                  "(goal 2x; docs/performance.md has the profile)."]
            summary.append(f"coupled step: {r['master']:.0f} ns, master's share {100 * share:.1f} % (goal < 25 %), FMI calls "
                           f"{r['fmu_calls']:.0f} ns, physics {sum(phys):.0f} ns = {sum(phys) / (r['libm_expm1'] + r['product_4x8']):.1f}x its arithmetic")
        if "ride_all" in r:
            road, ctrl, per = sc["ride_road_share_ns"], sc["ride_ctrl_share_ns"], sc["ride_car_damper_per_fmu_ns"]
            L += ["", "The ride study's system (docs/semi-active.md), the same run, ramp interpolation as in the study "
                  "(road: ISO 8608 class C at 20 m/s; controller: skyhook):", "",
                  "| system | ns per coupled step |", "|---|---:|",
                  f"| car + MR damper (the car's bump road) | {r['ride_car_damper']:.1f} |",
                  f"| car + MR damper + road | {r['ride_car_damper_road']:.1f} |",
                  f"| car + MR damper + controller | {r['ride_car_damper_ctrl']:.1f} |",
                  f"| car + MR damper + controller + road | {r['ride_all']:.1f} |",
                  f"| **the road's share** (all - without road) | **{road:.1f}** ({sc['ride_road_share_no_ctrl_ns']:.1f} without the controller) |",
                  f"| the controller's share | {ctrl:.1f} |",
                  f"| car + MR damper per FMU (half of the pair) | {per:.1f} |", "",
                  f"Goal (issue 19): the road adds at most one other FMU's step: {road:.1f} ns against the controller's "
                  f"{ctrl:.1f} ns and {per:.1f} ns per FMU of car + damper: "
                  + ("met." if road <= max(ctrl, per) else "**not met**.")]
            summary.append(f"ride system: the road adds {road:.0f} ns per coupled step (controller {ctrl:.0f} ns, "
                           f"car + damper {per:.0f} ns per FMU)")
        L.append("")

    # 8 ------------------------------------------------------------------------------------
    if sw:
        L += ["## 8. Sweeps on Dask: per process and batch against the physics", "",
              f"The shipped example sweep ({sw['spec']}, {sw['columns_recorded']} columns recorded, {sw['metrics']} "
              f"metrics) scaled up, on fresh LocalClusters; physics limit = steps per run x the CPU time of "
              f"a coupled step measured just before each row ({sw['step_cpu_s'] * 1e9:.1f} ns at the start; "
              f"`fmu-master --summary`"
              + (f"; {sw['recorded_step_cpu_s'] * 1e9:.1f} ns recording the columns" if sw.get("recorded_step_cpu_s") else "")
              + f") / workers. CPU = the workers and their masters per run ({sw['cpus']} cores; load average per row)."
              + (f" In a warm `fmu-master batch` a coupled step costs {sw['batch_step_cpu_s'] * 1e9:.1f} ns, "
                 f"{sw['batch_recorded_step_cpu_s'] * 1e9:.1f} ns recording the columns (x"
                 f"{sw['batch_recorded_step_cpu_s'] / sw['batch_step_cpu_s']:.2f}: the least a sweep recording every "
                 f"step costs, in units of the physics); CPU / recorded = CPU per run over that." if sw.get("batch_step_cpu_s") else ""), "",
              "| runs | path | workers | chunk | runs/s | limit | wall / limit | CPU per run [ms] | CPU / physics | CPU / recorded | worker peak [MiB] | load |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for x in sw["rows"]:
            L.append(f"| {x['runs']} x {x['stop']:g} s | {x['path']} | {x['workers']} | {x['chunk']} | {x['runs_per_s']:.1f} | "
                     f"{x['limit_runs_per_s']:.0f} | {x['wall_over_limit']:.2f} | {x['cpu_s_per_run'] * 1e3:.3f} | "
                     f"{x['cpu_over_physics']:.2f} | {x.get('cpu_over_warm_recorded_physics', float('nan')):.2f} | "
                     f"{x['worker_peak_rss_mib']:.0f} | {x['load_before']:.1f}-{x['load_after']:.1f} |")
        L += ["", f"Results Parquet: {sw['parquet_bytes_per_run']:.0f} B per run; optional time series "
              f"({sw['timeseries_columns']} columns): {sw['timeseries_bytes_per_run'] / 1024:.0f} KiB per run. "
              f"results.parquet identical on every path and worker count: {sw['all_paths_same_results_bytes']}."]
        best = {}
        for x in sw["rows"]:
            k = (x["stop"], x["path"])
            if x["workers"] == 2 and x["runs"] > best.get(k, {}).get("runs", 0):   # the largest sweep
                best[k] = x
        for k, x in best.items():   # a repeated row: its median repeat
            same = sorted((y for y in sw["rows"] if (y["stop"], y["path"], y["workers"], y["runs"]) == (*k, 2, x["runs"])),
                          key=lambda y: y["wall_over_limit"])
            best[k] = same[len(same) // 2]
        for name, v in sw.get("repeats", {}).items():
            st = sw.get("steady_repeats", {}).get(name, [])
            summary.append(f"sweeps, {name}: wall / limit over {len(v)} repeats (each against the physics measured "
                           f"just before and after it): median {statistics.median(v):.2f}x, {min(v):.2f}x to {max(v):.2f}x"
                           + (f"; the {len(st)} with the physics steady to {sw['steady_drift'] * 100:.0f} %: median "
                              f"{statistics.median(st):.2f}x, {min(st):.2f}x to {max(st):.2f}x" if st else ""))
            ins = sw.get("in_sweep_repeats", {}).get(name, [])
            if ins:
                summary.append(f"sweeps, {name}: wall / the limit measured in the sweep itself (its masters' stepping "
                               f"loops over the recording factor): median {statistics.median(ins):.2f}x, "
                               f"{min(ins):.2f}x to {max(ins):.2f}x")
        for stop in sorted({k[0] for k in best}):
            pp, bt = best.get((stop, "per-process")), best.get((stop, "batch"))
            if pp and bt:
                ins = (f", {bt['wall_over_in_sweep_limit']:.2f}x the limit measured in the sweep"
                       if "wall_over_in_sweep_limit" in bt else "")
                summary.append(f"sweeps, {stop:g} s runs on 2 workers: {pp['runs_per_s']:.1f} -> {bt['runs_per_s']:.1f} runs/s "
                               f"(batch path: {bt['wall_over_limit']:.2f}x the limit in wall time{ins}, target "
                               f"{2.0 if stop < 10 else 1.2:g}x), CPU {pp['cpu_over_physics']:.1f}x -> {bt['cpu_over_physics']:.2f}x the physics")
        L.append("")

    L += ["## Summary", ""] + [f"* {s}" for s in summary if s] + [""]
    MD.write_text("\n".join(L))
    C.progress(f"wrote {MD.relative_to(C.REPO)}")


def plot_scale(fl) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    n = [r["pairs"] for r in fl["by_instances"]]
    c = [r["cpu_median_s"] for r in fl["by_instances"]]
    ax[0].loglog(n, c, "o-", label="measured")
    ax[0].loglog(n, np.array(n) * c[-1] / n[-1], "k:", label="linear through N = 1000")
    ax[0].set_xlabel("car + damper pairs")
    ax[0].set_ylabel("CPU time for 1 s simulated [s]")
    ax[0].legend(fontsize=8)
    ax[0].grid(True, which="both", lw=0.3)
    t = [r["t_end"] for r in fl["by_time"]]
    ct = [r["cpu_median_s"] for r in fl["by_time"]]
    ax[1].plot(t, ct, "s-", label="1000 pairs")
    ax[1].plot([0] + t, [0] + list(np.array(t) * ct[-1] / t[-1]), "k:", label="linear")
    ax[1].set_xlabel("simulated time [s]")
    ax[1].set_ylabel("CPU time [s]")
    ax[1].legend(fontsize=8)
    ax[1].grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(C.OUT / "scale.png", dpi=110)


if __name__ == "__main__":
    sys.exit(main())
