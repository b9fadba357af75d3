"""FMI 3.0 Co-Simulation: the calls of one instance through fmpy's ``FMU3Slave``, with Event
Mode and early return (:class:`~unstick.fmi.calls.FmiCalls`)."""

from __future__ import annotations

import ctypes
import os
from typing import Any, ClassVar

import fmpy
from fmpy.fmi3 import FMU3Slave

from unstick.fmi.calls import P_BOOL, P_DOUBLE, FmiCalls, Sample
from unstick.fmi.log import WARNING, PlantError, PlantRefused, decode, time_text

#: The event rule (docs/spec.md §7): calls of fmi3UpdateDiscreteStates in one Event Mode until
#: discreteStatesNeedUpdate is false; an FMU still asking after this many is refused. The C
#: master's UNSTICK_MASTER_EVENT_ITERATION_LIMIT is the same.
EVENT_ITERATION_LIMIT = 10


def event_rule(call: str, fmu: str, when: str, output: str, why: str) -> PlantRefused:
    """The event rule's refusal of ``output`` returned by ``call`` of ``fmu`` ``when`` (``at
    t=...`` or ``from t=...``): one line, the C master's text word for word."""
    return PlantRefused(
        f"{call} of {fmu} {when} returned {output}: {why} (the event rule of docs/spec.md)"
    )


def library_path(unzipdir: str, model_identifier: str, platform_tuple: str) -> str:
    """The FMI 3.0 binary of ``platform_tuple`` in an extracted FMU (FMI 3.0 §2.5.1.4:
    ``binaries/<platform tuple>/``): the one fmpy's ``FMU3Slave`` loads, and the C master."""
    return os.path.join(
        unzipdir, "binaries", platform_tuple, model_identifier + fmpy.sharedLibraryExtension
    )


def resource_location(unzipdir: str) -> str:
    """The ``resourcePath`` of an extracted FMU (the folder with a trailing separator, as fmpy's
    instantiate passes it)."""
    return os.path.join(unzipdir, "resources") + os.path.sep


