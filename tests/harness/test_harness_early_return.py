"""The Python master does not trust an FMU's lastSuccessfulTime (docs/spec.md §7, "The
early-return rule"): an FMI 3.0 plant that returns early at its step's start without an event,
spins there, or reports a time beyond the step, NaN, inf or before the step is refused at that
step -- in the API with :class:`EarlyReturnRefused` (an UnstickError) naming the FMU, the step and
the value, in ``unstick run`` with one line and exit 2 and no file -- and nothing spins or runs
backwards on the way. The rule-abiding event at a step's start (eventHandlingNeeded, once) is
accepted. So is the event rule: terminateSimulation, a time event and an event iteration that
never settles are refused (:class:`EventRefused`), an iteration that settles late and an event at
a full step's end are handled. The FMU is the plant's own sources with fault-injecting FMI
functions (tests/faulty_fmu.py)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from faulty_fmu import (
    EVENT_REFUSED,
    GRID_STEPS_BEFORE,
    REFUSED,
    REVERSAL,
    SCENARIO,
    T,
    assert_names_the_event_fault,
    assert_names_the_fault,
)
from unstick.backends.base import Answer
from unstick.cosim.parts import EarlyReturnRefused, EventRefused, PlantFailed
from unstick.cosim.session import RunSession
from unstick.errors import UnstickError, UserError
from unstick.result import RunResult
from unstick.runs import run_scenario
from unstick.scenario import load_scenario

FaultyFmu = Callable[..., Path]


class SpinWatch:
    """A StepObserver that records the time of every point and fails the test at once when the
    loop goes back in time or records a third point at one instant (a spin), so that a loop
    without the rule fails here instead of hanging."""

    def __init__(self, h: float) -> None:
        self.h, self.times, self.missed = h, [0.0], 0

    def _at(self, t: float) -> None:
        assert t >= self.times[-1], f"time ran backwards: {self.times[-1]} -> {t}"
        assert self.times[-2:] != [t, t], f"the loop spins at t = {t}"
        self.times.append(t)

    def initial(self, x: float, v: float, stuck: bool, mode: int) -> None:
        pass

    def sample(self, n: int, x: float, v: float, stuck: bool, mode: int) -> None:
        self._at(n * self.h)

    def sample_at(self, t: float, x: float, v: float, stuck: bool, mode: int) -> None:
        self._at(t)

    def add_impulse(self, n: int, p: float) -> None:
        pass

    def answer(self, ans: Answer) -> None:
        pass


def _refused(fmu: Path, kind: type[PlantFailed]) -> tuple[PlantFailed, SpinWatch]:
    """paper-spring on ``fmu`` through the API until it raises ``kind`` (checked to be a
    PlantFailed, an UnstickError, one line with the plant's prefix), and the points it saw."""
    session = RunSession(load_scenario(SCENARIO), "sil", fmi=3, fmu=fmu)
    watch = SpinWatch(session.scenario.step)
    backend = session.open_backend()
    try:
        with pytest.raises(kind) as info, session.open_plant() as plant:
            session.drive(plant, backend, watch)
    finally:
        backend.close()
    exc = info.value
    assert isinstance(exc, PlantFailed) and isinstance(exc, UnstickError)
    assert str(exc).startswith("plant (FMU) error: ")
    return exc, watch


@pytest.mark.parametrize("fault", REFUSED)
def test_the_api_refuses_it_at_the_faulty_step_and_nothing_spins(
    faulty_fmu: FaultyFmu, fault: str
) -> None:
    """The run stops at the first faulty doStep with EarlyReturnRefused naming the FMU, the step
    and the value: its points are the grid points up to t = 2 s and, for the spin, the one
    accepted event at t = 2 s (eventHandlingNeeded, once), nothing after."""
    exc, watch = _refused(faulty_fmu(fault), EarlyReturnRefused)
    assert isinstance(exc, UserError)
    assert_names_the_fault(str(exc), fault)
    h = load_scenario(SCENARIO).step
    grid = [n * h for n in range(GRID_STEPS_BEFORE + 1)]
    assert watch.times == grid + ([T] if fault == "spin" else [])


#: What a run's summary says of its trajectory (not of its wall time).
TRAJECTORY = ("impulse_times", "impulse_values", "stuck_positions", "final_x", "final_v")


def _trajectory(result: RunResult) -> dict[str, object]:
    summary = result.summary()
    return {k: summary[k] for k in (*TRAJECTORY, "converged", "stick_events")}


def test_run_scenario_raises_it_and_the_legit_plant_still_runs(faulty_fmu: FaultyFmu) -> None:
    sc = load_scenario(SCENARIO)
    with pytest.raises(EarlyReturnRefused, match="lastSuccessfulTime=nan"):
        run_scenario(sc, "sil", fmi=3, fmu=faulty_fmu("nan"))
    # the same FMU before its fault starts (t >= 20 s: never in a 10 s run) is the plant
    clean = run_scenario(sc, "sil", fmi=3, fmu=faulty_fmu("nan", start=20.0))
    legit = run_scenario(sc, "sil", fmi=3)
    assert _trajectory(clean) == _trajectory(legit)
    assert legit.converged and legit.impulse_times


def test_an_event_at_the_step_start_is_accepted_once_in_a_row(faulty_fmu: FaultyFmu) -> None:
    """Every doStep first returns early at its own start with eventHandlingNeeded (once per
    communication point): the loop records the event, makes progress with the next doStep and
    ends the run; the plant's trajectory is unchanged (it never stepped at those returns)."""
    sc = load_scenario(SCENARIO)
    result = run_scenario(sc, "sil", fmi=3, fmu=faulty_fmu("event-at-start", start=0.0))
    legit = run_scenario(sc, "sil", fmi=3)
    assert result.do_steps == 2 * legit.do_steps  # each doStep after an early return at t
    assert result.converged and legit.converged
    assert result.final_x == legit.final_x
    assert result.impulse_times == legit.impulse_times


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    exe = Path(sys.executable).with_name("unstick")
    # the timeout only keeps a broken rule from hanging the suite; the rule ends the run at once
    return subprocess.run(
        [str(exe), *args], capture_output=True, text=True, timeout=120, check=False
    )


@pytest.mark.parametrize("fault", ["at-start", "spin", "beyond", "nan", "no-settle", "terminate"])
def test_unstick_run_says_it_in_one_line_and_exits_2(
    faulty_fmu: FaultyFmu, fault: str, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    fmu = faulty_fmu(fault)
    proc = _cli("run", SCENARIO, "--fmi", "3", "--fmu", str(fmu), "--out", str(out), "--no-plot")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("unstick: error: plant (FMU) error: "), lines
    assert "Traceback" not in proc.stderr
    if fault in EVENT_REFUSED:  # the event rule's refusal
        assert_names_the_event_fault(lines[0], fault)
    else:
        assert_names_the_fault(lines[0], fault)
    assert not out.exists() or not any(out.iterdir())  # nothing committed


# ---- the event rule (docs/spec.md §7): the outputs of fmi3DoStep and fmi3UpdateDiscreteStates


@pytest.mark.parametrize("fault", list(EVENT_REFUSED))
def test_the_api_refuses_what_the_event_rule_refuses(faulty_fmu: FaultyFmu, fault: str) -> None:
    """terminateSimulation (from fmi3DoStep or fmi3UpdateDiscreteStates), nextEventTimeDefined and
    an event iteration that never settles stop the run with EventRefused naming the FMU, the
    call, the time and the output, right where the FMU said it: after the grid point t = 2 s
    (the doStep from it), or at the Event Mode of the reversal at t = pi (recorded, then left)."""
    exc, watch = _refused(faulty_fmu(fault), EventRefused)
    assert_names_the_event_fault(str(exc), fault)
    last = watch.times[-1]
    if fault == "terminate":
        assert last == T
    else:  # the reversal's event point, off the grid, and no point after it
        assert abs(last - REVERSAL) < 1e-9 and watch.times[-2] < last


@pytest.mark.parametrize("fault", ["settles-late", "event-at-end"])
def test_what_the_event_rule_handles_leaves_the_run_as_it_is(
    faulty_fmu: FaultyFmu, fault: str
) -> None:
    """An event iteration that settles at the last call the rule allows (every Event Mode), and
    an event at the end of every full step (Event Mode entered there): the FMU refuses a master
    that skips them (fmi3EnterStepMode before it settles, fmi3DoStep without fmi3EnterEventMode
    are fmi3Error), and the plant's trajectory and doSteps are the installed FMU's."""
    sc = load_scenario(SCENARIO)
    result = run_scenario(sc, "sil", fmi=3, fmu=faulty_fmu(fault, start=0.0))
    legit = run_scenario(sc, "sil", fmi=3)
    assert _trajectory(result) == _trajectory(legit)
    assert result.do_steps == legit.do_steps
    assert legit.converged and legit.impulse_times
