import math

import numpy as np
import pinocchio as pin
import pytest

import pmwm_pin
from pmwm_pin import Design
from pmwm_pin.model.joints import ACTUATED_NAMES, COLUMN


def ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_load_returns_a_robot_wrapper_with_everything(robot, case):
    assert isinstance(robot, pin.RobotWrapper)
    assert robot.design == Design.case(case)
    assert robot.urdf.startswith("<?xml") and "<loop_closure" in robot.urdf
    assert len(robot.constraint_models) == 3
    assert all(isinstance(c, pin.RigidConstraintModel) for c in robot.constraint_models)
    assert all(c.type == pin.ContactType.CONTACT_6D for c in robot.constraint_models)
    assert len(robot.anchor_constraint_models) == 3
    assert all(isinstance(c, pin.FrameAnchorConstraintModel)
               for c in robot.anchor_constraint_models)
    assert [robot.model.names[j] for j in robot.actuated_joint_ids] == list(ACTUATED_NAMES)
    assert robot.visual_model.ngeoms == 13 + 13  # 13 meshed bodies + 13 joint spheres


def test_load_accepts_a_design_and_gives_independent_datas():
    a = pmwm_pin.load(Design.case("II", stroke=0.7))
    b = pmwm_pin.load(Design.case("II", stroke=0.7))
    assert a.data is not b.data
    assert a.model.upperPositionLimit[a.q_index[COLUMN["leg1_slide"]]] == pytest.approx(1.6)


def test_visual_meshes_are_loaded_on_first_use():
    robot = pmwm_pin.load(Design.case("II", r_B=0.45), q0="reference")
    assert not robot.visual_loaded  # a design search never pays for them
    vm = robot.visual_model
    assert robot.visual_loaded and vm.ngeoms == 26 and robot.visual_model is vm
    assert len(robot.visual_data.oMg) == 26


def tcp_on_axis(design, depth):
    """Independent: the TCP when O3 is on z0 at ``depth`` with the wrist at (0, 45°, 0)."""
    return np.array([0, 0, depth + design.d4 + design.d5]) + design.d6 * ry(math.pi / 4)[:, 2]


def test_reference_q0_closes_the_loops_at_mid_stroke(robot):
    d = robot.design
    ref = robot.reference_configurations["q0"]
    assert robot.closure_residual(ref) < 1e-10
    # legs at mid-stroke, platform parallel to the base on z0, wrist (0, 45°, 0)
    mid = d.l_min + d.stroke / 2
    depth = math.sqrt(mid**2 - (d.r_B - d.r_P) ** 2)
    tool = robot.tool_placement(ref)
    assert np.allclose(tool.translation, tcp_on_axis(d, depth), atol=1e-12)
    assert np.allclose(tool.rotation, ry(math.pi / 4), atol=1e-12)
    platform = robot.framePlacement(ref, robot.model.getFrameId("platform"))
    assert np.allclose(platform.translation, [0, 0, depth], atol=1e-12)
    assert np.allclose(platform.rotation, np.eye(3), atol=1e-12)
    q = robot.joints_from_q(ref)
    assert np.all((q > robot.lower) & (q < robot.upper)), "inside every joint range"
    home = robot.reference_configurations["home"]
    assert robot.closure_residual(home) < 1e-10
    assert robot.q0 is not robot.reference_configurations["q0"]


def test_q0_is_the_working_placement(robot, case):
    from pmwm_pin.analysis import workspace as ws

    d = robot.design
    assert robot.closure_residual(robot.q0) < 1e-10
    fit = ws.desired_fit(robot)
    if fit.meets:  # II, III: the middle of the depth band
        assert robot.q0_depth == pytest.approx(fit.working_depth, abs=1e-12)
        assert "working depth" in robot.q0_source
    else:  # I: the reference q0
        assert np.array_equal(robot.q0, robot.reference_configurations["q0"])
        assert "mid-stroke" in robot.q0_source
    tool = robot.tool_placement(robot.q0)
    assert np.allclose(tool.translation, tcp_on_axis(d, robot.q0_depth), atol=1e-12)
    assert np.allclose(tool.rotation, ry(math.pi / 4), atol=1e-12)
    ref = pmwm_pin.load(d, q0="reference")
    assert np.array_equal(ref.q0, robot.reference_configurations["q0"])
    with pytest.raises(pmwm_pin.InvalidInput, match="q0"):
        pmwm_pin.load(d, q0="home")


def test_mobility_is_six(robot):
    jac = pmwm_pin.model.closure.constraint_jacobian(robot.model, robot.data, robot.closures,
                                                     robot.q0)
    assert jac.shape == (18, 24)
    sv = np.linalg.svd(jac, compute_uv=False)
    assert sv.min() > 1e-3 * sv.max()
    assert np.linalg.matrix_rank(jac) == 18
    assert robot.model.nv - np.linalg.matrix_rank(jac) == 6
    # the actuated joints parametrise the closed chain: the passive block is invertible
    passive = jac[:, robot.passive_v]
    assert np.linalg.matrix_rank(passive) == 18


