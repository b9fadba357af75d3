"""The C master applies the early-return rule of docs/spec.md §7 as the Python master does: an
FMI 3.0 plant that returns early at its step's start without an event, spins there, or reports a
lastSuccessfulTime beyond the step, NaN, inf or before the step fails that run with
UNSTICK_MASTER_ERR_EARLY_RETURN at the first faulty doStep, with the Python master's message;
the sweep's C engine then gives the reference's failed row, and a rule-abiding event at a step's
start (eventHandlingNeeded, once) runs in C with the reference's row, bit for bit; the event rule
likewise (UNSTICK_MASTER_ERR_EVENT). The FMU is the
plant's own sources with a fault-injecting fmi3DoStep (tests/faulty_fmu.py); this file runs
under ASan + UBSan too (c_controller/tools/run-sanitized-tests).

The C runs go through a child process (:func:`in_child`): a master without the rule would spin
inside C, where no Python check can stop it, so the child's time limit turns that into a failed
test instead of a hung suite. The rule itself ends every run at once."""

from __future__ import annotations

import math
import multiprocessing
import multiprocessing.pool
import os
import struct
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cmaster_support import lib
from faulty_fmu import (
    EVENT_ITERATION_LIMIT,
    EVENT_REFUSED,
    GRID_STEPS_BEFORE,
    REFUSED,
    SCENARIO,
    assert_names_the_event_fault,
    assert_names_the_fault,
)
from unstick.cosim.cmaster import CMaster, MasterRuns
from unstick.fmi import fmi3
from unstick.scenario import load_scenario
from unstick.sweep.engine import CEngine
from unstick.sweep.outcome import OUTCOME_COLUMNS, RunWorker, run_outcome

FaultyFmu = Callable[..., Path]
#: A C run that takes longer than this (s) spun: the rule ends a run in milliseconds.
CHILD_LIMIT_S = 120.0
Child = Callable[..., Any]


class _Child:
    """One spawned child process for the module's C runs; one that overruns is killed and the
    next call gets a new child."""

    def __init__(self) -> None:
        self.pool: multiprocessing.pool.Pool | None = None

    def __call__(self, fn: Callable[..., Any], *args: Any) -> Any:
        if self.pool is None:
            self.pool = multiprocessing.get_context("spawn").Pool(1)
        try:
            return self.pool.apply_async(fn, args).get(timeout=CHILD_LIMIT_S)
        except multiprocessing.TimeoutError:
            self.close()
            pytest.fail(f"{fn.__name__}{args}: no result in {CHILD_LIMIT_S} s (a spin)")

    def close(self) -> None:
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None


@pytest.fixture(scope="module")
def in_child() -> Iterator[Child]:
    """``in_child(fn, *args)``: ``fn(*args)`` in a child process, its result, or a failed test
    when it takes longer than CHILD_LIMIT_S."""
    child = _Child()
    try:
        yield child
    finally:
        child.close()


def _c_rows(fmu: Path | None, n: int = 1) -> tuple[np.ndarray, str]:
    """paper-spring n times through one C master (event-driven) on ``fmu``, and its message;
    in the child, whose binding is the sanitized one in the sanitized run."""
    expect = os.environ.get("UNSTICK_EXPECT_SANITIZED", "0") == "1"
    assert bool(lib.unstick_binding_sanitized()) == expect
    with CMaster(fmi=3, event_driven=True, fmu=fmu) as master:
        rows = master.run(MasterRuns.of_scenarios([load_scenario(SCENARIO)] * n))
        return rows, master.message


@pytest.mark.parametrize("fault", REFUSED)
def test_the_c_master_refuses_it_at_the_faulty_step(
    faulty_fmu: FaultyFmu, in_child: Child, fault: str
) -> None:
    rows, message = in_child(_c_rows, faulty_fmu(fault), 2)
    # each run fails on its own (the instance is freed and instantiated anew for the next)
    assert rows["status"].tolist() == [lib.UNSTICK_MASTER_ERR_EARLY_RETURN] * 2
    assert lib.UNSTICK_MASTER_ERR_EARLY_RETURN == -103
    assert_names_the_fault(message, fault)
    # nothing spun: the 200 grid steps to t = 2 s, the faulty doStep, and for the spin the one
    # accepted early return at t = 2 s before it (eventHandlingNeeded, once)
    spin = fault == "spin"
    assert rows["do_steps"].tolist() == [GRID_STEPS_BEFORE + 1 + spin] * 2
    assert rows["event_points"].tolist() == [int(spin)] * 2


def test_the_shim_is_the_plant_until_its_fault(faulty_fmu: FaultyFmu, in_child: Child) -> None:
    """The faulty FMU whose fault starts after the run (t >= 20 s) gives the installed FMU's rows
    bit for bit: only the fault differs."""
    clean, _ = in_child(_c_rows, faulty_fmu("nan", start=20.0))
    legit, _ = in_child(_c_rows, None)
    assert clean.tobytes() == legit.tobytes()
    assert legit["status"][0] == 0 and legit["converged"][0] == 1


