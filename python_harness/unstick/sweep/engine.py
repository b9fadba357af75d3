"""The engines that run a sweep's chunk: ``c``, the C co-simulation master
(:mod:`unstick.cosim.cmaster`: a whole chunk per C call, no Python per run), and ``python``, the
reference (:class:`~unstick.sweep.outcome.RunWorker`: a run session per run). Both give the same
outcome rows bit for bit (docs/spec.md §7, "The loop rule"; tests/sweep/test_engines.py).

``auto`` (the default) is ``c`` where the C master covers the transport (``sil``: FMI 3.0
event-driven or sample-only, FMI 2.0 sampled), else ``python``.

The C engine turns a chunk's axis values into the master's columns with numpy, exactly as
:meth:`Scenario.with_values <unstick.scenario.Scenario.with_values>` would turn each run's
values into a scenario. A run it cannot vouch for goes to the reference instead, which gives
its row (with its error message, for a run that fails): one whose value the scenario would
refuse (a boolean for a number, a non-finite number, ``max_impulse`` <= 0, a step that does not
divide the stop time, a fractional value for a boolean field), and one the C master reports as
failed (a parameter the controller core or the FMU refuses, an FMI call that fails).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from unstick.backends import check_run
from unstick.backends.base import parse_transport
from unstick.controller import BOOL_FIELDS
from unstick.cosim.cmaster import CMaster, MasterRuns
from unstick.errors import UserError, quote
from unstick.fmi.installed import plant_variables
from unstick.result import MIN_BAND
from unstick.scenario import (
    THEOREM_PLANT,
    Scenario,
    Value,
    override_target,
    steps_for,
    theorem_applies,
)
from unstick.sweep.outcome import OUTCOME_COLUMNS, RunWorker, run_outcome

__all__ = ["DEFAULT_ENGINE", "ENGINES", "CEngine", "ChunkRuns", "chunk_runs", "resolve_engine"]

#: The engines a sweep can name (``engine`` in a sweep file, ``--engine``).
ENGINES: tuple[str, ...] = ("auto", "c", "python")
DEFAULT_ENGINE = "auto"

#: Outcome rows as columns: name -> values (numpy arrays, or lists for ``error``).
Outcomes = dict[str, Any]


#: The transport the C master runs (the run-range check of its runs is sil's).
SIL = parse_transport("sil")


def c_covers(transport: str) -> bool:
    """Whether the C master runs this transport's controller (``sil`` only: the CAN backends'
    frames stay in Python)."""
    return parse_transport(transport).kind == "sil"


def resolve_engine(engine: str, transport: str) -> str:
    """``c`` or ``python`` for ``engine`` (one of :data:`ENGINES`) on ``transport``; UserError
    for an unknown engine, or ``c`` on a transport it does not cover."""
    if engine not in ENGINES:
        raise UserError(f"engine: expected one of {', '.join(ENGINES)}, got {quote(engine)}")
    if engine == "auto":
        return "c" if c_covers(transport) else "python"
    if engine == "c" and not c_covers(transport):
        raise UserError(
            f"engine c: the C master runs the sil transport only, not {quote(transport)} "
            "(use engine python or auto)"
        )
    return engine


@dataclass(frozen=True)
class ChunkRuns:
    """A chunk's runs for the C master, the runs only the reference may run (``reference``:
    True), and each run's theorem bound q (NaN where the theorem does not apply)."""

    runs: MasterRuns
    reference: npt.NDArray[np.bool_]
    q: npt.NDArray[np.float64]


def _is_bool(col: np.ndarray) -> bool:
    return col.dtype.kind == "b"


