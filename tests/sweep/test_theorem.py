"""The paper's theorem, checked the way a sweep checks it (unstick.sweep.outcome.RunWorker, the
FMI 3.0 event-driven master, transport sil), on a small grid of admissible disturbances
|w| <= alpha0 < alpha/2 with exact model knowledge (r = x0 = D = b = 0):

- for a constant disturbance w = +-alpha0 every run converges, its whole stuck sequence is the
  closed-form return map's (tests/closed_forms.py, paper eqs. 16-17 and 24-25, derived from the
  energy balance independently of the code), so its impulse count and its largest contraction
  ratio are the closed form's, and that ratio is never above q = alpha0/(alpha - alpha0);
- for sinusoidal disturbances of the same bound (no closed form) every run converges with every
  ratio <= q.
"""

from __future__ import annotations

import itertools
import math

import pytest
from closed_forms import harmonic_rest, next_stuck_constant_w
from unstick.scenario import Scenario
from unstick.sweep.outcome import RunWorker

TOLERANCE = 1e-6
STOP = 40.0  # s: long enough for every sequence below to reach the band
#: communication step (s): the controller fires at the stick events; a mass that starts inside
#: the stuck zone is first offered at t = STEP
STEP = 1.0


def _scenario(m: float, k: float, alpha: float, x_start: float) -> Scenario:
    """The paper's spring-mass with exact controller estimates, tolerance band 1e-6 m."""
    return Scenario(
        "theorem",
        plant={"m": m, "k": k, "alpha": alpha, "x_start": x_start},
        controller={"m_hat": m, "k_hat": k, "alpha_hat": alpha, "tolerance": TOLERANCE},
        step=STEP,
        stop_time=STOP,
    )


def closed_form_stuck_positions(
    x_start: float, w: float, k: float, alpha: float, tol: float
) -> list[float]:
    """Stuck positions xi_0, xi_1, ... of the exact law under the constant force w, from rest
    at x_start: free half-swings (harmonic arcs about (w - s*alpha)/k) until the spring and w
    are held by friction (|w - k*x| <= alpha), then the return map until |xi| <= tol."""
    x = x_start
    for _ in range(1000):
        force = w - k * x
        if abs(force) <= alpha:
            break
        x = harmonic_rest(x, 0.0, 1 if force > 0 else -1, w, k=k, alpha=alpha)
    else:  # pragma: no cover - a set-up error of this test
        raise AssertionError("the free motion does not stick")
    xi = [x]
    while abs(xi[-1]) > tol:
        nxt = next_stuck_constant_w(xi[-1], w, k=k, alpha=alpha)
        assert abs(w - k * nxt) <= alpha  # it sticks there: the closed form applies
        xi.append(nxt)
    return xi


def _ratios(xi: list[float]) -> list[float]:
    return [abs(b) / abs(a) for a, b in itertools.pairwise(xi)]


# (m, k, alpha): the paper's unit case and a heavier, softer, rougher one
PLANTS = ((1.0, 1.0, 1.0), (2.0, 0.5, 2.0))
FRACTIONS = (0.1, 0.25, 0.4, 0.49)  # alpha0 / alpha, all below the theorem's 1/2
STARTS = (2.3, -1.7)


@pytest.fixture(scope="module")
def worker() -> RunWorker:
    return RunWorker(fmi=3, transport="sil")


@pytest.mark.parametrize(("m", "k", "alpha"), PLANTS)
@pytest.mark.parametrize("fraction", FRACTIONS)
@pytest.mark.parametrize("sign", (1.0, -1.0))
def test_constant_disturbance_follows_the_return_map(
    worker: RunWorker, m: float, k: float, alpha: float, fraction: float, sign: float
) -> None:
    alpha0 = fraction * alpha
    q = alpha0 / (alpha - alpha0)
    for x_start in STARTS:
        w = sign * alpha0
        row = worker.run(_scenario(m, k, alpha, x_start), {"w": w})
        xi = closed_form_stuck_positions(x_start, w, k, alpha, TOLERANCE)
        assert len(xi) >= 3  # at least two impulses: a ratio to compare
        expected_max = max(_ratios(xi))
        assert expected_max <= q  # the theorem, for the closed form itself
        assert row["error"] is None
        assert row["converged"] is True
        assert row["q"] == pytest.approx(q, rel=1e-15)
        assert row["impulses"] == len(xi) - 1
        assert row["final_error"] == pytest.approx(abs(xi[-1]), rel=1e-6, abs=1e-12)
        assert row["max_ratio"] == pytest.approx(expected_max, rel=1e-7)
        assert row["max_ratio"] <= q


def test_overshoot_ratio_approaches_q(worker: RunWorker) -> None:
    """The bound is nearly tight: with w pushing along the motion from a small xi the first
    ratio (eq. 16) tends to q; from xi_0 = -0.01 it is within 1 % of q."""
    alpha0 = 0.45
    q = alpha0 / (1 - alpha0)
    row = worker.run(_scenario(1.0, 1.0, 1.0, -0.01), {"w": alpha0})
    xi = closed_form_stuck_positions(-0.01, alpha0, 1.0, 1.0, TOLERANCE)
    assert xi[0] == -0.01  # inside the stuck zone: it never moves before the first impulse
    assert row["max_ratio"] == pytest.approx(_ratios(xi)[0], rel=1e-7)
    assert 0.99 * q < row["max_ratio"] <= q


@pytest.mark.parametrize("fraction", (0.2, 0.45))
@pytest.mark.parametrize("omega", (0.3, 1.0, 3.0, 10.0))
def test_sinusoidal_disturbance_within_the_bound(
    worker: RunWorker, fraction: float, omega: float
) -> None:
    alpha0 = fraction
    q = alpha0 / (1 - alpha0)
    for phase in (0.0, 2.5):
        row = worker.run(
            _scenario(1.0, 1.0, 1.0, 2.5),
            {"w_amplitude": alpha0, "w_omega": omega, "w_phase": phase},
        )
        assert row["error"] is None
        assert row["converged"] is True
        assert row["q"] == pytest.approx(q, rel=1e-15)
        assert not math.isnan(row["max_ratio"]) and row["max_ratio"] <= q
