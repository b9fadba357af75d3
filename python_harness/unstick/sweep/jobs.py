"""What travels between a sweep's driver and its workers, and what the driver keeps of an
invocation: the data of a sweep run, beside the modules that run it (:mod:`~unstick.sweep.runner`)
and store it (:mod:`~unstick.sweep.store`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy.typing as npt

from unstick.scenario import Scenario


@dataclass(frozen=True)
class ChunkJob:
    """What a worker needs to run one chunk and write its rows: the base scenario, how to run
    it (the transport, the FMI version and plant FMU, the engine: ``c`` or ``python``), for each
    run its index and the values of the axes and links (one array each), the sweep's seed, and
    the proof the chunk's file carries (:func:`unstick.sweep.store.chunk_proof`)."""

    index: int
    base: Scenario
    transport: str
    fmi: int
    runs: range
    values: Mapping[str, npt.NDArray[Any] | Sequence[Any]]
    engine: str = "python"
    seed: int = 0
    proof: Mapping[str, Any] = field(default_factory=dict)
    #: the plant FMU file (None: the installed one), at the same path on every worker
    fmu: str | None = None
    #: the SHA-256 of that file's bytes when the sweep was planned (each worker checks its copy)
    fmu_sha256: str | None = None


@dataclass(frozen=True)
class ChunkResult:
    """One chunk, run: its rows as the bytes of its Parquet file (made on the worker,
    :func:`unstick.sweep.store.chunk_file`: the driver stores them as they are), how many runs
    it holds, and where and how long it ran."""

    index: int
    parquet: bytes
    runs: int
    compute_s: float
    worker: str
    #: runs the C engine left to the reference (values it cannot vouch for, failed runs)
    reference_runs: int = 0


@dataclass
class SweepStats:
    """What one invocation did: runs executed, chunks resumed, time, workers."""

    runs_executed: int = 0
    chunks_executed: int = 0
    chunks_resumed: int = 0
    wall_s: float = 0.0
    compute_s: float = 0.0
    workers: int = 0
    scheduler: str = "local"
    dashboard: str | None = None
    chunks_per_worker: dict[str, int] = field(default_factory=dict)
    engine: str = "python"
    #: runs the C engine left to the reference (values it cannot vouch for, failed runs)
    reference_runs: int = 0


__all__ = ["ChunkJob", "ChunkResult", "SweepStats"]
