"""The application service behind both ``unstick.run()`` and the CLI's ``run``, ``demo`` and
``hil``: scenarios resolved and checked, one :class:`~unstick.cosim.session.RunSession` per
run, and -- for the CLI -- every run's rows streamed to its file as they are produced, its
figure drawn from the envelope gathered on the way (:func:`run_to_files`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from unstick.backends.base import TRANSPORTS_HELP, Transport, parse_transport
from unstick.cosim.parts import LOCKSTEP_TIMEOUT_S, Progress
from unstick.cosim.session import RunSession
from unstick.errors import UserError, quote, shorten
from unstick.output.plots import new_envelope
from unstick.output.rows_file import open_run_sink, rows_path
from unstick.output.run_files import (
    can_log_path,
    png_path,
    summary_path,
    write_plot,
    write_summary,
)
from unstick.output.staging import Staging
from unstick.progress import ProgressBar, default_enabled
from unstick.result import RunResult
from unstick.rows import RowSink
from unstick.scenario import Scenario, Value, load_scenario


def run_scenario(
    scenario: Scenario,
    transport: str | Transport = "sil",
    *,
    realtime: bool = False,
    can_log: Path | None = None,
    progress: Progress | None = None,
    timeout_s: float = LOCKSTEP_TIMEOUT_S,
    fmi: int = 2,
    sample_only: bool = False,
    sink: RowSink | None = None,
    firmware: Path | None = None,
    fmu: Path | None = None,
) -> RunResult:
    """Co-simulate ``scenario`` with the controller behind ``transport``: sampled on
    t_n = n·h with the FMI ``fmi`` FMU, or with ``fmi=3`` event-driven unless ``sample_only``
    (:class:`~unstick.cosim.session.RunSession`; ``fmu``: a plant FMU file instead of the
    installed one). With a ``sink`` the rows stream to it and the result keeps only the
    summary."""
    session = RunSession(
        scenario,
        transport,
        realtime=realtime,
        fmi=fmi,
        sample_only=sample_only,
        timeout_s=timeout_s,
        can_log=can_log,
        firmware=firmware,
        fmu=fmu,
    )
    return session.run(sink=sink, progress=progress)


def run(
    scenario: str | Path | Scenario,
    transport: str = "sil",
    *,
    realtime: bool = False,
    can_log: str | Path | None = None,
    progress: Progress | None = None,
    **overrides: Value,
) -> RunResult:
    """Co-simulate a scenario and return its :class:`~unstick.result.RunResult`
    (``unstick.run``).

    ``scenario``: a shipped scenario name (``"paper-spring"``), a scenario file, or a
    :class:`Scenario`. ``transport``: ``sil`` (in-process C controller, the default),
    ``virtual``, ``ecu:<channel>`` or ``socketcan:<channel>``. ``overrides``: values by name,
    as :meth:`Scenario.with_values` takes them — plant parameters and inputs (``x_start=1.0``,
    ``w=0.3``), controller fields (``alpha0=0.3``, ``tolerance=1e-6``), ``max_impulse``,
    ``step`` and ``stop_time``. ``can_log``: a CAN transport's frame log file, written only
    if the run completes (python-can's format by its suffix: ``.log`` candump, ``.blf``,
    ``.asc``, ...). Bad input raises :class:`~unstick.errors.UserError`.
    """
    if not isinstance(scenario, str | Path | Scenario):
        raise UserError(
            "unstick.run: scenario must be a shipped scenario name, a scenario file or a "
            f"Scenario, not {type(scenario).__name__} {quote(scenario)}"
        )
    if not isinstance(transport, str):
        raise UserError(
            f"unstick.run: transport must be a string ({TRANSPORTS_HELP}), not {quote(transport)}"
        )
    if can_log is not None and not isinstance(can_log, str | Path):
        raise UserError(f"unstick.run: can_log must be a file path, not {quote(can_log)}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if overrides:
        sc = sc.with_values(overrides)
    tr = parse_transport(transport)
    if can_log is None or not tr.uses_can:
        return run_scenario(sc, transport, realtime=realtime, progress=progress)
    log = Path(can_log)
    with Staging(log.parent) as stage:  # the log appears only with a completed run
        stage.check([log.name])
        return run_scenario(
            sc, tr, realtime=realtime, can_log=stage.dir / log.name, progress=progress
        )


@dataclass(frozen=True)
class FileRuns:
    """How the CLI runs scenarios into files: the output directory ``out`` (probed and locked
    by the CLI), the transport, the ``--set`` overrides, the run settings (None: each
    scenario's own), the rows file format, whether to draw the figure, whether to show a
    progress bar (None: when stderr is a terminal), ``pil``'s firmware, whether
    ``summary.json`` holds the one run's object (else a list, one object per run), and the
    plant FMU file (None: the installed one)."""

    out: Path
    transport: str
    sets: Sequence[str] = ()
    step: float | None = None
    stop_time: float | None = None
    realtime: bool = False
    fmi: int = 2
    sample_only: bool = False
    fmt: str = "csv"
    plot: bool = True
    progress: bool | None = None
    firmware: Path | None = None
    one_summary: bool = False
    fmu: Path | None = None


def run_to_files(names: Sequence[str], how: FileRuns) -> list[RunResult]:
    """Run scenarios one after another, each one's rows streamed to ``<out>/<scenario>.csv``
    (or ``.parquet``) as they are produced, then its PNG (and the CAN log of a CAN
    transport), and ``<out>/summary.json``. Everything is checked -- the transport, the
    scenarios, the run settings, the controllers' parameters, the format, the file names --
    before the first step. Every file is written in a staging directory and all of them are
    committed together when the last run has finished, or none is
    (:class:`~unstick.output.staging.Staging`). Returns the results (their summaries; the rows
    are in the files)."""
    transport = parse_transport(how.transport)
    scenarios = [
        load_scenario(n).with_overrides(list(how.sets)).with_run_settings(how.step, how.stop_time)
        for n in names
    ]
    rows_path(how.out, "x", how.fmt)  # a bad format fails here
    seen: set[str] = set()
    for sc in scenarios:  # one name, one set of files: a second run would overwrite the first's
        if sc.name in seen:
            raise UserError(f"scenario {quote(sc.name, 80)} named twice: its files would collide")
        seen.add(sc.name)
    show = default_enabled() if how.progress is None else how.progress
    results = []
    with Staging(how.out) as stage:
        sessions = [
            RunSession(
                sc,
                transport,
                realtime=how.realtime,
                fmi=how.fmi,
                sample_only=how.sample_only,
                can_log=can_log_path(stage.dir, sc.name),
                firmware=how.firmware,
                fmu=how.fmu,
            )
            for sc in scenarios
        ]
        stage.check(
            [summary_path(how.out).name]
            + [p.name for sc in scenarios for p in _files(sc.name, how, transport)]
        )
        for session in sessions:
            sc = session.scenario
            envelope = new_envelope(sc) if how.plot else None
            bar = ProgressBar(f"{shorten(sc.name, 24)} [{transport}]", show)
            try:
                with open_run_sink(
                    rows_path(stage.dir, sc.name, how.fmt), how.fmt, envelope
                ) as sink:
                    result = session.run(sink=sink, progress=bar)
            finally:
                bar.close()
            figure = sink.envelope_rows()
            if figure is not None:
                write_plot(stage.dir, sc, result.summary(), figure)
            results.append(result)
        summaries = [r.summary() for r in results]
        write_summary(stage.dir, summaries[0] if how.one_summary else summaries)
    return results


def _files(name: str, how: FileRuns, transport: Transport) -> list[Path]:
    """The files of its own a run of scenario ``name`` leaves in ``how.out`` (besides the
    command's one ``summary.json``)."""
    out = how.out
    files = [rows_path(out, name, how.fmt)]
    if how.plot:
        files.append(png_path(out, name))
    if transport.uses_can:
        files.append(can_log_path(out, name))
    return files


__all__ = ["FileRuns", "run", "run_scenario", "run_to_files"]
