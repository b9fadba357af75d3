"""The figure of one run, in the manner of the paper's Figs. 5-8: position and velocity over
time, the phase portrait with the velocity jumps dotted, and the impulses.

It draws the run's envelope (:mod:`unstick.envelope`): at most a few rows per pixel column of
the figure plus every event sample, so drawing costs the figure's pixels, not the run's rows.
matplotlib is imported only here, when a figure is drawn (``--no-plot`` never imports it).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from unstick.envelope import EnvelopeAccumulator, envelope_of
from unstick.errors import shorten
from unstick.outputs import atomic_path
from unstick.result import Columns, RunResult
from unstick.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
else:
    Axes = Any

#: Longest scenario name and description in the figure's title (text costs rendering time).
TITLE_LIMIT = 120
#: The figure: size in inches and resolution.
FIG_SIZE = (11.0, 7.5)
DPI = 110
#: Pixel columns of the figure: the envelope's resolution in time.
PIXEL_COLUMNS = round(FIG_SIZE[0] * DPI)


def time_span(scenario: Scenario) -> float:
    """The time axis of a run's figure: 0 .. N·h."""
    return scenario.n_steps * scenario.step


def new_envelope(scenario: Scenario) -> EnvelopeAccumulator:
    """The envelope a streamed run of ``scenario`` gathers for its figure."""
    return EnvelopeAccumulator(time_span(scenario), PIXEL_COLUMNS)


def plot_rows(result: RunResult) -> Columns:
    """The rows the figure draws: the streamed run's envelope, or that of the rows in memory."""
    if result.envelope is not None:
        return result.envelope
    cols = result.columns()
    return envelope_of(cols, time_span(result.scenario), PIXEL_COLUMNS)


def _segments(
    rows: Columns, m: float
) -> tuple[
    list[tuple[np.ndarray, np.ndarray, np.ndarray]], list[tuple[float, float, float, float]]
]:
    """Continuous pieces (t, x, v) between impulses, and the jumps (t, x, v_before, v_after).

    The impulse of row n is delivered at t_{n-1}: the velocity jumps there from v_{n-1} to
    v_{n-1} + p/m and the motion of step n continues from the jumped value."""
    t, x, v, impulse = rows["time"], rows["x"], rows["v"], rows["impulse"]
    jumps_idx = np.nonzero(impulse)[0]
    pieces = []
    jumps = []
    start, start_v = 0, v[0]
    for n in jumps_idx:
        j = n - 1
        pieces.append((t[start : j + 1], x[start : j + 1], np.r_[start_v, v[start + 1 : j + 1]]))
        v_after = v[j] + impulse[n] / m
        jumps.append((float(t[j]), float(x[j]), float(v[j]), float(v_after)))
        start, start_v = j, v_after
    pieces.append((t[start:], x[start:], np.r_[start_v, v[start + 1 :]]))
    return pieces, jumps


def _emptiest_corner(
    ax: Axes, pieces: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
) -> tuple[float, ...]:
    """Inset bounds (axes fraction) in the corner the trajectory crosses least."""
    ax.relim()
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    xs = np.concatenate([p[1] for p in pieces])
    vs = np.concatenate([p[2] for p in pieces])
    fx, fy = (xs - x0) / (x1 - x0), (vs - y0) / (y1 - y0)
    size = 0.38
    corners = [(0.6, 0.06), (0.02 + 0.06, 0.06), (0.6, 0.56), (0.08, 0.56)]

    def hits(c: tuple[float, float]) -> int:
        inside = (fx > c[0] - 0.04) & (fx < c[0] + size + 0.04)
        return int(np.count_nonzero(inside & (fy > c[1] - 0.04) & (fy < c[1] + size + 0.08)))

    cx, cy = min(corners, key=hits)
    return (cx, cy, size, size)


