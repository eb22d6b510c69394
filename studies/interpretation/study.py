#!/usr/bin/env python3
"""Which physical units did the paper mean for its printed Dahl parameters?

Printed (no units): u = 0.3 V, k_d = 5, k_wa = 80, k_wb = 80, rho = 10.
Model:  F = k_d*v + (k_wa + k_wb*u)*w ,   dw/dt = rho*(v - |v| w)
Plant:  quarter car, eq. (3) with the dissipative sign of docs/contract.md.

For every candidate unit interpretation this script computes
  1. the bench loop (piston x = 5 cm * sin(2*pi*1 Hz*t)): max force, force change
     per volt, whether the F-v loop has "hysteresis at low speed, almost linear at
     high speed" (w saturates), and the effective (secant) damping F(v_max)/v_max;
  2. the quarter-car response to a 5 cm square bump at 0/1/2 V for several bump
     widths: peak body displacement, its reduction, settling time and its reduction.

Run:  .venv/bin/python studies/interpretation/study.py
Writes PNGs into studies/interpretation/out/ and prints markdown tables.
"""
import os
import sys
import time
from multiprocessing import Pool

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "out")

# ----------------------------------------------------------------- plant (paper)
MB, MW, K, KT = 342.0, 38.0, 12500.0, 76000.0
H = 0.05            # bump height [m] ("5 cm square pulse")
T0 = 0.5            # bump leading edge used in the study [s]
T_AFTER = 8.0      # simulated time after the trailing edge [s]
TAIL = 3.0          # final-value window at the end of the run [s]
RTOL, ATOL = 1e-10, 1e-12
MAX_STEP = 0.01     # [s]; integration is piecewise between road edges
DT_OUT = 1e-3       # output grid [s] (dense output of DOP853)

# paper's headline (against 0 V): peak reduction [%], settling-time reduction [s]
PAPER = {"red1": 6.25, "red2": 11.25, "dts1": 0.72, "dts2": 1.41}

# ----------------------------------------------------------------- candidates
# printed numbers (k_d, k_wa, k_wb, rho) = (5, 80, 80, 10) read with force unit Ff [N]
# and length unit Lf [m]:  k_d -> 5*Ff/Lf N.s/m, k_w -> 80*Ff N (N/V), rho -> 10/Lf 1/m
def interp(Ff, Lf):
    return (5.0 * Ff / Lf, 80.0 * Ff, 80.0 * Ff, 10.0 / Lf)


CANDIDATES = {
    "a  SI (N, m)":        interp(1.0, 1.0),
    "b  daN, m":           interp(10.0, 1.0),
    "c  N, cm":            interp(1.0, 0.01),
    "d  N, mm":            interp(1.0, 0.001),
    "e  daN, cm":          interp(10.0, 0.01),
    "f  daN, mm":          interp(10.0, 0.001),
    # mixed (not one consistent unit system), for completeness:
    "g  c with k_w in daN":      (500.0, 800.0, 800.0, 1000.0),
    "h  c with k_wb=800 (bench)": (500.0, 80.0, 800.0, 1000.0),
}
NO_QC = {"f  daN, mm"}   # 16 kN at 0.3 m/s on the bench: not simulated in the car
SHORT = {"g  c with k_w in daN", "h  c with k_wb=800 (bench)"}  # only widths 1 s, step
CHOSEN = "c  N, cm"
DEFAULT_W = 2.0      # recommended default bump width [s]
FINE_WIDTHS = [0.4, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
WIDTHS = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0, None]     # None = step ("long" bump)
VOLTS = [0.0, 1.0, 2.0]