@pytest.mark.parametrize("fault", REFUSED)
def test_both_engines_refuse_it_alike(faulty_fmu: FaultyFmu, in_child: Child, fault: str) -> None:
    """The Python master's refusal is the C master's, word for word; the sweep's C engine gives
    the reference's failed rows."""
    fmu = faulty_fmu(fault)
    base = load_scenario(SCENARIO)
    with RunWorker(fmi=3, fmu=fmu) as worker:
        python = worker.run(base, {})
    _rows, message = in_child(_c_rows, fmu)
    assert python["error"] == f"plant (FMU) error: {message}"
    got, redone, want = in_child(_engines, fmu, [2.5, 3.0])
    assert redone == 2  # the C master failed both runs (status != 0): the reference's rows
    assert got == want
    assert all(row["error"] == python["error"] for row in want[:1])


def test_an_event_at_the_step_start_runs_in_c_as_in_python(
    faulty_fmu: FaultyFmu, in_child: Child
) -> None:
    """Every doStep first returns early at its own start with eventHandlingNeeded (once per
    communication point): accepted by both engines, which agree bit for bit with the C master
    running every run itself."""
    fmu = faulty_fmu("event-at-start", start=0.0)
    got, redone, want = in_child(_engines, fmu, [2.5, 3.0, 1.7])
    assert redone == 0
    assert got == want
    assert all(row["error"] is None for row in want)
    # every doStep of the plant's own was preceded by an accepted early return at its start
    rows, _ = in_child(_c_rows, fmu)
    legit, _ = in_child(_c_rows, None)
    assert rows["do_steps"][0] == 2 * legit["do_steps"][0]
    assert rows["event_points"][0] == legit["event_points"][0] + legit["do_steps"][0]
    assert rows["final_x"][0] == legit["final_x"][0]
    with RunWorker(fmi=3, fmu=fmu) as worker:
        worker.run(load_scenario(SCENARIO), {})
        assert worker.last_do_steps == rows["do_steps"][0]


def _key(kind: str, value: Any) -> Any:
    """A row value as both engines' rows compare: floats by their bits, counts as int or None."""
    if isinstance(value, np.generic):
        value = value.item()
    if kind == "int64":
        return None if value is None or math.isnan(value) else int(value)
    if kind == "float64":
        return struct.pack("<d", value)
    return value


def _engines(fmu: Path, x_start: list[float]) -> tuple[list[Any], int, list[Any]]:
    """paper-spring at these x_start through the C engine (its rows and how many runs it sent
    to the reference) and through the reference, run by run."""
    base = load_scenario(SCENARIO)
    with CEngine(3, fmu=fmu) as engine:
        out = engine.run_chunk(base, {"x_start": np.asarray(x_start)})
        redone = engine.last_reference_runs
    got = [{k: _key(t, out[k][i]) for k, t in OUTCOME_COLUMNS.items()} for i in range(len(x_start))]
    with RunWorker(fmi=3, fmu=fmu) as worker:
        ref = [run_outcome(worker, base, {"x_start": np.float64(x)}) for x in x_start]
    want = [{k: _key(t, row[k]) for k, t in OUTCOME_COLUMNS.items()} for row in ref]
    return got, redone, want


# ---- the event rule (docs/spec.md §7): the outputs of fmi3DoStep and fmi3UpdateDiscreteStates


@pytest.mark.parametrize("fault", list(EVENT_REFUSED))
def test_the_c_master_refuses_what_the_event_rule_refuses_as_python_does(
    faulty_fmu: FaultyFmu, in_child: Child, fault: str
) -> None:
    """terminateSimulation, nextEventTimeDefined and an event iteration that never settles fail
    each C run with UNSTICK_MASTER_ERR_EVENT and the Python master's message word for word; the
    sweep's C engine gives the reference's failed rows."""
    fmu = faulty_fmu(fault)
    rows, message = in_child(_c_rows, fmu, 2)
    assert lib.UNSTICK_MASTER_ERR_EVENT == -104
    assert rows["status"].tolist() == [lib.UNSTICK_MASTER_ERR_EVENT] * 2
    assert_names_the_event_fault(message, fault)
    if fault == "terminate":  # the 200 grid steps to t = 2 s; the refused one, as a failed call
        assert rows["do_steps"].tolist() == [GRID_STEPS_BEFORE] * 2
    with RunWorker(fmi=3, fmu=fmu) as worker:
        python = worker.run(load_scenario(SCENARIO), {})
    assert python["error"] == f"plant (FMU) error: {message}"
    got, redone, want = in_child(_engines, fmu, [2.5, 3.0])
    assert redone == 2 and got == want


@pytest.mark.parametrize("fault", ["settles-late", "event-at-end"])
def test_what_the_event_rule_handles_runs_in_c_as_the_installed_plant(
    faulty_fmu: FaultyFmu, in_child: Child, fault: str
) -> None:
    """An event iteration that settles at the last call the rule allows, and an event at the end
    of every full step: the FMU fails a master that skips them, and the C master's rows are the
    installed FMU's bit for bit; both engines agree."""
    # the bound of docs/spec.md in both masters (the test FMU settles at its last call)
    assert lib.UNSTICK_MASTER_EVENT_ITERATION_LIMIT == fmi3.EVENT_ITERATION_LIMIT
    assert fmi3.EVENT_ITERATION_LIMIT == EVENT_ITERATION_LIMIT == 10
    fmu = faulty_fmu(fault, start=0.0)
    rows, message = in_child(_c_rows, fmu)
    legit, _ = in_child(_c_rows, None)
    assert rows["status"][0] == 0, message
    assert rows.tobytes() == legit.tobytes()
    got, redone, want = in_child(_engines, fmu, [2.5, 3.0, 1.7])
    assert redone == 0 and got == want
