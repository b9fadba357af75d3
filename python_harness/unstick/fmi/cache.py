"""The per-process cache behind :class:`~unstick.fmi.plant.Plant` (issue 10 §5): every FMU
archive extracted and its model description parsed once, keyed by the archive's SHA-256, and a
pool of fmpy slaves whose instance was freed but whose library stays loaded (fmpy's
constructor -- dlopen and binding 75 functions through ``inspect`` -- is 90 % of a Plant's
cost). Everything is removed when the process exits."""

from __future__ import annotations

import atexit
import hashlib
import shutil
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

from fmpy import extract, read_model_description
from fmpy.model_description import ModelDescription


class Extracted(NamedTuple):
    """One FMU archive, extracted and parsed once per process."""

    md: ModelDescription
    unzipdir: str
    variables: dict[str, Any]  # name -> fmpy ScalarVariable
    vr: dict[str, int]  # name -> value reference


_EXTRACTED: dict[str, Extracted] = {}
#: The archive's SHA-256 by (path, device, inode, size, mtime in ns): an unchanged file is
#: hashed once per process (a replaced or rewritten one has another key and is hashed again).
_DIGESTS: dict[tuple[str, int, int, int, int], str] = {}
#: fmpy slaves whose instance was freed, library still loaded, by extraction directory
_IDLE: dict[str, list[Any]] = {}


def _cleanup() -> None:
    for hit in _EXTRACTED.values():
        shutil.rmtree(hit.unzipdir, ignore_errors=True)
    _EXTRACTED.clear()
    _DIGESTS.clear()
    _IDLE.clear()


atexit.register(_cleanup)


def file_sha256(path: Path) -> str:
    """SHA-256 of the file's bytes, computed once per (path, inode, size, mtime) in a process."""
    st = path.stat()
    key = (str(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    digest = _DIGESTS.get(key)
    if digest is None:
        digest = _DIGESTS[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return digest


def extracted(path: Path) -> Extracted:
    """The parsed model description and the extraction directory of the FMU at ``path``."""
    digest = file_sha256(path)
    hit = _EXTRACTED.get(digest)
    if hit is None or not Path(hit.unzipdir).is_dir():
        md = read_model_description(str(path))
        unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="unstick-fmu-"))
        variables = {v.name: v for v in md.modelVariables}
        vr = {name: v.valueReference for name, v in variables.items()}
        hit = Extracted(md, unzipdir, variables, vr)
        _EXTRACTED[digest] = hit
    return hit


def idle_slave(unzipdir: str) -> Any | None:
    """A pooled fmpy slave of this extraction (its instance freed, its library loaded), or
    None."""
    idle = _IDLE.get(unzipdir)
    return idle.pop() if idle else None


def release_slave(unzipdir: str, slave: Any) -> None:
    """Put a slave whose instance was freed back into the pool."""
    _IDLE.setdefault(unzipdir, []).append(slave)


__all__ = ["Extracted", "extracted", "file_sha256", "idle_slave", "release_slave"]
