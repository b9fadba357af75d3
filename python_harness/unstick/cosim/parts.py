"""The parts the co-simulation loops are made of, one job each: :class:`Pacer` (how long to wait
for answer n), :class:`SilenceWatch` (the silence rule: when a controller that stopped answering
stops the run), :class:`StepObserver` (what the loops report: samples, impulses, answers),
:func:`take_answer` (an answer with news, counted), and the plant's errors as one bounded line
(:func:`plant_error_message`, :class:`PlantFailed`), and the early-return rule
(:func:`refuse_early_return`, :class:`EarlyReturnRefused`), and the event rule's refusals as
:class:`EventRefused`."""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from typing import Protocol

from unstick.backends.base import Answer
from unstick.errors import UserError, shorten
from unstick.fmi.log import PlantError, PlantRefused, time_text

#: The silence rule (docs/spec.md §5), N: in lock-step, this many unanswered samples in a row
#: stop the run. A live ECU answers every sample it accepts; the E2E window tolerates up to two
#: lost frames in a row, so a third unanswered sample is no longer a lost frame.
SILENT_SAMPLES = 3
#: The silence rule, M: in either mode, unanswered samples in a row whose deadlines span this
#: much wall time (s) stop the run -- in real time a missed deadline is a late answer, which a
#: run measures, so only wall time tells a frozen controller from a slow one.
SILENT_WALL_S = 2.0
#: Old name of :data:`SILENT_SAMPLES`, kept for one release (``unstick.master``).
SILENCE_LIMIT = SILENT_SAMPLES
#: Lock-step wait for one answer (generous: python-can under TCG takes ~1 ms per round trip).
LOCKSTEP_TIMEOUT_S = 1.0
#: Longest FMU error text in a message.
PLANT_ERROR_LIMIT = 300

#: ``progress(done, total)``, called as the steps go.
Progress = Callable[[int, int], None]


class StepObserver(Protocol):
    """What the loops report of a run, as it happens (:class:`~unstick.cosim.recorder.Recorder`
    is one; a sweep run's tally is another)."""

    #: unanswered samples so far (the loops count them here)
    missed: int

    def initial(self, x: float, v: float, stuck: bool, mode: int) -> None:
        """The plant's outputs at t_0 = 0, before the first step."""

    def sample(self, n: int, x: float, v: float, stuck: bool, mode: int) -> None:
        """The plant's outputs at the grid point t_n = n·h."""

    def sample_at(self, t: float, x: float, v: float, stuck: bool, mode: int) -> None:
        """The plant's outputs at an event instant t (event-driven loop only)."""

    def add_impulse(self, n: int, p: float) -> None:
        """Impulse p (N·s) handed to the plant before step n (delivered at its start)."""

    def answer(self, ans: Answer) -> None:
        """An answer other than NO_IMPULSE and not missed (refused, or carrying an impulse)."""


class Pacer:
    """How long the loop waits for answer n: ``timeout_s`` in lock-step; in real time it
    first sleeps until sample n is due (wall start + n·h, counting an overrun when late) and
    then waits only until step n+1 is due."""

    def __init__(self, h: float, realtime: bool, timeout_s: float) -> None:
        self.h, self.realtime, self.timeout_s = h, realtime, timeout_s
        self.start = time.perf_counter()
        self.overruns = 0

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def answer_wait(self, n: int) -> float:
        if not self.realtime:
            return self.timeout_s
        due = self.start + n * self.h
        now = time.perf_counter()
        if now < due:
            time.sleep(due - now)
        else:
            self.overruns += 1
        return max(0.0, self.start + (n + 1) * self.h - time.perf_counter())


class ControllerSilent(UserError):
    """A run stopped by the silence rule (:class:`SilenceWatch`): one line naming the transport
    and the step."""


