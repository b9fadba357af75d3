"""Bounded doSteps and finite outputs for every admissible parameter set.

The work of a step is read from the FMU's declared local variable ``solver_evaluations``
(evaluations of event functions in the last doStep); its declared ``max`` is the solver's budget, a
step that would need more fails with fmi2Error. Reading it through fmi2GetInteger measures the
shipped binary through the real FMI interface (no separate test build), and a count, unlike wall
time, does not depend on the machine or its load.
"""

from __future__ import annotations

import math

import pytest
from fmpy import read_model_description
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from unstick.plant import Plant, PlantError

REAL_OUTPUTS = ("x", "v", "friction", "energy")


@pytest.fixture(scope="module")
def budget(fmu_file) -> int:
    md = read_model_description(str(fmu_file))
    var = next(v for v in md.modelVariables if v.name == "solver_evaluations")
    assert var.causality == "local" and int(var.min) == 0
    return int(var.max)


def evaluations(plant: Plant) -> int:
    """The local Integer (FMI 3.0: Int32) ``solver_evaluations``, read through the FMI call."""
    vr = plant._ref("solver_evaluations")
    fmu = plant.slave
    get = fmu.getInt32 if plant.fmi_version >= 3 else fmu.getInteger
    return int(get([vr])[0])


def assert_finite_outputs(plant: Plant) -> None:
    for name in REAL_OUTPUTS:
        assert math.isfinite(plant.get_real(name)), name


def step_bounded(plant: Plant, h: float, budget: int) -> str | None:
    """One doStep; returns None (fmi2OK, outputs finite) or the error's log lines, joined."""
    t = plant.time
    try:
        plant.do_step(t, h)
    except PlantError as err:
        assert evaluations(plant) <= budget
        plant.time = t  # state unchanged: continue from the same point
        assert err.log and all(status == "Error" for status, _c, _m in err.log)
        return " | ".join(msg for _s, _c, msg in err.log)
    assert evaluations(plant) <= budget
    assert_finite_outputs(plant)
    return None


# -- each red-team finding (issue: "the FMU hangs forever on finite, accepted parameters") --------


@pytest.mark.parametrize(
    ("params", "needle"),
    [
        ({"m": 1e-320}, "invalid parameters k = 1, m = 9.99989e-321: k/m overflows"),
        ({"k": 1e300, "m": 1e-10}, "invalid parameters k = 1e+300, m = 1e-10: k/m overflows"),
        ({"b": 1e300, "m": 1e-10}, "invalid parameters b = 1e+300, m = 1e-10: b/m overflows"),
        (
            {"x_start": 1e308, "x0": -1e308},
            "invalid parameters x_start = 1e+308, x0 = -1e+308: x_start - x0 overflows",
        ),
        ({"k": 1e200, "x_start": 1e200}, "the forces on the mass overflow"),
        ({"m": 1e300, "v_start": 1e10}, "the initial energy"),
        ({"alpha": 1e308, "alpha_s_excess": 1e308}, "the forces on the mass overflow"),
    ],
)
def test_overflowing_combination_rejected(make_plant, params, needle: str) -> None:
    with pytest.raises(PlantError) as err:
        make_plant(**params)
    assert any(needle in msg for _s, _c, msg in err.value.log), err.value.log


@pytest.mark.parametrize(
    ("t0", "omega"), [(1.0, 1e16), (8192.0, 1e12)], ids=["1e16-at-t1", "1e12-at-t8192"]
)
def test_stuck_under_a_disturbance_faster_than_time_resolution(budget, t0, omega) -> None:
    # stuck at 0.5 (F = -0.5); 2 sin(omega t) could break it loose, but a sub-interval of
    # 0.5/omega is below half an ulp of t0: the step cannot be resolved and says so, at once
    with Plant(
        parameters={"x_start": 0.5, "w_amplitude": 2.0, "w_omega": omega}, start_time=t0
    ) as p:
        why = step_bounded(p, 1e-3, budget)
        assert why is not None and "cannot be resolved in double time" in why
        assert evaluations(p) <= 2
    # with |F| + |A| < alpha_s no breakaway is possible whatever the frequency: it stays stuck
    with Plant(
        parameters={"x_start": 0.5, "w_amplitude": 0.4, "w_omega": omega}, start_time=t0
    ) as p:
        for _ in range(3):
            assert step_bounded(p, 1e-3, budget) is None
        assert p.outputs().stuck and p.outputs().x == 0.5 and evaluations(p) == 0


def test_stiff_damping_step_is_bounded(make_plant, budget) -> None:
    # b = 1e10: sampling at the fast rate b/m asked for 2e7 sub-intervals in one 1 ms step (5.4 s
    # before). Overdamped without a sinusoid the event functions have at most one extremum, so
    # the search needs no sampling: a few evaluations, and the closed form: from rest at 2.5
    # (k = alpha = 1) the mass creeps at b v = -(k x - alpha), v = -1.5e-10, after a transient of
    # m/b = 1e-10 s
    plant = make_plant(b=1e10, x_start=2.5)
    assert step_bounded(plant, 1e-3, budget) is None
    assert evaluations(plant) <= 10
    assert plant.outputs().v == pytest.approx(-1.5e-10, rel=1e-9)
    assert plant.outputs().x == pytest.approx(2.5 - 1.5e-13, rel=1e-15)
    # with a sinusoid the fast rate must be sampled: the budget ends the step, naming the rate
    plant = make_plant(b=1e10, x_start=2.5, w_amplitude=0.1)
    why = step_bounded(plant, 1e-3, budget)
    assert why is not None and f"event search exceeded {budget} evaluations" in why
    assert "fastest rate of the motion 1e+10 1/s" in why
    # the FMI 2.0 glue keeps the count of the failed step; the FMI 3.0 glue restores the model
    assert evaluations(plant) == (budget if plant.fmi_version < 3 else 0)
    assert step_bounded(plant, 1e-5, budget) is None  # a step the budget covers succeeds