def test_anchor_constraint_api_agrees_with_the_legacy_one(robot):
    model, data = robot.model, robot.model.createData()
    q = robot.q0
    jac_legacy = pmwm_pin.model.closure.constraint_jacobian(model, data, robot.closures, q)
    cds = [cm.createData() for cm in robot.anchor_constraint_models]
    pin.computeJointJacobians(model, data, q)
    blocks = []
    for cm, cd in zip(robot.anchor_constraint_models, cds, strict=True):
        cm.calc(model, data, cd)
        blocks.append(cm.jacobian(model, data, cd))
        assert np.abs(cd.constraint_position_error).max() < 1e-10
    # new API: c1Xc2 J2 - J1, the negative of the legacy Jacobian
    assert np.allclose(np.vstack(blocks), -jac_legacy, atol=1e-12)


def test_gravity_follows_the_mount_tilt(robot):
    g = robot.model.gravity.linear
    assert np.allclose(g, 9.81 * np.array([math.sin(math.pi / 4), 0, math.cos(math.pi / 4)]))
    tilted = pmwm_pin.load(Design.case("II", mount_tilt=0.0))
    assert np.allclose(tilted.model.gravity.linear, [0, 0, 9.81])


def test_close_loops_with_pinocchio_from_neutral_gives_q0(robot):
    q = pin.neutral(robot.model)
    q[robot.actuated_v] = robot.q0[robot.actuated_v]
    closed = robot.close_loops(q)
    assert robot.closure_residual(closed) < 1e-12
    assert np.allclose(closed, robot.q0, atol=1e-9)


def test_no_collision_at_q0(robot):
    assert not robot.in_collision(robot.q0)
    assert robot.contacts(robot.q0) == []
    assert len(robot.collision_model.collisionPairs) > 40


def test_leg_swung_into_the_central_axis_collides(robot):
    q = robot.q0.copy()
    q[robot.q_index[COLUMN["leg1_sy"]]] = -0.7  # leg 1 swings inward across the central axis
    assert robot.in_collision(q)
    hits = robot.contacts(q)
    pairs = {frozenset((c.link1, c.link2)) for c in hits}
    assert frozenset(("central_tube", "leg1_housing")) in pairs
    assert all(c.distance < 0 for c in hits)
    # the distance computation is coal's; a free pair has positive distance
    free = robot.collision_data.distanceResults
    assert any(r.min_distance > 0 for r in free)


def test_capsules_are_built_for_actuators_and_central_axis(robot):
    import coal

    kinds = {g.name: type(g.geometry) for g in robot.collision_model.geometryObjects}
    for name in ("leg1_housing_0", "leg1_rod_0", "central_tube_0", "central_rod_0"):
        assert kinds[name] is coal.Capsule
    housing = robot.collision_model.geometryObjects[
        robot.collision_model.getGeometryId("leg1_housing_0")].geometry
    d = robot.design
    # the capsule covers the tube from 0.06 m to l_min - 0.08 m along the leg
    assert 2 * housing.halfLength + 2 * housing.radius == pytest.approx(d.l_min - 0.14)


def test_srdf_disables_the_closure_pairs(robot):
    names = [(robot.model.frames[robot.collision_model.geometryObjects[p.first].parentFrame].name,
              robot.model.frames[robot.collision_model.geometryObjects[p.second].parentFrame].name)
             for p in robot.collision_model.collisionPairs]
    active = {frozenset(p) for p in names}
    for i in (1, 2, 3):
        assert frozenset((f"leg{i}_rod", "platform")) not in active
        assert frozenset((f"leg{i}_housing", f"leg{i}_rod")) not in active
        assert frozenset((f"leg{i}_rod", "central_rod")) in active


def test_load_builds_one_robot_and_finds_the_working_placement_lazily(monkeypatch):
    from pmwm_pin.analysis import workspace as ws
    from pmwm_pin.model import core as core

    built = []
    original = core.PmwmModel.__init__

    def counting(self, design, **kwargs):
        built.append(design)
        original(self, design, **kwargs)

    monkeypatch.setattr(core.PmwmModel, "__init__", counting)
    design = Design.case("III", r_B=0.51)  # not cached by any other test
    robot = pmwm_pin.load(design)
    assert len(built) == 1  # load itself runs no analysis
    depth = robot.q0_depth  # the first read runs the desired fit on this very robot
    assert len(built) == 1 and depth == pytest.approx(ws.working_depth(robot), abs=1e-12)
    again = pmwm_pin.load(design)
    assert again.q0_depth == depth and len(built) == 2  # cached per design
