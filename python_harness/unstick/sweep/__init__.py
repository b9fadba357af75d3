"""Robustness sweeps: many closed-loop runs of one base scenario over axes of parameters, on
Dask (docs/spec.md §7, ``unstick sweep``).

From Python::

    from unstick.sweep import load_sweep, run_sweep

    table = run_sweep("theorem-boundary")  # a shipped study, a sweep file, or a SweepSpec
    table.groupby("w_amplitude").converged.mean()

The parts: :mod:`unstick.sweep.spec` (sweep files), :mod:`unstick.sweep.runner` (chunks on a
Dask cluster), :mod:`unstick.sweep.store` (Parquet chunks, ``--resume``, the final table),
:mod:`unstick.sweep.outcome` (one run's outcome row, the plant reused per worker),
:mod:`unstick.sweep.maps` (heat maps). Importing this package imports neither Dask nor numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from unstick.sweep.spec import SweepSpec, load_sweep, shipped_sweeps

__all__ = ["SweepSpec", "load_sweep", "run_sweep", "shipped_sweeps"]


def run_sweep(spec: Any, client: Any = None, **kwargs: Any) -> pd.DataFrame:
    """Run a sweep and return its table (see :func:`unstick.sweep.runner.run_sweep`)."""
    from unstick.sweep.runner import run_sweep as _run_sweep

    return _run_sweep(spec, client, **kwargs)


def __getattr__(name: str) -> object:
    if name in ("SweepSpec", "load_sweep", "shipped_sweeps"):  # lazily: numpy
        from unstick.sweep import spec

        return getattr(spec, name)
    raise AttributeError(f"module 'unstick.sweep' has no attribute {name!r}")
