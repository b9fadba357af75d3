"""The ``unstick`` process host (docs/spec.md §7): it parses the command line, gives the run a
private temporary directory and a checked, locked output directory, and turns every outcome
into an exit status.

One error vocabulary: every failure caused by the input or the environment — unknown scenario,
bad value, a run too large for memory, missing SocketCAN interface, silent ECU, FMU or controller
rejecting a parameter, unwritable output directory — is one line ``unstick: error: ...`` on
stderr with exit status 2, never a traceback. ``unstick: internal error: ...`` (exit 1) is a
bug. SIGINT ends a run with status 130, SIGTERM with 143; either way the run's temporary files
(in the output directory and in a private temporary directory) are removed first.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import FrameType

from unstick.cli.parser import build_parser, chosen_command
from unstick.errors import UnstickError, shorten
from unstick.output.files import lock_directory, probe_directory

EXIT_INTERNAL_ERROR = 1
EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + signal.SIGTERM
#: Longest error line (a value quoted in it is cut much earlier; see unstick.errors.quote).
MESSAGE_LIMIT = 500


def _describe(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc) or type(exc).__name__
    return shorten(text, MESSAGE_LIMIT)


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every cleanup runs (like KeyboardInterrupt)."""


def _on_sigterm(_signum: int, _frame: FrameType | None) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # one cleanup; a second TERM must not cut it
    raise Terminated


def _matplotlib_config_usable() -> bool:
    """Whether matplotlib will find its configuration directory (``$MPLCONFIGDIR``, else
    ``$XDG_CONFIG_HOME/matplotlib`` or ``~/.config/matplotlib``) writable, as it decides."""
    if os.environ.get("MPLCONFIGDIR"):
        return True
    home = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    candidate = os.path.join(home, "matplotlib")
    try:
        os.makedirs(candidate, exist_ok=True)
    except OSError:
        return False
    return os.access(candidate, os.W_OK)


@contextlib.contextmanager
def _private_tmpdir() -> Iterator[None]:
    """Every temporary file of the run (extracted FMUs, ...) goes into one directory of this
    process, removed at the end whatever happens.

    Where matplotlib's configuration directory is not writable (a read-only home, as in the
    vcan VM) it would make a temporary one inside this directory and remove it at exit, after
    this directory is gone (a traceback at exit): it is given a directory in here instead."""
    saved = tempfile.tempdir
    path = tempfile.mkdtemp(prefix="unstick-run-")
    tempfile.tempdir = path
    mpl_dir = None
    if not _matplotlib_config_usable():
        mpl_dir = os.path.join(path, "matplotlib")
        os.environ["MPLCONFIGDIR"] = mpl_dir
    try:
        yield
    finally:
        tempfile.tempdir = saved
        if mpl_dir is not None and os.environ.get("MPLCONFIGDIR") == mpl_dir:
            del os.environ["MPLCONFIGDIR"]
        shutil.rmtree(path, ignore_errors=True)


def _prepare_out(args: argparse.Namespace, stack: contextlib.ExitStack) -> None:
    """For commands that write files: the output directory exists, is writable (a probe file
    is created and removed) and is locked for this run — before any simulation. A command
    whose default directory depends on its arguments gives ``default_out(args)``."""
    if not hasattr(args, "out"):
        return
    if args.out is None:
        default_out = getattr(args, "default_out", None)
        if default_out is None:
            return
        args.out = default_out(args)
    out = Path(args.out)
    probe_directory(out)
    stack.enter_context(lock_directory(out))
    args.out_dir = out


def _terminated_at_exit(_signum: int, _frame: FrameType | None) -> None:
    """SIGTERM once the command is over (its files committed or removed) while the process
    shuts down: the same line and status, at once."""
    with contextlib.suppress(OSError, ValueError):
        print("unstick: terminated", file=sys.stderr, flush=True)
    os._exit(EXIT_TERMINATED)


_STATUS: list[int] = []


def _exit_now() -> None:
    """The last exit handler: the process ends here with the command's status. What remains
    of the interpreter's shutdown frees memory only, and runs after Python has put SIGTERM
    back to its default -- a sweep's Dask threads make that a third of a second in which a
    SIGTERM killed the process without its line."""
    with contextlib.suppress(OSError, ValueError):
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(_STATUS[-1] if _STATUS else EXIT_INTERNAL_ERROR)


def console_main() -> int:
    """The ``unstick`` console script: :func:`main`, with SIGTERM answered until the process
    has exited, not only while the command runs (``unstick: terminated``, 143). It owns the
    process: its last exit handler ends the interpreter with the command's status, whatever the
    caller does afterwards. To run a command inside a program of your own, call
    :func:`main` (it returns the status and leaves the process alone)."""
    signal.signal(signal.SIGTERM, _terminated_at_exit)
    atexit.register(_exit_now)  # registered before the command's own handlers: runs last
    status = EXIT_INTERNAL_ERROR
    try:
        status = main()
    except SystemExit as exc:  # argparse: --help and --version (0), and its usage errors
        status = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        raise
    finally:
        _STATUS.append(status)  # the status _exit_now ends the process with
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, 1 internal error, 2 user error, 130,
    143)."""
    previous = None
    with contextlib.suppress(ValueError):  # not the main thread: leave SIGTERM alone
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _main(argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main(argv: Sequence[str] | None) -> int:
    try:
        with contextlib.ExitStack() as stack:
            words = sys.argv[1:] if argv is None else list(argv)
            args = build_parser(chosen_command(words)).parse_args(words)
            stack.enter_context(_private_tmpdir())
            _prepare_out(args, stack)
            return int(args.func(args))
    except (UnstickError, OSError) as exc:  # input or environment
        print(f"unstick: error: {_describe(exc)}", file=sys.stderr)
    except MemoryError:
        print("unstick: error: out of memory (try a larger step or a shorter run)", file=sys.stderr)
    except RecursionError:
        print("unstick: error: input nested too deeply", file=sys.stderr)
    except KeyboardInterrupt:
        print("unstick: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("unstick: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except Exception as exc:  # a bug: still one line, the traceback on request
        if os.environ.get("UNSTICK_DEBUG"):
            raise
        print(
            f"unstick: internal error: {type(exc).__name__}: {_describe(exc)} "
            "(UNSTICK_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR
    return EXIT_USER_ERROR


__all__ = [
    "EXIT_INTERNAL_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_USER_ERROR",
    "Terminated",
    "console_main",
    "main",
]
