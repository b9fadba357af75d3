"""One sweep run's outcome, on a plant instance that a worker process keeps between runs.

A :class:`RunWorker` holds one plant FMU instance (:class:`unstick.fmi.plant.Plant`) for its
whole life and gives every run a fresh start with ``fmiXReset`` and the run's parameters
(:meth:`RunSession.prepare <unstick.cosim.session.RunSession.prepare>`), so the fixed cost of a
run is a reset, not an unzip and an instantiation. Each run goes through a run session exactly
as ``unstick run`` does — by default event-driven on the FMI 3.0 FMU (the controller fires at
the stick instant), with ``fmi=2`` sampled on t_n = n·h — with a running tally as the loop's
observer instead of the recorder: it keeps only counters, never the per-step rows::

    worker = RunWorker()                      # FMI 3.0, event-driven, transport sil
    base = load_scenario("paper-spring-disturbed")
    row = worker.run(base, {"w_amplitude": 0.2, "w_omega": 3.0})
    row["converged"], row["max_ratio"], row["q"]

The row has the columns of :data:`OUTCOME_COLUMNS`:

- ``converged``: stuck at the end within the tolerance band of r (:func:`unstick.result.converged`
  with :func:`unstick.result.convergence_band`, as ``RunResult.converged``);
- ``impulses``: impulses delivered to the plant; ``stick_events``: the FMU's stick counter;
- ``final_error``: |x - r| at the end (m);
- ``time_to_band``: the time (s) from which on every recorded point (grid points, and with
  FMI 3.0 the event instants) lies within that band; NaN if the run ends outside it;
- ``max_ratio``: the largest contraction ratio |xi_{i+1} - r| / |xi_i - r| of successive stuck
  positions (:func:`unstick.result.contraction_ratio` of the episodes
  :func:`unstick.result.starts_episode` finds, as ``RunResult.contraction_ratios``; NaN with
  fewer than two stuck positions);
- ``q``: the theorem's q = alpha0/(alpha - alpha0) for the run's parameters where the theorem
  applies (``Scenario.theorem_bound``: r = x0 = D = b = 0, alpha0 < alpha/2; it does not look
  at the controller's estimates), else NaN;
- ``refused``: impulses the actuator limit refused; ``missed``: unanswered samples;
- ``error``: None, or the one-line message of a run that failed (a bad override, parameters the
  controller core or the FMU refuses: :class:`UserError` / :class:`PlantError`); then the
  counts are None (null), the floats NaN and ``converged`` False. Such runs never raise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from unstick.backends.base import Answer, Backend, parse_transport
from unstick.cosim.parts import PlantFailed
from unstick.cosim.session import RunSession
from unstick.errors import UserError, shorten
from unstick.fmi.plant import Plant
from unstick.result import (
    contraction_ratio,
    converged,
    convergence_band,
    in_band,
    starts_episode,
)
from unstick.scenario import Scenario, Value

__all__ = ["ERROR_LIMIT", "OUTCOME_COLUMNS", "RunWorker", "failed_outcome", "run_outcome"]

#: Outcome columns of a sweep run, in order: name -> type, as pyarrow type aliases
#: (``pyarrow.type_for_alias``; ``bool``, ``int64``, ``float64`` are numpy dtypes too). The
#: int64 columns are null for a failed run, ``error`` is null for a run that did not fail.
OUTCOME_COLUMNS: dict[str, str] = {
    "converged": "bool",
    "impulses": "int64",
    "stick_events": "int64",
    "final_error": "float64",
    "time_to_band": "float64",
    "max_ratio": "float64",
    "q": "float64",
    "refused": "int64",
    "missed": "int64",
    "error": "string",
}


#: Longest message kept in the row of a run that raised something unexpected.
ERROR_LIMIT = 300


def failed_outcome(message: str) -> dict[str, object]:
    """The row of a run that failed with ``message``."""
    nan = math.nan
    return {
        "converged": False,
        "impulses": None,
        "stick_events": None,
        "final_error": nan,
        "time_to_band": nan,
        "max_ratio": nan,
        "q": nan,
        "refused": None,
        "missed": None,
        "error": message,
    }


class _Tally:
    """The running outcome of one run, a :class:`~unstick.cosim.parts.StepObserver` of the
    loops: told every recorded point (time, outputs, and the impulse delivered in the step that
    led there), it keeps counters and the last stuck position only.

    Stuck episodes are those of ``RunResult.stuck_positions`` (:func:`starts_episode`); the
    initial point (t = 0) never starts one."""

    def __init__(self, setpoint: float, band: float, h: float) -> None:
        self.r, self.band, self.h = setpoint, band, h
        self.missed = self.refused = 0
        self._delivered = 0.0  # the impulse handed to the plant before the coming point
        self.impulses = 0
        self.prev_stuck = False
        self.prev_x = math.nan
        self.xi: float | None = None  # the last stuck position
        self.max_ratio = math.nan
        self.entered: float | None = None  # start of the current stay in the band
        self.x, self.stuck = math.nan, False

    # -- StepObserver -------------------------------------------------------------------------
    def initial(self, x: float, v: float, stuck: bool, mode: int) -> None:
        self.x, self.prev_x, self.prev_stuck, self.stuck = x, x, False, stuck
        self._band(0.0, x)

    def sample(self, n: int, x: float, v: float, stuck: bool, mode: int) -> None:
        self.point(n * self.h, x, stuck)

    def sample_at(self, t: float, x: float, v: float, stuck: bool, mode: int) -> None:
        self.point(t, x, stuck)

    def add_impulse(self, n: int, p: float) -> None:
        self._delivered = p

    def answer(self, ans: Answer) -> None:
        self.refused += int(ans.refused)

    # -----------------------------------------------------------------------------------------

    def point(self, t: float, x: float, stuck: bool) -> None:
        delivered, self._delivered = self._delivered, 0.0
        if delivered != 0.0:
            self.impulses += 1
        if starts_episode(stuck, self.prev_stuck, delivered != 0.0, x != self.prev_x):
            self._stuck_at(x)
        self.prev_stuck, self.prev_x = stuck, x
        self.x, self.stuck = x, stuck
        self._band(t, x)

    def _stuck_at(self, x: float) -> None:
        if self.xi is not None:
            ratio = contraction_ratio(self.xi, x, self.r)
            if ratio is not None and not ratio <= self.max_ratio:  # replaces the initial NaN
                self.max_ratio = ratio
        self.xi = x

    def _band(self, t: float, x: float) -> None:
        if in_band(x, self.r, self.band):
            if self.entered is None:
                self.entered = t
        else:
            self.entered = None


class RunWorker:
    """Runs scenarios on one plant instance kept for the worker's life (module docstring).

    ``fmi``: 3 (default; event-driven unless ``sample_only``) or 2 (sampled); ``transport``: as
    ``unstick run --transport`` (``sil`` by default; a CAN transport builds its backend per
    run); ``step``: a communication step (s) replacing the scenarios' own; None keeps the
    scenario's. Event-driven, a controller without dwell fires at the stick instants whatever
    the step, so a coarse step (1 s for the paper scenarios) gives the fine step's outcome at a
    fraction of the doSteps -- except that the grid is still where retries happen and where a
    mass that starts inside the stuck zone is first seen (t = step). ``fmu``: a plant FMU file
    of version ``fmi`` instead of the installed one. Not thread-safe: one worker per thread or
    process."""

    def __init__(
        self,
        fmi: int = 3,
        transport: str = "sil",
        *,
        step: float | None = None,
        sample_only: bool = False,
        fmu: Path | None = None,
    ) -> None:
        if fmi not in (2, 3):
            raise UserError(f"fmi must be 2 or 3, not {fmi!r}")
        self.fmi = fmi
        self.fmu = fmu
        self._transport = parse_transport(transport)
        self.transport = str(self._transport)
        self.step = step
        self.sample_only = sample_only
        self._plant: Plant | None = None
        #: fmiXDoStep calls of the last run (a diagnostic for benchmarks)
        self.last_do_steps = 0
        #: plant instances created so far (1 unless a failed run forced a new one)
        self.plants_created = 0

    # -- the plant kept between runs ------------------------------------------------------------
    def close(self) -> None:
        """Free the plant instance (a later run creates a new one)."""
        plant, self._plant = self._plant, None
        if plant is not None:
            plant.close()

    def __enter__(self) -> RunWorker:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- runs ---------------------------------------------------------------------------------

    def scenario(self, base: Scenario, overrides: Mapping[str, Value]) -> Scenario:
        """The scenario of one run: ``base`` with ``overrides`` (names as ``--set``, plus
        ``step``/``stop_time``) and the worker's step."""
        sc = base.with_values(dict(overrides)) if overrides else base
        if self.step is not None:
            sc = sc.with_run_settings(self.step, None)
        return sc

    def run(self, base: Scenario, overrides: Mapping[str, Value]) -> dict[str, object]:
        """Co-simulate ``base`` with ``overrides`` and return its outcome row; a run the
        scenario, the controller core or the FMU refuses returns :func:`failed_outcome`."""
        self.last_do_steps = 0
        try:
            session = RunSession(
                self.scenario(base, overrides),
                self._transport,
                fmi=self.fmi,
                sample_only=self.sample_only,
                fmu=self.fmu,
            )
            backend = session.open_backend()
            try:
                return self._run(session, backend)
            finally:
                backend.close()
        except PlantFailed as exc:
            self.close()  # after an FMI error only reset/free are allowed: start afresh
            return failed_outcome(str(exc))
        except UserError as exc:
            return failed_outcome(str(exc))

    def _run(self, session: RunSession, backend: Backend) -> dict[str, object]:
        sc = session.scenario
        tally = _Tally(sc.setpoint, convergence_band(sc), sc.step)
        if self._plant is None:
            self.plants_created += 1
        with session.plant_errors():
            self._plant = session.prepare(self._plant)
        drive = session.drive(self._plant, backend, tally)
        self.last_do_steps = sc.n_steps if drive.do_steps is None else drive.do_steps
        q = sc.theorem_bound()
        entered = math.nan if tally.entered is None else float(tally.entered)
        return {
            "converged": converged(tally.stuck, tally.x, sc.setpoint, tally.band),
            "impulses": tally.impulses,
            "stick_events": int(drive.stick_events),
            "final_error": abs(tally.x - sc.setpoint),
            "time_to_band": entered,
            "max_ratio": tally.max_ratio,
            "q": math.nan if q is None else q,
            "refused": tally.refused,
            "missed": tally.missed,
            "error": None,
        }


def run_outcome(
    worker: RunWorker, base: Scenario, overrides: Mapping[str, Any]
) -> dict[str, object]:
    """One run's outcome row, the one per-run step of both engines (the Python engine's every
    run, the C engine's reference runs): ``overrides`` as a sweep's run table holds them --
    numpy scalars (``np.int64``, ``np.bool_``, ``np.float64``) taken as the Python values they
    are -- and a run that raises anything unexpected recorded as failed with its type and
    message (a run must not stop the sweep)."""
    values = {k: v.item() if isinstance(v, np.generic) else v for k, v in overrides.items()}
    try:
        return worker.run(base, values)
    except Exception as exc:
        return failed_outcome(shorten(f"{type(exc).__name__}: {exc}", ERROR_LIMIT))
