"""A parsed sweep (docs/spec.md §7, ``unstick sweep``): the base scenario, the transport, the
axes and the links of a robustness sweep, as a :class:`SweepSpec` that lists every run
(:meth:`SweepSpec.columns`) and names them by a hash (:meth:`SweepSpec.spec_hash`). Sweep files
are read into it by :mod:`unstick.sweep.parse`.

The runs are the product of the grid axes, each crossed with the N random draws (drawn once,
in file order, from ``numpy.random.default_rng(seed)``): run r is grid point r // N, draw
r % N.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from unstick.fmi.cache import file_sha256
from unstick.scenario import Scenario, Value

__all__ = [
    "FORMAT_VERSION",
    "GRID_KINDS",
    "MAX_CHUNK",
    "MAX_POINTS",
    "MAX_RUNS",
    "RANDOM_KINDS",
    "Axis",
    "Link",
    "SweepSpec",
    "default_chunk_size",
]

#: Axis kinds that give a fixed list of values (combined as a product).
GRID_KINDS: tuple[str, ...] = ("values", "linspace", "logspace")
#: Axis kinds that draw ``samples`` random values.
RANDOM_KINDS: tuple[str, ...] = ("uniform", "normal", "lhs")
#: The most runs one sweep may have (its run table is held in memory, some 100 bytes a run).
MAX_RUNS = 10_000_000
#: The most points of one grid axis: more than any heat map resolves (its columns are pixels),
#: and its values are checked against the controller core in well under a second
#: (docs/performance.md, bench/bench_sweep_parse.py); more runs come from products of axes.
MAX_POINTS = 10_000
#: Bumped when the meaning of a sweep file or of a chunk changes (part of the spec hash).
FORMAT_VERSION = 2  # 2: chunks prove their runs (schema metadata unstick.chunk)
#: The most runs a chunk gets by default (:func:`default_chunk_size`).
MAX_CHUNK = 4096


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
    #: the plant FMU file (absolute), None: the installed one; its SHA-256 is part of the hash
    fmu: str | None = None
    fixed: dict[str, Value] = field(default_factory=dict)
    links: tuple[Link, ...] = ()
    samples: int = 0
    seed: int = 0
    chunk_size: int = 0  # 0: default_chunk_size(n_runs)
    #: the engine that runs the chunks (unstick.sweep.engine.ENGINES); not part of the spec
    #: hash: both engines give the same rows, so a sweep resumes with either
    engine: str = "auto"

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
        """The value of every axis and link for every run, as columns of length n_runs
        (computed once per spec; the arrays are shared, read them only)."""
        return self._columns

    @functools.cached_property
    def _columns(self) -> dict[str, np.ndarray]:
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
        for col in ordered.values():
            col.flags.writeable = False
        return ordered

    def spec_hash(self) -> str:
        """SHA-256 over everything that decides the runs and their chunks (not the
        description, not the engine): two sweeps with the same hash run the same runs in the
        same chunks."""
        return self._hash

    @functools.cached_property
    def fmu_sha256(self) -> str | None:
        """SHA-256 of the plant FMU file's bytes as the sweep was planned (None: the installed
        FMU): the spec hash holds it, and every worker checks its copy against it."""
        return None if self.fmu is None else file_sha256(Path(self.fmu))

    @functools.cached_property
    def _hash(self) -> str:
        h = hashlib.sha256()
        doc: dict[str, object] = {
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
        if self.fmu is not None:  # the FMU's bytes decide the runs (the installed one's: no key)
            doc["fmu_sha256"] = self.fmu_sha256
        h.update(json.dumps(doc, sort_keys=True, default=repr).encode())
        for name, col in self.columns().items():
            h.update(name.encode() + b"\0" + str(col.dtype).encode() + b"\0")
            h.update(np.ascontiguousarray(col).tobytes())
        return h.hexdigest()


def default_chunk_size(n_runs: int) -> int:
    """Runs per chunk unless the file says: about 32 chunks, at least 8 and at most
    :data:`MAX_CHUNK` runs each (a chunk costs the driver a few milliseconds -- a task, a
    Parquet file --, a run of the C engine some 0.1 ms, of the Python engine about 1 ms: a
    million runs are 245 chunks of a third of a second in C)."""
    return max(1, min(MAX_CHUNK, max(8, -(-n_runs // 32)), n_runs))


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