def test_zero_times_infinite_never_reaches_an_output(make_plant, budget) -> None:
    # k = 0 with x_start - x0 = inf: friction -k d and energy 0.5 k d^2 were 0 * inf = NaN
    with pytest.raises(PlantError) as err:
        make_plant(k=0.0, x_start=1e308, x0=-1e308)
    assert "x_start - x0 overflows" in str(err.value.log)
    # |x - x0| near overflow but finite: 0.5 k d^2 is 0
    plant = make_plant(k=0.0, x_start=1e308, x0=-1e307)
    assert_finite_outputs(plant)
    assert plant.get_real("energy") == 0.0 and plant.outputs().stuck
    assert step_bounded(plant, 1.0, budget) is None


def test_energy_overflow_in_a_step_is_an_error(make_plant, budget, fmi_name) -> None:
    # m = 1e300 under u = 2e300 + alpha (k = 0): a = 2, so at t = 1e10 x = 1e20 and v = 2e10 are
    # finite but 0.5 m v^2 = 2e320 is not: fmi2Error naming the output, state unchanged
    plant = make_plant(m=1e300, k=0.0)
    plant.set_inputs(u=2e300 + 1.0)
    why = step_bounded(plant, 1e10, budget)
    assert why == f"{fmi_name('fmi2DoStep')}: the energy output overflows at t=10000000000", why
    assert plant.outputs().x == 0.0 and plant.time == 0.0
    # a shorter step is fine: x = t^2, v = 2 t
    assert step_bounded(plant, 1e3, budget) is None
    assert plant.outputs().x == pytest.approx(1e6, rel=1e-12)
    assert plant.outputs().v == pytest.approx(2e3, rel=1e-12)
    assert plant.outputs().energy == pytest.approx(2e306, rel=1e-12)
    # the same overflow on a step without new inputs or impulse, the glue's quiet step (a slip
    # without events): declined there, refused by the full step, state unchanged
    why = step_bounded(plant, 1e10, budget)
    assert why == f"{fmi_name('fmi2DoStep')}: the energy output overflows at t=10000001000", why
    assert plant.outputs().x == pytest.approx(1e6, rel=1e-12) and plant.time == 1e3


def test_spring_rate_underflowing_to_zero(make_plant, budget) -> None:
    # k > 0 with k/m = 5e-325 -> 0 (found by the sanitized C driver: sin(wn t)/wn with wn = 0
    # was 0/0). Then m v' = -alpha + A sin t: v = 1 - t/10 + (1 - cos t)/10,
    # x = t - t^2/20 + (t - sin t)/10
    plant = make_plant(m=10.0, k=5e-324, w_amplitude=1.0, v_start=1.0)
    assert step_bounded(plant, 2.0, budget) is None
    assert plant.outputs().v == pytest.approx(0.8 + (1 - math.cos(2.0)) / 10, abs=1e-15)
    assert plant.outputs().x == pytest.approx(1.8 + (2.0 - math.sin(2.0)) / 10, abs=1e-15)


# -- the property: log-uniform parameters over the whole double range ------------------------------


def log_uniform(signed: bool) -> st.SearchStrategy[float]:
    """|value| = mantissa * 2**e, e uniform over the whole double range (subnormals included,
    up to the largest finite double), plus the exact ends 0, 5e-324 and DBL_MAX."""
    magnitude = st.one_of(
        st.builds(
            math.ldexp,
            st.floats(0.5, 1.0, exclude_max=True),
            st.integers(-1073, 1024),
        ),
        st.sampled_from([0.0, 5e-324, 2.2250738585072014e-308, 1.0, 1.7976931348623157e308]),
    )
    if not signed:
        return magnitude
    return st.builds(lambda a, s: a * s, magnitude, st.sampled_from([1.0, -1.0]))


PARAMETERS = {
    "m": log_uniform(False),
    "k": log_uniform(False),
    "alpha": log_uniform(False),
    "alpha_s_excess": log_uniform(False),
    "b": log_uniform(False),
    "x0": log_uniform(True),
    "D": log_uniform(False),
    "x_start": log_uniform(True),
    "v_start": log_uniform(True),
    "w_amplitude": log_uniform(True),
    "w_omega": log_uniform(True),
    "w_phase": log_uniform(True),
}


@st.composite
def hostile_cases(draw: st.DrawFn) -> tuple[dict[str, float], list[float], float, float]:
    # each parameter either at its start value or drawn over the whole range
    params = {
        name: value
        for name, strategy in PARAMETERS.items()
        if (value := draw(st.one_of(st.none(), strategy))) is not None
    }
    steps = draw(st.lists(log_uniform(False).filter(lambda h: h > 0), min_size=1, max_size=4))
    return params, steps, draw(log_uniform(True)), draw(log_uniform(True))


@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,  # fixed seed: the same cases on every run
    suppress_health_check=[HealthCheck.too_slow],
)
@given(hostile_cases())
def test_every_step_bounded_and_finite(fmu_file, budget, case) -> None:
    params, steps, u, impulse = case
    try:
        plant = Plant(fmu_file, parameters=params)
    except PlantError as err:  # refused: by a log line that says why
        assert err.log and all(status == "Error" for status, _c, _m in err.log), err.log
        event("refused at initialization")
        return
    with plant:
        assert_finite_outputs(plant)
        for n, h in enumerate(steps):
            if n == 1:
                plant.set_inputs(u=u)
            if n == 2:
                plant.apply_impulse(impulse)
            why = step_bounded(plant, h, budget)
            event("step ok" if why is None else "step refused: " + why.split(" (")[0][:40])