class Fmi3Calls(FmiCalls):
    """FMI 3.0 Co-Simulation (fmpy ``FMU3Slave``); with ``early_return`` instantiated with
    Event Mode and early return: a step stops at the next friction mode switch and the
    instance then sits in Event Mode at that instant until the next step."""

    version = 3
    slave_type = FMU3Slave
    hot_names: ClassVar[dict[str, str]] = {
        "doStep": "fmi3DoStep",
        "getReal": "fmi3GetFloat64",
        "getInteger": "fmi3GetInt32",
        "getBoolean": "fmi3GetBoolean",
        "setReal": "fmi3SetFloat64",
        "setInteger": "fmi3SetInt32",
    }
    value_types: ClassVar[dict[str, Any]] = {
        "getReal": ctypes.c_double,
        "setReal": ctypes.c_double,
        "getInteger": ctypes.c_int32,
        "setInteger": ctypes.c_int32,
        "getBoolean": ctypes.c_bool,
    }
    do_step_args: ClassVar[list[Any]] = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_bool,
        *([P_BOOL] * 3),
        P_DOUBLE,
    ]
    size_args: ClassVar[list[Any]] = [ctypes.c_size_t]
    real_calls = ("getFloat64", "setFloat64")
    state_calls = (
        "getFMUState",
        "setFMUState",
        "freeFMUState",
        "serializeFMUState",
        "deserializeFMUState",
    )
    free_call = "fmi3FreeInstance"
    #: eventHandlingNeeded of the last early return
    event_needed = False

    def _bind(self) -> None:
        super()._bind()
        # fmi3DoStep's out flags: eventHandlingNeeded, terminateSimulation, earlyReturn
        self._step_flags = [(ctypes.c_bool * 1)() for _ in range(3)]
        self._step_last = (ctypes.c_double * 1)()

    def _instantiate(self, f: Any) -> None:
        def log3(_env: Any, status: int, category: bytes, message: bytes) -> None:
            self.log(decode(status, category, message))

        def intermediate_update(
            _env: Any,
            _time: float,
            _set_requested: bool,
            _get_allowed: bool,
            _step_finished: bool,
            can_return_early: bool,
            early_return_requested: Any,
            early_return_time: Any,
        ) -> None:
            # return at the mode switch itself (earlyReturnTime <= the event time)
            early_return_requested[0] = bool(can_return_early)
            early_return_time[0] = _time

        # loggingOn: FMI 3.0 silences even errors without it; categories pick the rest
        f.instantiate(
            loggingOn=True,
            eventModeUsed=self.early_return,
            earlyReturnAllowed=self.early_return,
            logMessage=log3,
            intermediateUpdate=intermediate_update if self.early_return else None,
        )
        self._keep = (log3, intermediate_update)

    def prepare(self, start_time: float, log_events: bool) -> None:
        if log_events:
            categories = self._categories(log_events)
            self.call("setDebugLogging", lambda f: f.setDebugLogging(True, categories))
        else:  # loggingOn = true enabled every category: events off again
            self.call("setDebugLogging", lambda f: f.setDebugLogging(False, ["logEvents"]))

    def enter_initialization(self, start_time: float) -> None:
        self.call(
            "enterInitializationMode",
            lambda f: f.enterInitializationMode(startTime=start_time),
        )

    def exit_initialization(self) -> None:
        super().exit_initialization()
        self.event_mode = self.early_return  # with Event Mode, initialization ends there

    def check_input_derivatives(self) -> None:
        raise PlantError("input derivatives: FMI 3.0 has none (u and w are held over a step)", [])

    def reset(self) -> None:
        super().reset()
        self.event_mode = False

    def _leave_event_mode(self, t: float) -> None:
        """Event Mode at ``t`` left by the event rule (docs/spec.md §7): fmi3UpdateDiscreteStates
        until discreteStatesNeedUpdate is false, at most EVENT_ITERATION_LIMIT times, refusing
        terminateSimulation and nextEventTimeDefined; then fmi3EnterStepMode. Our FMU's single
        update with nothing set is the fast path."""
        out = self.call("updateDiscreteStates", lambda f: f.updateDiscreteStates())
        if out[0] or out[1] or out[4]:  # discreteStatesNeedUpdate, terminate-, nextEventTimeDefined
            self._event_iteration(t, out)
        self.call("enterStepMode", lambda f: f.enterStepMode())
        self.event_mode = False

    def _event_iteration(self, t: float, out: tuple[Any, ...]) -> None:
        """The rest of the event iteration at ``t`` after an update that returned ``out``: more
        updates until one settles (EVENT_ITERATION_LIMIT in all), or the refusal."""
        fmu = self.fmu.modelIdentifier
        for calls in range(1, EVENT_ITERATION_LIMIT + 1):
            again, terminate, _nominals, _values, timed, next_time = out
            if terminate:
                output, why = "terminateSimulation=true", "a run has no early end"
            elif timed:
                output = f"nextEventTimeDefined=true (nextEventTime={time_text(next_time)})"
                why = "the loop schedules no time events"
            elif not again:
                return
            elif calls < EVENT_ITERATION_LIMIT:
                out = self.call("updateDiscreteStates", lambda f: f.updateDiscreteStates())
                continue
            else:
                output = f"discreteStatesNeedUpdate=true {calls} times in a row"
                why = "an event iteration that does not settle"
            raise event_rule("fmi3UpdateDiscreteStates", fmu, f"at t={time_text(t)}", output, why)

    # -- the hot path -----------------------------------------------------------------------
    def step(self, t: float, h: float) -> bool:
        """fmi3DoStep from ``t`` by ``h``: True when it returned early (``early_return``);
        :attr:`time` is the time reached, the event time exactly after an early return (the
        instance is then in Event Mode there until the next step): the FMU's lastSuccessfulTime
        as it gave it, with :attr:`event_needed` its eventHandlingNeeded (the loops judge them:
        docs/spec.md §7, "The early-return rule"). After a full step :attr:`time` is ``t + h``,
        whatever lastSuccessfulTime says (FMI 3.0 lets it deviate); with eventHandlingNeeded
        the instance is then in Event Mode at ``t + h``, as after an early return (the event
        rule). terminateSimulation is refused (:class:`~unstick.fmi.log.PlantRefused`)."""
        c = self._instance("doStep")
        t, h = float(t), float(h)
        if self.event_mode:
            self._leave_event_mode(t)
        pending = self.pending
        if pending:
            pending.clear()
        event, terminate, early = self._step_flags
        status = self._c_do_step(c, t, h, True, event, terminate, early, self._step_last)
        if status > WARNING:
            raise self._failed("doStep", "doStep", status)
        if terminate[0]:
            raise event_rule(
                "fmi3DoStep",
                self.fmu.modelIdentifier,
                f"from t={time_text(t)}",
                "terminateSimulation=true",
                "a run has no early end",
            )
        if early[0]:
            self.time = self._step_last[0]
            self.event_needed = bool(event[0])
            if self.early_return:
                self.call("enterEventMode", lambda f: f.enterEventMode())
                self.event_mode = True
            return True
        self.time = t + h
        if event[0] and self.early_return:  # an event at the step's end: Event Mode at t + h
            self.call("enterEventMode", lambda f: f.enterEventMode())
            self.event_mode = True
        return False

    def sample(self) -> Sample:
        """(x, v, stuck, mode, stick_events): one get per type into the buffers."""
        c = self._instance("get outputs")
        pending = self.pending
        if pending:
            pending.clear()
        real = self._real_val
        status = self._c_get_real(c, self._real_vr, 4, real, 4)
        if status > WARNING:
            raise self._failed("getReal", "getReal", status)
        if pending:
            pending.clear()
        ints = self._int_val
        status = self._c_get_int(c, self._int_vr, 3, ints, 3)
        if status > WARNING:
            raise self._failed("getInteger", "getInteger", status)
        if pending:
            pending.clear()
        stuck = self._bool_val
        status = self._c_get_bool(c, self._bool_vr, 1, stuck, 1)
        if status > WARNING:
            raise self._failed("getBoolean", "getBoolean", status)
        return real[0], real[1], stuck[0] != 0, ints[0], ints[2]

    def step_sample(self, t: float, h: float) -> Sample:
        """:meth:`step`, then :meth:`sample`."""
        self.step(t, h)
        return self.sample()

    def apply_impulse(self, p: float) -> None:
        """Momentum ``p`` (N·s) at the start of the next doStep (``impulse_seq`` + 1)."""
        c = self._instance("set impulse")
        self.seq += 1
        pending = self.pending
        if pending:
            pending.clear()
        self._impulse_val[0] = p
        status = self._c_set_real(c, self._impulse_vr, 1, self._impulse_val, 1)
        if status > WARNING:
            raise self._failed("set impulse", "setReal", status)
        if pending:
            pending.clear()
        self._seq_val[0] = self.seq
        status = self._c_set_int(c, self._seq_vr, 1, self._seq_val, 1)
        if status > WARNING:
            raise self._failed("set impulse_seq", "setInteger", status)


__all__ = ["Fmi3Calls", "library_path", "resource_location"]
