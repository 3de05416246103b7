"""The closed chain's regressor and its base parameters, against the inverse dynamics."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.analysis import regressor as reg

PAYLOAD = dyn.Payload(5.0, (0.01, -0.02, 0.05), (0.02, 0.03, 0.01, 0.001, -0.002, 0.003))


@settings(max_examples=12, deadline=None)
@given(st.sampled_from(["I", "II", "III"]), st.integers(0, 10_000), st.floats(0.0, 500.0),
       st.floats(0.0, 200.0))
def test_the_regressor_times_the_parameters_is_the_inverse_dynamics(robots, case, seed, fv,
                                                                    fc):
    """Y_a π = the closed chain's inverse dynamics with the payload, plus friction and the
    rotors, to 1e-9 relative, at random closed motions."""
    robot = robots[case]
    pi = reg.nominal_parameters(robot, fv=fv, fc=fc, payload=PAYLOAD)
    rotors = pi[-6:]
    for motion in reg.sample_motions(robot, 3, seed=seed):
        rates, accel = motion.v[robot.actuated_v], motion.a[robot.actuated_v]
        efforts = dyn.inverse_dynamics(robot, motion, payload=PAYLOAD).efforts
        efforts = efforts + fv * rates + fc * np.sign(rates) + rotors * accel
        got = reg.regressor(robot, motion) @ pi
        assert np.abs(got - efforts).max() <= 1e-9 * np.abs(efforts).max()


def test_a_parameters_move_is_pinocchios_placement_of_an_inertia():
    rng = np.random.default_rng(2)
    for _ in range(20):
        placement = pin.SE3.Random()
        a = rng.normal(size=(3, 3))
        inertia = pin.Inertia(float(rng.uniform(0.1, 10)), rng.normal(size=3), a @ a.T)
        moved = reg.moved_parameters(placement) @ inertia.toDynamicParameters()
        assert np.allclose(moved, placement.act(inertia).toDynamicParameters(), atol=1e-12)


@pytest.fixture(scope="module")
def stacked(robots):
    robot = robots["II"]
    return robot, np.vstack([reg.regressor(robot, m)
                             for m in reg.sample_motions(robot, 60, seed=7)])


def test_the_base_parameters_give_the_same_efforts_for_any_parameters(stacked):
    """W π = W_B β with β = combination @ π, for parameters that are not the drawing's."""
    robot, w = stacked
    base = reg.base_parameters(robot, w)
    assert base.count == np.linalg.matrix_rank(w, tol=1e-8 * np.linalg.norm(w, 2))
    rng = np.random.default_rng(3)
    for _ in range(3):
        pi = rng.normal(size=w.shape[1])
        assert np.allclose(base.reduce(w) @ (base.combination @ pi), w @ pi,
                           atol=1e-9 * np.abs(w @ pi).max())
    assert np.linalg.cond(base.reduce(w)) < 1e10


def test_the_base_parameters_are_named_as_physics_says(stacked):
    """A leg housing's mass sits on its fixed spherical joint's centre: no effort sees it. The
    spindle and a payload on it move as one body: only their sums are seen. The friction and
    the rotors of each drive are seen alone."""
    robot, w = stacked
    base = reg.base_parameters(robot, w)
    assert {"leg1_housing.m", "leg2_housing.m", "leg3_housing.m"} <= set(base.unidentifiable)
    assert any("spindle.my" in n and "payload.my" in n for n in base.names)
    for joint in ("leg1_slide", "tool_roll"):
        for k in ("fv", "fc", "rotor"):
            assert f"{joint}.{k}" in base.names
    names = reg.parameter_names(robot)
    assert len(names) == len(set(names)) == w.shape[1] == 10 * 24 + 10 + 12 + 6
