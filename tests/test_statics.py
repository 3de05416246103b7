"""Statics: eq. (12) vs virtual work vs platform equilibrium vs Pinocchio's full tree."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmwm_pin import InvalidInput, SingularConfiguration
from pmwm_pin.model import statics
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.task import DEFAULT_TASK, working_wrench

SETTINGS = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
wrenches = st.lists(st.floats(-1e4, 1e4), min_size=6, max_size=6).map(np.array)


@pytest.fixture(scope="module")
def configurations(robots, random_configurations):
    return {c: random_configurations(robots[c], np.random.default_rng(21), 4) for c in robots}


@SETTINGS
@given(w=wrenches, k=st.integers(0, 3), case=st.sampled_from(["I", "II", "III"]))
def test_virtual_work_with_finite_displacements(robots, configurations, w, k, case):
    robot = robots[case]
    q = configurations[case][k]
    tau = robot.actuator_efforts(q, w)
    a = robot.joints_from_q(q)[ACTUATED_COLUMNS]
    rng = np.random.default_rng(k)
    da = rng.normal(size=6) * 1e-6
    # τ · δa = w · δξ for a finite displacement of the actuators (to O(|δa|²))
    plus = robot.forward_kinematics(a + da, check_limits=False).pose
    minus = robot.forward_kinematics(a - da, check_limits=False).pose
    dxi = np.concatenate([plus.translation - minus.translation,
                          pin.log3(plus.rotation @ minus.rotation.T)]) / 2
    scale = np.abs(tau).max() * 1e-6 + np.abs(w).max() * 1e-6 + 1e-9
    assert tau @ da == pytest.approx(w @ dxi, abs=1e-6 * scale)
    # the inverse map recovers the wrench
    assert np.allclose(robot.tool_wrench(q, tau), w, atol=1e-9 * (1 + np.abs(w).max()))


def test_working_load_efforts_equal_the_pinocchio_equilibrium(robots, configurations, case):
    robot = robots[case]
    for q in [robot.q0, *configurations[case]]:
        w = working_wrench(robot.tool_placement(q).rotation)
        assert np.linalg.norm(w[:3]) == pytest.approx(DEFAULT_TASK.force)
        tau = robot.actuator_efforts(q, w)
        eq = robot.equilibrium(q, w)
        assert np.abs(eq.efforts - tau).max() <= 1e-9 * np.abs(tau).max()
        assert eq.passive_residual <= 1e-9 * np.abs(tau).max()
        # the central axis: closed-form platform equilibrium vs Pinocchio's joint wrench
        cw = robot.central_axis_wrench(q, w)
        assert np.allclose(cw.leg_forces[0], tau[:3], rtol=1e-9, atol=1e-6)
        got = np.concatenate([cw.force[0], cw.moment[0]])
        assert np.allclose(got, eq.central_wrench, atol=1e-8 * DEFAULT_TASK.force)
        assert abs(cw.force[0, 2]) < 1e-8 * DEFAULT_TASK.force  # the slide is passive


def test_a_push_along_the_axis_is_shared_by_the_legs(robots, case):
    """A push F along z0 whose line runs along the central axis: τ_i = F / (3 u_z), no wrist load.

    The central axis cannot carry it (passive slide) and, by symmetry, carries nothing.
    """
    robot = robots[case]
    d = robot.design
    q = robot.reference_configurations["q0"]  # legs at mid-stroke
    o6 = robot.tool_placement(q).translation
    force = np.array([0.0, 0.0, 3000.0])
    moment = np.cross(np.array([0.0, 0.0, o6[2]]) - o6, force)  # line of action on z0
    tau = robot.actuator_efforts(q, np.concatenate([force, moment]))
    length = d.l_min + d.stroke / 2
    depth = math.sqrt(length**2 - (d.r_B - d.r_P) ** 2)
    assert tau[:3] == pytest.approx([3000.0 * length / (3 * depth)] * 3, rel=1e-12)
    assert np.abs(tau[3:]).max() < 1e-9
    cw = robot.central_axis_wrench(q, np.concatenate([force, moment]))
    assert np.abs(cw.force).max() < 1e-9 and np.abs(cw.moment).max() < 1e-9


def test_batched_statics_match_single(robots, configurations):
    robot = robots["I"]
    qs = np.array(configurations["I"])
    w = np.random.default_rng(3).normal(size=(len(qs), 6)) * 1000
    tau = robot.actuator_efforts(qs, w)
    for k in range(len(qs)):
        assert np.allclose(tau[k], robot.actuator_efforts(qs[k], w[k]), rtol=1e-14, atol=1e-9)
    assert np.allclose(robot.tool_wrench(qs, tau), w, atol=1e-8)


def test_singular_configurations_are_reported(robots):
    robot = robots["II"]
    home = robot.reference_configurations["home"]
    tau = robot.actuator_efforts(home, [0, 0, 1e4, 0, 0, 0])  # defined: K is regular
    assert np.isfinite(tau).all()
    with pytest.raises(SingularConfiguration, match="serial"):
        robot.tool_wrench(home, tau)


def test_singular_leg_rate_matrices_are_reported_with_their_sigma_min():
    """The 3×3 check (closed-form σ_min) names the first singular matrix, as SVD would."""
    rng = np.random.default_rng(6)
    k = rng.normal(size=(5, 3, 3))
    k[3, :, 2] = k[3, :, 0] - 2 * k[3, :, 1] + 1e-11 * rng.normal(size=3)  # nearly rank 2
    k[4, :, 2] = k[4, :, 0] + k[4, :, 1]  # rank 2, later
    with pytest.raises(SingularConfiguration, match="parallel") as err:
        statics._require_regular(k, "parallel", 1e-9)
    assert err.value.sigma_min == pytest.approx(np.linalg.svd(k[3], compute_uv=False)[-1],
                                                rel=1e-3)
    statics._require_regular(k[:3], "parallel", 1e-9)  # regular ones: nothing raised


def test_bad_wrench_is_rejected(robots):
    robot = robots["II"]
    with pytest.raises(InvalidInput, match="wrench"):
        robot.actuator_efforts(robot.q0, [1, 2, 3])
    with pytest.raises(InvalidInput, match="non-finite"):
        robot.actuator_efforts(robot.q0, [0, 0, math.nan, 0, 0, 0])
