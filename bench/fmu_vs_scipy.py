"""Accuracy vs cost: the FMU's exact event-driven solver against scipy's solve_ivp (DOP853 with
event location and a stick/slip mode machine written here) on the paper case with a constant
disturbance w = +0.4 (docs/spec.md §8): from x = 2.5 the mass sticks at 0.3, then the paper's
impulses give 0.08851..., 0.02552..., ... Reference values: the closed forms (eq. 24, smaller root).

Three ways to the same four stuck positions:

- scipy DOP853 at rtol 1e-8, 1e-10, 1e-12 (atol = rtol/100): its cost grows with the number of
  events (one solve_ivp per slip segment) and the tolerance (right-hand-side evaluations);
- the FMI 2.0 FMU through fmpy sampled at h = 1, 0.1, 0.01, 0.001: exact at any h, its cost grows
  with T/h (per step one doStep and one get per type, ``Plant.step_sample``, as in the master;
  at h = 0.01 also through the general ``do_step`` + ``outputs()``);
- the FMI 3.0 FMU with early return at h = 100 s: one doStep per friction event (the FMU stops
  at the stick instant), so its cost, like scipy's, grows with the events.

Times are process CPU time (``time.process_time``: waiting for a core on a loaded machine does
not count), medians over ``--repeat`` interleaved repetitions; the FMU's exclude the instance
creation (the stepping loop only). The ratio of two variants is the median of their per-repetition
ratios (paired: both ran back to back under the same load).

    python bench/fmu_vs_scipy.py [--repeat 7] [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from benchinfo import RunInfo, write_json
from scipy.integrate import solve_ivp
from unstick.plant import Plant

W, ALPHA, K, M = 0.4, 1.0, 1.0, 1.0
N_STICKS = 4


def exact_sequence() -> list[float]:
    """0.3, then the smaller root of k/2 x^2 - (alpha + w) x + w xi = 0 (w opposes the motion)."""
    xs = [0.3]
    while len(xs) < N_STICKS:
        c = W * xs[-1]
        b = ALPHA + W
        xs.append(2 * c / (b + math.sqrt(b * b - 2 * K * c)))
    return xs


def impulse(xi: float) -> float:
    return -math.copysign(math.sqrt(M * (2 * ALPHA * abs(xi) - K * xi * xi)), xi)


LABELS = {"solve_ivp_calls": "solve_ivp calls", "rhs_evaluations": "RHS evaluations",
          "do_steps": "doSteps"}  # fmt: skip

# Each variant returns (stuck positions, CPU seconds of its solving loop, work counter).
Outcome = tuple[list[float], float, dict[str, int]]


def scipy_sequence(rtol: float) -> Outcome:
    """Stick/slip mode machine around solve_ivp(DOP853) with a terminal v = 0 event."""
    t0 = time.process_time()
    x, v, sticks = 2.5, 0.0, []
    segments = nfev = 0
    while len(sticks) < N_STICKS:
        if v == 0.0:
            f = -K * x + W
            if abs(f) <= ALPHA:  # stuck: the controller fires the paper's impulse
                sticks.append(x)
                v = impulse(x) / M
                continue
            s = math.copysign(1.0, f)
        else:
            s = math.copysign(1.0, v)

        def rhs(_t: float, y: np.ndarray, s: float = s) -> list[float]:
            return [y[1], (-K * y[0] - s * ALPHA + W) / M]

        def stop(_t: float, y: np.ndarray) -> float:
            return y[1]

        stop.terminal = True  # type: ignore[attr-defined]
        stop.direction = -s  # type: ignore[attr-defined]
        sol = solve_ivp(
            rhs, (0.0, 100.0), [x, v], method="DOP853", rtol=rtol, atol=rtol * 1e-2, events=stop
        )
        segments += 1
        nfev += int(sol.nfev)
        x, v = float(sol.y_events[0][0][0]), 0.0
    return sticks, time.process_time() - t0, {"solve_ivp_calls": segments, "rhs_evaluations": nfev}


def _fmu_sequence(plant: Plant, h: float) -> Outcome:
    """Step ``plant`` by h (or to its next event) through the master's hot path
    (``Plant.step_sample``: one doStep, one get per type), the impulse at the stick sample."""
    sticks: list[float] = []
    t0 = time.process_time()
    plant.set_inputs(w=W)
    n_seen = steps = 0
    while len(sticks) < N_STICKS:
        x, _v, _stuck, _mode, stick_events = plant.step_sample(plant.time, h)
        steps += 1
        if stick_events > n_seen:
            n_seen = stick_events
            sticks.append(x)
            plant.apply_impulse(impulse(x))
    return sticks, time.process_time() - t0, {"do_steps": steps}


def fmu2_sequence(h: float) -> Outcome:
    """The FMI 2.0 FMU sampled at h."""
    with Plant(parameters={"x_start": 2.5}) as plant:
        return _fmu_sequence(plant, h)


def fmu2_general_api(h: float) -> Outcome:
    """The same through the general API: ``do_step`` + ``outputs()`` (a PlantOutputs per step)."""
    sticks: list[float] = []
    with Plant(parameters={"x_start": 2.5}) as plant:
        t0 = time.process_time()
        plant.set_inputs(w=W)
        n_seen = steps = 0
        while len(sticks) < N_STICKS:
            plant.do_step(plant.time, h)
            steps += 1
            out = plant.outputs()
            if out.stick_events > n_seen:
                n_seen = out.stick_events
                sticks.append(out.x)
                plant.apply_impulse(impulse(out.x))
        return sticks, time.process_time() - t0, {"do_steps": steps}


def fmu3_sequence(h: float) -> Outcome:
    """The FMI 3.0 FMU with early return: doStep towards t + h stops at every friction event."""
    with Plant(fmi_version=3, early_return=True, parameters={"x_start": 2.5}) as plant:
        return _fmu_sequence(plant, h)


def variants(quick: bool) -> list[tuple[str, Callable[[], Outcome]]]:
    out: list[tuple[str, Callable[[], Outcome]]] = [
        (f"scipy DOP853 rtol={r:g}", lambda r=r: scipy_sequence(r)) for r in (1e-8, 1e-10, 1e-12)
    ]
    for h in (1.0, 0.1, 0.01) if quick else (1.0, 0.1, 0.01, 0.001):
        out.append((f"FMI 2.0 FMU, h={h:g}", lambda h=h: fmu2_sequence(h)))
    out.append(("FMI 2.0 FMU, h=0.01, do_step + outputs()", lambda: fmu2_general_api(0.01)))
    out.append(("FMI 3.0 FMU early return, h=100", lambda: fmu3_sequence(100.0)))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--repeat", type=int, default=7, help="interleaved repetitions (median)")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON here")
    ap.add_argument("--quick", action="store_true", help="one repetition, no h = 0.001 (smoke)")
    args = ap.parse_args()
    repeat = 1 if args.quick else args.repeat
    info = RunInfo()
    exact = exact_sequence()
    print(f"stuck positions (closed form): {', '.join(f'{x:.15g}' for x in exact)}")
    cases = variants(args.quick)
    cpu: dict[str, list[float]] = {name: [] for name, _ in cases}
    last: dict[str, Outcome] = {}
    for _ in range(repeat):
        for name, fn in cases:
            last[name] = fn()
            cpu[name].append(last[name][1])
    rows = []
    print("| solver | max stuck-position error (m) | CPU time (ms) | work |")
    print("|---|---|---|---|")
    for name, _ in cases:
        sticks, _, work = last[name]
        err = max(abs(a - b) for a, b in zip(sticks, exact, strict=True))
        med = statistics.median(cpu[name])
        work_text = ", ".join(f"{v} {LABELS[k]}" for k, v in work.items())
        print(f"| {name} | {err:.2g} | {med * 1e3:.2f} | {work_text} |")
        rows.append({"solver": name, "max_error": err, "cpu_ms_median": med * 1e3, **work})

    def paired(a: str, b: str) -> float:
        return statistics.median(x / y for x, y in zip(cpu[a], cpu[b], strict=True))

    scipy12 = "scipy DOP853 rtol=1e-12"
    ratios = {
        f"{a} / {scipy12}": paired(a, scipy12)
        for a in (
            "FMI 2.0 FMU, h=0.01",
            "FMI 2.0 FMU, h=0.01, do_step + outputs()",
            "FMI 2.0 FMU, h=0.1",
            "FMI 3.0 FMU early return, h=100",
        )
    }
    for k, v in ratios.items():
        print(f"CPU-time ratio {k}: {v:.2f}")
    meta = info.finish()
    if args.json:
        write_json(args.json, {**meta, "repeat": repeat, "rows": rows, "paired_ratios": ratios})
    return 0


if __name__ == "__main__":
    sys.exit(main())