# ----------------------------------------------------------------- bench
def bench(p, u, A=0.05, f=1.0, cycles=3, n=4001):
    """Prescribed piston displacement x = A sin(2 pi f t); returns last cycle."""
    kd, kwa, kwb, rho = p
    om = 2 * np.pi * f

    def rhs(t, y):
        v = A * om * np.cos(om * t)
        return [rho * (v - abs(v) * y[0])]

    Tc = 1.0 / f
    t_eval = np.linspace((cycles - 1) * Tc, cycles * Tc, n)
    s = solve_ivp(rhs, (0, cycles * Tc), [0.0], method="DOP853", rtol=RTOL,
                  atol=ATOL, max_step=Tc / 400, t_eval=t_eval)
    t = s.t
    w = s.y[0]
    x = A * np.sin(om * t)
    v = A * om * np.cos(om * t)
    F = kd * v + (kwa + kwb * u) * w
    return t, x, v, w, F


def bench_metrics(p):
    res = {}
    vmax = 0.05 * 2 * np.pi
    for u in (0.0, 0.3, 1.0, 2.0):
        t, x, v, w, F = bench(p, u)
        hi = np.abs(v) > 0.5 * vmax
        i03 = np.argmin(np.abs(v - 0.3))   # a point where v = +0.3 m/s
        res[u] = dict(Fmax=F.max(), F03=F[i03], wmin_hi=np.min(np.abs(w[hi])),
                      # force jump at reversal (loop width at v = 0)
                      width0=2 * (p[1] + p[2] * u) * np.abs(w[np.argmin(np.abs(v))]),
                      secant=F.max() / vmax)
    return res


# ----------------------------------------------------------------- quarter car
def quarter_car(p, u, width, t0=T0, t_after=T_AFTER):
    kd, kwa, kwb, rho = p
    fw = kwa + kwb * u

    def rhs(t, y, zr):
        zb, vb, zw, vw, w = y
        v = vb - vw
        F = kd * v + fw * w
        s = K * (zb - zw)
        return [vb, (-s - F) / MB, vw, (s + F - KT * (zw - zr)) / MW,
                rho * (v - abs(v) * w)]

    if width is None:
        edges, zrs = [0.0, t0, t0 + t_after], [0.0, H]
    else:
        edges, zrs = [0.0, t0, t0 + width, t0 + width + t_after], [0.0, H, 0.0]
    y = np.zeros(5)
    T, Y = [], []
    for (a, b), zr in zip(zip(edges[:-1], edges[1:]), zrs):
        te = a + DT_OUT * np.arange(int((b - a) / DT_OUT) + 1)
        te = np.append(te[te < b - 1e-12], b)
        s = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=RTOL, atol=ATOL,
                      max_step=MAX_STEP, t_eval=te, args=(zr,))
        if not s.success:
            raise RuntimeError(s.message)
        T.append(s.t[:-1]); Y.append(s.y[:, :-1])
        y = s.y[:, -1]
    T.append(np.array([edges[-1]])); Y.append(y[:, None])
    return np.concatenate(T), np.concatenate(Y, axis=1)


def settling(t, zb, frac, t0=T0, ref=None):
    """Last time |z_b - z_final| > frac*max|z_b|, measured from the leading edge.
    z_final = mean of z_b over the last TAIL seconds of the run (the Dahl element
    leaves a small static offset and, at 1-2 V, a tiny slowly decaying wheel-hop
    ripple, so the band is centred on the actual rest position, not on the road).
    Returns inf if the band is still left during the last TAIL seconds."""
    tail = t > t[-1] - TAIL
    zf = np.mean(zb[tail]) if ref is None else ref
    thr = frac * np.max(np.abs(zb))
    out = np.nonzero(np.abs(zb - zf) > thr)[0]
    if len(out) == 0:
        return 0.0
    i = out[-1]
    if t[i] > t[-1] - TAIL:
        return np.inf   # not settled within the run
    e0, e1 = abs(zb[i] - zf) - thr, abs(zb[i + 1] - zf) - thr
    ti = t[i] + (t[i + 1] - t[i]) * e0 / (e0 - e1)
    return ti - t0


