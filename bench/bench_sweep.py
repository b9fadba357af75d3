"""Sweep performance (issues 11 and 23, docs/performance.md "Sweeps"): the cost of a run on a
warm worker with each engine, in instructions and in CPU time; scaling from 1 to 2 local Dask
workers; a million runs of paper-spring-disturbed through ``unstick sweep`` with the C engine,
and 10 000 with the Python engine beside it; the driver's memory; the progress bar's truth.

    python bench/bench_sweep.py            # every part (some minutes on 2 cores)
    python bench/bench_sweep.py --quick    # small sizes, seconds; no assertion on speed
    python bench/bench_sweep.py --parts million,python --json out.json

1. **fixed**: the Python engine's fixed cost per run on a warm
   :class:`~unstick.sweep.outcome.RunWorker` (overrides, controller parameters validated by the
   C core, the sil backend, ``fmi3Reset`` + parameters + initialization of the reused plant,
   inputs), against the construction of a plant in a fresh process and a second plant in a
   warm process.
2. **runs**: a whole run of paper-spring-disturbed (10 s) on a warm worker, Python engine:
   event-driven FMI 3.0 with h = 1 s (the shipped studies' setting) and h = 0.01 s, sampled
   FMI 2.0 with h = 0.01 s, with the doSteps per run; and the C engine's CPU time per run of
   the same three, a chunk of runs per call.
3. **instructions**: callgrind, load-independent, in one child process: instructions per run of
   the C master alone (``CMaster.run``), of the C engine's chunk (with its numpy columns) and
   of the Python engine (``RunWorker.run``), paper-spring-disturbed, h = 1 s, x_start drawn in
   [2, 3]; their ratio.
4. **scaling**: the same sweep (x_start uniform in [2, 3], paper-spring-disturbed, h = 1 s,
   10 s) on a LocalCluster of 1 and of 2 worker processes through ``run_sweep`` with the C
   engine, as ``unstick sweep`` runs it (chunk files and ``sweep.parquet`` in a directory, no
   table kept); runs/s from the wall time of ``run_sweep`` (cluster start excluded, the table
   written from the chunks included) and of the runs alone, the workers' and the driver's CPU
   time per run (W, D) and the ceiling they set, 2W/(W + D). 10^6 runs, the size of the
   target: the fixed costs (the first chunk's imports on each worker, the table at the end)
   weigh less in the ratio the longer the sweep.
5. **million**: ``unstick sweep`` of 10^6 runs of that sweep (``--engine c``, 2 workers, the
   progress bar on) as a child process: its wall time from start to exit (cluster start, the
   table and the totals included), the driver's resident memory sampled every 0.2 s (and its
   peak for 10^4 and 10^5 runs: flat), and the progress bar read as it is drawn -- its last
   line, and its ETA against the time the runs really took.
6. **python**: the same ``unstick sweep`` of 10^4 runs with ``--engine python``: the ratio.

The machine is shared: the load average is printed before and after every part.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from benchinfo import build_cg_lib, callgrind_windows, cpu_model

FRESH_PLANT = """
import time
from unstick.plant import Plant
t = time.perf_counter()
p = Plant(fmi_version=3, early_return=True, parameters={"x_start": 2.5})
print(time.perf_counter() - t)
"""


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def _median(xs: list[float]) -> float:
    s = sorted(xs)
    return s[len(s) // 2]


def fixed_cost(n: int) -> dict[str, float]:
    """Median seconds of a warm run's set-up (all but the stepping), of a fresh process's first
    plant (import excluded), and of a second plant in a warm process."""
    from unstick.cosim.session import RunSession
    from unstick.plant import Plant
    from unstick.scenario import load_scenario
    from unstick.sweep.outcome import RunWorker

    base = load_scenario("paper-spring-disturbed")
    worker = RunWorker(fmi=3, transport="sil", step=1.0)
    worker.run(base, {})  # warm: the plant exists
    setup: list[float] = []
    setup_cpu: list[float] = []
    for i in range(n):
        c = time.process_time()
        t = time.perf_counter()
        sc = worker.scenario(base, {"x_start": 2.0 + i / n})
        session = RunSession(sc, worker.transport, fmi=worker.fmi)
        backend = session.open_backend()
        plant = worker._plant = session.prepare(worker._plant)
        plant.outputs()
        backend.close()
        setup.append(time.perf_counter() - t)
        setup_cpu.append(time.process_time() - c)
    worker.close()
    second: list[float] = []
    for _ in range(max(3, n // 10)):
        t = time.perf_counter()
        p = Plant(fmi_version=3, early_return=True, parameters={"x_start": 2.5})
        second.append(time.perf_counter() - t)
        p.close()
    fresh: list[float] = []
    for _ in range(3 if n < 100 else 5):
        out = subprocess.run(
            [sys.executable, "-c", FRESH_PLANT], capture_output=True, text=True, check=True
        )
        fresh.append(float(out.stdout.strip().splitlines()[-1]))
    return {
        "warm_setup_s": _median(setup),
        "warm_setup_cpu_s": sum(setup_cpu) / len(setup_cpu),
        "second_plant_s": _median(second),
        "fresh_process_plant_s": _median(fresh),
    }


def whole_runs(n: int) -> dict[str, dict[str, float]]:
    """Median seconds and doSteps of a paper-spring-disturbed run on a warm worker."""
    from unstick.scenario import load_scenario
    from unstick.sweep.outcome import RunWorker

    base = load_scenario("paper-spring-disturbed")
    out: dict[str, dict[str, float]] = {}
    for label, fmi, step, count in (
        ("fmi3 events h=1", 3, 1.0, n),
        ("fmi3 events h=0.01", 3, 0.01, max(3, n // 50)),
        ("fmi2 sampled h=0.01", 2, 0.01, max(3, n // 50)),
    ):
        worker = RunWorker(fmi=fmi, transport="sil", step=step)
        worker.run(base, {})
        times: list[float] = []
        c = time.process_time()
        for i in range(count):
            t = time.perf_counter()
            row = worker.run(base, {"x_start": 2.0 + i / count})
            times.append(time.perf_counter() - t)
            assert row["error"] is None, row["error"]
        cpu = (time.process_time() - c) / count
        out[label] = {
            "run_s": _median(times),
            "run_cpu_s": cpu,
            "do_steps": float(worker.last_do_steps),
        }
        worker.close()
    return out


def c_runs(n: int) -> dict[str, dict[str, float]]:
    """CPU seconds per run of the C engine (a chunk of n runs per call), the three settings of
    :func:`whole_runs`."""
    import numpy as np
    from unstick.scenario import load_scenario
    from unstick.sweep.engine import CEngine

    base = load_scenario("paper-spring-disturbed")
    out: dict[str, dict[str, float]] = {}
    for label, fmi, step, count in (
        ("fmi3 events h=1", 3, 1.0, n),
        ("fmi3 events h=0.01", 3, 0.01, max(8, n // 50)),
        ("fmi2 sampled h=0.01", 2, 0.01, max(8, n // 50)),
    ):
        values = {"x_start": (2.0 + np.arange(count) / count).tolist()}
        with CEngine(fmi, step=step) as engine:
            engine.run_chunk(base, values)  # warm: the library loaded, the instance made
            c = time.process_time()
            rows = engine.run_chunk(base, values)
            cpu = (time.process_time() - c) / count
        assert all(e is None for e in rows["error"])
        out[label] = {"run_cpu_s": cpu, "runs": float(count)}
    return out


def _cg_child(n: int, lib_path: str) -> None:
    """The callgrind child: three bracketed windows of n runs each (the Python engine n / 10):
    CMaster.run, CEngine.run_chunk, RunWorker.run."""
    import ctypes

    import numpy as np
    from unstick.cosim.cmaster import CMaster
    from unstick.scenario import load_scenario
    from unstick.sweep.engine import CEngine, chunk_runs
    from unstick.sweep.outcome import RunWorker

    cg = ctypes.CDLL(lib_path)
    base = load_scenario("paper-spring-disturbed").with_run_settings(1.0, None)
    values = {"x_start": np.random.default_rng(1).uniform(2.0, 3.0, n).tolist()}
    runs = chunk_runs(base, values).runs
    with CMaster(3) as master:
        master.run(runs)
        cg.bench_cg_on()
        master.run(runs)
        cg.bench_cg_off()
    with CEngine(3) as engine:
        engine.run_chunk(base, values)
        cg.bench_cg_on()
        engine.run_chunk(base, values)
        cg.bench_cg_off()
    worker = RunWorker(fmi=3)
    few = max(1, n // 10)
    worker.run(base, {"x_start": 2.5})
    cg.bench_cg_on()
    for x in values["x_start"][:few]:
        worker.run(base, {"x_start": x})
    cg.bench_cg_off()
    worker.close()


def instructions(n: int) -> dict[str, float]:
    """Callgrind instructions per run of the C master, the C engine and the Python engine."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-cg-") as tmp:
        lib = build_cg_lib(Path(tmp))
        master, engine, python = callgrind_windows(
            Path(__file__), ["--cg-child", str(n), str(lib)], 3, Path(tmp)
        )
    few = max(1, n // 10)
    per = {
        "c_master_per_run": master / n,
        "c_engine_per_run": engine / n,
        "python_engine_per_run": python / few,
    }
    per["python_over_c_engine"] = per["python_engine_per_run"] / per["c_engine_per_run"]
    return per


def sweep_doc(n_runs: int) -> dict[str, Any]:
    """paper-spring-disturbed (10 s, h = 1 s, event-driven) over n_runs starting positions."""
    return {
        "name": "bench",
        "base": "paper-spring-disturbed",
        "fmi": 3,
        "step": 1.0,
        "samples": n_runs,
        "seed": 1,
        "axes": {"x_start": {"uniform": [2.0, 3.0]}},
    }


def sweep_toml(n_runs: int) -> str:
    """:func:`sweep_doc` as a sweep file."""
    return (
        'description = "bench: paper-spring-disturbed, x_start uniform in [2, 3]"\n'
        'base = "paper-spring-disturbed"\nfmi = 3\nstep = 1.0\n'
        f"samples = {n_runs}\nseed = 1\n[axes]\nx_start = {{ uniform = [2.0, 3.0] }}\n"
    )


def timed_sweep(n_runs: int, workers: int, engine: str = "c") -> dict[str, float]:
    """Runs/s of the sweep on a fresh LocalCluster of ``workers`` processes (cluster start
    timed apart), as ``unstick sweep`` runs it: the chunks and ``sweep.parquet`` written to a
    directory, no table kept (``table=False``), no maps. The CPU time of the driver's process
    (the scheduler and the nannies included) and of the workers in the sweep, per run."""
    import json

    from unstick.sweep import run_sweep
    from unstick.sweep.runner import connect

    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with tempfile.TemporaryDirectory(prefix="bench-sweep-scaling-") as tmp:
        t0 = time.perf_counter()
        with connect(None, workers) as client:
            cpu0 = client.run(time.process_time)  # also: the workers are up
            t1 = time.perf_counter()
            driver0 = time.process_time()
            run_sweep(
                sweep_doc(n_runs), client, out_dir=tmp, maps=False, engine=engine, table=False
            )
            driver_cpu = time.process_time() - driver0
            t2 = time.perf_counter()
            cpu1 = client.run(time.process_time)
        totals = json.loads((Path(tmp) / "sweep.json").read_text(encoding="utf-8"))
    worker_cpu = sum(cpu1[w] - cpu0[w] for w in cpu1 if w in cpu0)
    assert totals["runs"] == n_runs and totals["failed"] == 0, totals
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "runs": n_runs,
        "workers": workers,
        "engine": engine,  # type: ignore[dict-item]
        "cluster_start_s": t1 - t0,
        "sweep_s": t2 - t1,  # the runs, then sweep.parquet and sweep.json from the chunks
        "runs_s": totals["wall_time_s"],  # the runs alone: first task submitted to last stored
        "total_s": time.perf_counter() - t0,
        "runs_per_s": n_runs / (t2 - t1),
        "runs_per_s_runs_alone": n_runs / totals["wall_time_s"],
        "worker_cpu_per_run_s": worker_cpu / n_runs,
        "driver_cpu_per_run_s": driver_cpu / n_runs,  # the scheduler's, the nannies' included
        "runs_per_s_on_free_cores": workers * n_runs / worker_cpu,
        "converged_share": totals["converged"] / n_runs,
        "driver_rss_growth_mb": (rss1 - rss0) / 1024,
    }


