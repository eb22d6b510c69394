"""A sweep spec (TOML or YAML): read, validate against the system's FMUs, expand into runs.

Layout (studies/sweeps/example.toml is a complete example; docs/sweeps.md the reference)::

    name = "example"            # optional
    seed = 2026                 # seeds the random sample (required when [random] is given)
    [system]                    # an SSP ...
    ssp = "dist/quarter_car_mr_damper.ssp"
    # ... or FMUs and connections:
    # fmus = { car = "dist/quarter_car.fmu", damper = "dist/mr_damper.fmu" }
    # connections = ["car.v_rel -> damper.v_rel", "damper.F -> car.F_d"]
    [simulation]
    stop = 1.5                  # [s]; start (default 0), step [s], interpolation (zoh|ramp)
    step = 1e-3
    [parameters]                # the same value in every run
    "car.road" = 1
    [grid]                      # full factorial: every combination
    "damper.u" = [0.0, 1.0, 2.0]
    [random]                    # `samples` draws per grid point, seeded by (seed, run index)
    samples = 4
    "damper.rho" = { uniform = [500.0, 2000.0] }
    [metrics]                   # name = { kind = <registry name>, column = "comp.var", ... }
    z_b_peak = { kind = "peak", column = "car.z_b" }
    [output]
    timeseries = false          # also keep every run's recorded time series
    record = ["car.a_b"]        # extra columns to record (the metrics' columns always are)

Every axis (``parameters``, ``grid``, ``random``) is a generic ``<instance>.<variable>`` of the
system: a control law, a road class, a speed or a road seed are parameters of the FMU
instances that have them. Values are checked for type (Real, Integer, Boolean) here; ranges
are the FMU's business (an out-of-range value is a failed run, recorded with the FMU's
message). Every error names the field: ``SpecError("grid.\\"damper.uu\\": ...")``.
"""
from __future__ import annotations

import hashlib
import io
import itertools
import json
import math
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import metrics as metric_registry

TOP_KEYS = {"name", "seed", "system", "simulation", "parameters", "grid", "random", "metrics", "output"}
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "integers", "choice")


class SpecError(ValueError):
    """A bad sweep spec; the message starts with the field."""


@dataclass(frozen=True)
class Variable:
    name: str
    type: str            # Real, Integer, Enumeration, Boolean, String
    causality: str
    variability: str


@dataclass
class Spec:
    path: Path
    name: str
    seed: int
    system_args: list[str]            # fmu-master arguments naming the system
    system_files: list[Path]
    instances: dict[str, dict[str, Variable]]
    start: float
    stop: float
    step: float
    interpolation: str
    parameters: dict[str, object]
    grid: dict[str, list]
    random: dict[str, tuple[str, list]]
    samples: int
    metrics: dict[str, dict]
    record: list[str]
    timeseries: bool
    raw: dict = field(repr=False, default_factory=dict)

    @property
    def n_runs(self) -> int:
        return math.prod(len(v) for v in self.grid.values()) * self.samples

    def digest(self) -> str:
        """Hash of everything that defines the runs' results (resume refuses another spec)."""
        blob = json.dumps({"raw": self.raw, "files": [hashlib.sha256(p.read_bytes()).hexdigest() for p in self.system_files]},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def axes(self) -> list[str]:
        return list(self.grid) + [k for k in self.random if k not in self.grid]

    def runs(self):
        """Every run as ``(run_id, {name: value})``: grid-major, then sample index; the random
        draws of run ``i`` come from ``SeedSequence([seed, i])`` alone (any order, any worker)."""
        names = list(self.grid)
        run_id = 0
        for combo in itertools.product(*(self.grid[n] for n in names)):
            for _ in range(self.samples):
                p = dict(zip(names, combo))
                if self.random:
                    rng = np.random.default_rng(np.random.SeedSequence([self.seed, run_id]))
                    for n, (dist, args) in self.random.items():
                        p[n] = draw(rng, dist, args)
                yield run_id, p
                run_id += 1


def draw(rng, dist: str, args: list):
    if dist == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if dist == "loguniform":
        return float(math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))))
    if dist == "normal":
        return float(rng.normal(args[0], args[1]))
    if dist == "integers":
        return int(rng.integers(args[0], args[1], endpoint=True))
    if dist == "choice":
        return args[int(rng.integers(0, len(args)))]
    raise AssertionError(dist)


