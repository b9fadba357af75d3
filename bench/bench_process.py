"""Cost of ``unstick run`` as a process (issue 10 §4: within 1.5x of ``python -c "import numpy,
fmpy"``).

Runs, alternating so that load affects both alike, ``--repeat`` times each:

- ``unstick run paper-spring --transport sil --no-plot --out <tmp>`` (the whole command: imports,
  FMU, 1000 steps, CSV, summary.json);
- ``python -c "import numpy, fmpy"`` (the floor: what any run must import).

Reports the median wall time and the median CPU time (user + sys of the child, from
``wait4``) of both and their ratios. Then ``python -X importtime`` of the same command lists
the heavy packages it imports: pandas, matplotlib, cantools, can (python-can), dask, pyarrow
must not be among them.

    python bench/bench_process.py [--quick] [--repeat 11]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchinfo import RunInfo

TARGET = 1.5
HEAVY = ("pandas", "matplotlib", "cantools", "can", "dask", "pyarrow", "scipy")


def _timed(cmd: list[str]) -> tuple[float, float]:
    """(wall, user + sys CPU) seconds of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _pid, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode() if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"bench_process: {' '.join(cmd)} failed:\n{err[-2000:]}")
    return wall, usage.ru_utime + usage.ru_stime


def _imported(cmd: list[str]) -> list[str]:
    """Top-level packages of HEAVY that ``python -X importtime`` shows ``cmd`` importing."""
    r = subprocess.run(
        [sys.executable, "-X", "importtime", *cmd], capture_output=True, text=True, check=False
    )
    if r.returncode != 0:
        raise SystemExit(f"bench_process: importtime run failed:\n{r.stderr[-2000:]}")
    names = set()
    for line in r.stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+\d+ \|\s*(\S+)", line)
        if m:
            names.add(m.group(1).split(".")[0])
    return sorted(names & set(HEAVY))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 runs of each")
    ap.add_argument("--repeat", type=int, default=11)
    args = ap.parse_args()
    repeat = 2 if args.quick else args.repeat
    exe = shutil.which("unstick") or str(Path(sys.executable).with_name("unstick"))
    info = RunInfo()
    floor = [sys.executable, "-c", "import numpy, fmpy"]
    walls: dict[str, list[float]] = {"run": [], "floor": []}
    cpus: dict[str, list[float]] = {"run": [], "floor": []}
    with tempfile.TemporaryDirectory(prefix="bench-process-") as tmp:
        run = [exe, "run", "paper-spring", "--transport", "sil", "--no-plot", "--out", tmp]
        _timed(floor)  # warm the page cache of both
        _timed(run)
        for _ in range(repeat):
            for key, cmd in (("run", run), ("floor", floor)):
                wall, cpu = _timed(cmd)
                walls[key].append(wall)
                cpus[key].append(cpu)
        # the run through the same interpreter, for -X importtime
        probe = ["-c", "import sys; from unstick.cli import main; sys.exit(main(sys.argv[1:]))"]
        heavy = _imported([*probe, *run[1:]])
    w = {k: statistics.median(v) for k, v in walls.items()}
    c = {k: statistics.median(v) for k, v in cpus.items()}
    print(f"# medians of {repeat} alternating runs each")
    print(f"{'process':<58} {'wall [s]':>8} {'CPU [s]':>8}")
    print(
        f"{'unstick run paper-spring --transport sil --no-plot':<58} {w['run']:>8.3f} "
        f"{c['run']:>8.3f}"
    )
    label = 'python -c "import numpy, fmpy"'
    print(f"{label:<58} {w['floor']:>8.3f} {c['floor']:>8.3f}")
    print(
        f"# ratio run / floor: wall {w['run'] / w['floor']:.2f}x, CPU "
        f"{c['run'] / c['floor']:.2f}x (target <= {TARGET}x)"
    )
    print(f"# heavy packages imported by the run (-X importtime): {heavy or 'none'}")
    info.finish()
    return 0


if __name__ == "__main__":
    sys.exit(main())
