"""The registry of per-run metrics: functions of the recorded time series, one float each.

Two sorts, one implementation each:

* **the master's** (``peak``, ``max``, ``min``, ``rms``, ``final``, ``settling_time``): computed
  by ``fmu-master`` itself (``--metric``, master/src/metrics.rs) from the run's recorded values,
  so a run whose series is not kept sends back its metrics, not its columns. Declared here with
  :func:`native` (their options, for the spec validator; the definitions are in the Rust);
* **numpy's**: a Python function of the recorded columns, registered with the names of its
  options that are *columns* (recorded outputs, ``component.variable``), so the spec validator
  knows what to record::

    @register("rms_wk", columns=("column",), options=("warmup",))
    def rms_wk(t, cols, column, warmup=0.0):
        ...

  Every function gets the time vector ``t``, the recorded columns ``cols`` (name -> array) and
  its options; it returns a float. The ride-comfort figures (python/mrfmu/sweeps/ride.py) are
  of this sort.

Either is used in a sweep spec as ``[metrics] a_b_rms = { kind = "rms", column = "car.a_b" }``.
Metrics must be deterministic functions of their inputs (no reductions whose order depends on
anything but the arrays), so a run gives the same bits wherever it runs.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Metric:
    name: str
    fn: Callable[..., float] | None   # None: computed by fmu-master (--metric)
    columns: tuple[str, ...]      # option names whose values are recorded columns
    options: tuple[str, ...]      # other accepted option names (with defaults in fn)
    doc: str


REGISTRY: dict[str, Metric] = {}


def register(name: str, columns: tuple[str, ...] = ("column",), options: tuple[str, ...] = ()):
    """Decorator: add ``fn(t, cols, **opts) -> float`` to the registry as ``name``."""
    def deco(fn):
        if name in REGISTRY:
            raise ValueError(f"metric `{name}` registered twice")
        REGISTRY[name] = Metric(name, fn, tuple(columns), tuple(options), (fn.__doc__ or "").strip())
        return fn
    return deco


def native(name: str, doc: str, options: tuple[str, ...] = ()) -> None:
    """Declare ``fmu-master --metric NAME=name:COLUMN[:OPTION=VALUE]`` as the metric ``name``
    (one recorded column, option ``column``)."""
    if name in REGISTRY:
        raise ValueError(f"metric `{name}` registered twice")
    REGISTRY[name] = Metric(name, None, ("column",), tuple(options), doc)


native("peak", "max |x| over the run.")
native("max", "max x over the run.")
native("min", "min x over the run.")
native("rms", "root mean square of the recorded samples (uniform grid: the time RMS; the "
       "squares summed in numpy's pairwise order).")
native("final", "value at the stop time.")
native("settling_time", "time from the start after which |x - x_final| stays within tolerance * "
       "max|x - x_final| (tolerance 0.02 by default; 0 if x never leaves the band; the stop time "
       "minus the start if it never settles before the last sample).", options=("tolerance",))


# the ride study's figures (rms_wk, rms_relative, mean): python/mrfmu/sweeps/ride.py
from . import ride  # noqa: E402,F401  (registers on import)