def _read_file(path: Path) -> dict:
    text = path.read_text()
    if path.suffix.lower() == ".toml":
        import tomllib
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise SpecError(f"{path}: not valid TOML: {e}") from None
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise SpecError(f"{path}: not valid YAML: {e}") from None
        if not isinstance(data, dict):
            raise SpecError(f"{path}: the top level must be a mapping")
        return data
    raise SpecError(f"{path}: a sweep spec is a .toml or .yaml file")


def _variables(md_xml: bytes, where: str) -> dict[str, Variable]:
    root = ET.fromstring(md_xml)
    out = {}
    for sv in root.iter("ScalarVariable"):
        kind = next((c.tag for c in sv if c.tag in ("Real", "Integer", "Enumeration", "Boolean", "String")), "?")
        out[sv.get("name")] = Variable(sv.get("name"), kind, sv.get("causality", "local"), sv.get("variability", "continuous"))
    if not out:
        raise SpecError(f"{where}: modelDescription.xml declares no variable")
    return out


def _fmu_variables(data: bytes, where: str) -> dict[str, Variable]:
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            return _variables(z.read("modelDescription.xml"), where)
    except (zipfile.BadZipFile, KeyError) as e:
        raise SpecError(f"{where}: not an FMU ({e})") from None


def _ssp_instances(path: Path, field_name: str) -> dict[str, dict[str, Variable]]:
    try:
        z = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as e:
        raise SpecError(f"{field_name}: {path} is not an SSP archive ({e})") from None
    with z:
        try:
            ssd = ET.fromstring(z.read("SystemStructure.ssd"))
        except KeyError:
            raise SpecError(f"{field_name}: {path} has no SystemStructure.ssd") from None
        out = {}
        for c in ssd.iter():
            if c.tag.endswith("}Component") and c.get("source"):
                src = c.get("source")
                try:
                    data = z.read(src)
                except KeyError:
                    raise SpecError(f"{field_name}: {path}: component {c.get('name')} source {src} is not in the archive") from None
                out[c.get("name")] = _fmu_variables(data, f"{field_name}: {path}!{src}")
        return out


def _resolve(p, spec_dir: Path, field_name: str) -> Path:
    if not isinstance(p, str) or not p:
        raise SpecError(f"{field_name}: expected a file path, got {p!r}")
    for base in (Path.cwd(), spec_dir):
        q = (base / p).resolve()
        if q.is_file():
            return q
    raise SpecError(f"{field_name}: file {p} not found (relative paths: to the current directory, then to the spec's)")


