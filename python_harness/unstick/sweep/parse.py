"""Sweep files (TOML, docs/spec.md §7) read into a :class:`~unstick.sweep.spec.SweepSpec`, each
part of the document by a small function of its own.

File format (every key optional except ``base`` and at least one axis; unknown keys are an
error)::

    description = "alpha0/alpha against the disturbance frequency"
    base = "paper-spring"          # a shipped scenario, or a scenario file (relative to this file)
    transport = "sil"              # any `unstick run --transport` (default sil)
    engine = "auto"                # auto (default): the C master on sil, else python; c; python
    fmi = 3                        # 3: the event-driven FMI 3.0 master (default); 2: sampled
    fmu = "my-plant.fmu"           # a plant FMU of that version (relative to this file) instead
                                   #   of the installed one (`unstick run --fmu`)
    step = 1.0                     # run settings of every run (default: the base scenario's)
    stop_time = 20.0
    samples = 100                  # N: the number of draws of the random axes
    seed = 0                       # seed of the random axes (default 0)
    chunk_size = 64                # runs per chunk (default: from the number of runs)

    [set]                          # fixed overrides of every run: any `--set` name
    "controller.tolerance" = 1e-6

    [axes]                         # any `--set` name; grids combine as a product
    w_amplitude = { linspace = [0.0, 0.8, 9] }   # start, stop, number of points
    w_omega = { logspace = [0.1, 10, 5] }        # first, last (same sign, not 0), points
    "controller.m_hat" = [0.5, 1.0, 1.5]         # a list (or { values = [...] })
    b = { uniform = [0.0, 0.2] }                 # random: low, high
    x_start = { normal = [2.5, 0.1] }            # random: mean, standard deviation
    alpha = { lhs = [0.5, 1.5] }                 # random: low, high, all lhs axes drawn together
                                                 #   by scipy's Latin-hypercube sampler (qmc)

    [link]                          # values that follow an axis: NAME = "AXIS" or
    "controller.alpha0" = "w_amplitude"          #   { axis = "AXIS", scale = F }

The axes and links are read by :mod:`unstick.sweep.axes`. Every error is a
:class:`~unstick.errors.UserError` naming the file, the key and the reason, on one line.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from importlib.resources import files
from pathlib import Path
from typing import Any

from unstick.backends import check_run
from unstick.backends.base import parse_transport
from unstick.errors import UserError, quote
from unstick.fmi.foreign import check_plant_fmu
from unstick.scenario import Scenario, Value, load_scenario, shipped_scenarios
from unstick.sweep.axes import count, grid_runs, number, read_axes, read_links
from unstick.sweep.engine import DEFAULT_ENGINE, resolve_engine
from unstick.sweep.spec import MAX_RUNS, Axis, SweepSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser as a package
    import tomli as tomllib

__all__ = ["MAX_FILE_BYTES", "load_sweep", "shipped_sweeps", "sweep_from_dict"]

_TOP_KEYS = (
    "description",
    "base",
    "transport",
    "engine",
    "fmi",
    "fmu",
    "step",
    "stop_time",
    "samples",
    "seed",
    "chunk_size",
    "set",
    "axes",
    "link",
)
_NAMESPACES = ("controller", "actuator")
#: The largest sweep file read (its parse is bounded before it starts): room for several
#: axes of MAX_POINTS values written out.
MAX_FILE_BYTES = 1 << 20


def _shipped_dir() -> Path:
    return Path(str(files("unstick") / "sweeps"))


def shipped_sweeps() -> dict[str, Path]:
    """Name → file of every study shipped in the package (``unstick/sweeps/*.toml``)."""
    folder = _shipped_dir()
    return {p.stem: p for p in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def load_sweep(name_or_path: str | Path) -> SweepSpec:
    """A shipped study by name, or a sweep file (TOML) by path; UserError otherwise."""
    shipped = shipped_sweeps()
    text = str(name_or_path)
    path = shipped[text] if text in shipped else Path(name_or_path)
    if text not in shipped and not path.is_file():
        names = ", ".join(shipped) or "none installed"
        raise UserError(
            f"unknown sweep {quote(text)}: not a shipped study ({names}) nor a sweep file"
        )
    where = quote(str(path), 200)[1:-1]
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise UserError(f"{where}: cannot read ({exc.strerror})") from None
    if size > MAX_FILE_BYTES:
        raise UserError(
            f"{where}: {size} bytes, more than a sweep file may have ({MAX_FILE_BYTES}): a sweep "
            "names its axes, it does not list its runs"
        )
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{where}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise UserError(f"{where}: not UTF-8 text (byte {exc.start})") from None
    except RecursionError:
        raise UserError(f"{where}: TOML nested too deeply") from None
    except OSError as exc:
        raise UserError(f"{where}: cannot read ({exc.strerror})") from None
    return sweep_from_dict(path.stem, data, where, path.parent)


def _flatten(section: object, key: str) -> dict[str, object]:
    """A ``[set]``/``[axes]``/``[link]`` table with the dotted names TOML nests
    (``controller.m_hat = …`` is ``{"controller": {"m_hat": …}}``) flattened back."""
    if not isinstance(section, dict):
        raise UserError(f"{key}: expected a table, got {quote(section)}")
    out: dict[str, object] = {}
    for name, value in section.items():
        if name in _NAMESPACES and isinstance(value, dict):
            for sub, v in value.items():
                out[f"{name}.{sub}"] = v
        else:
            out[name] = value
    return out


def sweep_from_dict(
    name: str, data: Mapping[str, Any], where: str = "sweep", folder: Path | None = None
) -> SweepSpec:
    """Validate a parsed sweep document (``folder``: where a relative ``base`` file is);
    UserError naming the key otherwise."""
    if not isinstance(data, Mapping):
        raise UserError(f"{where}: a sweep must be a table")
    unknown = [str(k) for k in data if k not in _TOP_KEYS]
    if unknown:
        raise UserError(f"{where}: unknown key {quote(unknown[0])} (known: {', '.join(_TOP_KEYS)})")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise UserError(f"{where}: description: expected a string, got {quote(description)}")
    base = _base(data.get("base"), where, folder)
    transport = _transport(data.get("transport", "sil"), where)
    engine = _engine(data.get("engine", DEFAULT_ENGINE), transport, where)
    fmi = data.get("fmi", 3)
    if fmi not in (2, 3) or isinstance(fmi, bool):
        raise UserError(f"{where}: fmi: expected 2 or 3, got {quote(fmi)}")
    fmu = _fmu(data.get("fmu"), int(fmi), where, folder)
    base = _run_settings(base, data.get("step"), data.get("stop_time"), where)
    try:  # the run-range check once, for the base (an axis of step or stop_time: per run)
        check_run(parse_transport(transport), base.step, base.stop_time, False)
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None
    fixed = _fixed(data.get("set", {}), where)
    try:
        base = base.with_values(fixed)
        base.controller_params()
    except UserError as exc:
        raise UserError(f"{where}: set: {exc}") from None
    if "axes" not in data:
        raise UserError(f"{where}: axes: missing (a sweep needs at least one axis)")
    raw_axes = _flatten(data["axes"], f"{where}: axes")
    seen: dict[str, str] = {}  # canonical name -> the key that set it
    axes = read_axes(base, raw_axes, seen, where)
    raw_links = _flatten(data.get("link", {}), f"{where}: link")
    links = read_links(base, raw_links, axes, seen, where)
    samples = _samples(axes, data.get("samples"), where)
    seed = count(f"{where}: seed", data.get("seed", 0), 0, 2**63 - 1)
    chunk_size = count(f"{where}: chunk_size", data.get("chunk_size", 0), 0, MAX_RUNS)
    total = grid_runs(axes) * (samples or 1)
    if total > MAX_RUNS:
        raise UserError(f"{where}: axes: {total} runs, more than {MAX_RUNS}")
    return SweepSpec(
        name=name,
        base=base,
        axes=tuple(axes),
        description=description,
        transport=transport,
        fmi=int(fmi),
        fmu=fmu,
        fixed=fixed,
        links=tuple(links),
        samples=samples or 0,
        seed=seed,
        chunk_size=chunk_size,
        engine=engine,
    )


def _base(raw: object, where: str, folder: Path | None) -> Scenario:
    """``base``: a shipped scenario, or a scenario file (relative to the sweep file)."""
    if not isinstance(raw, str) or not raw:
        raise UserError(f"{where}: base: expected a scenario name or file, got {quote(raw)}")
    ref: str | Path = raw
    if raw not in shipped_scenarios() and folder is not None:
        candidate = folder / raw  # a relative file is next to the sweep file
        ref = candidate if candidate.is_file() else raw
    try:
        return load_scenario(ref)
    except UserError as exc:
        raise UserError(f"{where}: base: {exc}") from None


def _fmu(raw: object, fmi: int, where: str, folder: Path | None) -> str | None:
    """``fmu``: a plant FMU file of version ``fmi`` (relative to the sweep file), as an absolute
    path; None: the installed one."""
    if raw is None:
        return None
    if not isinstance(raw, str) or not raw:
        raise UserError(f"{where}: fmu: expected an FMU file, got {quote(raw)}")
    path = Path(raw) if folder is None else folder / raw
    try:
        return str(check_plant_fmu(path, fmi))
    except UserError as exc:
        raise UserError(f"{where}: fmu: {exc}") from None


def _transport(raw: object, where: str) -> str:
    if not isinstance(raw, str):
        raise UserError(f"{where}: transport: expected a string, got {quote(raw)}")
    try:
        return str(parse_transport(raw))
    except UserError as exc:
        raise UserError(f"{where}: transport: {exc}") from None


def _engine(raw: object, transport: str, where: str) -> str:
    """``engine``: one of ENGINES, and one that runs the transport."""
    if not isinstance(raw, str):
        raise UserError(f"{where}: engine: expected a string, got {quote(raw)}")
    try:
        resolve_engine(raw, transport)
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None
    return raw


def _run_settings(base: Scenario, step: object, stop_time: object, where: str) -> Scenario:
    """``step`` and ``stop_time`` of every run (None: the base scenario's)."""
    try:
        return base.with_run_settings(
            None if step is None else number("step", step),
            None if stop_time is None else number("stop_time", stop_time),
        )
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None


def _fixed(section: object, where: str) -> dict[str, Value]:
    """``[set]``: the fixed overrides of every run."""
    fixed: dict[str, Value] = {}
    for key, raw in _flatten(section, f"{where}: set").items():
        if isinstance(raw, dict | list) or not isinstance(raw, int | float | str | bool):
            raise UserError(f"{where}: set.{key}: expected a value, got {quote(raw)}")
        fixed[key] = raw
    return fixed


def _samples(axes: list[Axis], raw: object, where: str) -> int | None:
    """``samples``: required with a random axis, refused without one."""
    if any(a.random for a in axes):
        if raw is None:
            raise UserError(f"{where}: samples: missing (the number of draws of the random axes)")
        return count(f"{where}: samples", raw, 1, MAX_RUNS)
    if raw is not None:
        raise UserError(f"{where}: samples: given, but no axis is random")
    return None
