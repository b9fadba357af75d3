"""One run of one scenario, from its set-up to its :class:`~unstick.result.RunResult`: the one
recipe behind ``unstick run`` (and ``demo``, ``hil``, ``unstick.run``), the sweep worker and
``unstick compare``.

A :class:`RunSession` is made once per run. It parses the transport and checks the run settings
and the controller's parameters there, once; it opens the backend (:meth:`open_backend`) and
the plant (:meth:`open_plant`, or :meth:`prepare` for a plant kept between runs), picks the
loop -- sampled (:func:`~unstick.cosim.lockstep.lockstep_steps`) or event-driven
(:func:`~unstick.cosim.events.event_steps`) -- and runs it with the pacer and the silence
watch (:meth:`drive`), and maps the plant's errors to one line (:meth:`plant_errors`).
:meth:`run` does all of it with a :class:`~unstick.cosim.recorder.Recorder` and builds the
run's RunResult, once, when the run ends; the sweep worker drives its own tally, compare its
force loop (:mod:`unstick.cosim.forced`), each through the same session.
"""

from __future__ import annotations

from pathlib import Path

from unstick.backends import check_run, make_backend
from unstick.backends.base import Backend, BackendOptions, Transport, parse_transport
from unstick.controller import ControllerParams
from unstick.cosim.events import event_steps
from unstick.cosim.lockstep import lockstep_steps
from unstick.cosim.parts import (
    LOCKSTEP_TIMEOUT_S,
    Pacer,
    Progress,
    SilenceWatch,
    StepObserver,
    plant_errors,
)
from unstick.cosim.recorder import Drive, Recorder
from unstick.errors import UserError
from unstick.fmi.foreign import check_plant_fmu
from unstick.fmi.plant import Plant
from unstick.result import RunResult
from unstick.rows import RowSink
from unstick.scenario import Scenario


class RunSession:
    """One co-simulation of ``scenario`` (module docstring).

    ``transport``: a transport string (``sil``, ``virtual``, ``ecu:<ch>``, ``socketcan:<ch>``,
    ``pil``) or a parsed one; ``realtime`` paces the loop by the wall clock; ``fmi``: the plant
    FMU, 2 (sampled) or 3 (event-driven unless ``sample_only``); ``timeout_s``: the lock-step
    wait for one answer; ``can_log``: a CAN transport's frame log; ``firmware``: ``pil``'s ELF;
    ``fmu``: a plant FMU file of that version with the same interface (docs/spec.md §4) instead
    of the installed one (None).
    Bad settings, a run the transport cannot carry (the run-range check,
    :func:`unstick.backends.check_run`) and bad controller parameters raise
    :class:`UserError` here, before anything runs."""

    def __init__(
        self,
        scenario: Scenario,
        transport: str | Transport = "sil",
        *,
        realtime: bool = False,
        fmi: int = 2,
        sample_only: bool = False,
        timeout_s: float = LOCKSTEP_TIMEOUT_S,
        can_log: Path | None = None,
        firmware: Path | None = None,
        fmu: Path | None = None,
    ) -> None:
        self.scenario = scenario
        self.transport = (
            transport if isinstance(transport, Transport) else parse_transport(transport)
        )
        if fmi not in (2, 3):
            raise UserError(f"--fmi must be 2 or 3, not {fmi!r}")
        self.fmi = fmi
        self.fmu = None if fmu is None else check_plant_fmu(Path(fmu), fmi)
        self.event_driven = fmi == 3 and not sample_only
        if self.event_driven and realtime:
            raise UserError("the event-driven FMI 3.0 master is lock-step; use --sample-only")
        self.realtime = realtime
        self.timeout_s = timeout_s
        check_run(self.transport, scenario.step, scenario.stop_time, realtime)
        self.params: ControllerParams = scenario.controller_params()
        log = can_log if self.transport.uses_can else None
        self.options = BackendOptions(log_path=log, realtime=realtime, firmware=firmware)

    # ---- what a run opens -------------------------------------------------------------------
    def open_backend(self) -> Backend:
        """The controller behind the session's transport, with its parameters and the
        actuator's limit (the caller closes it)."""
        return make_backend(self.transport, self.params, self.scenario.max_impulse, self.options)

    def open_plant(self) -> Plant:
        """A new plant instance for this run: the session's FMU, with early return when
        event-driven, the scenario's parameters and initial inputs."""
        sc = self.scenario
        return Plant(
            self.fmu,
            fmi_version=self.fmi,
            early_return=self.event_driven,
            parameters=sc.plant_parameters(),
            inputs=sc.plant_inputs(),
            start_time=0.0,
        )

    def prepare(self, plant: Plant | None) -> Plant:
        """``plant`` (an instance of this session's FMU kept between runs, as a sweep worker
        does) reset to this run's parameters and initial inputs, or a new one when None."""
        if plant is None:
            return self.open_plant()
        plant.reset(self.scenario.plant_parameters(), self.scenario.plant_inputs())
        return plant

    #: a failed FMI call of the plant inside the block becomes PlantFailed, one bounded line
    plant_errors = staticmethod(plant_errors)

    # ---- the loop ---------------------------------------------------------------------------
    def drive(
        self,
        plant: Plant,
        backend: Backend,
        observer: StepObserver,
        progress: Progress | None = None,
    ) -> Drive:
        """The run's loop on ``plant`` (at t_0) and ``backend``, told to ``observer``: the
        sample of t_0, the sampled or the event-driven steps with their pacer and silence
        watch, and the silence check at the end."""
        sc = self.scenario
        h, n_steps = sc.step, sc.n_steps
        cause = getattr(backend, "silence_cause", None)
        silence = SilenceWatch(backend.transport, self.realtime, h, cause)
        with self.plant_errors():
            x, v, stuck, mode, stick_events = plant.sample()
            observer.initial(x, v, stuck, mode)
            pacer = Pacer(h, self.realtime, self.timeout_s)
            args = (plant, backend, observer, silence, pacer, n_steps, stick_events, progress)
            do_steps: int | None = None
            exchanges = n_steps
            if self.event_driven:
                stick_events, do_steps, exchanges = event_steps(*args)
            else:
                stick_events = lockstep_steps(*args)
            wall = pacer.elapsed()
            silence.finish(exchanges)
        return Drive(stick_events, do_steps, wall, pacer.overruns)

    def run(
        self,
        *,
        backend: Backend | None = None,
        sink: RowSink | None = None,
        progress: Progress | None = None,
    ) -> RunResult:
        """The whole run (module docstring) and its :class:`RunResult`. ``backend``: one the
        caller opened (and closes), else the session opens and closes its own; with a ``sink``
        the rows stream to it and the result keeps only the summary
        (:class:`~unstick.cosim.recorder.Recorder`)."""
        own = backend is None
        live = self.open_backend() if backend is None else backend
        try:
            rec = Recorder(self.scenario, sink, events=self.event_driven)
            with self.plant_errors(), self.open_plant() as plant:
                drive = self.drive(plant, live, rec, progress)
            counters = live.counters()
        finally:
            if own:
                live.close()
        return rec.result(live.transport, self.realtime, drive, counters, self.fmi)


__all__ = ["RunSession"]
