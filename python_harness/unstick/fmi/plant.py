"""One instance of a FrictionOscillator FMU, initialized and ready to step: the life cycle over
the version's calls (:mod:`unstick.fmi.calls`, :mod:`unstick.fmi.fmi2`, :mod:`unstick.fmi.fmi3`).

One class for both installed FMUs (FMI 2.0 ``FrictionOscillator.fmu``, FMI 3.0
``FrictionOscillator-fmi3.fmu``; the version is read from the model description). Value
references are looked up by name in the model description. Every FMI call that fails raises
:class:`PlantError` carrying the FMU's log lines, e.g.::

    with Plant(parameters={"x_start": 2.5}) as plant:
        n, h = 0, 1e-3
        while not plant.outputs().stuck:
            plant.do_step(n * h, h)
            n += 1

With FMI 3.0 and ``early_return=True`` a step stops at the exact time of a friction mode switch
(stick, breakaway, reversal, crossing x0): :meth:`Plant.do_step` then returns a
:class:`StepResult` with ``early=True`` and ``time`` = the event time, and the next step starts
there::

    with Plant(fmi_version=3, early_return=True, parameters={"x_start": 2.5}) as plant:
        r = plant.do_step(0.0, 10.0)   # StepResult(time=3.141592653589793..., early=True)

The extracted FMU and its parsed model description are cached per process, keyed by the
archive's SHA-256, so a second ``Plant`` of the same FMU costs no unzip and no XML parse
(:mod:`unstick.fmi.cache`).

The hot path (issue 10 §1) is the calls' own: :attr:`Plant.sample` reads all outputs with one
get per type, :attr:`Plant.step_sample` is a doStep followed by that read, both bound to the
version's calls object, so a step costs no frame of Plant's::

    with Plant(parameters={"x_start": 2.5}) as plant:
        h = 1e-3
        for n in range(1000):
            x, v, stuck, mode, stick_events = plant.step_sample(n * h, h)
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, NamedTuple

from unstick.fmi import cache
from unstick.fmi.calls import FmiCalls, Sample
from unstick.fmi.fmi2 import Fmi2Calls
from unstick.fmi.fmi3 import Fmi3Calls
from unstick.fmi.installed import fmu_path as installed_fmu_path
from unstick.fmi.log import Logger, LogLine, PlantError

__all__ = ["LogLine", "Plant", "PlantError", "PlantOutputs", "Sample", "StepResult"]


@dataclass(frozen=True)
class PlantOutputs:
    """Outputs of the plant at the current communication point."""

    x: float
    v: float
    stuck: bool
    mode: int
    friction: float
    energy: float
    impulses_applied: int
    stick_events: int


class StepResult(NamedTuple):
    """What a :meth:`Plant.do_step` reached: ``time`` (s), and ``early`` when the FMU returned
    early at a friction mode switch (FMI 3.0 with ``early_return``); then ``time`` is the event
    time exactly and the state is consistent there."""

    time: float
    early: bool


#: The calls class of each FMI major version.
CALLS: dict[int, type[FmiCalls]] = {2: Fmi2Calls, 3: Fmi3Calls}

_STATE_HEADER = struct.Struct("<8sdq")
#: Plant blob magic: in Step Mode / (FMI 3.0) in Event Mode at an event
_STATE_MAGIC, _STATE_MAGIC_EVENT = b"UNSTKPL1", b"UNSTKPE1"


class Plant:
    """One instance of a FrictionOscillator FMU, initialized and ready to step.

    ``fmu_path``: an FMU file (default: the installed one of ``fmi_version``, 2 unless given);
    ``parameters`` maps docs/spec.md §4 parameter names to values; ``logger`` receives every log
    line ``(status, category, message)``; ``log_events`` enables the ``logEvents`` category.
    ``inputs`` (``u``, ``w``) are set in Initialization Mode, so that the initial state (stuck or
    slipping, and a stuck initial state's stick event) is that of these inputs, not of their
    start values.
    ``early_return`` (FMI 3.0 only) instantiates with Event Mode and early return: every step
    stops at the next friction mode switch, the plant then sits in Event Mode at that instant
    (inputs and impulses set there act from that time on) until the next :meth:`do_step`.
    """

    #: ``()`` -> (x, v, stuck, mode, stick_events) at the current communication point: all
    #: outputs read with one get per type into the instance's buffers (:meth:`outputs` has
    #: the rest)
    sample: Callable[[], Sample]
    #: ``(t, h)`` -> :attr:`step` from ``t`` by ``h`` (floats), then :attr:`sample`: the
    #: master's step (FMI 2.0: the four calls in one frame)
    step_sample: Callable[[float, float], Sample]
    #: ``(t, h)`` -> :meth:`do_step` without the :class:`StepResult`: True when the step
    #: returned early (FMI 3.0 with ``early_return``); :attr:`time` is the time reached
    step: Callable[[float, float], bool]
    #: ``(p)``: deliver momentum ``p`` (N·s) at the start of the next doStep (increments
    #: impulse_seq)
    apply_impulse: Callable[[float], None]

    def __init__(
        self,
        fmu_path: str | Path | None = None,
        parameters: Mapping[str, float] | None = None,
        start_time: float = 0.0,
        logger: Logger | None = None,
        log_events: bool = False,
        fmi_version: int | None = None,
        early_return: bool = False,
        inputs: Mapping[str, float] | None = None,
    ) -> None:
        if fmu_path is not None:
            self._path = Path(fmu_path)
        else:
            try:
                self._path = installed_fmu_path(2 if fmi_version is None else fmi_version)
            except ValueError as exc:
                raise PlantError(str(exc), []) from None
        self._log_events = log_events
        self._calls: FmiCalls | None = None
        self._initialized = False  # fmiXTerminate is allowed only after initialization
        try:
            extracted = cache.extracted(self._path)
        except Exception as exc:  # fmpy's reader raises what the zip and XML parsers raise
            raise PlantError(f"{self._path.name}: not a readable FMU ({exc})", []) from None
        self._md, self._unzipdir = extracted.md, extracted.unzipdir
        self.fmi_version = int(self._md.fmiVersion.split(".")[0])
        if fmi_version is not None and fmi_version != self.fmi_version:
            raise PlantError(
                f"{self._path.name} is an FMI {self._md.fmiVersion} FMU, not FMI {fmi_version}",
                [],
            )
        if early_return and self.fmi_version < 3:
            raise PlantError("early return needs the FMI 3.0 FMU (fmi_version=3)", [])
        self.early_return = early_return
        self._vars = extracted.variables  # shared by the Plants of this FMU: read only
        self._parameters: dict[str, float] = {}
        self._inputs: dict[str, float] = {}
        self._start_time = float(start_time)
        kind = CALLS[3 if self.fmi_version >= 3 else 2]
        try:
            slave = cache.idle_slave(self._unzipdir) or kind.new_slave(self._md, self._unzipdir)
            try:
                calls = self._calls = kind(slave, extracted.vr, logger, early_return)
            except BaseException:
                cache.release_slave(self._unzipdir, slave)  # no instance yet: back to the pool
                raise
            calls.time = self._start_time
            # the hot path: the calls' own bound methods, no frame of Plant's per call
            self.sample, self.step_sample = calls.sample, calls.step_sample
            self.step, self.apply_impulse = calls.step, calls.apply_impulse
            calls.instantiate()
            self._initialize(parameters or {}, inputs or {})
        except BaseException:
            self.close()
            raise

    def _ref(self, name: str) -> int:
        return self._live().ref(name)

    def _live(self) -> FmiCalls:
        calls = self._calls
        assert calls is not None  # set in __init__ before anything can call this
        return calls

    def _initialize(self, parameters: Mapping[str, float], inputs: Mapping[str, float]) -> None:
        """Set ``parameters`` before and ``inputs`` in Initialization Mode, so that the initial
        state (stuck or not, the first stick event) is that of the run's own inputs."""
        calls = self._live()
        params, ins = dict(parameters), dict(inputs)
        for names, causality in ((params, "a parameter"), (ins, "an input")):
            for name in names:
                var = self._vars.get(name)
                if var is None or var.causality != causality.split()[1]:
                    raise PlantError(f"{name!r} is not {causality} of the plant FMU", [])
        calls.prepare(self._start_time, self._log_events)
        for name, value in params.items():
            calls.set_real(name, value)
        calls.enter_initialization(self._start_time)
        for name, value in ins.items():
            calls.set_real(name, value)
        calls.exit_initialization()
        self._initialized = True
        self._parameters = params
        self._inputs = ins
        calls.seq = 0
        calls.time = self._start_time

    # -- public API ---------------------------------------------------------------------------
    @property
    def parameters(self) -> dict[str, float]:
        """The parameters this instance was initialized with (names as in docs/spec.md §4)."""
        return dict(self._parameters)

    @property
    def slave(self) -> Any:
        """The fmpy slave (``FMU2Slave`` / ``FMU3Slave``) of this instance, for an FMI call
        Plant does not wrap (a test's raw get, a benchmark's raw doStep); None once closed."""
        return self._live().fmu

    @property
    def time(self) -> float:
        """The communication point reached (s)."""
        return self._live().time

    @time.setter
    def time(self, value: float) -> None:
        self._live().time = float(value)

    @property
    def model_identifier(self) -> str:
        """The FMU's model identifier (its Co-Simulation binary's name), for messages."""
        return str(self._md.coSimulation.modelIdentifier)

    @property
    def event_needed(self) -> bool:
        """FMI 3.0: eventHandlingNeeded of the last early return (False for FMI 2.0)."""
        return bool(getattr(self._live(), "event_needed", False))

    def do_step(self, t: float, h: float) -> StepResult:
        """fmiXDoStep from communication point ``t`` (must equal the plant's time) by ``h`` > 0.

        Returns the time reached: ``t + h``, or with ``early_return`` the time of the first
        friction mode switch inside the step (``early=True``; the plant is then in Event Mode
        at that instant until the next step)."""
        if self.step(t, h):
            return StepResult(self.time, True)
        return StepResult(self.time, False)

    def set_inputs(self, u: float | None = None, w: float | None = None) -> None:
        """Set the continuous force ``u`` and/or the disturbance ``w`` (N) from now on."""
        for name, value in (("u", u), ("w", w)):
            if value is not None:
                self._live().set_real(name, value)

    def set_input_derivatives(self, du: float | None = None, dw: float | None = None) -> None:
        """Order-1 time derivatives (N/s) of ``u``/``w``: linear interpolation from now on
        (FMI 2.0 only: PlantError with the FMI 3.0 FMU, which the standard gives none)."""
        calls = self._live()
        for name, value in (("u", du), ("w", dw)):
            if value is not None:
                calls.check_input_derivatives()
                calls.set_input_derivative(name, float(value))

    def outputs(self) -> PlantOutputs:
        """All outputs at the current communication point (one get per type, as
        :attr:`sample`)."""
        x, v, stuck, mode, stick_events = self.sample()
        friction, energy, impulses_applied = self._live().extras()
        return PlantOutputs(
            x=x,
            v=v,
            stuck=stuck,
            mode=mode,
            friction=friction,
            energy=energy,
            impulses_applied=impulses_applied,
            stick_events=stick_events,
        )

    def get_real(self, name: str) -> float:
        """Any Real (FMI 3.0: Float64) variable by name."""
        return self._live().get_real(name)

    def reset(
        self,
        parameters: Mapping[str, float] | None = None,
        inputs: Mapping[str, float] | None = None,
    ) -> None:
        """fmiXReset and re-initialize (with the same parameters and initial inputs unless new
        ones are given)."""
        params = self._parameters if parameters is None else parameters
        ins = self._inputs if inputs is None else inputs
        self._live().reset()
        self._initialized = False
        self._initialize(params, ins)

    def save_state(self) -> bytes:
        """Serialized FMU state, restorable with :meth:`restore_state` (also in another Plant of
        the same FMU)."""
        calls = self._live()
        raw = calls.save_state()
        magic = _STATE_MAGIC_EVENT if calls.event_mode else _STATE_MAGIC
        return _STATE_HEADER.pack(magic, calls.time, calls.seq) + raw

    def restore_state(self, blob: bytes) -> None:
        """Restore a state saved by :meth:`save_state` (of this or another Plant instance)."""
        if len(blob) < _STATE_HEADER.size:
            raise PlantError("restore state: not a Plant state (too short)", [])
        magic, t, seq = _STATE_HEADER.unpack_from(blob)
        if magic not in (_STATE_MAGIC, _STATE_MAGIC_EVENT):
            raise PlantError("restore state: not a Plant state (bad magic)", [])
        calls = self._live()
        calls.restore_state(blob[_STATE_HEADER.size :])
        calls.time = float(t)
        calls.seq = int(seq)
        calls.event_mode = magic == _STATE_MAGIC_EVENT

    def close(self) -> None:
        """Free the instance; the extracted FMU and the loaded library stay cached for the next
        Plant of the same FMU."""
        calls = self._calls
        if calls is None:
            return
        slave = calls.free(self._initialized)
        if slave is not None:
            cache.release_slave(self._unzipdir, slave)

    def __enter__(self) -> Plant:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
