"""Sweep files (TOML, docs/spec.md §7): a base scenario, the transport, and the axes of a
robustness sweep, parsed into a :class:`SweepSpec` that lists every run.

File format (every key optional except ``base`` and at least one axis; unknown keys are an
error)::

    description = "alpha0/alpha against the disturbance frequency"
    base = "paper-spring"          # a shipped scenario, or a scenario file (relative to this file)
    transport = "sil"              # any `unstick run --transport` (default sil)
    fmi = 3                        # 3: the event-driven FMI 3.0 master (default); 2: sampled
    step = 1.0                     # run settings of every run (default: the base scenario's)
    stop_time = 20.0
    samples = 100                  # N: the number of draws of the random axes
    seed = 0                       # seed of the random axes (default 0)
    chunk_size = 64                # runs per chunk (default: from the number of runs)

    [set]                          # fixed overrides of every run: any `--set` name
    "controller.tolerance" = 1e-6

    [axes]                         # any `--set` name; grids combine as a product
    w_amplitude = { linspace = [0.0, 0.8, 9] }   # start, stop, number of points
    w_omega = { logspace = [0.1, 10, 5] }        # first, last (same sign, not 0), points
    "controller.m_hat" = [0.5, 1.0, 1.5]         # a list (or { values = [...] })
    b = { uniform = [0.0, 0.2] }                 # random: low, high
    x_start = { normal = [2.5, 0.1] }            # random: mean, standard deviation
    alpha = { lhs = [0.5, 1.5] }                 # random: low, high, all lhs axes drawn together
                                                 #   by scipy's Latin-hypercube sampler (qmc)

    [link]                          # values that follow an axis: NAME = "AXIS" or
    "controller.alpha0" = "w_amplitude"          #   { axis = "AXIS", scale = F }

The runs are the product of the grid axes, each crossed with the N random draws (drawn once,
in file order, from ``numpy.random.default_rng(seed)``): run r is grid point r // N, draw
r % N. Every error is a :class:`~unstick.errors.UserError` naming the file, the key and the
reason, on one line.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from unstick.errors import UserError, quote
from unstick.scenario import Scenario, Value, load_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser as a package
    import tomli as tomllib

__all__ = [
    "GRID_KINDS",
    "MAX_RUNS",
    "RANDOM_KINDS",
    "Axis",
    "Link",
    "SweepSpec",
    "load_sweep",
    "shipped_sweeps",
    "sweep_from_dict",
]

#: Axis kinds that give a fixed list of values (combined as a product).
GRID_KINDS: tuple[str, ...] = ("values", "linspace", "logspace")
#: Axis kinds that draw ``samples`` random values.
RANDOM_KINDS: tuple[str, ...] = ("uniform", "normal", "lhs")
#: The most runs one sweep may have (its run table is held in memory, some 100 bytes a run).
MAX_RUNS = 10_000_000
#: The most points of one grid axis.
MAX_POINTS = 1_000_000
#: Bumped when the meaning of a sweep file or of a chunk changes (part of the spec hash).
FORMAT_VERSION = 1

_TOP_KEYS = (
    "description",
    "base",
    "transport",
    "fmi",
    "step",
    "stop_time",
    "samples",
    "seed",
    "chunk_size",
    "set",
    "axes",
    "link",
)
_NAMESPACES = ("controller", "actuator")


@dataclass(frozen=True)
class Axis:
    """One axis: ``name`` (a ``--set`` name), ``kind`` (GRID_KINDS or RANDOM_KINDS) and its
    arguments; a grid axis has its ``values``."""

    name: str
    kind: str
    args: tuple[float, ...]
    values: tuple[Value, ...] = ()

    @property
    def random(self) -> bool:
        return self.kind in RANDOM_KINDS


@dataclass(frozen=True)
class Link:
    """A value that follows an axis: ``name`` = ``scale`` times the value of ``axis``."""

    name: str
    axis: str
    scale: float = 1.0


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep: the base scenario (with ``[set]`` and the run settings applied), the
    transport and FMI version of every run, and the axes. :meth:`columns` lists the runs."""

    name: str
    base: Scenario
    axes: tuple[Axis, ...]
    description: str = ""
    transport: str = "sil"
    fmi: int = 3
    fixed: dict[str, Value] = field(default_factory=dict)
    links: tuple[Link, ...] = ()
    samples: int = 0
    seed: int = 0
    chunk_size: int = 0  # 0: default_chunk_size(n_runs)

    @property
    def axis_names(self) -> list[str]:
        """The names that vary between runs: the axes, then the links."""
        return [a.name for a in self.axes] + [lk.name for lk in self.links]

    @property
    def grid_size(self) -> int:
        return math.prod(len(a.values) for a in self.axes if not a.random)

    @property
    def n_runs(self) -> int:
        random = any(a.random for a in self.axes)
        return self.grid_size * (self.samples if random else 1)

    @property
    def runs_per_chunk(self) -> int:
        return self.chunk_size or default_chunk_size(self.n_runs)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_runs // self.runs_per_chunk)

    def chunk_bounds(self, index: int) -> tuple[int, int]:
        """Runs ``[start, stop)`` of chunk ``index``."""
        start = index * self.runs_per_chunk
        return start, min(self.n_runs, start + self.runs_per_chunk)

    def columns(self) -> dict[str, np.ndarray]:
        """The value of every axis and link for every run, as columns of length n_runs."""
        grid = [a for a in self.axes if not a.random]
        random = [a for a in self.axes if a.random]
        n_draws = self.samples if random else 1
        cols: dict[str, np.ndarray] = {}
        if grid:
            mesh = np.meshgrid(*[_array(a.values) for a in grid], indexing="ij")
            for a, m in zip(grid, mesh, strict=True):
                cols[a.name] = np.repeat(m.ravel(), n_draws)
        if random:
            draws = _draw(random, self.samples, self.seed)
            for a in random:
                cols[a.name] = np.tile(draws[a.name], self.grid_size)
        ordered = {a.name: cols[a.name] for a in self.axes}
        for lk in self.links:
            ordered[lk.name] = lk.scale * ordered[lk.axis].astype(float)
        return ordered

    def spec_hash(self) -> str:
        """SHA-256 over everything that decides the runs and their chunks (not the
        description): two sweeps with the same hash run the same runs in the same chunks."""
        h = hashlib.sha256()
        doc = {
            "format": FORMAT_VERSION,
            "base": asdict(self.base) | {"description": ""},
            "transport": self.transport,
            "fmi": self.fmi,
            "fixed": self.fixed,
            "axes": [asdict(a) for a in self.axes],
            "links": [asdict(lk) for lk in self.links],
            "samples": self.samples,
            "seed": self.seed,
            "chunk_size": self.runs_per_chunk,
        }
        h.update(json.dumps(doc, sort_keys=True, default=repr).encode())
        for name, col in self.columns().items():
            h.update(name.encode() + b"\0" + str(col.dtype).encode() + b"\0")
            h.update(np.ascontiguousarray(col).tobytes())
        return h.hexdigest()


