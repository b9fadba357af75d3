"""What every figure in docs/performance.md states besides itself: the machine, the date and the
load average around the run; plus an atomic JSON writer for ``--json FILE``.

Not a benchmark: the scripts beside it import it (``python bench/<name>.py`` puts bench/ first on
``sys.path``).
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path


def cpu_model() -> str:
    """``Model name`` of /proc/cpuinfo (what ``lscpu`` prints), else the platform's name."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, as ``uptime`` prints them."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


class RunInfo:
    """Machine, date and the load average before (at construction) and after (:meth:`finish`)."""

    def __init__(self) -> None:
        self.date = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        self.machine = f"{cpu_model()}, {os.cpu_count()} CPUs"
        self.python = platform.python_version()
        self.load_before = load_average()
        self.load_after = ""
        print(f"# {self.date}; {self.machine}; Python {self.python}")
        print(f"# load average before: {self.load_before}")

    def finish(self) -> dict[str, str]:
        self.load_after = load_average()
        print(f"# load average after: {self.load_after}")
        return self.as_dict()

    def as_dict(self) -> dict[str, str]:
        return {
            "date": self.date,
            "machine": self.machine,
            "python": self.python,
            "load_average_before": self.load_before,
            "load_average_after": self.load_after,
        }


def write_json(path: Path, obj: object) -> None:
    """Write ``obj`` as JSON to ``path`` atomically (temp file in the same folder, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(json.dumps(obj, indent=2) + "\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
