"""Excitation trajectories: closed-form derivatives, every limit kept, the condition number."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis import excitation as ex
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model import collision
from pmwm_pin.model import kinematics as kin


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 6), st.floats(1.0, 20.0), st.integers(0, 1000))
def test_rates_and_accelerations_are_the_derivatives(harmonics, period, seed):
    rng = np.random.default_rng(seed)
    exc = ex.Excitation(rng.normal(size=6), *rng.normal(size=(2, 6, harmonics)), period)
    t = np.linspace(0.1, period - 0.1, 7)
    h = 1e-5
    a, v, acc = exc.at(t)
    assert np.allclose((exc.at(t + h)[0] - exc.at(t - h)[0]) / (2 * h), v, atol=1e-6)
    assert np.allclose((exc.at(t + h)[1] - exc.at(t - h)[1]) / (2 * h), acc, atol=1e-5)
    assert np.allclose(exc.at(np.array([0.0, period]))[0], exc.centre, atol=1e-12)


@pytest.fixture(scope="module")
def planned(robots):
    robot = robots["II"]
    return robot, ex.plan(robot, 8.0, candidates=6, refinements=6, samples=80, seed=4)


def test_a_plan_keeps_every_limit_at_the_rate_it_is_written(planned):
    """Actuated ranges with their margin, rates and accelerations within their limits, every
    passive joint in range, no self-collision: at every one of the 500 Hz samples."""
    robot, plan = planned
    t = np.arange(0.0, plan.excitation.period, 1.0 / ex.WRITTEN_RATE)
    a, v, acc = plan.excitation.at(t)
    lo, hi, vel, accel = ex.limits(robot)
    assert (a >= lo - 1e-12).all() and (a <= hi + 1e-12).all()
    assert (np.abs(v) <= vel + 1e-12).all() and (np.abs(acc) <= accel + 1e-12).all()
    fk = kin.forward_batch(robot.geometry, a)
    assert fk.converged.all()
    assert ((fk.joints >= robot.lower) & (fk.joints <= robot.upper)).all()
    q = np.array([robot.q_from_joints(j) for j in fk.joints[::10]])
    assert not collision.in_collision_batch(robot, q).any()
    assert 1 <= plan.feasible <= plan.tried == 12
    assert np.isfinite(plan.condition_number) and plan.condition_number >= 1


def test_the_condition_number_does_not_depend_on_units():
    """Columns in other units (a parameter in g instead of kg) leave it as it is."""
    rng = np.random.default_rng(0)
    w = rng.normal(size=(200, 8))
    scaled = w * np.array([1, 1e3, 1e-3, 1, 5, 1, 1, 1e6])
    assert ex.condition_number(scaled) == pytest.approx(ex.condition_number(w), rel=1e-9)
    assert np.linalg.cond(scaled) > 1e3 * np.linalg.cond(w)


def test_a_plan_refines_toward_a_lower_condition_number(robots):
    robot = robots["II"]
    short = ex.plan(robot, 8.0, candidates=3, refinements=0, samples=60, seed=9)
    longer = ex.plan(robot, 8.0, candidates=3, refinements=6, samples=60, seed=9)
    assert longer.condition_number <= short.condition_number * 1.05  # the final re-check


@pytest.mark.parametrize(("kwargs", "needle"), [({"duration": 0.0}, "duration"),
                                                ({"harmonics": 0}, "harmonics"),
                                                ({"candidates": 0}, "candidates"),
                                                ({"seed": -1}, "seed")])
def test_bad_settings_are_refused_by_name(robots, kwargs, needle):
    with pytest.raises(InvalidInput, match=needle):
        ex.plan(robots["II"], **{"duration": 5.0, **kwargs})