_BAR = re.compile(r"(\d+)/(\d+) runs\s+(\?|[\d.]+) runs/s\s+ETA\s+(\?|[\d.]+) s")


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def cli_sweep(n_runs: int, engine: str, workers: int = 2) -> dict[str, Any]:
    """``unstick sweep`` of n_runs as a child process, with the progress bar: wall time from
    start to exit, the driver's RSS over time (every 0.2 s), the bar's lines as they come."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-cli-") as tmp:
        spec = Path(tmp) / "bench.toml"
        spec.write_text(sweep_toml(n_runs), encoding="utf-8")
        exe = Path(sys.executable).parent / "unstick"
        cmd = [str(exe), "sweep", str(spec), "--out", f"{tmp}/out", "--workers", str(workers)]
        cmd += ["--engine", engine, "--progress", "--no-maps"]
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp, bufsize=0
        )
        bar: list[tuple[float, int, int, float | None, float | None]] = []
        err: list[str] = []

        def read_bar() -> None:
            """The bar's lines as they arrive, stamped on arrival (each is drawn as "\\r" and
            the whole line, then flushed: a line is complete when its ETA is)."""
            assert proc.stderr is not None
            fd = proc.stderr.fileno()
            pending = b""
            while data := os.read(fd, 65536):
                now = time.perf_counter() - t0
                pending += data
                *lines, pending = re.split(rb"[\r\n]", pending)
                if _BAR.search(pending.decode(errors="replace")):
                    lines, pending = [*lines, pending], b""
                for raw in lines:
                    text = raw.decode(errors="replace")
                    m = _BAR.search(text)
                    if m:
                        eta = None if m.group(4) == "?" else float(m.group(4))
                        done, total = int(m.group(1)), int(m.group(2))
                        rate = None if m.group(3) == "?" else float(m.group(3))
                        bar.append((now, done, total, rate, eta))
                    elif text.strip():
                        err.append(text)

        reader = threading.Thread(target=read_bar, daemon=True)
        reader.start()
        rss: list[tuple[float, float]] = []
        while proc.poll() is None:
            mb = _rss_mb(proc.pid)
            if mb is not None:
                rss.append((time.perf_counter() - t0, mb))
            time.sleep(0.2)
        wall = time.perf_counter() - t0
        reader.join(timeout=10)
        out = proc.stdout.read().decode() if proc.stdout else ""
        if proc.returncode != 0:
            raise SystemExit(f"unstick sweep failed ({proc.returncode}): {err[-3:]}")
        totals = __import__("json").loads((Path(tmp) / "out" / "sweep.json").read_text())
    return {
        "runs": n_runs,
        "engine": engine,
        "workers": workers,
        "wall_s": wall,
        "sweep_runs_per_s": totals["runs_per_s"],
        "converged": totals["converged"],
        "failed": totals["failed"],
        "driver_rss_mb": rss,
        "bar": bar,
        "stdout": out.strip(),
    }


def bar_truth(bar: list[tuple[float, int, int, float | None, float | None]]) -> dict[str, float]:
    """What the bar said against what happened, by the times its lines arrived: its last
    line's count; the runs/s it showed against the runs its lines showed over the 5 s before
    (the bar's window); the ETA it showed against the time the runs then still took (until its
    last line), in seconds, and relative to that time while a tenth or more of the sweep's time
    was still to come (the ETA is whole seconds: near the end its rounding alone is a large
    share)."""
    t_end = bar[-1][0]
    t_first = bar[0][0]
    rate_err = 0.0
    eta_abs = 0.0
    eta_rel = 0.0
    for i, (t, done, total, rate, eta) in enumerate(bar):
        before = [b for b in bar[:i] if b[0] <= t - 5.0 and b[1] > bar[0][1]]
        if rate and before:
            seen = (done - before[-1][1]) / (t - before[-1][0])
            rate_err = max(rate_err, abs(rate - seen) / seen)
        if eta is not None and done < total:
            left = t_end - t
            eta_abs = max(eta_abs, abs(eta - left))
            if left >= 0.1 * (t_end - t_first):
                eta_rel = max(eta_rel, abs(eta - left) / left)
    return {
        "lines": float(len(bar)),
        "last_done": float(bar[-1][1]),
        "total": float(bar[-1][2]),
        "max_rate_error": rate_err,
        "max_eta_error_s": eta_abs,
        "max_eta_error_while_a_tenth_left": eta_rel,
    }


def _flat(
    rss: list[tuple[float, float]], bar: list[tuple[float, int, int, float | None, float | None]]
) -> dict[str, float]:
    """The driver's RSS: its peak; during the sweep, from the line that first shows a tenth of
    the runs done (the cluster up, pyarrow imported, the first chunks stored) to the last line
    (every run stored), its growth; and after the last line (sweep.parquet and the totals
    written from the chunk files) its peak."""
    total = bar[-1][2]
    t10 = next(t for t, done, *_ in bar if done >= total / 10)
    t_last = bar[-1][0]
    during = [mb for t, mb in rss if t10 <= t <= t_last] or [rss[-1][1]]
    at10 = [mb for t, mb in rss if t <= t10] or during[:1]
    after = [mb for t, mb in rss if t > t_last] or [during[-1]]
    return {
        "peak_mb": max(mb for _, mb in rss),
        "at_a_tenth_mb": at10[-1],
        "growth_from_a_tenth_to_all_mb": max(during) - at10[-1],
        "at_all_mb": during[-1],
        "peak_after_all_mb": max(after),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, seconds")
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument(
        "--parts",
        default="fixed,runs,instructions,scaling,million,python",
        help="comma list of: fixed, runs, instructions, scaling, million, python",
    )
    ap.add_argument("--cg-child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.cg_child:
        _cg_child(int(args.cg_child[0]), args.cg_child[1])
        return 0
    parts = set(args.parts.split(","))
    quick = args.quick
    report: dict[str, Any] = {
        "machine": f"{cpu_model()}, {os.cpu_count()} cores, {platform.platform()}",
        "python": platform.python_version(),
        "quick": quick,
    }
    print(f"machine: {report['machine']}; load {load()}")
    if "fixed" in parts:
        fc = fixed_cost(20 if quick else 500)
        report["fixed"] = fc | {"load": load()}
        print(
            f"fixed cost per run (Python engine, warm worker): {fc['warm_setup_s'] * 1e3:.3f} ms "
            f"({fc['warm_setup_cpu_s'] * 1e3:.3f} ms CPU); "
            f"a plant in a fresh process: {fc['fresh_process_plant_s'] * 1e3:.1f} ms; "
            f"a second plant in a warm process: {fc['second_plant_s'] * 1e3:.2f} ms "
            f"(load {load()})"
        )
    if "runs" in parts:
        wr = whole_runs(20 if quick else 300)
        cr = c_runs(200 if quick else 20_000)
        report["runs"] = wr | {"load": load()}
        report["c_runs"] = cr | {"load": load()}
        for label, v in wr.items():
            c = cr[label]["run_cpu_s"]
            print(
                f"paper-spring-disturbed, {label}: Python engine {v['run_s'] * 1e3:.2f} ms per run "
                f"({v['run_cpu_s'] * 1e3:.2f} ms CPU), {v['do_steps']:.0f} doSteps; C engine "
                f"{c * 1e6:.1f} us CPU: {v['run_cpu_s'] / c:.1f}x"
            )
        print(f"(load {load()})")
    if "instructions" in parts:
        ins = instructions(50 if quick else 2000)
        report["instructions"] = ins | {"load": load()}
        print(
            f"instructions per run (callgrind): C master {ins['c_master_per_run']:,.0f}, C engine "
            f"{ins['c_engine_per_run']:,.0f}, Python engine {ins['python_engine_per_run']:,.0f} "
            f"({ins['python_over_c_engine']:.1f}x) (load {load()})"
        )
    if "scaling" in parts:
        n = 2000 if quick else 1_000_000
        before = load()
        one = timed_sweep(n, 1)
        two = timed_sweep(n, 2)
        w, d = two["worker_cpu_per_run_s"], two["driver_cpu_per_run_s"]
        report["scaling"] = {
            "one": one,
            "two": two,
            "speedup": two["runs_per_s"] / one["runs_per_s"],
            "speedup_runs_alone": two["runs_per_s_runs_alone"] / one["runs_per_s_runs_alone"],
            "ceiling_2w_over_w_plus_d": 2 * w / (w + d),
            "load": f"{before} -> {load()}",
        }
        print(
            f"scaling, {n} runs, C engine: 1 worker {one['runs_per_s']:.0f} runs/s, 2 workers "
            f"{two['runs_per_s']:.0f} runs/s: {report['scaling']['speedup']:.3f}x "
            f"({report['scaling']['speedup_runs_alone']:.3f}x the runs alone, without the "
            f"table); worker CPU per run {one['worker_cpu_per_run_s'] * 1e6:.1f} / "
            f"{w * 1e6:.1f} us, the driver's {one['driver_cpu_per_run_s'] * 1e6:.2f} / "
            f"{d * 1e6:.2f} us: ceiling 2W/(W+D) {2 * w / (w + d):.3f}x (load "
            f"{report['scaling']['load']})"
        )
    if "million" in parts:
        sizes = (1_000, 10_000) if quick else (10_000, 100_000, 1_000_000)
        runs: dict[str, Any] = {}
        for n in sizes:
            before = load()
            r = cli_sweep(n, "c")
            bar = r.pop("bar")
            rss = r.pop("driver_rss_mb")
            truth, flat = bar_truth(bar), _flat(rss, bar)
            runs[str(n)] = r | {"bar": truth, "driver": flat, "load": f"{before} -> {load()}"}
            # the series, one sample a second: (s since start, MB) and (s, runs the bar showed)
            runs[str(n)]["driver_rss_series"] = [(round(t, 1), mb) for t, mb in rss[::5]]
            runs[str(n)]["bar_series"] = [(round(b[0], 1), b[1]) for b in bar[::5]]
            print(
                f"unstick sweep, {n} runs, C engine, 2 workers: {r['wall_s']:.1f} s wall from "
                f"start to exit ({r['sweep_runs_per_s']:.0f} runs/s in the sweep); driver RSS "
                f"{flat['at_a_tenth_mb']:.0f} MB at a tenth of the runs, "
                f"+{flat['growth_from_a_tenth_to_all_mb']:.1f} MB to the last run, peak "
                f"{flat['peak_after_all_mb']:.0f} MB writing the table; bar: last "
                f"{truth['last_done']:.0f}/{truth['total']:.0f}, runs/s within "
                f"{truth['max_rate_error']:.1%}, ETA within {truth['max_eta_error_s']:.1f} s "
                f"({truth['max_eta_error_while_a_tenth_left']:.1%} while a tenth was left) "
                f"(load {runs[str(n)]['load']})"
            )
        report["million"] = runs
    if "python" in parts:
        n = 1_000 if quick else 10_000
        before = load()
        r = cli_sweep(n, "python")
        bar = r.pop("bar")
        flat = _flat(r.pop("driver_rss_mb"), bar)
        report["python"] = r | {"driver": flat, "load": f"{before} -> {load()}"}
        print(
            f"unstick sweep, {n} runs, Python engine, 2 workers: {r['wall_s']:.1f} s wall "
            f"({r['sweep_runs_per_s']:.0f} runs/s in the sweep) (load {report['python']['load']})"
        )
    if args.json is not None:  # atomically, the folder created if needed
        from unstick.output.files import write_json

        write_json(args.json, report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
