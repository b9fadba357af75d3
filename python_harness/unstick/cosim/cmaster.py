"""The C co-simulation master (``c_master/``, the cffi module ``unstick._cmaster``): the installed
plant FMU driven through its FMI C API, the double controller core and the sampled or
event-driven loop in C, with the semantics of :func:`~unstick.cosim.lockstep.lockstep_steps` and
:func:`~unstick.cosim.events.event_steps` on the ``sil`` transport (docs/spec.md §7, "The loop
rule"). It runs a whole chunk of runs per call: :class:`MasterRuns` (one column per value) in,
one summary row per run out (:data:`ROW_DTYPE`), no Python per step.

:class:`CMaster` loads the installed FMU's binary out of the harness's extraction cache
(:mod:`unstick.fmi.cache`) and names every variable by its value reference from the model
description, so the C side knows no variable of its own::

    with CMaster(fmi=3, event_driven=True) as master:
        rows = master.run(MasterRuns.of_scenarios([load_scenario("paper-spring")]))
    rows["converged"], rows["final_x"], rows["impulses"]

A row whose ``status`` is not 0 is a run that failed (a parameter the controller core or the FMU
refused, an FMI call that failed): its other fields mean nothing, :attr:`CMaster.message` has
the last failure's text, and the sweep runs it again through the Python master, the reference,
for its error row.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, NamedTuple

import fmpy
import numpy as np
import numpy.typing as npt

from unstick import _cmaster
from unstick.controller import PARAM_IDS
from unstick.errors import UnstickError, UserError
from unstick.fmi import cache, fmi2, fmi3
from unstick.fmi.foreign import check_plant_fmu
from unstick.fmi.installed import fmu_path
from unstick.result import convergence_band
from unstick.scenario import Scenario

__all__ = ["ROW_DTYPE", "CMaster", "MasterError", "MasterRuns", "Trace"]

_ffi, _lib = _cmaster.ffi, _cmaster.lib

#: The variables the master reads and sets, by the role they play (``unstick_master_vrs_t``).
_ROLES = tuple(name for name, _ in _ffi.typeof("unstick_master_vrs_t").fields)

_NUMPY = {"double": "f8", "int64_t": "i8", "int32_t": "i4"}


def _row_dtype() -> np.dtype[Any]:
    """``unstick_master_row_t`` as a numpy dtype (the compiler's offsets, read from cffi)."""
    row = _ffi.typeof("unstick_master_row_t")
    names = [name for name, _ in row.fields]
    return np.dtype(
        {
            "names": names,
            "formats": [_NUMPY[f.type.cname] for _, f in row.fields],
            "offsets": [f.offset for _, f in row.fields],
            "itemsize": _ffi.sizeof(row),
        }
    )


#: One summary row (``unstick_master_row_t``): final_x, final_v, final_error, time_to_band,
#: max_ratio, impulses, refused, missed, stick_events, stuck_positions, do_steps, event_points,
#: status, converged.
ROW_DTYPE = _row_dtype()


class MasterError(UnstickError):
    """The C master could not be opened or given its runs (not a run that failed)."""


FloatColumn = npt.NDArray[np.float64]


@dataclass(frozen=True)
class MasterRuns:
    """The runs of one chunk as columns of equal length (docs of ``unstick_master_runs_t`` in
    ``c_master/include/unstick/cmaster.h``).

    ``plant``: FMU parameter name -> value per run, set in this order before initialization;
    ``u``, ``w``: the inputs, set in Initialization Mode; ``controller``: ``ControllerParams``
    field -> value per run, set on the core's defaults with ``unstick_params_set``;
    ``max_impulse``: the actuator's limit; ``step`` and ``n_steps``: the grid; ``setpoint`` and
    ``band``: the set-point and the convergence band of the outcome
    (:func:`unstick.result.convergence_band`)."""

    plant: Mapping[str, FloatColumn]
    u: FloatColumn
    w: FloatColumn
    controller: Mapping[str, FloatColumn]
    max_impulse: FloatColumn
    step: FloatColumn
    n_steps: npt.NDArray[np.int64]
    setpoint: FloatColumn
    band: FloatColumn

    def __len__(self) -> int:
        return len(self.u)

    @classmethod
    def of_scenarios(cls, scenarios: Sequence[Scenario]) -> MasterRuns:
        """The runs of these scenarios, each as a run session would run it. Every scenario must
        name the same plant parameters and controller fields (a sweep's runs do)."""
        if not scenarios:
            raise MasterError("MasterRuns.of_scenarios: no scenario")
        plant_names = list(scenarios[0].plant_parameters())
        ctrl_names = list(scenarios[0].controller)

        def col(values: list[float]) -> FloatColumn:
            return np.asarray(values, dtype=np.float64)

        for sc in scenarios:
            if list(sc.plant_parameters()) != plant_names or list(sc.controller) != ctrl_names:
                raise MasterError("MasterRuns.of_scenarios: the scenarios name different values")
        return cls(
            plant={n: col([sc.plant_parameters()[n] for sc in scenarios]) for n in plant_names},
            u=col([sc.u for sc in scenarios]),
            w=col([sc.w for sc in scenarios]),
            controller={n: col([float(sc.controller[n]) for sc in scenarios]) for n in ctrl_names},
            max_impulse=col([sc.max_impulse for sc in scenarios]),
            step=col([sc.step for sc in scenarios]),
            n_steps=np.asarray([sc.n_steps for sc in scenarios], dtype=np.int64),
            setpoint=col([sc.setpoint for sc in scenarios]),
            band=col([convergence_band(sc) for sc in scenarios]),
        )


class Trace(NamedTuple):
    """The first ``capacity`` impulses (delivery time, value) and stuck positions of each run
    (rows of ``capacity`` entries; the row's counts say how many there were)."""

    impulse_times: FloatColumn
    impulse_values: FloatColumn
    stuck_positions: FloatColumn


def _binary(fmi: int, fmu: Path | None = None) -> tuple[cache.Extracted, str, str]:
    """The installed FMU of ``fmi`` (or the FMU file ``fmu``) extracted (once per process), its
    binary for this platform and its resource location, as fmpy's slaves load and pass them."""
    if fmu is not None:
        try:
            fmu = check_plant_fmu(Path(fmu), fmi)
        except UserError as exc:
            raise MasterError(f"C master: {exc}") from None
    try:
        extracted = cache.extracted(fmu_path(fmi) if fmu is None else fmu)
    except Exception as exc:  # fmpy's reader raises what the zip and XML parsers raise
        raise MasterError(f"C master: {fmu}: not a readable FMU ({exc})") from None
    mid = extracted.md.coSimulation.modelIdentifier
    if fmi == 2:
        library = fmi2.library_path(extracted.unzipdir, mid, fmpy.platform_tuple)
        return extracted, library, fmi2.resource_location(extracted.unzipdir)
    library = fmi3.library_path(extracted.unzipdir, mid, fmpy.platform_tuple)
    return extracted, library, fmi3.resource_location(extracted.unzipdir)


class CMaster:
    """One C master on the installed FMU of ``fmi`` (2 or 3): event-driven (FMI 3.0 with Event
    Mode and early return) or sampled (FMI 2.0, or FMI 3.0 ``sample-only``); ``fmu``: an FMU
    file of that version with the same interface instead of the installed one. It keeps one FMU
    instance, reset between runs. :class:`MasterError` when the binary cannot be loaded. Not
    thread-safe: one master per thread."""

    def __init__(self, fmi: int = 3, event_driven: bool = True, fmu: Path | None = None) -> None:
        if fmi not in (2, 3):
            raise MasterError(f"fmi must be 2 or 3, not {fmi!r}")
        if event_driven and fmi != 3:
            raise MasterError("the event-driven master needs the FMI 3.0 FMU (fmi=3)")
        self.fmi, self.event_driven = fmi, event_driven
        # a user's FMU passed check_plant_fmu in _binary (its version and the plant's variables,
        # _ROLES among them); the installed one is the plant
        extracted, library, resources = _binary(fmi, fmu)
        self._vr = extracted.vr
        self._master = _ffi.new("unstick_master_t *")
        spec = _ffi.new("unstick_master_spec_t *")
        strings = [_ffi.new("char[]", s.encode()) for s in (library, extracted.md.guid)]
        strings += [_ffi.new("char[]", s.encode()) for s in (resources, "plant")]
        spec.fmi_version = fmi
        spec.loop = _lib.UNSTICK_MASTER_EVENTS if event_driven else _lib.UNSTICK_MASTER_SAMPLED
        spec.library, spec.token, spec.resources, spec.instance_name = strings
        for role in _ROLES:
            setattr(spec.vrs, role, self._vr[role])
        rc = _lib.unstick_master_open(self._master, spec)
        if rc != _lib.UNSTICK_MASTER_OK:
            raise MasterError(f"C master: {self.message}")
        self._open = True

    @property
    def message(self) -> str:
        """The last failure's text (the FMI call and the FMU's log line), or ""."""
        return str(_ffi.string(_lib.unstick_master_message(self._master)).decode(errors="replace"))

    def run(self, runs: MasterRuns) -> np.ndarray:
        """Run every run of ``runs``; returns their rows (:data:`ROW_DTYPE`)."""
        return self._run(runs, 0)[0]

    def run_traced(self, runs: MasterRuns, capacity: int) -> tuple[np.ndarray, Trace]:
        """:meth:`run`, and the first ``capacity`` impulses and stuck positions of every run."""
        if capacity < 1:
            raise MasterError(f"C master: a trace needs a capacity >= 1, not {capacity!r}")
        rows, trace = self._run(runs, capacity)
        assert trace is not None
        return rows, trace

    def _run(self, runs: MasterRuns, capacity: int) -> tuple[np.ndarray, Trace | None]:
        if not self._open:
            raise MasterError("C master: closed")
        n = len(runs)
        keep: list[np.ndarray] = []  # the arrays the C struct points into, alive for the call

        def buf(ctype: str, values: npt.ArrayLike, dtype: Any) -> Any:
            arr = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
            keep.append(arr)
            return _ffi.from_buffer(ctype, arr) if arr.size else _ffi.NULL

        try:
            vrs = [self._vr[name] for name in runs.plant]
            ids = [PARAM_IDS[name] for name in runs.controller]
        except KeyError as exc:
            raise MasterError(f"C master: unknown variable {exc.args[0]!r}") from None
        c = _ffi.new("unstick_master_runs_t *")
        c.n_runs = n
        c.n_params = len(vrs)
        c.param_vrs = buf("uint32_t[]", vrs, np.uint32)
        c.params = buf("double[]", _matrix(runs.plant, n), np.float64)
        c.n_controller = len(ids)
        c.controller_ids = buf("int32_t[]", ids, np.int32)
        c.controller = buf("double[]", _matrix(runs.controller, n), np.float64)
        for name in ("u", "w", "max_impulse", "step", "setpoint", "band"):
            column = np.broadcast_to(np.asarray(getattr(runs, name), dtype=np.float64), (n,))
            setattr(c, name, buf("double[]", column, np.float64))
        c.n_steps = buf("int64_t[]", np.broadcast_to(runs.n_steps, (n,)), np.int64)
        rows = np.zeros(n, dtype=ROW_DTYPE)
        c_rows = _ffi.from_buffer("unstick_master_row_t[]", rows) if n else _ffi.NULL
        c_trace, trace = _ffi.NULL, None
        if capacity:
            trace = Trace(*(np.full((n, capacity), math.nan) for _ in range(3)))
            c_trace = _ffi.new("unstick_master_trace_t *")
            c_trace.capacity = capacity
            c_trace.impulse_times = _ffi.from_buffer("double[]", trace.impulse_times)
            c_trace.impulse_values = _ffi.from_buffer("double[]", trace.impulse_values)
            c_trace.stuck_positions = _ffi.from_buffer("double[]", trace.stuck_positions)
        rc = _lib.unstick_master_run(self._master, c, c_rows, c_trace)
        if rc < 0:
            raise MasterError(f"C master: {self.message}")
        return rows, trace

    def close(self) -> None:
        """Free the FMU instance and unload the library (idempotent)."""
        if getattr(self, "_open", False):
            _lib.unstick_master_close(self._master)
            self._open = False

    def __enter__(self) -> CMaster:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


def _matrix(columns: Mapping[str, npt.ArrayLike], n: int) -> FloatColumn:
    """Columns of n values as an (n, k) row-major matrix (a scalar column is broadcast)."""
    if not columns:
        return np.zeros((n, 0))
    return np.column_stack(
        [np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)) for v in columns.values()]
    )
