"""The ride study's metrics (scripts/paper/ride_metrics.py) and a reduced study run.

* ``W_k`` from the filter definition against the weighting factors tabulated in
  ISO 2631-1:1997 (Table 3, vertical, 1-80 Hz one-third-octave centres): within 1 %
  (measured: 0.28 % at worst, at 80 Hz); the digital filter (bilinear, 1 kHz) on sines: within 1 % of the
  analog gain from 1 to 16 Hz;
* RMS, peak and the H1 transmissibility of a known linear system (a first-order low-pass,
  within 3 % below its corner);
* a reduced study (class C, 20 m/s, passive / MR 0 V / skyhook, 6 s): finite metrics, the same
  numbers for the same seed, other numbers for another seed, the MR damper at 0 V draws no
  coil power and the skyhook law does.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from paper import ride, ride_metrics as rm

#: ISO 2631-1:1997 Table 3, W_k (x 1000 in the standard), Hz -> factor
WK_TABLE = {1.0: 0.482, 1.25: 0.484, 1.6: 0.494, 2.0: 0.531, 2.5: 0.631, 3.15: 0.804,
            4.0: 0.967, 5.0: 1.039, 6.3: 1.054, 8.0: 1.036, 10.0: 0.988, 12.5: 0.902,
            16.0: 0.768, 20.0: 0.636, 25.0: 0.513, 31.5: 0.405, 40.0: 0.314, 50.0: 0.246,
            63.0: 0.186, 80.0: 0.132}


def test_wk_matches_the_standards_table():
    for f, w in WK_TABLE.items():
        got = abs(rm.wk_response(f))
        assert abs(got / w - 1) <= 0.01, f"{f} Hz: {got:.4f} vs {w}"


def test_wk_filter_weights_sines_like_the_analog_filter():
    fs = 1000.0
    t = np.arange(0, 20, 1 / fs)
    for f in (1.0, 2.0, 4.0, 8.0, 16.0):
        x = np.sin(2 * np.pi * f * t)
        y = rm.wk_filter(x, fs)
        gain = rm.rms(y[t >= 10]) / rm.rms(x[t >= 10])
        assert abs(gain / abs(rm.wk_response(f)) - 1) <= 0.01, f


def test_rms_peak_and_transmissibility():
    assert rm.rms([3.0, -4.0]) == pytest.approx(np.sqrt(12.5))
    assert rm.peak([0.1, -0.7, 0.3]) == 0.7
    fs, fc = 1000.0, 5.0
    x = np.random.default_rng(0).standard_normal(200_000)
    a = np.exp(-2 * np.pi * fc / fs)
    y = lfilter([1 - a], [1, -a], x)
    f, tr = rm.transmissibility(x, y, fs)
    sel = (f > 0.5) & (f < 3.0)
    exact = np.abs((1 - a) / (1 - a * np.exp(-2j * np.pi * f[sel] / fs)))
    assert np.max(np.abs(tr[sel] / exact - 1)) < 0.03


@pytest.fixture(scope="module")
def reduced():
    cfgs = [c for c in ride.configs() if c.label in ("passive", "MR 0 V", "skyhook")]
    kw = dict(t_end=6.0, h=1e-3, workers=2, classes=((3, "C"),), speeds=(20.0,), cfgs=cfgs,
              keep_runs=False)
    return ride.study(seed=1, **kw)[0], ride.study(seed=1, **kw)[0], ride.study(seed=2, **kw)[0]


def test_reduced_study_is_reproducible_from_its_seed(reduced):
    a, b, c = reduced
    assert [r["config"] for r in a] == ["passive", "MR 0 V", "skyhook"]
    assert a == b
    assert all(ra["rms_a_w"] != rc["rms_a_w"] for ra, rc in zip(a, c))
    for r in a:
        for k, v in r.items():
            if k.startswith(("rms", "peak", "mean")):
                assert np.isfinite(v) and v >= 0, (r["config"], k, v)
    by = {r["config"]: r for r in a}
    assert by["passive"]["mean_p_coil"] == 0.0 and by["MR 0 V"]["mean_p_coil"] == 0.0
    assert by["skyhook"]["mean_p_coil"] > 0.0
    # the W_k weighting lowers the RMS of a car's body acceleration (power near the 1 Hz body
    # mode, weighted ~0.5)
    assert all(r["rms_a_w"] < r["rms_a_b"] for r in a)


def test_headline_picks_the_lowest_weighted_acceleration(reduced):
    rows = reduced[0]
    head = ride.headline(rows)
    assert len(head) == 1
    best = min((r for r in rows if r["config"] in ride.LAW_LABELS), key=lambda r: r["rms_a_w"])
    assert head[0]["best"] == best["config"] == "skyhook"
    overall = min((r for r in rows if r["config"] != "passive"), key=lambda r: r["rms_a_w"])
    assert head[0]["best_overall"] == overall["config"]
    base = next(r for r in rows if r["config"] == "passive")
    assert head[0]["d_rms_a_w_pct"] == pytest.approx(100 * (best["rms_a_w"] / base["rms_a_w"] - 1))
