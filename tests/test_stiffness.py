"""Elastic model: compliance vs finite displacements of the kinematic model, Castigliano."""

import math

import numpy as np
import pinocchio as pin
import pytest

from pmwm_pin.analysis import stiffness as st
from pmwm_pin.model.joints import ACTUATED_COLUMNS, COLUMN
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.task import working_rotation, working_wrench

POINTS = np.array([[0.0, 0.0, 1.35], [0.2, -0.15, 1.3], [-0.25, 0.1, 1.5]])


@pytest.fixture(scope="module")
def setup(robots):
    robot = robots["II"]
    q = platform_configurations(robot, POINTS)
    joints = robot.joints_from_q(q)
    mat = st.Materials.for_design(robot.design)
    return robot, q, joints, mat, st.compliance(robot.geometry, joints, mat)


def test_element_loads_are_the_six_equation_equilibrium(setup):
    """The central axis' (α, β, μ) projected from the leg forces equal the 6×6 solve of
    statics.central_axis_matrix, and the leg rows its leg forces."""
    from pmwm_pin.model.statics import central_axis_matrix

    robot, joints = setup[0], setup[2]
    b = st.element_loads(robot.geometry, joints)
    x = central_axis_matrix(robot.geometry, joints)
    assert np.abs(b[:, 6:] - x[:, 3:]).max() < 1e-12 * max(1.0, np.abs(x[:, 3:]).max())
    assert np.abs(b[:, :3] - x[:, :3]).max() < 1e-12 * max(1.0, np.abs(x[:, :3]).max())


def test_compliance_is_symmetric_positive_and_inverts(setup):
    *_, comp = setup
    for c, k in zip(comp.C, comp.K, strict=True):
        assert np.allclose(c, c.T, atol=1e-15)
        assert np.linalg.eigvalsh(c).min() > 0
        assert np.allclose(c @ k, np.eye(6), atol=1e-8)


def test_legs_and_wrist_compliance_match_forward_kinematics(setup):
    """Stretch each actuator and wrist joint by its load times its compliance: the tool moves
    by (C_legs + C_wrist) w, through the nonlinear forward kinematics."""
    robot, q, joints, mat, comp = setup
    ce = st.element_compliances(robot.geometry, joints, mat)
    w = working_wrench(working_rotation()) * 1e-3  # small: first order
    for k in range(len(q)):
        tau = comp.loads[k, :6] @ w
        da = np.diag(ce[k])[:6] * tau
        a = joints[k, ACTUATED_COLUMNS]
        plus = robot.forward_kinematics(a + da, check_limits=False).pose
        minus = robot.forward_kinematics(a - da, check_limits=False).pose
        dxi = np.concatenate([plus.translation - minus.translation,
                              pin.log3(plus.rotation @ minus.rotation.T)]) / 2
        expected = (comp.parts["legs"][k] + comp.parts["wrist"][k]) @ w
        assert np.allclose(dxi, expected, rtol=1e-5, atol=1e-12)


def test_central_axis_deformation_moves_the_tool_as_its_loads_say(setup):
    """Reciprocity: ∂ξ/∂(u_x, u_y, φ) of the deformed kinematic model equals B_cᵀ."""
    robot, q, joints, _, comp = setup
    for k in range(len(q)):
        p0, _ = st.deformed_tool_pose(robot.geometry, joints[k], np.zeros(3))
        assert np.allclose(p0, robot.tool_placement(q[k]).translation, atol=1e-12)
        h = 1e-6
        cols = []
        for e in np.eye(3):
            pp, rp = st.deformed_tool_pose(robot.geometry, joints[k], h * e)
            pm, rm = st.deformed_tool_pose(robot.geometry, joints[k], -h * e)
            cols.append(np.concatenate([pp - pm, pin.log3(rp @ rm.T)]) / (2 * h))
        assert np.allclose(np.column_stack(cols), comp.loads[k, 6:].T, atol=1e-7)


def test_central_compliance_is_castigliano(setup):
    """½ xᵀ C x equals the beam's complementary energy integrated numerically."""
    robot, _, joints, mat, _ = setup
    ce = st.element_compliances(robot.geometry, joints, mat)
    e, g = mat.young, mat.shear
    inertia = math.pi * mat.central_diameter**4 / 64
    for k in range(len(joints)):
        span = joints[k, COLUMN["central_slide"]]
        t2 = joints[k, COLUMN["central_uy"]]
        alpha, beta, mu = 800.0, -1300.0, 250.0
        x = np.linspace(0.0, span, 20001)
        bend_x = -mu * math.sin(t2) + x * beta
        bend_y = -x * alpha
        torsion = mu * math.cos(t2)
        energy = np.trapezoid((bend_x**2 + bend_y**2) / (2 * e * inertia), x) \
            + torsion**2 * span / (2 * g * 2 * inertia)
        v = np.array([alpha, beta, mu])
        assert 0.5 * v @ ce[k, 6:, 6:] @ v == pytest.approx(energy, rel=1e-8)


def test_stiffer_materials_deflect_less(setup):
    robot, _, joints, mat, comp = setup
    from dataclasses import replace

    stiff = st.compliance(robot.geometry, joints, replace(mat, young=2 * mat.young,
                                                           shear=2 * mat.shear,
                                                           drive_stiffness=1e30,
                                                           wrist_stiffness=1e30))
    half = 0.5 * (comp.parts["legs"] - comp.loads[:, :3].transpose(0, 2, 1)
                  @ comp.loads[:, :3] / mat.drive_stiffness + comp.parts["central"])
    assert np.allclose(stiff.C, half, rtol=1e-6, atol=1e-16)


def test_stiffness_map_of_the_desired_cylinder(robots):
    m = st.stiffness_map(robots["II"], 1.3466, spacing=0.1)
    assert len(m.points) > 50
    assert np.all(m.displacement > 0) and np.all(m.min_stiffness > 0)
    # the deflection is the compliance times the working push at each point
    comp = st.compliance(robots["II"].geometry,
                         robots["II"].joints_from_q(platform_configurations(robots["II"],
                                                                             m.points[:5])),
                         st.Materials.for_design(robots["II"].design))
    assert np.allclose(m.deflection[:5], comp.deflection(m.wrench))
