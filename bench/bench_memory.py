"""Peak memory of a streamed run against its length (issue 10 §3: flat within 20 MiB).

Runs ``unstick run paper-spring --transport sil --no-plot`` as a process under
``/usr/bin/time -v`` with the step chosen for 10^4, 10^5, 10^6 (and, in the full run, 10^7)
steps over the scenario's 10 s, and reports the maximum resident set size of each and its growth
over the shortest run. The rows stream to the CSV (or ``--format parquet``); memory keeps the
summary. ``--plot`` also draws the PNG (the envelope is gathered while streaming). The 10^7-step
run takes tens of minutes on a loaded machine.

    python bench/bench_memory.py [--quick] [--format csv|parquet] [--plot] [--max-exp 7]
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchinfo import RunInfo

STOP_TIME = 10.0  # s, paper-spring's
TARGET_MIB = 20.0


def peak_rss(steps: int, fmt: str, plot: bool) -> tuple[float, float]:
    """(peak RSS in MiB, wall seconds) of one ``unstick run`` process of ``steps`` steps."""
    exe = shutil.which("unstick") or str(Path(sys.executable).with_name("unstick"))
    with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
        cmd = [
            "/usr/bin/time",
            "-v",
            exe,
            "run",
            "paper-spring",
            "--transport",
            "sil",
            "--step",
            repr(STOP_TIME / steps),
            "--format",
            fmt,
            "--no-progress",
            "--out",
            tmp,
        ]
        if not plot:
            cmd.append("--no-plot")
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"bench_memory: {' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    match = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    if match is None:
        raise SystemExit("bench_memory: /usr/bin/time -v printed no maximum resident set size")
    return int(match.group(1)) / 1024.0, wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^3 and 10^4 steps only")
    ap.add_argument("--format", choices=("csv", "parquet"), default="csv")
    ap.add_argument("--plot", action="store_true", help="also draw the PNG")
    ap.add_argument("--max-exp", type=int, default=7, help="largest run: 10^N steps (default 7)")
    args = ap.parse_args()
    exps = [3, 4] if args.quick else list(range(4, args.max_exp + 1))
    info = RunInfo()
    flags = f"--format {args.format}" + ("" if args.plot else " --no-plot")
    print(f"# unstick run paper-spring --transport sil --step 10/N {flags} (/usr/bin/time -v)")
    print(f"{'steps N':>10}  {'peak RSS [MiB]':>14}  {'growth [MiB]':>12}  {'wall [s]':>9}")
    base = None
    worst = 0.0
    for e in exps:
        steps = 10**e
        rss, wall = peak_rss(steps, args.format, args.plot)
        base = rss if base is None else base
        worst = max(worst, rss - base)
        print(f"{steps:>10}  {rss:>14.1f}  {rss - base:>12.1f}  {wall:>9.1f}", flush=True)
    info.finish()
    verdict = "yes" if worst <= TARGET_MIB else "NO"
    print(f"# flat within {TARGET_MIB:g} MiB from 10^{exps[0]} to 10^{exps[-1]}: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
