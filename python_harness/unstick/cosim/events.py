"""The event-driven co-simulation loop (FMI 3.0, ``unstick run --fmi 3``; docs/spec.md §7,
"The loop rule").

The controller still samples on the grid t_n = n·h (times computed as n·h, never accumulated),
but the plant runs as the FMI 3.0 FMU with Event Mode and early return, so a doStep towards
t_n stops at every friction mode switch inside it. At such an event the row (t_e, x, v, …) is
recorded with ``event = 1``. If the mass has just stuck, the sample (x, stuck) of t_e is offered
to the controller at t_e itself (in ``sil`` at once; on CAN with the SimTime of t_e), and an
impulse it fires is set in Event Mode and delivered at t_e: the paper's ideal controller, which
fires at the stick instant instead of up to h later. Other events (breakaway, reversal, crossing
x0) are recorded only. At every grid point the sample is offered as in the sampled loop
(:mod:`unstick.cosim.lockstep`), so a controller with a dwell still sees its periodic samples.

The loop does not trust the FMU's lastSuccessfulTime: an early return must end inside the step,
t < lastSuccessfulTime < t_n, or at t itself with eventHandlingNeeded, once in a row
(:func:`~unstick.cosim.parts.refuse_early_return`, docs/spec.md §7 "The early-return rule");
anything else stops the run with :class:`~unstick.cosim.parts.EarlyReturnRefused` before the
outputs are read, so a misbehaving FMU can neither spin the loop nor run it backwards.

The plant's other event outputs follow the event rule (docs/spec.md §7), in
:class:`~unstick.fmi.fmi3.Fmi3Calls`: Event Mode is left by an event iteration of at most
:data:`~unstick.fmi.fmi3.EVENT_ITERATION_LIMIT` updates, an eventHandlingNeeded at a full step's
end enters Event Mode at t_n (its grid point is then offered there as any other), and
terminateSimulation or a time event stop the run with :class:`~unstick.cosim.parts.EventRefused`.

The cost of a run grows with the number of events, not with T/h: with h = 1 s a paper run takes
a few dozen doSteps (docs/performance.md).
"""

from __future__ import annotations

from unstick.backends.base import NO_IMPULSE, Backend
from unstick.cosim.parts import (
    Pacer,
    Progress,
    SilenceWatch,
    StepObserver,
    refuse_early_return,
    take_answer,
)
from unstick.fmi.plant import Plant

__all__ = ["event_steps"]


def event_steps(
    plant: Plant,
    backend: Backend,
    rec: StepObserver,
    silence: SilenceWatch,
    pacer: Pacer,
    n_steps: int,
    stick_events: int,
    progress: Progress | None = None,
) -> tuple[int, int, int]:
    """Grid steps 1..``n_steps`` of the event-driven loop (module docstring) on an FMI 3.0
    plant with early return that has been sampled at t_0, told to ``rec``; returns the FMU's
    stick counter after the last step (``stick_events`` if there is none), the doSteps made
    and the samples offered (grid points and stick instants)."""
    h, timeout_s = pacer.h, pacer.timeout_s
    do_steps = 0
    step, sample_plant, exchange, news = plant.step, plant.sample, backend.exchange, take_answer
    pending, seq, n, t = 0.0, 0, 1, 0.0
    zero = 0  # accepted early returns in a row at the step's own start (the early-return rule)
    while n <= n_steps:
        if pending != 0.0:
            plant.apply_impulse(pending)
            rec.add_impulse(n, pending)
            pending = 0.0
        t_n = n * h
        early = step(t, t_n - t)
        do_steps += 1
        if early:
            t_e = plant.time
            if t < t_e < t_n:
                zero = 0
            else:
                zero = refuse_early_return(
                    plant.model_identifier, t, t_n, t_e, plant.event_needed, zero
                )
            t = t_e
            x, v, stuck, mode, stick_events = sample_plant()
            rec.sample_at(t, x, v, stuck, mode)
            if not stuck:
                continue  # breakaway, reversal, crossing x0: recorded, not offered
        else:
            t, zero = t_n, 0
            x, v, stuck, mode, stick_events = sample_plant()
            rec.sample(n, x, v, stuck, mode)
            if progress is not None:
                progress(n, n_steps)
            n += 1
        seq += 1
        ans = exchange(seq, t, x, stuck, timeout_s)
        if ans is not NO_IMPULSE:
            pending = news(ans, rec, silence, seq, t)
    return stick_events, do_steps, seq