def _zoom(
    ax: Axes,
    pieces: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    jumps: list[tuple[float, float, float, float]],
    r: float,
) -> None:
    """An inset of the phase portrait around the impulses (they are small near r)."""
    xs = [xj for _, xj, _, _ in jumps] + [r]
    vs = [va for _, _, _, va in jumps] + [0.0]
    half_x = 1.2 * max(abs(x - r) for x in xs) or 1e-3
    top_v = 1.2 * max(abs(v) for v in vs) or 1e-3
    ins = ax.inset_axes(_emptiest_corner(ax, pieces))
    for _, xx, vv in pieces:
        ins.plot(xx, vv, color="C2", lw=1.0)
    for _, xj, vb, va in jumps:
        ins.plot([xj, xj], [vb, va], ":", color="k", lw=1.0)
    ins.plot([r], [0.0], "k+", ms=8)
    ins.set_xlim(r - half_x, r + half_x)
    ins.set_ylim(-top_v, top_v)
    ins.tick_params(labelsize=7)
    ins.set_title("zoom: impulses", fontsize=7)
    ins.grid(True, alpha=0.3)


def _plain(text: str) -> str:
    """User text shown as it is: ``$`` would start matplotlib's math mode."""
    return text.replace("$", r"\$")


def render(result: RunResult, path: Path) -> None:
    """Write the run's figure to ``path`` as PNG, atomically."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sc = result.scenario
    rows = plot_rows(result)
    pieces, jumps = _segments(rows, sc.plant_value("m"))
    fig = Figure(figsize=FIG_SIZE, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2)
    ax_x, ax_v, ax_ph, ax_p = axes[0, 0], axes[1, 0], axes[0, 1], axes[1, 1]
    for tt, xx, vv in pieces:
        ax_x.plot(tt, xx, color="C0", lw=1.4)
        ax_v.plot(tt, vv, color="C1", lw=1.4)
        ax_ph.plot(xx, vv, color="C2", lw=1.4)
    for tj, xj, vb, va in jumps:
        ax_v.plot([tj, tj], [vb, va], ":", color="C1", lw=1.2)
        ax_ph.plot([xj, xj], [vb, va], ":", color="k", lw=1.2)
    if jumps:
        v_all = np.concatenate([p[2] for p in pieces])
        v_span = float(v_all.max() - v_all.min()) or 1.0
        if max(abs(va) for _, _, _, va in jumps) < 0.25 * v_span:  # too small to see
            _zoom(ax_ph, pieces, jumps, sc.setpoint)
    r = sc.setpoint
    ax_x.axhline(r, color="0.6", lw=0.8, ls="--")
    ax_x.set(xlabel="time t [s]", ylabel="position x [m]", title="position")
    ax_v.axhline(0.0, color="0.6", lw=0.8)
    ax_v.set(xlabel="time t [s]", ylabel="velocity v [m/s]", title="velocity (jumps dotted)")
    ax_ph.plot([r], [0.0], "k+", ms=10)
    ax_ph.set(
        xlabel="position x [m]",
        ylabel="velocity v [m/s]",
        title="phase portrait (velocity jumps dotted)",
    )
    times, values = result.impulse_times, result.impulse_values
    if values:
        ax_p.stem(times, values, basefmt=" ")
    ax_p.axhline(0.0, color="0.6", lw=0.8)
    ax_p.set_xlim(ax_x.get_xlim())
    ax_p.set(xlabel="time t [s]", ylabel="impulse p [N·s]", title=f"impulses ({len(values)})")
    if values:
        top = 1.15 * max(abs(p) for p in values)
        ax_p.set_ylim(-top, top)
    if sc.disturbance_bound > 0:
        ax_w = ax_p.twinx()
        ax_w.plot(rows["time"], rows["w"], color="0.5", lw=0.8, alpha=0.7)
        ax_w.set_ylim(-1.15 * sc.disturbance_bound, 1.15 * sc.disturbance_bound)
        ax_w.set_ylabel("disturbance w [N] (grey)", color="0.4")
    for ax in (ax_x, ax_v, ax_ph, ax_p):
        ax.grid(True, alpha=0.3)
    state = "converged" if result.converged else "not converged"
    final = f"final x = {result.final_x:.3g} m, {state}"
    name, description = (_plain(shorten(t, TITLE_LIMIT)) for t in (sc.name, sc.description))
    fig.suptitle(f"{name} [{result.transport}] — {final}\n{description}", fontsize=10)
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
