"""Time to write the PNG of a long run (issue 10 §4: 10^6 rows in at most 0.5 s).

In one process: co-simulate ``paper-spring-disturbed`` (``sil``, rows in memory) with the step
chosen for N rows over its 10 s, then time only the plot writing, :func:`unstick.plots.render`
(the envelope of the rows — min/max per pixel column plus the event samples — and matplotlib
drawing it), median of ``--repeat``. matplotlib is imported, and a first figure drawn, before any
timing. Baselines, timed the same way: the PNG of the scenario's own 10^3-row run (the figure's
fixed cost; the ratio shows what the rows add) and, once, the PNG drawn through every row (what
the figure cost before the envelope).

    python bench/bench_plot.py [--quick] [--rows 1000000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from benchinfo import RunInfo
from unstick.envelope import envelope_of
from unstick.master import run_scenario
from unstick.plots import PIXEL_COLUMNS, render, time_span
from unstick.result import RunResult
from unstick.scenario import load_scenario

SCENARIO = "paper-spring-disturbed"
TARGET_S = 0.5
#: CPU seconds of each _time_render call, in call order.
CPU_TIMES: list[float] = []


def _run(rows: int) -> RunResult:
    sc = load_scenario(SCENARIO)
    return run_scenario(sc.with_run_settings(sc.stop_time / (rows - 1), None), "sil")


def _time_render(res: RunResult, out: Path, repeat: int) -> float:
    """Median wall seconds of ``render`` (CPU seconds of the process: in CPU_TIMES)."""
    times, cpus = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        render(res, out / "fig.png")
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    CPU_TIMES.append(statistics.median(cpus))
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^4 rows, 2 repeats")
    ap.add_argument("--rows", type=int, default=1_000_001, help="rows of the long run")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rows, repeat = (10_001, 2) if args.quick else (args.rows, args.repeat)
    info = RunInfo()
    with tempfile.TemporaryDirectory(prefix="bench-plot-") as tmp:
        out = Path(tmp)
        short = run_scenario(load_scenario(SCENARIO), "sil")
        t0 = time.perf_counter()
        render(short, out / "warm.png")  # imports matplotlib
        first = time.perf_counter() - t0
        t_short = _time_render(short, out, repeat)
        t0 = time.perf_counter()
        long = _run(rows)
        t_sim = time.perf_counter() - t0
        cols = long.columns()
        t_end = time_span(long.scenario)
        t0 = time.perf_counter()
        env = envelope_of(cols, t_end, PIXEL_COLUMNS)
        t_env = time.perf_counter() - t0
        t_long = _time_render(long, out, repeat)
        size = (out / "fig.png").stat().st_size
        every = {k: cols[k] for k in ("time", "x", "v", "w", "impulse", "stuck")}
        every["row"] = np.arange(len(cols["time"]))
        long.envelope = every  # draw through every row: the figure before the envelope
        t_every = _time_render(long, out, 1)
    print(f"# {SCENARIO}, sil; simulation of {rows} rows: {t_sim:.1f} s (not timed below)")
    print(f"# first figure of the process (matplotlib import included): {first:.2f} s")
    cpu_short, cpu_long, cpu_every = CPU_TIMES[-3:]
    print(
        f"# CPU [s] (process time) of the three: {cpu_short:.3f}, {cpu_long:.3f}, {cpu_every:.3f}"
    )
    print(f"{'PNG of':<40} {'rows drawn':>10}  {'wall [s]':>8}")
    print(f"{f'{short.steps + 1} rows (baseline)':<40} {short.steps + 1:>10}  {t_short:>8.3f}")
    print(f"{f'{rows} rows (envelope)':<40} {len(env['row']):>10}  {t_long:>8.3f}")
    print(f"{f'  of which the envelope of {rows} rows':<40} {'':>10}  {t_env:>8.3f}")
    print(f"{f'{rows} rows through every row (before)':<40} {rows:>10}  {t_every:>8.3f}")
    print(
        f"# ratio to the {short.steps + 1}-row baseline: {t_long / t_short:.2f}x; "
        f"speed-up over every row: {t_every / t_long:.1f}x; PNG {size} B"
    )
    info.finish()
    print(f"# PNG of {rows} rows <= {TARGET_S} s: {'yes' if t_long <= TARGET_S else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
