"""Instructions per lock-step step in the C ECU node (callgrind): SimTime and PlantState E2E
checks and decode, controller step, ImpulseCmd encode and E2E protect -- the work unstick-ecu
does per step besides the socket calls. Float core, as on every ECU host. Deterministic, unlike
wall time.

    python bench/bench_ecu_node_ir.py [--frames N] [--quick]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from benchinfo import RunInfo

ROOT = Path(__file__).resolve().parents[1]
CAN = ROOT / "c_controller" / "can"
CTRL = ROOT / "c_controller"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="100 frames (smoke)")
    args = ap.parse_args()
    if args.quick:
        args.frames = 100
    info = RunInfo()
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "ecu_node_ir"
        sources = [
            CAN / "src" / "can_e2e.c",
            CAN / "src" / "ecu_node.c",
            CAN / "generated" / "unstick_can.c",
        ]
        sources += [CTRL / "src" / "controller.c", CTRL / "src" / "params.c"]
        subprocess.run(
            [
                "cc",
                "-std=c99",
                "-O2",
                "-DUNSTICK_REAL=float",
                "-I",
                str(CAN / "include"),
                "-I",
                str(CAN / "generated"),
                "-I",
                str(CTRL / "include"),
                "-o",
                str(exe),
                str(ROOT / "bench" / "ecu_node_ir.c"),
                *map(str, sources),
                "-lm",
            ],
            check=True,
        )
        out = Path(tmp) / "cg.out"
        counts = {}
        for n in (args.frames, 2 * args.frames):  # difference removes start-up cost
            subprocess.run(
                [
                    "valgrind",
                    "--tool=callgrind",
                    f"--callgrind-out-file={out}",
                    "--toggle-collect=unstick_ecu_node_rx",
                    str(exe),
                    str(n),
                ],
                check=True,
                capture_output=True,
            )
            text = out.read_text()
            m = re.search(r"^summary:\s+(\d+)", text, re.MULTILINE)
            if m is None:
                m = re.search(r"^totals:\s+(\d+)", text, re.MULTILINE)
            assert m is not None, "no callgrind summary"
            counts[n] = int(m.group(1))
    per = (counts[2 * args.frames] - counts[args.frames]) / args.frames
    print(
        f"unstick_ecu_node_rx: {per:.0f} instructions per step (SimTime + PlantState; "
        "x86-64, -O2, float core)"
    )
    info.finish()
    return 0


if __name__ == "__main__":
    sys.exit(main())
