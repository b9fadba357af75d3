"""What an FMU says: its log lines, and the error of a failed FMI call that carries them."""

from __future__ import annotations

import math
from collections.abc import Callable

from unstick.errors import UnstickError

#: fmiXStatus names, by value (FMI 2.0 and 3.0 share them; Pending is FMI 2.0's).
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
#: Status above which an FMI call failed (fmiXWarning; fmpy's own check).
WARNING = 1

#: One log line of the FMU: (status, category, message).
LogLine = tuple[str, str, str]
#: Called with every log line of the FMU: logger(status, category, message).
Logger = Callable[[str, str, str], None]


class PlantError(UnstickError, RuntimeError):
    """An FMI call of the plant FMU failed; ``log`` holds the FMU's log lines of that call."""

    def __init__(self, message: str, log: list[LogLine]) -> None:
        detail = "; ".join(msg for _status, _cat, msg in log)
        super().__init__(f"{message}: {detail}" if detail else message)
        self.log = log


class PlantRefused(PlantError):
    """An FMI 3.0 output the masters refuse (docs/spec.md §7, "The event rule"): the FMU asked
    for what the loop does not do (terminate early, a time event, an event iteration that does
    not settle). The message is the whole line, naming the FMU, the time and the output."""

    def __init__(self, message: str) -> None:
        super().__init__(message, [])


def time_text(value: float) -> str:
    """A time in a message: 17 significant digits (it reads back exactly), ``nan``/``inf``/``-inf``
    spelled out; the C master writes the same text (``%.17g``)."""
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return format(value, ".17g")


def decode(status: int, category: bytes | None, message: bytes | None) -> LogLine:
    """A log line of the FMU's callback arguments (bytes) as text."""
    return (
        STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status),
        (category or b"").decode("utf-8", "replace"),
        (message or b"").decode("utf-8", "replace"),
    )


__all__ = ["STATUS_NAMES", "WARNING", "LogLine", "Logger", "PlantError", "decode"]
