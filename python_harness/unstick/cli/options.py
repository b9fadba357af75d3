"""What several commands share: argument types, the run and output options of ``run``,
``demo`` and ``hil``, their help epilogs, and the :class:`~unstick.runs.FileRuns` their options
ask for."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from unstick.controller import PARAM_IDS
from unstick.fmi.installed import plant_variables
from unstick.output.files import ROW_FORMATS as FORMATS
from unstick.progress import add_progress_flags
from unstick.rows import COLUMNS
from unstick.runs import FileRuns


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def add_scenario_argument(p: argparse.ArgumentParser) -> None:
    """The one SCENARIO of ``run`` and ``export``."""
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="a shipped scenario name (see 'unstick scenarios') or a scenario file",
    )


def add_run_settings(p: argparse.ArgumentParser, whose: str = "the scenario's") -> None:
    """--step and --stop-time, which override a scenario's (``run``, ``export``, ``hil``;
    ``whose``: the default's owner in the help)."""
    p.add_argument(
        "--step",
        type=positive_float,
        metavar="H",
        help=f"communication step in s (default: {whose})",
    )
    p.add_argument(
        "--stop-time",
        type=positive_float,
        metavar="T",
        help=f"stop time in s, a whole multiple of the step (default: {whose})",
    )


def add_set_option(p: argparse.ArgumentParser) -> None:
    """--set NAME=VALUE (repeatable): a scenario's value overridden (``run``, ``export``)."""
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a value, e.g. --set w_amplitude=0.4 --set controller.tolerance=0"
        " (repeatable)",
    )


def add_output_options(p: argparse.ArgumentParser, default_out: str = "out") -> None:
    p.add_argument(
        "--out",
        metavar="DIR",
        default=default_out,
        help=f"output directory (default: {default_out})",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="pace the loop by the wall clock (one step per h seconds); answers are "
        "applied when they arrive, latency recorded",
    )
    p.add_argument(
        "--firmware", metavar="ELF", help="--transport pil: this firmware ELF, not the cached build"
    )
    p.add_argument(
        "--no-plot",
        dest="plot",
        action="store_false",
        help="write no PNG (the rows file and summary.json only; matplotlib is not imported)",
    )
    p.add_argument(
        "--format",
        choices=tuple(FORMATS),
        default="csv",
        help="rows file: csv (default, DIR/<scenario>.csv) or parquet (DIR/<scenario>.parquet, "
        "pyarrow); rows are streamed to it as they are produced",
    )
    p.add_argument(
        "--fmi",
        type=int,
        choices=(2, 3),
        default=2,
        help="plant FMU: 2 (default) sampled at t = n*h like a real ECU; 3 event-driven: the "
        "FMU returns early at every friction mode switch and the controller gets the sample "
        "at the exact stick instant (CSV rows at events, marked in an 'event' column)",
    )
    p.add_argument(
        "--fmu",
        metavar="FILE",
        help="plant FMU file of the --fmi version with the FrictionOscillator's interface "
        "(docs/spec.md §4), e.g. your own build of it (default: the installed one)",
    )
    p.add_argument(
        "--sample-only",
        action="store_true",
        help="with --fmi 3: keep the FMI 2.0 sampled semantics (no early return)",
    )
    add_progress_flags(p)


def file_runs(
    args: argparse.Namespace, transport: str, sets: Sequence[str] = (), *, one_summary: bool = False
) -> FileRuns:
    """What the output options of ``args`` ask for (the directory checked and locked by the
    process host: ``args.out_dir``); ``one_summary``: summary.json holds the one run's object."""
    return FileRuns(
        out=args.out_dir,
        transport=transport,
        sets=tuple(sets),
        step=getattr(args, "step", None),
        stop_time=getattr(args, "stop_time", None),
        realtime=args.realtime,
        fmi=args.fmi,
        sample_only=args.sample_only,
        fmt=args.format,
        plot=args.plot,
        progress=args.progress,
        firmware=Path(args.firmware).resolve() if args.firmware else None,
        fmu=Path(args.fmu).resolve() if args.fmu else None,
        one_summary=one_summary,
    )


def files_epilog() -> str:
    return (
        f"Files: DIR/<scenario>.csv (columns {', '.join(COLUMNS)}; a row's impulse was "
        "delivered at the start of its step; DIR/<scenario>.parquet with --format parquet), "
        "DIR/<scenario>.png (unless --no-plot), DIR/summary.json, and "
        "DIR/<scenario>.can.log (candump format) when a CAN transport ran. DIR is checked "
        "writable before the run; one run at a time writes into it."
    )


def set_names_epilog() -> str:
    table = plant_variables()
    return (
        files_epilog()
        + " Names for --set: the FMU parameters and inputs of docs/spec.md §4 ("
        + ", ".join([*table.parameters, *table.inputs])
        + "), controller.<name> for the controller's parameters ("
        + ", ".join(PARAM_IDS)
        + "), and actuator.max_impulse."
    )


def plant_names_epilog() -> str:
    table = plant_variables()
    return "Names for --set: " + ", ".join([*table.parameters, *table.inputs]) + "."


__all__ = [
    "FORMATS",
    "add_output_options",
    "add_run_settings",
    "add_scenario_argument",
    "add_set_option",
    "file_runs",
    "files_epilog",
    "plant_names_epilog",
    "positive_float",
    "set_names_epilog",
]
