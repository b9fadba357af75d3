"""A run's outputs committed together or not at all (docs/spec.md §7).

:class:`Staging` is a private directory inside the output directory (``.unstick-stage-*``) in
which a command writes every file of its runs under its final name -- the rows file as it
streams, the figure, ``summary.json``, the CAN frame log of a CAN transport. When the command
has finished, :meth:`Staging.commit` moves them into the output directory (a rename each, in one
directory: no copy, nothing that can run out of space); if anything raises first -- a silent
ECU, QEMU dying, a full disk, Ctrl-C, SIGTERM -- the staging directory is removed and the output
directory is as it was. SIGINT and SIGTERM are held off while the renames run, so a signal
cannot split them. A directory of a run killed with SIGKILL is removed by the next run that
locks the directory (:func:`unstick.output.files.lock_directory`); each staging directory holds
its own flock'ed lock file while it lives, so a live one (the API stages without locking the
directory) is left alone.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from types import TracebackType

from unstick import signals
from unstick.output.files import (
    NEW_STAGE_PREFIX,
    STAGE_PREFIX,
    OutputError,
    lock_stage,
    output_errors,
)


class Staging:
    """The files of one command in ``out``, staged in :attr:`dir` (module docstring). Use it
    as a context manager: the files are committed when the block ends normally, discarded when
    it raises. Writers write into :attr:`dir` under the files' final names; an
    :class:`~unstick.output.files.OutputError` raised for a staged file names its final path."""

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        with output_errors(self.out):
            self.out.mkdir(parents=True, exist_ok=True)
            if not self.out.is_dir():
                raise OutputError(self.out, "not a directory")
            # made under another name, locked, then renamed: a staging directory is never
            # seen unlocked by another run's clean-up (output.files._remove_stale_stages)
            new = Path(tempfile.mkdtemp(prefix=NEW_STAGE_PREFIX, dir=self.out))
            self._lock: int | None = None
            try:
                self._lock = lock_stage(new)
                self.dir = new.with_name(STAGE_PREFIX + new.name[len(NEW_STAGE_PREFIX) :])
                new.rename(self.dir)
            except BaseException:
                shutil.rmtree(new, ignore_errors=True)
                if self._lock is not None:
                    os.close(self._lock)
                raise
        self._done = False

    def final(self, path: Path) -> Path:
        """The final path of ``path`` (a file in :attr:`dir`, or any other path unchanged)."""
        try:
            return self.out / Path(path).relative_to(self.dir)
        except ValueError:
            return Path(path)

    def check(self, names: list[str]) -> None:
        """Before any work: each final name must be free for a file (not a directory) and
        taken by one file of the command only (a second writer would replace the first's
        file in the staging directory, in silence)."""
        seen: set[str] = set()
        for name in names:
            target = self.out / name
            if name in seen:
                raise OutputError(target, "two files of this command would take this name")
            seen.add(name)
            if target.is_dir() and not target.is_symlink():
                raise OutputError(target, "a directory of that name is in the way")

    def commit(self) -> list[Path]:
        """Move every staged file into :attr:`out`; returns their final paths."""
        if self._done:
            return []
        with output_errors(self.out):
            staged = sorted(p for p in self.dir.iterdir() if not p.name.startswith("."))
        self.check([p.name for p in staged])
        moved: list[Path] = []
        with signals.held():
            for p in staged:
                target = self.out / p.name
                with output_errors(target):
                    os.replace(p, target)
                moved.append(target)
        self.discard()
        return moved

    def discard(self) -> None:
        """Remove the staging directory and whatever is still in it."""
        self._done = True
        with signals.held():  # rmtree and close are not safe to cut (a descriptor closed twice)
            shutil.rmtree(self.dir, ignore_errors=True)
            fd, self._lock = self._lock, None
            if fd is not None:
                os.close(fd)

    def __enter__(self) -> Staging:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc is None:
            try:
                self.commit()
            finally:
                self.discard()
            return
        self.discard()
        if isinstance(exc, OutputError):
            exc.path = self.final(exc.path)


__all__ = ["Staging"]