class SilenceWatch:
    """The silence rule (docs/spec.md §5): the run stops at an unanswered sample that is the
    SILENT_SAMPLES-th in a row (lock-step), or whose deadline comes SILENT_WALL_S or more after
    that of the first of the row (either mode); and a run that ends without a single answer is
    silent too. The loops report only the unanswered samples (:meth:`missed`, with their
    sample number): an answer is what ends a row, so the answered samples cost nothing here.

    ``cause``: asked once, when the rule stops a run, for what the transport saw of the
    controller (e.g. an ECU of another protocol version); None: nothing to add."""

    def __init__(
        self,
        transport: str,
        realtime: bool,
        step: float = 0.0,
        cause: Callable[[], str | None] | None = None,
    ) -> None:
        self.transport, self.realtime, self.step = transport, realtime, step
        self._cause = cause
        self.row = 0  # unanswered samples in a row, ending at sample self._last
        self._last = -1
        self._first_seq = 0
        self._first_t = 0.0
        self._since = 0.0  # wall time (perf_counter) at the first deadline of the row

    def missed(self, seq: int, t: float) -> None:
        """Sample ``seq`` (at simulated time ``t``) got no valid answer by its deadline (now);
        raises :class:`ControllerSilent` when the rule says so."""
        now = time.perf_counter()
        if seq != self._last + 1:  # an answer came between: a new row
            self.row, self._first_seq, self._first_t, self._since = 0, seq, t, now
        self._last = seq
        self.row += 1
        span = now - self._since
        if span >= SILENT_WALL_S or (not self.realtime and self.row >= SILENT_SAMPLES):
            raise ControllerSilent(self._message(t, span))

    def _where(self, t: float) -> str:
        if self.step > 0:
            return f"step {max(1, math.ceil(t / self.step - 1e-9))} (t = {t:.9g} s)"
        return f"t = {t:.9g} s"

    def _message(self, t: float, span: float) -> str:
        first = "" if self.row == 1 else f" since {self._where(self._first_t)}"
        text = (
            f"controller on {self.transport} is silent at {self._where(t)}: no valid answer to "
            f"{self.row} sample(s) in a row{first}, {span:.1f} s of wall time between their "
            f"deadlines; the run stops (silence rule: {SILENT_SAMPLES} in a row in lock-step, "
            f"or {SILENT_WALL_S:g} s)"
        )
        cause = self._cause() if self._cause is not None else None
        return f"{text}; {cause}" if cause else text

    def finish(self, exchanges: int) -> None:
        """After the last of ``exchanges`` samples: a run that never got an answer is silent."""
        if exchanges and self._first_seq == 1 and self._last == exchanges:
            cause = self._cause() if self._cause is not None else None
            text = f"controller on {self.transport} is silent: no answer in {exchanges} samples"
            raise ControllerSilent(f"{text}; {cause}" if cause else text)


def take_answer(
    ans: Answer, rec: StepObserver, silence: SilenceWatch, seq: int, t: float | None = None
) -> float:
    """An answer with news (not NO_IMPULSE) to sample ``seq`` (at ``t``; None: the grid point
    seq·h), counted: a missed one in ``rec.missed`` and by ``silence``, any other by
    ``rec.answer``; returns the impulse to deliver before the next step (N·s; 0.0 when missed
    or not firing)."""
    if ans.missed:
        rec.missed += 1
        silence.missed(seq, seq * silence.step if t is None else t)
        return 0.0
    rec.answer(ans)
    return ans.impulse


def plant_error_message(exc: PlantError) -> str:
    """One bounded line for a failed FMI call: the call and the FMU's error lines (the cause),
    not the event log of the step (which can be megabytes)."""
    text = str(exc)
    if exc.log:
        causes = [msg for status, cat, msg in exc.log if cat != "logEvents" or status != "OK"]
        head = text.split(": ", 1)[0]
        text = f"{head}: {'; '.join(causes)}" if causes else head
    return f"plant (FMU) error: {shorten(text, PLANT_ERROR_LIMIT)}"


