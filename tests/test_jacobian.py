"""The Jacobian by motor vectors (paper) vs Pinocchio vs finite differences of IK."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmwm_pin import InvalidInput, SingularConfiguration
from pmwm_pin.model.jacobian import paper_matrices, slide_rows
from pmwm_pin.model.joints import COLUMN
from pmwm_pin.model.screws import chains, motor_vectors

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def test_motor_vectors_reproduce_pinocchio_on_the_ur5():
    import example_robot_data

    ur5 = example_robot_data.load("ur5")
    model, data = ur5.model, ur5.model.createData()
    frame = model.getFrameId("tool0")
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, model.nq)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        expected = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        axes, points = [], []
        for j in range(1, model.njoints):
            local = np.eye(3)["XYZ".index(model.joints[j].shortname()[-1])]
            axes.append(data.oMi[j].rotation @ local)
            points.append(data.oMi[j].translation)
        got = motor_vectors("R" * 6, np.array(axes)[None], np.array(points)[None],
                            data.oMf[frame].translation[None])[0]
        assert np.allclose(got, expected, atol=1e-12)
    # a prismatic joint's motor vector is its axis, with no rotation
    pv = motor_vectors("P", np.array([[[0.0, 0.6, 0.8]]]), np.zeros((1, 1, 3)), np.ones((1, 3)))
    assert np.allclose(pv[0, :, 0], [0, 0.6, 0.8, 0, 0, 0])
    with pytest.raises(ValueError, match="'R' or 'P'"):
        motor_vectors("X", np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros((1, 3)))


@pytest.mark.parametrize("case", ["I", "II", "III"])
def test_paper_and_pinocchio_routes_and_finite_differences_agree(robots, case,
                                                                 random_configurations):
    robot = robots[case]
    rng = np.random.default_rng(11)
    for q in random_configurations(robot, rng, 6):
        j_paper = robot.jacobian(q)
        j_pin = robot.jacobian(q, method="pinocchio")
        assert np.abs(j_paper - j_pin).max() <= 1e-9 * np.abs(j_paper).max()
        # central differences of IK along each twist direction
        pose = robot.tool_placement(q)
        prev = robot.inverse_kinematics(pose).a
        fd = np.empty((6, 6))
        h = 1e-6
        for k in range(6):
            xi = np.zeros(6)
            xi[k] = h
            plus = pin.SE3(pin.exp3(xi[3:]) @ pose.rotation, pose.translation + xi[:3])
            minus = pin.SE3(pin.exp3(-xi[3:]) @ pose.rotation, pose.translation - xi[:3])
            fd[:, k] = (robot.inverse_kinematics(plus, previous=prev, check_limits=False).a
                        - robot.inverse_kinematics(minus, previous=prev,
                                                   check_limits=False).a) / (2 * h)
        assert np.abs(fd - j_paper).max() <= 1e-6 * max(1.0, np.abs(j_paper).max())


def test_the_paper_matrices_have_the_shapes_of_eq_10(robots):
    robot = robots["II"]
    m = paper_matrices(robot.geometry, robot.joints_from_q(robot.q0)[None])
    assert m.A.shape == (1, 6, 21) and m.B.shape == (1, 21, 6)
    ab = m.A[0] @ m.B[0]
    expected = np.zeros((6, 6))
    expected[:3, :3] = m.K[0]
    expected[3:, 3:] = np.eye(3)
    assert np.allclose(ab, expected, atol=1e-14)
    # S_i3 is the slide row of O4J_i⁻¹
    for i in range(3):
        assert np.allclose(m.S[0, i], np.linalg.inv(m.O4J_legs[0, i])[3], atol=1e-12)
    # J = A B J_c⁻¹
    assert np.allclose(robot.jacobian(robot.q0), ab @ np.linalg.inv(m.J_c[0]), atol=1e-12)


def test_slide_rows_are_the_slide_rows_of_the_leg_inverses(robots, random_configurations):
    """S_i3 O4J_i = e_slide at random configurations (the closed form is the inverse's row);
    at a spherical joint's gimbal lock, where O4J_i is singular, S_i3 still gives the
    slide rate of the platform twist."""
    robot = robots["III"]
    q = np.array(random_configurations(robot, np.random.default_rng(8), 40))
    m = paper_matrices(robot.geometry, robot.joints_from_q(q))
    unit = np.zeros(6)
    unit[3] = 1.0
    got = np.einsum("nik,nikj->nij", m.S, m.O4J_legs)
    assert np.abs(got - unit).max() < 1e-12
    # a leg along its sy = 90° lock: the slide rate is still u · v_P
    j = robot.joints_from_q(q[:1]).copy()
    j[0, COLUMN["leg1_sy"]] = math.pi / 2
    c = chains(robot.geometry, j)
    legs = paper_matrices(robot.geometry, j, c).O4J_legs[0, 0]
    assert np.linalg.matrix_rank(legs, tol=1e-9) < 6
    rates = np.random.default_rng(2).normal(size=6)
    twist = legs @ rates  # the platform twist at O4 the leg's joint rates give
    assert slide_rows(c)[0, 0] @ twist == pytest.approx(rates[3], abs=1e-12)


@SETTINGS
@given(t2=st.floats(-0.4, 0.4), t5=st.floats(-1.5, 1.5), t3=st.floats(1.0, 1.5),
       t1=st.floats(-0.4, 0.4), t4=st.floats(-3, 3))
def test_det_jc_has_the_analytic_form(robots, t1, t2, t3, t4, t5):
    robot = robots["II"]
    d = robot.design
    joints = robot.joints_from_q(robot.q0).copy()
    joints[18:24] = [t1, t2, t3, t4, t5, 0.3]
    m = paper_matrices(robot.geometry, joints[None])
    rho = t3 + d.d4 + d.d5
    assert np.linalg.det(m.J_c[0]) == pytest.approx(-rho**2 * math.cos(t2) * math.sin(t5),
                                                    abs=1e-12)


def test_home_is_singular_and_the_45_degree_configuration_is_not(robots, case):
    robot = robots[case]
    home = robot.reference_configurations["home"]
    assert robot.joints_from_q(home)[22] == 0.0  # wrist_pitch
    s = robot.singularity(home)
    assert s.singular and s.kind == "serial" and s.sigma_min_serial < 1e-12
    assert s.det_J_c == pytest.approx(0.0, abs=1e-12) and math.isinf(s.det_J)
    with pytest.raises(SingularConfiguration) as err:
        robot.jacobian(home)
    assert err.value.kind == "serial"
    with pytest.raises(SingularConfiguration):
        robot.jacobian(home, method="pinocchio")
    s0 = robot.singularity(robot.q0)
    assert not s0.singular and s0.kind == "" and s0.sigma_min > 0.1
    assert math.isfinite(s0.det_J) and s0.det_J != 0
    assert s0.cond_serial >= 1 and s0.cond_parallel >= 1


def test_numerical_singularity_search_finds_the_analytic_locus(robots):
    """Scan wrist_pitch at a fixed platform pose: σ_min vanishes exactly where sin θ5 = 0."""
    robot = robots["II"]
    base = robot.joints_from_q(robot.q0)
    t5 = np.linspace(-1.0, 1.0, 2001)
    joints = np.repeat(base[None], len(t5), axis=0)
    joints[:, COLUMN["wrist_pitch"]] = t5
    s = robot.singularity(robot.q_from_joints(joints))
    k = int(np.argmin(s.sigma_min_serial))
    assert t5[k] == pytest.approx(0.0, abs=1e-12)
    assert s.singular.sum() == 1 and s.kind[k] == "serial"
    # σ_min grows linearly away from the locus, like |sin θ5|
    ratio = s.sigma_min_serial[k + 10] / s.sigma_min_serial[k + 20]
    assert ratio == pytest.approx(0.5, rel=1e-3)
    # the legs stay far from a parallel singularity (σ_min of ∂l/∂O3, threshold 0.05)
    assert (s.sigma_min_parallel > 0.3).all()


def test_batched_matches_single(robots, random_configurations):
    robot = robots["III"]
    qs = np.array(random_configurations(robot, np.random.default_rng(5), 8))
    jb, serial = robot.jacobian_batch(qs)
    assert not serial.any()
    sb = robot.singularity(qs)
    for k, q in enumerate(qs):
        assert np.array_equal(jb[k], robot.jacobian(q))
        s = robot.singularity(q)
        assert s.sigma_min == sb.sigma_min[k] and s.det_J == sb.det_J[k]


def test_jacobian_rejects_open_configurations_and_bad_methods(robots):
    robot = robots["II"]
    q = robot.q0.copy()
    q[robot.q_index[COLUMN["leg1_sy"]]] += 0.01
    with pytest.raises(InvalidInput, match="does not close the loops"):
        robot.jacobian(q)
    with pytest.raises(InvalidInput, match="method"):
        robot.jacobian(robot.q0, method="screw")
    with pytest.raises(InvalidInput, match=r"q: expected shape"):
        robot.jacobian(np.zeros(5))