def _number(x, field_name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise SpecError(f"{field_name}: expected a finite number, got {x!r}")
    return x


def _check_value(x, var: Variable, field_name: str):
    if var.type == "Real":
        return _number(x, field_name)
    if var.type in ("Integer", "Enumeration"):
        if isinstance(x, bool) or not isinstance(x, int):
            raise SpecError(f"{field_name}: {var.name} is an {var.type} variable, got {x!r}")
        if not -2**31 <= x < 2**31:
            raise SpecError(f"{field_name}: {x} does not fit a 32-bit Integer")
        return x
    if var.type == "Boolean":
        if not isinstance(x, bool):
            raise SpecError(f"{field_name}: {var.name} is a Boolean variable, got {x!r}")
        return x
    raise SpecError(f"{field_name}: {var.name} is a {var.type} variable: only Real, Integer and Boolean can be swept")


def _lookup(instances, name, field_name: str, settable: bool) -> Variable:
    if not isinstance(name, str) or "." not in name:
        raise SpecError(f"{field_name}: `{name}` is not `<instance>.<variable>`")
    inst, var = name.split(".", 1)
    if inst not in instances:
        raise SpecError(f"{field_name}: the system has no instance `{inst}` (instances: {', '.join(instances)})")
    v = instances[inst].get(var)
    if v is None:
        raise SpecError(f"{field_name}: instance `{inst}` has no variable `{var}`")
    if settable and not (v.causality in ("parameter", "input") and v.variability != "constant"):
        raise SpecError(f"{field_name}: {name} is not a parameter or input (causality {v.causality}, variability {v.variability})")
    return v


def _table(raw: dict, key: str) -> dict:
    v = raw.get(key, {})
    if not isinstance(v, dict):
        raise SpecError(f"{key}: expected a table, got {type(v).__name__}")
    return v


def _unknown(d: dict, allowed, where: str):
    for k in d:
        if k not in allowed:
            raise SpecError(f"{where}{k}: unknown field (allowed: {', '.join(sorted(allowed))})")


def load(path) -> Spec:
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such spec file")
    raw = _read_file(path)
    return validate(raw, path)


def validate(raw: dict, path: Path) -> Spec:
    spec_dir = path.parent
    _unknown(raw, TOP_KEYS, "")
    name = raw.get("name", path.stem)
    if not isinstance(name, str):
        raise SpecError(f"name: expected a string, got {name!r}")

    # system
    system = _table(raw, "system")
    if not system:
        raise SpecError("system: missing (give system.ssp, or system.fmus and system.connections)")
    _unknown(system, {"ssp", "fmus", "connections"}, "system.")
    if "ssp" in system:
        if "fmus" in system:
            raise SpecError("system: give either ssp or fmus (+ connections), not both")
        ssp = _resolve(system["ssp"], spec_dir, "system.ssp")
        instances = _ssp_instances(ssp, "system.ssp")
        system_args, files = [str(ssp)], [ssp]
        if "connections" in system:
            raise SpecError("system.connections: only with system.fmus (an SSP has its own)")
    else:
        fmus = system.get("fmus")
        if not isinstance(fmus, dict) or not fmus:
            raise SpecError("system.fmus: expected a table instance = \"file.fmu\"")
        instances, system_args, files = {}, [], []
        for inst, f in fmus.items():
            if "." in inst or not inst:
                raise SpecError(f"system.fmus.{inst}: an instance name has no dot")
            p = _resolve(f, spec_dir, f"system.fmus.{inst}")
            instances[inst] = _fmu_variables(p.read_bytes(), f"system.fmus.{inst}")
            system_args += ["--fmu", f"{inst}={p}"]
            files.append(p)
        conns = system.get("connections", [])
        if not isinstance(conns, list):
            raise SpecError("system.connections: expected a list of \"a.y -> b.u\"")
        for k, c in enumerate(conns):
            fld = f"system.connections[{k}]"
            parts = [s.strip() for s in str(c).replace("->", "=").split("=")] if isinstance(c, str) else []
            if len(parts) != 2:
                raise SpecError(f"{fld}: expected \"a.y -> b.u\", got {c!r}")
            a = _lookup(instances, parts[0], fld, settable=False)
            b = _lookup(instances, parts[1], fld, settable=True)
            if a.causality != "output" or b.causality != "input":
                raise SpecError(f"{fld}: {parts[0]} must be an output and {parts[1]} an input")
            system_args += ["--connect", f"{parts[0]}={parts[1]}"]

    # simulation
    sim = _table(raw, "simulation")
    _unknown(sim, {"start", "stop", "step", "interpolation"}, "simulation.")
    for k in ("stop", "step"):
        if k not in sim:
            raise SpecError(f"simulation.{k}: missing")
    start = float(_number(sim.get("start", 0.0), "simulation.start"))
    stop = float(_number(sim["stop"], "simulation.stop"))
    step = float(_number(sim["step"], "simulation.step"))
    if not step > 0:
        raise SpecError(f"simulation.step: must be > 0, got {step}")
    if not stop > start:
        raise SpecError(f"simulation.stop: must be > start ({start}), got {stop}")
    interpolation = sim.get("interpolation", "zoh")
    if interpolation not in ("zoh", "ramp"):
        raise SpecError(f"simulation.interpolation: zoh or ramp, got {interpolation!r}")

    # axes
    parameters = {}
    for n, x in _table(raw, "parameters").items():
        parameters[n] = _check_value(x, _lookup(instances, n, f'parameters."{n}"', True), f'parameters."{n}"')
    grid = {}
    for n, xs in _table(raw, "grid").items():
        fld = f'grid."{n}"'
        var = _lookup(instances, n, fld, True)
        if not isinstance(xs, list) or not xs:
            raise SpecError(f"{fld}: expected a non-empty list of values, got {xs!r}")
        grid[n] = [_check_value(x, var, f"{fld}[{k}]") for k, x in enumerate(xs)]
        if n in parameters:
            raise SpecError(f"{fld}: also in [parameters]")
    rnd = dict(_table(raw, "random"))
    samples = rnd.pop("samples", 1 if not rnd else None)
    if samples is None:
        raise SpecError("random.samples: missing (draws per grid point)")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise SpecError(f"random.samples: expected an integer >= 1, got {samples!r}")
    random = {}
    for n, d in rnd.items():
        fld = f'random."{n}"'
        var = _lookup(instances, n, fld, True)
        if n in grid or n in parameters:
            raise SpecError(f"{fld}: also in [grid] or [parameters]")
        if not isinstance(d, dict) or len(d) != 1 or next(iter(d)) not in DISTRIBUTIONS:
            raise SpecError(f"{fld}: expected one of {{ {' | '.join(f'{x} = [...]' for x in DISTRIBUTIONS)} }}, got {d!r}")
        dist, args = next(iter(d.items()))
        fld = f"{fld}.{dist}"
        if not isinstance(args, list):
            raise SpecError(f"{fld}: expected a list, got {args!r}")
        if dist == "choice":
            if not args:
                raise SpecError(f"{fld}: empty list")
            args = [_check_value(x, var, f"{fld}[{k}]") for k, x in enumerate(args)]
        else:
            if len(args) != 2:
                raise SpecError(f"{fld}: expected [a, b], got {args!r}")
            a, b = (_number(x, f"{fld}[{k}]") for k, x in enumerate(args))
            if dist == "integers":
                if var.type not in ("Integer", "Enumeration") or not all(isinstance(x, int) for x in args) or a > b:
                    raise SpecError(f"{fld}: integers = [lo, hi] (lo <= hi, integers) for an Integer variable, got {args!r} for {var.type} {n}")
            elif var.type != "Real":
                raise SpecError(f"{fld}: {dist} draws Reals, {n} is {var.type}")
            elif dist == "normal" and not b > 0:
                raise SpecError(f"{fld}: the standard deviation must be > 0, got {b}")
            elif dist in ("uniform", "loguniform") and not a < b:
                raise SpecError(f"{fld}: expected a < b, got {args!r}")
            elif dist == "loguniform" and not a > 0:
                raise SpecError(f"{fld}: loguniform needs a > 0, got {a}")
        random[n] = (dist, args)
    seed = raw.get("seed")
    if random and seed is None:
        raise SpecError("seed: missing (a [random] sample needs it)")
    seed = 0 if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError(f"seed: expected an integer >= 0, got {seed!r}")

    # output and metrics
    out = _table(raw, "output")
    _unknown(out, {"timeseries", "record"}, "output.")
    timeseries = out.get("timeseries", False)
    if not isinstance(timeseries, bool):
        raise SpecError(f"output.timeseries: expected true or false, got {timeseries!r}")
    record: list[str] = []
    extra = out.get("record", [])
    if not isinstance(extra, list):
        raise SpecError("output.record: expected a list of \"comp.var\"")
    mets = {}
    for mname, m in _table(raw, "metrics").items():
        fld = f"metrics.{mname}"
        if not isinstance(m, dict) or "kind" not in m:
            raise SpecError(f"{fld}: expected {{ kind = ..., column = \"comp.var\" }}")
        kind = m["kind"]
        reg = metric_registry.REGISTRY.get(kind)
        if reg is None:
            raise SpecError(f"{fld}.kind: unknown metric `{kind}` (known: {', '.join(sorted(metric_registry.REGISTRY))})")
        opts = {k: v for k, v in m.items() if k != "kind"}
        _unknown(opts, set(reg.columns) | set(reg.options), f"{fld}.")
        for c in reg.columns:
            if c not in opts:
                raise SpecError(f"{fld}.{c}: missing (the recorded column of metric {kind})")
            v = _lookup(instances, opts[c], f"{fld}.{c}", settable=False)
            if v.type != "Real":
                raise SpecError(f"{fld}.{c}: {opts[c]} is not a Real variable")
            if opts[c] not in record:
                record.append(opts[c])
        for o in reg.options:
            if o in opts:
                _number(opts[o], f"{fld}.{o}")
        if mname in parameters or mname in grid or mname in random or mname in ("run", "status", "error"):
            raise SpecError(f"{fld}: the name is taken by a parameter or a result column")
        mets[mname] = {"kind": kind, **opts}
    if not mets and not timeseries:
        raise SpecError("metrics: none given (and output.timeseries is false): the sweep would record nothing")
    for k, c in enumerate(extra):
        v = _lookup(instances, c, f"output.record[{k}]", settable=False)
        if v.type != "Real":
            raise SpecError(f"output.record[{k}]: {c} is not a Real variable")
        if c not in record:
            record.append(c)
    if not record:
        raise SpecError("output.record: nothing to record")

    spec = Spec(path=path, name=name, seed=seed, system_args=system_args, system_files=files, instances=instances,
                start=start, stop=stop, step=step, interpolation=interpolation, parameters=parameters, grid=grid,
                random=random, samples=samples, metrics=mets, record=record, timeseries=timeseries, raw=raw)
    if spec.n_runs > 10**8:
        raise SpecError(f"grid: {spec.n_runs} runs is more than 1e8")
    return spec