class PlantFailed(UserError):
    """A run stopped by a failed FMI call of the plant: :func:`plant_error_message`'s line.
    After it the plant instance allows only reset and free (a sweep worker starts afresh)."""


#: The early-return rule (docs/spec.md §7, "Early return"): early returns in a row at the step's
#: own start (lastSuccessfulTime = t) that the event-driven loop accepts, each only with
#: eventHandlingNeeded (an event at the communication point, FMI 3.0 §4.2.1). The next one at the
#: same t is a spin and is refused. The C master's UNSTICK_MASTER_ZERO_PROGRESS_LIMIT is the same.
ZERO_PROGRESS_LIMIT = 1


class EarlyReturnRefused(PlantFailed):
    """An FMI 3.0 early return whose lastSuccessfulTime the event-driven loop refuses (the
    early-return rule, :func:`refuse_early_return`): one line naming the FMU, the step and the
    value. The run stops there; the plant instance is left to be freed (a sweep worker starts
    afresh, as after any :class:`PlantFailed`)."""


def refuse_early_return(fmu: str, t: float, t_n: float, last: float, event: bool, zero: int) -> int:
    """The early-return rule for an early return from ``t`` towards the grid point ``t_n`` at
    ``last`` that is *not* inside (t, t_n), after ``zero`` accepted early returns in a row at
    ``t``: an early return at ``last == t`` with ``event`` (eventHandlingNeeded) is accepted while
    ``zero`` < :data:`ZERO_PROGRESS_LIMIT` (returns ``zero + 1``); anything else raises
    :class:`EarlyReturnRefused` naming the FMU ``fmu``, the step and the value."""
    if last == t and event and zero < ZERO_PROGRESS_LIMIT:
        return zero + 1
    if math.isnan(last) or math.isinf(last):
        why = "not a finite time"
    elif last < t:
        why = "before the step's start: time would run backwards"
    elif last == t and not event:
        why = "no progress, and no eventHandlingNeeded"
    elif last == t:
        why = (
            f"no progress again ({zero + 1} early returns in a row at this time, "
            f"{ZERO_PROGRESS_LIMIT} accepted)"
        )
    else:
        why = "at or beyond the step's end: an early return ends before it"
    raise EarlyReturnRefused(
        f"plant (FMU) error: fmi3DoStep of {fmu} from t={time_text(t)} towards "
        f"{time_text(t_n)} returned early with lastSuccessfulTime={time_text(last)}: {why} "
        "(the early-return rule of docs/spec.md)"
    )


class EventRefused(PlantFailed):
    """An FMI 3.0 output the event rule refuses (docs/spec.md §7, "The event rule":
    ``terminateSimulation``, ``nextEventTimeDefined``, an event iteration that does not settle
    in :data:`~unstick.fmi.fmi3.EVENT_ITERATION_LIMIT` calls): one line naming the FMU, the time
    and the output. The run stops there, as after an :class:`EarlyReturnRefused`."""


@contextlib.contextmanager
def plant_errors() -> Iterator[None]:
    """A failed FMI call of the plant inside the block becomes :class:`PlantFailed`, one
    bounded line naming the call and the FMU's error; an output the event rule refuses
    becomes :class:`EventRefused`."""
    try:
        yield
    except PlantRefused as exc:
        raise EventRefused(f"plant (FMU) error: {exc}") from None
    except PlantError as exc:
        raise PlantFailed(plant_error_message(exc)) from None


__all__ = [
    "LOCKSTEP_TIMEOUT_S",
    "PLANT_ERROR_LIMIT",
    "SILENCE_LIMIT",
    "SILENT_SAMPLES",
    "SILENT_WALL_S",
    "ZERO_PROGRESS_LIMIT",
    "ControllerSilent",
    "EarlyReturnRefused",
    "EventRefused",
    "Pacer",
    "PlantFailed",
    "Progress",
    "SilenceWatch",
    "StepObserver",
    "plant_error_message",
    "plant_errors",
    "refuse_early_return",
    "take_answer",
    "time_text",
]
