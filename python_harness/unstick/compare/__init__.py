"""``unstick compare``: the impulsive law beside PID, PID with Coulomb feed-forward, pulse-width
control and the impulsive law with a finite pulse, on the same plant FMU (docs/paper.md,
"Against the usual controllers").

Modules, one job each: :mod:`~unstick.compare.baselines` (the C baselines through cffi),
:mod:`~unstick.compare.laws` (the controllers and their tuning rules),
:mod:`~unstick.compare.sim` (the lock-step loop with the finite-pulse actuator),
:mod:`~unstick.compare.metrics` (the table's columns), :mod:`~unstick.compare.report` (table,
CSV, JSON, figure), :mod:`~unstick.compare.run` (the whole comparison), :mod:`~unstick.compare.cli`
(the subcommand).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from unstick.compare.run import Comparison, compare, prepare, write

__all__ = ["Comparison", "compare", "prepare", "write"]


def __getattr__(name: str) -> object:
    # lazily: the CLI registers the subcommand (unstick.compare.cli) on every command, and
    # ``unstick run`` should not import the comparison's modules
    if name in __all__:
        from unstick.compare import run

        return getattr(run, name)
    raise AttributeError(f"module 'unstick.compare' has no attribute {name!r}")