def qc_metrics(job):
    name, p, u, width = job[:4]
    t_after = job[4] if len(job) > 4 else T_AFTER
    t, y = quarter_car(p, u, width, t_after=t_after)
    zb = y[0]
    ipk = np.argmax(np.abs(zb))
    last = t > t[-1] - 1.0
    F = p[0] * (y[1] - y[3]) + (p[1] + p[2] * u) * y[4]
    keep = slice(None, None, 10)
    return (name, u, width, dict(
        peak=zb[ipk], t_peak=t[ipk] - T0,
        ts5=settling(t, zb, 0.05), ts2=settling(t, zb, 0.02),
        ts5_road=settling(t, zb, 0.05, ref=H if width is None else 0.0),
        z_end=np.mean(zb[t > t[-1] - TAIL]), tail_pp=np.ptp(zb[last]),
        xrel_max=np.max(np.abs(y[0] - y[2])), vrel_max=np.max(np.abs(y[1] - y[3])),
        Fmax=np.max(np.abs(F)), traj=(t[keep], zb[keep], y[2][keep])))


def wlabel(w):
    return "step" if w is None else f"{w:g}"


def fmt_ts(x):
    return "n.s." if not np.isfinite(x) else f"{x:.2f}"


def fmt_d(a, b):
    return "-" if not (np.isfinite(a) and np.isfinite(b)) else f"{a - b:+.2f}"