def default_chunk_size(n_runs: int) -> int:
    """Runs per chunk unless the file says: about 32 chunks, at least 8 and at most 256 runs
    each (a run of the event-driven master takes milliseconds; a chunk's scheduling overhead
    is about one)."""
    return max(1, min(256, max(8, -(-n_runs // 32)), n_runs))


def _array(values: tuple[Value, ...]) -> np.ndarray:
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    return np.array([float(v) for v in values], dtype=float)


def _draw(axes: list[Axis], n: int, seed: int) -> dict[str, np.ndarray]:
    """The N draws of the random axes, in file order, from one generator."""
    rng = np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {}
    lhs = [a for a in axes if a.kind == "lhs"]
    lhs_draws: np.ndarray | None = None
    for a in axes:
        if a.kind == "uniform":
            out[a.name] = rng.uniform(a.args[0], a.args[1], n)
        elif a.kind == "normal":
            out[a.name] = rng.normal(a.args[0], a.args[1], n)
        else:
            if lhs_draws is None:  # all lhs axes jointly, at the first of them
                from scipy.stats import qmc

                unit = qmc.LatinHypercube(d=len(lhs), rng=rng).random(n)
                low = np.array([b.args[0] for b in lhs])
                high = np.array([b.args[1] for b in lhs])
                lhs_draws = low + unit * (high - low)
            out[a.name] = lhs_draws[:, lhs.index(a)]
    return out


# ---- parsing ------------------------------------------------------------------------------
def _shipped_dir() -> Path:
    return Path(str(files("unstick") / "sweeps"))


def shipped_sweeps() -> dict[str, Path]:
    """Name → file of every study shipped in the package (``unstick/sweeps/*.toml``)."""
    folder = _shipped_dir()
    return {p.stem: p for p in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def load_sweep(name_or_path: str | Path) -> SweepSpec:
    """A shipped study by name, or a sweep file (TOML) by path; UserError otherwise."""
    shipped = shipped_sweeps()
    text = str(name_or_path)
    path = shipped[text] if text in shipped else Path(name_or_path)
    if text not in shipped and not path.is_file():
        names = ", ".join(shipped) or "none installed"
        raise UserError(
            f"unknown sweep {quote(text)}: not a shipped study ({names}) nor a sweep file"
        )
    where = quote(str(path), 200)[1:-1]
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{where}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise UserError(f"{where}: not UTF-8 text (byte {exc.start})") from None
    except RecursionError:
        raise UserError(f"{where}: TOML nested too deeply") from None
    except OSError as exc:
        raise UserError(f"{where}: cannot read ({exc.strerror})") from None
    return sweep_from_dict(path.stem, data, where, path.parent)


def _number(key: str, raw: object) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise UserError(f"{key}: expected a number, got {quote(raw)}")
    value = float(raw)
    if not math.isfinite(value):
        raise UserError(f"{key}: must be finite, got {quote(raw)}")
    return value


def _count(key: str, raw: object, low: int, high: int) -> int:
    if isinstance(raw, bool) or not isinstance(raw, int) or not low <= raw <= high:
        raise UserError(f"{key}: expected an integer in [{low}, {high}], got {quote(raw)}")
    return raw


def _numbers(key: str, raw: object, n: int, what: str) -> tuple[float, ...]:
    if not isinstance(raw, list) or len(raw) != n:
        raise UserError(f"{key}: expected [{what}], got {quote(raw)}")
    return tuple(_number(key, v) for v in raw)


def _flatten(section: object, key: str) -> dict[str, object]:
    """A ``[set]``/``[axes]``/``[link]`` table with the dotted names TOML nests
    (``controller.m_hat = …`` is ``{"controller": {"m_hat": …}}``) flattened back."""
    if not isinstance(section, dict):
        raise UserError(f"{key}: expected a table, got {quote(section)}")
    out: dict[str, object] = {}
    for name, value in section.items():
        if name in _NAMESPACES and isinstance(value, dict):
            for sub, v in value.items():
                out[f"{name}.{sub}"] = v
        else:
            out[name] = value
    return out


def _canonical(name: str) -> str:
    from unstick.controller import PARAM_IDS

    if name in PARAM_IDS:
        return f"controller.{name}"
    return "actuator.max_impulse" if name == "max_impulse" else name


def _check_value(base: Scenario, key: str, name: str, value: Value) -> None:
    """``base`` with ``name`` = ``value`` is a scenario the controller core accepts."""
    try:
        base.with_values({name: value}).controller_params()
    except UserError as exc:
        raise UserError(f"{key}: {exc}") from None


def _axis(key: str, name: str, raw: object) -> Axis:
    if isinstance(raw, list):
        raw = {"values": raw}
    if not isinstance(raw, dict) or len(raw) != 1:
        kinds = ", ".join(GRID_KINDS + RANDOM_KINDS)
        raise UserError(
            f"{key}: expected a list of values or a table with one of {kinds}, got {quote(raw)}"
        )
    ((kind, args),) = raw.items()
    key = f"{key}.{kind}"
    if kind == "values":
        if not isinstance(args, list) or not args:
            raise UserError(f"{key}: expected a non-empty list of values, got {quote(args)}")
        if len(args) > MAX_POINTS:
            raise UserError(f"{key}: more than {MAX_POINTS} values")
        values: list[Value] = []
        for v in args:
            if isinstance(v, bool | int):
                values.append(v)
            else:
                values.append(_number(key, v))
        if len(set(values)) != len(values):
            raise UserError(f"{key}: a value appears twice in {quote(args)}")
        return Axis(name, kind, (), tuple(values))
    if kind in ("linspace", "logspace"):
        if not isinstance(args, list) or len(args) != 3:
            raise UserError(f"{key}: expected [start, stop, number of points], got {quote(args)}")
        start, stop = _number(key, args[0]), _number(key, args[1])
        n = _count(f"{key} number of points", args[2], 1, MAX_POINTS)
        if n > 1 and start == stop:
            raise UserError(f"{key}: start and stop are equal with {n} points")
        if kind == "linspace":
            grid = np.linspace(start, stop, n)
        else:
            if start == 0 or stop == 0 or (start < 0) != (stop < 0):
                raise UserError(
                    f"{key}: first and last must be non-zero and of one sign, got {quote(args)}"
                )
            grid = np.geomspace(start, stop, n)
        return Axis(name, kind, (start, stop, float(n)), tuple(float(v) for v in grid))
    if kind in ("uniform", "lhs"):
        low, high = _numbers(key, args, 2, "low, high")
        if not low <= high:
            raise UserError(f"{key}: low must not exceed high, got {quote(args)}")
        return Axis(name, kind, (low, high))
    if kind == "normal":
        mean, std = _numbers(key, args, 2, "mean, standard deviation")
        if not std >= 0:
            raise UserError(f"{key}: the standard deviation must be >= 0, got {quote(args)}")
        return Axis(name, kind, (mean, std))
    kinds = ", ".join(GRID_KINDS + RANDOM_KINDS)
    raise UserError(f"{key}: unknown axis kind (known: values or a list, {kinds})")


def _check_axis(base: Scenario, key: str, axis: Axis) -> None:
    """Every grid value, and a random axis's bounds (uniform, lhs) or mean (normal), make a
    scenario the controller core accepts; a random draw the FMU refuses is a failed run."""
    if axis.random:
        probes: tuple[Value, ...] = axis.args if axis.kind != "normal" else axis.args[:1]
    else:
        probes = axis.values
    for v in dict.fromkeys(probes):
        _check_value(base, key, axis.name, v)


def sweep_from_dict(
    name: str, data: Mapping[str, Any], where: str = "sweep", folder: Path | None = None
) -> SweepSpec:
    """Validate a parsed sweep document (``folder``: where a relative ``base`` file is);
    UserError naming the key otherwise."""
    if not isinstance(data, Mapping):
        raise UserError(f"{where}: a sweep must be a table")
    unknown = [str(k) for k in data if k not in _TOP_KEYS]
    if unknown:
        raise UserError(f"{where}: unknown key {quote(unknown[0])} (known: {', '.join(_TOP_KEYS)})")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise UserError(f"{where}: description: expected a string, got {quote(description)}")

    raw_base = data.get("base")
    if not isinstance(raw_base, str) or not raw_base:
        raise UserError(f"{where}: base: expected a scenario name or file, got {quote(raw_base)}")
    from unstick.scenario import shipped_scenarios

    base_ref: str | Path = raw_base
    if raw_base not in shipped_scenarios() and folder is not None:
        candidate = folder / raw_base  # a relative file is next to the sweep file
        base_ref = candidate if candidate.is_file() else raw_base
    try:
        base = load_scenario(base_ref)
    except UserError as exc:
        raise UserError(f"{where}: base: {exc}") from None

    transport = data.get("transport", "sil")
    if not isinstance(transport, str):
        raise UserError(f"{where}: transport: expected a string, got {quote(transport)}")
    from unstick.backends import parse_transport

    try:
        transport = str(parse_transport(transport))
    except UserError as exc:
        raise UserError(f"{where}: transport: {exc}") from None
    fmi = data.get("fmi", 3)
    if fmi not in (2, 3) or isinstance(fmi, bool):
        raise UserError(f"{where}: fmi: expected 2 or 3, got {quote(fmi)}")

    step = data.get("step")
    stop_time = data.get("stop_time")
    try:
        base = base.with_run_settings(
            None if step is None else _number("step", step),
            None if stop_time is None else _number("stop_time", stop_time),
        )
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None

    fixed: dict[str, Value] = {}
    for key, raw in _flatten(data.get("set", {}), f"{where}: set").items():
        if isinstance(raw, dict | list) or not isinstance(raw, int | float | str | bool):
            raise UserError(f"{where}: set.{key}: expected a value, got {quote(raw)}")
        fixed[key] = raw
    try:
        base = base.with_values(fixed)
        base.controller_params()
    except UserError as exc:
        raise UserError(f"{where}: set: {exc}") from None

    if "axes" not in data:
        raise UserError(f"{where}: axes: missing (a sweep needs at least one axis)")
    raw_axes = _flatten(data["axes"], f"{where}: axes")
    if not raw_axes:
        raise UserError(f"{where}: axes: empty (a sweep needs at least one axis)")
    axes: list[Axis] = []
    seen: dict[str, str] = {}
    for key, raw in raw_axes.items():
        where_key = f"{where}: axes.{key}"
        _check_name(where_key, key)
        canon = _canonical(key)
        if canon in seen:
            raise UserError(f"{where_key}: the same value as axes.{seen[canon]}")
        seen[canon] = key
        axes.append(_axis(where_key, key, raw))
    grid = math.prod(len(a.values) for a in axes if not a.random)
    if grid > MAX_RUNS:
        raise UserError(f"{where}: axes: {grid} runs, more than {MAX_RUNS}")
    for axis in axes:
        _check_axis(base, f"{where}: axes.{axis.name}", axis)

    links: list[Link] = []
    for key, raw in _flatten(data.get("link", {}), f"{where}: link").items():
        where_key = f"{where}: link.{key}"
        if isinstance(raw, str):
            raw = {"axis": raw}
        if not isinstance(raw, dict) or "axis" not in raw or set(raw) - {"axis", "scale"}:
            raise UserError(
                f'{where_key}: expected "AXIS" or {{ axis = "AXIS", scale = F }}, got {quote(raw)}'
            )
        target = raw["axis"]
        if target not in raw_axes:
            raise UserError(f"{where_key}: {quote(target)} is not an axis of this sweep")
        scale = _number(f"{where_key}.scale", raw.get("scale", 1.0))
        canon = _canonical(key)
        if canon in seen:
            raise UserError(f"{where_key}: the same value as axes.{seen[canon]}")
        seen[canon] = key
        _check_name(where_key, key)
        link = Link(key, str(target), scale)
        (axis,) = [a for a in axes if a.name == link.axis]
        for v in dict.fromkeys(axis.values):
            _check_value(base, where_key, key, scale * float(v))
        links.append(link)

    random = any(a.random for a in axes)
    samples = data.get("samples")
    if random:
        if samples is None:
            raise UserError(f"{where}: samples: missing (the number of draws of the random axes)")
        samples = _count(f"{where}: samples", samples, 1, MAX_RUNS)
    elif samples is not None:
        raise UserError(f"{where}: samples: given, but no axis is random")
    seed = _count(f"{where}: seed", data.get("seed", 0), 0, 2**63 - 1)
    chunk_size = _count(f"{where}: chunk_size", data.get("chunk_size", 0), 0, MAX_RUNS)

    grid = math.prod(len(a.values) for a in axes if not a.random)
    total = grid * (samples or 1) if random else grid
    if total > MAX_RUNS:
        raise UserError(f"{where}: axes: {total} runs, more than {MAX_RUNS}")
    return SweepSpec(
        name=name,
        base=base,
        axes=tuple(axes),
        description=description,
        transport=transport,
        fmi=int(fmi),
        fixed=fixed,
        links=tuple(links),
        samples=int(samples or 0),
        seed=seed,
        chunk_size=chunk_size,
    )


def _check_name(key: str, name: str) -> None:
    """``name`` is a name :meth:`Scenario.with_values` takes."""
    from unstick.controller import PARAM_IDS
    from unstick.scenario import RUN_KEYS, plant_variables

    table = plant_variables()
    bare = name.removeprefix("controller.")
    known = (
        name in table.parameters
        or name in table.inputs
        or bare in PARAM_IDS
        or name in ("actuator.max_impulse", "max_impulse", *RUN_KEYS)
    )
    if not known:
        raise UserError(
            f"{key}: not a --set name (plant: {', '.join([*table.parameters, *table.inputs])}; "
            f"controller.<{'|'.join(PARAM_IDS)}>; actuator.max_impulse; step; stop_time)"
        )