def _number(col: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """A column as float64, as ``float(value)`` of each (a boolean column is no number: every
    run to the reference); NaN where bad."""
    if _is_bool(col) or col.dtype.kind not in "iuf":
        bad |= True
        return np.full(col.shape, math.nan)
    return col.astype(np.float64)


def _controller_value(key: str, col: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """A controller column as the core's ``unstick_params_set`` takes it
    (:func:`unstick.scenario.parse_controller_value`): a boolean field takes booleans or the
    integers 0 and 1, the others numbers (not booleans, not NaN); the core itself decides
    integral and in range."""
    if key in BOOL_FIELDS:
        if _is_bool(col):
            return col.astype(np.float64)
        if col.dtype.kind in "iu":
            bad |= (col != 0) & (col != 1)
            return col.astype(np.float64)
        bad |= True
        return np.zeros(col.shape)
    value = _number(col, bad)
    bad |= np.isnan(value)
    return value


def _steps(
    step: np.ndarray, stop: np.ndarray, worker_step: float | None, bad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each run's step and number of steps (:func:`unstick.scenario.steps_for` on every
    distinct pair, then on the worker's step if it has one); bad where a pair is refused, by
    :func:`~unstick.scenario.steps_for` or by sil's run-range check
    (:func:`unstick.backends.check_run`)."""
    n_steps = np.ones(step.shape, dtype=np.int64)
    h = step.copy()
    pairs: dict[tuple[float, float], int] = {}
    for i, pair in enumerate(zip(step.tolist(), stop.tolist(), strict=True)):
        n = pairs.get(pair)
        if n is None:
            try:
                n = steps_for(pair[1], pair[0])
                if worker_step is not None:
                    n = steps_for(pair[1], worker_step)
                # the run-range check of the run session (docs/spec.md §5), on sil
                check_run(SIL, pair[0] if worker_step is None else worker_step, pair[1], False)
            except UserError:
                n = 0
            pairs[pair] = n
        if n == 0:
            bad[i] = True
        else:
            n_steps[i] = n
    if worker_step is not None:
        h[:] = worker_step
    return h, n_steps


def chunk_runs(
    base: Scenario,
    values: Mapping[str, npt.NDArray[Any] | Sequence[Value]],
    step: float | None = None,
) -> ChunkRuns:
    """The master's columns for the runs of ``base`` with the axis ``values`` (name -> one value
    per run, in the order :meth:`Scenario.with_values` applies them), and the worker's ``step``
    if it replaces the scenarios' (:meth:`RunWorker.scenario`)."""
    n = len(next(iter(values.values()))) if values else 1
    bad = np.zeros(n, dtype=bool)

    def const(v: float) -> np.ndarray:
        return np.full(n, float(v))

    plant: dict[str, np.ndarray] = {k: const(v) for k, v in base.plant.items()}
    inputs = {"u": const(base.u), "w": const(base.w)}
    controller: dict[str, np.ndarray] = {k: const(float(v)) for k, v in base.controller.items()}
    max_impulse = const(base.max_impulse)
    run = {"step": const(base.step), "stop_time": const(base.stop_time)}
    for name, raw in values.items():
        col = np.asarray(raw)
        if col.shape != (n,):
            raise UserError(f"chunk values of {quote(name)}: {col.shape[0]} values, not {n}")
        kind, key = override_target(name)
        if kind in ("plant", "input"):
            value = _number(col, bad)
            bad |= ~np.isfinite(value)
            (plant if kind == "plant" else inputs)[key] = value
        elif kind == "controller":
            controller[key] = _controller_value(key, col, bad)
        elif kind == "actuator":
            max_impulse = _number(col, bad)
            bad |= ~(max_impulse > 0)
        else:
            run[key] = _number(col, bad)
    h, n_steps = _steps(run["step"], run["stop_time"], step, bad)
    tolerance = controller.get("tolerance", const(0.0))
    setpoint = controller.get("setpoint", const(0.0))
    defaults = plant_variables().parameters

    def plant_value(name: str) -> np.ndarray:
        return plant[name] if name in plant else const(defaults[name])

    alpha = plant_value("alpha")
    alpha0 = np.abs(inputs["w"]) + np.abs(plant_value("w_amplitude"))
    applies = np.asarray(
        theorem_applies(
            alpha0=alpha0,
            setpoint=setpoint,
            **{name: plant_value(name) for name in THEOREM_PLANT},
        ),
        dtype=bool,
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(applies, alpha0 / (alpha - alpha0), math.nan)
    runs = MasterRuns(
        plant=plant,
        u=inputs["u"],
        w=inputs["w"],
        controller=controller,
        max_impulse=max_impulse,
        step=h,
        n_steps=n_steps,
        setpoint=setpoint,
        band=np.maximum(tolerance, MIN_BAND),
    )
    return ChunkRuns(runs, bad, q)


class CEngine:
    """The C engine of one worker: a :class:`~unstick.cosim.cmaster.CMaster` on the plant FMU
    of ``fmi`` (event-driven unless ``sample_only`` or FMI 2.0), kept for the worker's life,
    and the reference :class:`RunWorker` for the runs the master does not run. ``step`` and
    ``fmu``: as :class:`RunWorker`'s. Not thread-safe: one per thread."""

    def __init__(
        self,
        fmi: int = 3,
        *,
        step: float | None = None,
        sample_only: bool = False,
        fmu: Path | None = None,
    ) -> None:
        self.fmi, self.step, self.sample_only, self.fmu = fmi, step, sample_only, fmu
        self.reference = RunWorker(
            fmi=fmi, transport="sil", step=step, sample_only=sample_only, fmu=fmu
        )
        self._master: CMaster | None = None
        #: runs of the last chunk the reference ran (a diagnostic)
        self.last_reference_runs = 0

    def close(self) -> None:
        """Free the master's instance and the reference's plant."""
        master, self._master = self._master, None
        if master is not None:
            master.close()
        self.reference.close()

    def __enter__(self) -> CEngine:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def _cmaster(self) -> CMaster:
        if self._master is None:
            events = self.fmi == 3 and not self.sample_only
            self._master = CMaster(self.fmi, event_driven=events, fmu=self.fmu)
        return self._master

    def run_chunk(
        self, base: Scenario, values: Mapping[str, npt.NDArray[Any] | Sequence[Value]]
    ) -> Outcomes:
        """The outcome columns (:data:`~unstick.sweep.outcome.OUTCOME_COLUMNS`) of the runs of
        ``base`` with the axis ``values``: numpy arrays, the integer columns as float64 with
        NaN for a failed run (null in the table), ``error`` a list (None or the message)."""
        chunk = chunk_runs(base, values, self.step)
        rows = self._cmaster().run(chunk.runs)
        n = len(rows)
        redo = chunk.reference | (rows["status"] != 0)
        out: Outcomes = {
            "converged": rows["converged"] != 0,
            "impulses": rows["impulses"].astype(np.float64),
            "stick_events": rows["stick_events"].astype(np.float64),
            "final_error": rows["final_error"].copy(),
            "time_to_band": rows["time_to_band"].copy(),
            "max_ratio": rows["max_ratio"].copy(),
            "q": chunk.q,
            "refused": rows["refused"].astype(np.float64),
            "missed": rows["missed"].astype(np.float64),
            "error": [None] * n,
        }
        index = np.flatnonzero(redo)
        self.last_reference_runs = int(index.size)
        for i in index.tolist():
            row = run_outcome(self.reference, base, {name: col[i] for name, col in values.items()})
            for name in OUTCOME_COLUMNS:
                value = row[name]
                if name == "error":
                    out[name][i] = value
                else:
                    out[name][i] = math.nan if value is None else value
        return out