def qc_table(R, names, widths, PRINT=print):
    PRINT("| cand | width s | peak 0/1/2V cm | red. 1V % | red. 2V % | t_s(5%) 0/1/2V s "
          "| dt_s5 1V | dt_s5 2V | t_s(2%) 0/1/2V s | dt_s2 1V | dt_s2 2V | tail p-p 0/1/2V mm |")
    PRINT("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in names:
        for w in widths:
            r0, r1, r2 = (R[(n, u, w)] for u in VOLTS)
            pk = [abs(r["peak"]) for r in (r0, r1, r2)]
            red1 = 100 * (pk[0] - pk[1]) / pk[0]
            red2 = 100 * (pk[0] - pk[2]) / pk[0]
            PRINT(f"| {n} | {wlabel(w)} | {pk[0]*100:.2f}/{pk[1]*100:.2f}/{pk[2]*100:.2f} "
                  f"| {red1:.2f} | {red2:.2f} "
                  f"| {'/'.join(fmt_ts(r['ts5']) for r in (r0, r1, r2))} "
                  f"| {fmt_d(r0['ts5'], r1['ts5'])} | {fmt_d(r0['ts5'], r2['ts5'])} "
                  f"| {'/'.join(fmt_ts(r['ts2']) for r in (r0, r1, r2))} "
                  f"| {fmt_d(r0['ts2'], r1['ts2'])} | {fmt_d(r0['ts2'], r2['ts2'])} "
                  f"| {'/'.join(format(r['tail_pp']*1000, '.1f') for r in (r0, r1, r2))} |")
    PRINT("\npaper (against 0 V): peak reduction 6.25 % (1 V) / 11.25 % (2 V); "
          "damping-time reduction 0.72 s / 1.41 s.  n.s. = still outside the band "
          f"in the last {TAIL:g} s of the run.\n")


def main():
    t_start = time.time()
    os.makedirs(OUT, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(CANDIDATES)

    # ------------------------------------------------------------- bench table
    print("## Bench: piston x = 5 cm sin(2 pi 1 Hz t), v_max = 0.314 m/s (3rd cycle)\n")
    print("| cand | k_d N.s/m | k_wa N | k_wb N/V | rho 1/m | rho*A | Fmax 0V N | Fmax 0.3V "
          "| Fmax 1V | dF 0->1V | Fmax 2V | min abs(w) for abs(v)>v_max/2 | viscous share of Fmax 0V "
          "| secant F/v at v_max 0/1/2V N.s/m |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, p in CANDIDATES.items():
        m = bench_metrics(p)
        vs = p[0] * 0.05 * 2 * np.pi / m[0.0]["Fmax"]
        print(f"| {name} | {p[0]:g} | {p[1]:g} | {p[2]:g} | {p[3]:g} | {p[3]*0.05:g} "
              f"| {m[0.0]['Fmax']:.0f} | {m[0.3]['Fmax']:.0f} | {m[1.0]['Fmax']:.0f} "
              f"| {m[1.0]['Fmax']-m[0.0]['Fmax']:.0f} | {m[2.0]['Fmax']:.0f} "
              f"| {m[0.0]['wmin_hi']:.2f} | {vs:.2f} | {m[0.0]['secant']:.0f}/"
              f"{m[1.0]['secant']:.0f}/{m[2.0]['secant']:.0f} |")
    print()

    fig, axs = plt.subplots(2, len(names), figsize=(3.0 * len(names), 6.4))
    for j, name in enumerate(names):
        for u in (0.0, 0.3, 1.0, 2.0):
            t, x, v, w, F = bench(CANDIDATES[name], u)
            axs[0, j].plot(v, F, label=f"{u:g} V")
            axs[1, j].plot(x * 100, F)
        axs[0, j].set_title(name, fontsize=8)
        axs[0, j].set_xlabel("v [m/s]"); axs[1, j].set_xlabel("x [cm]")
        axs[0, j].grid(alpha=.3); axs[1, j].grid(alpha=.3)
    axs[0, 0].set_ylabel("F [N]"); axs[1, 0].set_ylabel("F [N]")
    axs[0, 0].legend(fontsize=7)
    fig.suptitle("Bench loops, x = 5 cm sin(2 pi t): F-v (top), F-x (bottom)")
    fig.tight_layout(); fig.savefig(os.path.join(OUT, "bench_loops.png"), dpi=100)
    plt.close(fig)

    # ------------------------------------------------------------- quarter car
    qnames = [n for n in names if n not in NO_QC]
    widths_of = {n: ([1.0, None] if n in SHORT else WIDTHS) for n in qnames}
    jobs = [(n, CANDIDATES[n], u, w) for n in qnames for w in widths_of[n] for u in VOLTS]
    jobs.sort(key=lambda j: j[0] in SHORT or j[0].startswith("a"), reverse=True)
    jobs += [(CHOSEN, CANDIDATES[CHOSEN], u, w) for w in FINE_WIDTHS
             if w not in WIDTHS for u in VOLTS]
    # robustness of the settling numbers to the run length (final-value window)
    jobs += [("len+6s", CANDIDATES[CHOSEN], u, DEFAULT_W, T_AFTER + 6.0) for u in VOLTS]
    with Pool(min(2, os.cpu_count() or 1)) as pool:
        res = pool.map(qc_metrics, jobs, chunksize=1)
    R = {(n, u, w): r for n, u, w, r in res}

    print(f"## Quarter car, 5 cm square bump, leading edge t = {T0} s, run to "
          f"{T_AFTER:g} s after the trailing edge; settling time from the leading edge\n")
    qc_table(R, [n for n in qnames if n not in SHORT], WIDTHS)
    qc_table(R, [n for n in qnames if n in SHORT], [1.0, None])
    print(f"## Chosen interpretation {CHOSEN}: bump-width scan\n")
    qc_table(R, [CHOSEN], sorted(set(FINE_WIDTHS) | {w for w in WIDTHS if w}) + [None])
    print(f"## Run-length check ({CHOSEN}, width {DEFAULT_W:g} s, run {T_AFTER+6:g} s after the edge)\n")
    qc_table(R, ["len+6s"], [DEFAULT_W])
    print(f"## {CHOSEN}: 5 % settling with the band centred on the road level (0, or H for the step)\n")
    print("| width s | t_s5,road 0/1/2V s | dt 1V | dt 2V |")
    print("|---|---|---|---|")
    for w in sorted(set(FINE_WIDTHS) | {w for w in WIDTHS if w}) + [None]:
        r0, r1, r2 = (R[(CHOSEN, u, w)]["ts5_road"] for u in VOLTS)
        print(f"| {wlabel(w)} | {fmt_ts(r0)}/{fmt_ts(r1)}/{fmt_ts(r2)} | {fmt_d(r0, r1)} | {fmt_d(r0, r2)} |")
    print()

    print(f"## Physical indicators, width {DEFAULT_W:g} s (g, h: 1 s)\n")
    print("| cand | u V | max abs x_rel cm | max abs v_rel m/s | max abs F N | z_final mm |")
    print("|---|---|---|---|---|---|")
    for n in qnames:
        for u in VOLTS:
            r = R[(n, u, DEFAULT_W if DEFAULT_W in widths_of[n] else 1.0)]
            print(f"| {n} | {u:g} | {r['xrel_max']*100:.2f} | {r['vrel_max']:.2f} "
                  f"| {r['Fmax']:.0f} | {r['z_end']*1000:.2f} |")
    print()

    # ------------------------------------------------------------- plots
    for w in (DEFAULT_W, None):
        fig, axs = plt.subplots(2, 4, figsize=(16, 7), sharex=True)
        for ax, n in zip(axs.flat, qnames):
            ww = w if (n, 0.0, w) in R else 1.0
            for u in VOLTS:
                t, zb, zw = R[(n, u, ww)]["traj"]
                ax.plot(t, zb * 100, label=f"{u:g} V")
            ax.set_title(n + ("" if ww == w else " (width 1 s)"), fontsize=9); ax.grid(alpha=.3); ax.set_xlim(0, 10)
            ax.set_xlabel("t [s]"); ax.set_ylabel("z_b [cm]")
        axs.flat[0].legend()
        for ax in list(axs.flat)[len(qnames):]:
            ax.axis("off")
        fig.suptitle(f"Body displacement, 5 cm bump, width {wlabel(w)} s, leading edge {T0} s")
        fig.tight_layout()
        fig.savefig(os.path.join(OUT, f"body_width_{wlabel(w)}.png"), dpi=90)
        plt.close(fig)

    fig, axs = plt.subplots(1, 2, figsize=(13, 4.5))
    for u in VOLTS:
        r = R[(CHOSEN, u, DEFAULT_W)]
        t, zb, zw = r["traj"]
        axs[0].plot(t, zb * 100, label=f"{u:g} V: peak {r['peak']*100:.2f} cm, "
                    f"t_s5 {fmt_ts(r['ts5'])} s, t_s2 {fmt_ts(r['ts2'])} s")
        axs[1].plot(t, zb * 100)
    axs[0].set_xlim(0, 10); axs[1].set_xlim(2.5, 12); axs[1].set_ylim(-0.5, 0.5)
    for ax in axs:
        ax.grid(alpha=.3); ax.set_xlabel("t [s]"); ax.set_ylabel("z_b [cm]")
    pk0 = abs(R[(CHOSEN, 0.0, DEFAULT_W)]["peak"]) * 100
    for f_ in (0.05, 0.02):
        axs[1].axhline(f_ * pk0, color="k", lw=.6, ls="--")
        axs[1].axhline(-f_ * pk0, color="k", lw=.6, ls="--")
    axs[0].legend(fontsize=8)
    axs[0].set_title(f"default {CHOSEN}: k_d=500, k_wa=80, k_wb=80, rho=1000; bump 5 cm, "
                     f"{T0} s + {DEFAULT_W:g} s", fontsize=9)
    axs[1].set_title("tail, with 5 % / 2 % of the 0 V peak (dashed)", fontsize=9)
    fig.tight_layout(); fig.savefig(os.path.join(OUT, "default_scenario.png"), dpi=100)
    plt.close(fig)

    print(f"(runtime {time.time()-t_start:.0f} s)")
    return R


if __name__ == "__main__":
    main()
