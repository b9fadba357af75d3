"""A plant FMU of the user's (``--fmu FILE``, the sweep key ``fmu``) checked before any run: one
check for every place that takes one (the run session, the C master, the sweep file), so that
what cannot run is one line naming the file, not an error of the first FMI call."""

from __future__ import annotations

import functools
import zipfile
from pathlib import Path, PurePath

import fmpy
from fmpy import read_model_description

from unstick.errors import UserError, quote
from unstick.fmi import fmi2, fmi3
from unstick.fmi.cache import file_sha256
from unstick.fmi.installed import model_description

#: Causalities of the installed plant's variables that a replacement must declare by name and
#: type: what the loops set and read (the plant's parameters, its inputs and outputs).
_INTERFACE = ("parameter", "input", "output")


def check_plant_fmu(path: Path, fmi_version: int) -> Path:
    """``path`` as an absolute path if it is an FMU the loops can run as the plant of FMI
    ``fmi_version`` (2 or 3): a readable archive of that version with a Co-Simulation interface,
    a binary for this platform, and every parameter, input and output of the installed plant,
    by name and type. Else :class:`~unstick.errors.UserError`, one line naming the file."""
    path = Path(path)
    name = quote(str(path), 120)
    if not path.exists():
        raise UserError(f"plant FMU {name}: no such file")
    if not path.is_file():
        raise UserError(f"plant FMU {name}: not a file")
    # once per file and version in a process (a sweep's Python engine opens a session per run)
    _check(str(path), fmi_version, file_sha256(path))
    return path.resolve()


@functools.lru_cache(maxsize=64)
def _check(where: str, fmi_version: int, digest: str) -> None:
    """check_plant_fmu's archive checks for the file at ``where`` with these bytes."""
    path, name = Path(where), quote(where, 120)
    try:
        md = read_model_description(str(path))
    except Exception as exc:  # fmpy's reader raises what the zip and XML parsers raise
        raise UserError(f"plant FMU {name}: not a readable FMU ({exc})") from None
    if not md.fmiVersion.startswith(f"{fmi_version}."):
        raise UserError(f"plant FMU {name}: an FMI {md.fmiVersion} FMU, not FMI {fmi_version}")
    if md.coSimulation is None:
        raise UserError(f"plant FMU {name}: it has no Co-Simulation interface")
    # the binary the loops load (fmi2/fmi3.library_path: FMI 2.0's folder names, FMI 3.0's tuples)
    calls = fmi2 if fmi_version == 2 else fmi3
    mid = md.coSimulation.modelIdentifier
    library = PurePath(calls.library_path("", mid, fmpy.platform_tuple)).as_posix()
    with zipfile.ZipFile(path) as archive:
        if library not in archive.namelist():
            raise UserError(f"plant FMU {name}: no binary for this platform ({library})")
    theirs = {v.name: v.type for v in md.modelVariables}
    ours = model_description(fmi_version).modelVariables
    missing = [
        f"{v.name} ({v.type})"
        for v in ours
        if v.causality in _INTERFACE and theirs.get(v.name) != v.type
    ]
    if missing:
        raise UserError(
            f"plant FMU {name}: the plant's variables {', '.join(missing[:6])}"
            f"{' …' if len(missing) > 6 else ''} are missing or of another type"
        )


__all__ = ["check_plant_fmu"]
