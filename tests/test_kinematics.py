"""Kinematics against independent routes: composed SE3 products, Pinocchio, the closure equation."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pmwm_pin
from pmwm_pin import InvalidInput, NoConvergence, Unreachable
from pmwm_pin.model.backends import wrap
from pmwm_pin.model.joints import ACTUATED_NAMES, COLUMN, JOINT_NAMES

SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def rx(t):
    return pin.SE3(pin.utils.rotate("x", t), np.zeros(3))


def ry(t):
    return pin.SE3(pin.utils.rotate("y", t), np.zeros(3))


def rz(t):
    return pin.SE3(pin.utils.rotate("z", t), np.zeros(3))


def tz(d):
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))


def tool_pose(design, s):
    """TCP pose in {0} composed from the conventions: Rx Ry Tz(θ3) Tz(d4) Rz Tz(d5) Ry Rz Tz(d6)."""
    t1, t2, t3, t4, t5, t6 = s
    return (rx(t1) * ry(t2) * tz(t3) * tz(design.d4) * rz(t4) * tz(design.d5) * ry(t5) * rz(t6)
            * tz(design.d6))


def mid_depth(d):
    mid = d.l_min + d.stroke / 2
    return math.sqrt(mid**2 - (d.r_B - d.r_P) ** 2)


@st.composite
def serial(draw, case):
    d = pmwm_pin.Design.case(case)
    return np.array([  # central axis ±17°, depth ±0.3 m around mid-stroke: ~80-90 % reachable
        draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)),
        mid_depth(d) + draw(st.floats(-0.3, 0.3)),
        draw(st.floats(-3.1, 3.1)), draw(st.floats(0.05, 1.5)), draw(st.floats(-3.1, 3.1)),
    ])


def rotation_distance(a, b):
    return float(np.linalg.norm(pin.log3(a.T @ b)))


@pytest.mark.parametrize("case", ["I", "II", "III"])
@SETTINGS
@given(data=st.data())
def test_ik_fk_round_trip_and_pinocchio_agree(robots, case, data):
    robot = robots[case]
    s = data.draw(serial(case))
    pose = tool_pose(robot.design, s)
    batch = robot.inverse_kinematics_batch(pose.translation[None], pose.rotation[None])
    assume(batch.reachable[0])
    ik = robot.inverse_kinematics(pose)
    # the closed form recovers the serial coordinates it was built from (θ5 > 0 branch)
    assert np.allclose(ik.s, s, atol=1e-12)
    # FK(IK(pose)) = pose
    fk = robot.forward_kinematics(ik.a)
    assert np.abs(fk.pose.translation - pose.translation).max() < 1e-9
    assert rotation_distance(fk.pose.rotation, pose.rotation) < 1e-9
    assert np.allclose(fk.q, ik.q, atol=1e-9)
    # IK's q closes the loops and Pinocchio puts the TCP at the pose
    assert robot.closure_residual(ik.q) < 1e-10
    tool = robot.tool_placement(ik.q)
    assert np.abs(tool.translation - pose.translation).max() < 1e-9
    assert rotation_distance(tool.rotation, pose.rotation) < 1e-9
    # batched and single agree to rounding
    assert np.allclose(batch.a[0], ik.a, rtol=0, atol=1e-13)
    assert np.allclose(robot.q_from_joints(batch.joints[0]), ik.q, rtol=0, atol=1e-13)
    fkb = robot.forward_kinematics_batch(ik.a[None])
    assert fkb.converged[0]
    assert np.allclose(fkb.positions[0], fk.pose.translation, rtol=0, atol=1e-13)
    assert np.allclose(fkb.rotations[0], fk.pose.rotation, rtol=0, atol=1e-13)
    assert np.allclose(fkb.joints[0], robot.joints_from_q(fk.q), rtol=0, atol=1e-13)


@pytest.mark.parametrize("case", ["I", "II", "III"])
@SETTINGS
@given(data=st.data())
def test_passive_angles_satisfy_the_closure_equation(robots, case, data):
    robot = robots[case]
    d = robot.design
    s = data.draw(serial(case))
    pose = tool_pose(d, s)
    ik = robot.inverse_kinematics(pose, check_limits=False)
    ang = robot.passive_angles(ik.q)
    r03 = pin.utils.rotate("x", s[0]) @ pin.utils.rotate("y", s[1])
    o3 = s[2] * r03[:, 2]
    for i, phi in enumerate(np.radians([0, 120, 240]), start=1):
        mount = rz(phi).rotation
        chain = (mount @ rx(ang[f"leg{i}_sx"]).rotation @ ry(ang[f"leg{i}_sy"]).rotation
                 @ rz(ang[f"leg{i}_sz"]).rotation @ rx(ang[f"leg{i}_ux"]).rotation
                 @ ry(ang[f"leg{i}_uy"]).rotation)
        assert np.abs(chain - r03 @ mount).max() < 1e-13
        b = d.r_B * np.array([math.cos(phi), math.sin(phi), 0])
        p = o3 + r03 @ (d.r_P * np.array([math.cos(phi), math.sin(phi), 0]))
        length = ik.a[i - 1]
        assert length == pytest.approx(np.linalg.norm(p - b), abs=1e-14)  # eq. (2)
        leg_axis = (mount @ rx(ang[f"leg{i}_sx"]).rotation @ ry(ang[f"leg{i}_sy"]).rotation)[:, 2]
        assert np.abs(b + length * leg_axis - p).max() < 1e-13


@pytest.mark.parametrize("case", ["I", "II", "III"])
def test_pinocchio_constraint_projection_gives_the_same_q(robots, case):
    robot = robots[case]
    rng = np.random.default_rng(7)
    for _ in range(5):
        s = np.array([*rng.uniform(-0.1, 0.1, 2), mid_depth(robot.design) + rng.uniform(-.1, .1),
                      *rng.uniform(-2, 2, 1), rng.uniform(0.2, 1.2), *rng.uniform(-2, 2, 1)])
        ik = robot.inverse_kinematics(tool_pose(robot.design, s))
        start = ik.q.copy()
        start[robot.passive_v] += rng.normal(0, 0.05, len(robot.passive_v))
        closed = robot.close_loops(start)
        assert robot.closure_residual(closed) < 1e-12
        assert np.abs(closed - ik.q).max() < 1e-9


def test_unreachable_names_each_violated_joint(robots):
    robot = robots["II"]
    d = robot.design
    far = tool_pose(d, [0, 0, 1.9, 0, math.pi / 4, 0])  # legs beyond l_max = 1.7 m
    with pytest.raises(Unreachable) as err:
        robot.inverse_kinematics(far)
    names = [v.name for v in err.value.violations]
    assert {"leg1_slide", "leg2_slide", "leg3_slide"} <= set(names)
    v = err.value.violations[0]
    assert v.upper == pytest.approx(1.7) and v.value > 1.7
    assert "leg1_slide at 1.9" in str(err.value) and "> 1.7000 m" in str(err.value)
    # platform away from leg 1: its spherical joint leaves ±25°, the leg lengths stay in stroke
    tilted = tool_pose(d, [0.0, -0.3, 1.0, 0, math.pi / 4, 0])
    with pytest.raises(Unreachable) as err:
        robot.inverse_kinematics(tilted)
    assert [v.name for v in err.value.violations] == ["leg1_sy"]
    assert str(err.value) == "unreachable: leg1_sy at -28.41° < -25.00°"
    batch = robot.inverse_kinematics_batch(np.array([far.translation, tilted.translation]),
                                           np.array([far.rotation, tilted.rotation]))
    assert not batch.reachable.any()
    first_far = JOINT_NAMES[int(np.argmax(batch.violated[0]))]
    assert batch.reason[0] == first_far == "leg1_slide"
    assert batch.reason[1] == JOINT_NAMES[int(np.argmax(batch.violated[1]))]


def test_batch_reason_and_reachable_match_single(robots):
    robot = robots["III"]
    rng = np.random.default_rng(3)
    n = 3000
    pos = np.column_stack([rng.uniform(-0.6, 0.6, n), rng.uniform(-0.6, 0.6, n),
                           rng.uniform(1.0, 2.6, n)])
    rot = np.broadcast_to(ry(math.pi / 4).rotation, (n, 3, 3))
    batch = robot.inverse_kinematics_batch(pos, rot)
    assert 0.05 < batch.reachable.mean() < 0.95
    for k in range(0, n, 97):
        pose = pin.SE3(rot[k], pos[k])
        try:
            res = robot.inverse_kinematics(pose)
            assert batch.reachable[k] and batch.reason[k] == ""
            assert np.allclose(batch.a[k], res.a, atol=1e-13)
        except Unreachable as err:
            assert not batch.reachable[k]
            assert batch.reason[k] == err.violations[0].name


def test_wrist_branch_rules(robots):
    robot = robots["II"]
    d = robot.design
    s = np.array([0.05, -0.03, 1.25, 0.4, 0.6, -0.5])
    pose = tool_pose(d, s)
    assert np.allclose(robot.inverse_kinematics(pose).s, s, atol=1e-12)  # θ5 ≥ 0 by default
    flipped = s.copy()
    flipped[3:] = [0.4 - math.pi, -0.6, -0.5 + math.pi]
    prev = np.array([1.3, 1.3, 1.3, *flipped[3:]])
    res = robot.inverse_kinematics(pose, previous=prev)
    assert np.allclose(res.s, flipped, atol=1e-12)
    assert robot.tool_placement(res.q).isApprox(pose, 1e-12)
    # at the wrist singularity θ4 keeps its previous value, θ6 takes the rest
    sing = tool_pose(d, [0.05, -0.03, 1.25, 0.3, 0.0, 0.5])
    res = robot.inverse_kinematics(sing, previous=np.array([1.3, 1.3, 1.3, 0.3, 0.0, 0.0]))
    assert res.singular_wrist
    assert res.s[3:] == pytest.approx([0.3, 0.0, 0.5], abs=1e-12)
    res = robot.inverse_kinematics(sing)
    assert res.s[3:] == pytest.approx([0.0, 0.0, 0.8], abs=1e-12)
    assert robot.tool_placement(res.q).isApprox(sing, 1e-12)


def test_forward_kinematics_warm_start_and_no_convergence(robots):
    robot = robots["II"]
    a = np.array([robot.q0[robot.q_index[COLUMN[n]]] for n in ACTUATED_NAMES])
    cold = robot.forward_kinematics(a + [0.1, -0.05, 0.02, 0, 0, 0])
    warm = robot.forward_kinematics(a + [0.1, -0.05, 0.02, 0, 0, 0], guess=cold.s[:3])
    assert warm.iterations == 0 and cold.iterations > 0
    assert warm.pose.isApprox(cold.pose, 1e-12)
    with pytest.raises(NoConvergence) as err:
        robot.forward_kinematics([0.1, 0.1, 3.0, 0, 0, 0], check_limits=False)
    assert err.value.iterations >= 1 and err.value.residual > 1e-12
    batch = robot.forward_kinematics_batch(np.array([a, [0.1, 0.1, 3.0, 0, 0, 0]]))
    assert batch.converged.tolist() == [True, False]
    assert np.isnan(batch.positions[1]).all() and np.isfinite(batch.positions[0]).all()
    with pytest.raises(Unreachable, match="leg1_slide at 1.8000 m > 1.7000 m"):
        robot.forward_kinematics([1.8, 1.8, 1.8, 0, 0.5, 0])


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda r: r.inverse_kinematics(np.eye(4)), "pinocchio.SE3"),
        (lambda r: r.inverse_kinematics(pin.SE3(np.eye(3), np.array([0, 0, np.nan]))),
         "non-finite"),
        (lambda r: r.inverse_kinematics_batch(np.zeros((2, 3)), np.zeros((3, 3, 3))),
         "rotations: expected shape (2, 3, 3)"),
        (lambda r: r.inverse_kinematics_batch(np.zeros((2, 2)), np.zeros((2, 3, 3))),
         "positions: expected shape (N, 3)"),
        (lambda r: r.inverse_kinematics_batch(np.zeros((2, 3)), np.stack([np.eye(3),
                                                                          2 * np.eye(3)])),
         "pose 1 is not a rotation matrix"),
        (lambda r: r.inverse_kinematics_batch(np.full((1, 3), np.inf), np.eye(3)[None]),
         "positions: non-finite value inf at index (0, 0)"),
        (lambda r: r.forward_kinematics([1, 1, 1, 0, 0]), "a: expected shape (6,)"),
        (lambda r: r.forward_kinematics([1, 1, np.nan, 0, 0, 0]), "non-finite"),
        (lambda r: r.forward_kinematics("abcdef"), "a: expected real numbers"),
        (lambda r: r.forward_kinematics_batch(np.zeros((2, 5))), "expected shape (N, 6)"),
        (lambda r: r.inverse_kinematics(r.tool_placement(r.q0), previous=[0, 0]),
         "previous: expected shape (6,)"),
        (lambda r: r.passive_angles(np.zeros(3)), "q: expected shape (24,)"),
    ],
)
def test_malformed_input_gets_a_specific_error(robots, call, needle):
    with pytest.raises(InvalidInput) as err:
        call(robots["II"])
    assert needle in str(err.value)


def test_mirror_reflection_is_not_a_rotation(robots):
    pose = pin.SE3.Identity()
    pose.rotation = np.diag([1.0, 1.0, -1.0])  # orthonormal but left-handed
    with pytest.raises(InvalidInput, match="not a rotation matrix"):
        robots["II"].inverse_kinematics(pose)


# ---------------------------------------------------------------------------- edges
def _wrist_pitch():
    """θ5 near the wrist singularity: exactly 0, uniform in ±1e-3, and log-uniform down to 1e-18."""
    tiny = st.tuples(st.floats(-18, -3), st.sampled_from((-1.0, 1.0))).map(
        lambda e: e[1] * 10.0 ** e[0])
    return st.one_of(st.just(0.0), st.floats(-1e-3, 1e-3), tiny)


@settings(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_edge_ik_reproduces_every_pose_near_the_wrist_singularity(robots, data):
    """Every pose returned reproduces the request to 1e-9; below SINGULAR_SIN it is flagged
    singular and θ4 keeps the previous value (wrapped), single and batched alike."""
    from pmwm_pin.model.equations import SINGULAR_SIN

    robot = robots["II"]
    s = data.draw(serial("II"))
    s[4] = data.draw(_wrist_pitch())
    pose = tool_pose(robot.design, s)
    prev = data.draw(st.none() | st.lists(st.floats(-10, 10), min_size=6, max_size=6))
    ik = robot.inverse_kinematics(pose, previous=prev, check_limits=False)
    got = robot.tool_placement(ik.q)
    assert np.abs(got.translation - pose.translation).max() < 1e-9
    assert rotation_distance(got.rotation, pose.rotation) < 1e-9
    fk = robot.forward_kinematics(ik.a, check_limits=False)
    assert rotation_distance(fk.pose.rotation, pose.rotation) < 1e-9
    theta5 = ik.a[ACTUATED_NAMES.index("wrist_pitch")]
    assert ik.singular_wrist == (abs(math.sin(theta5)) < SINGULAR_SIN) or \
        abs(abs(math.sin(theta5)) - SINGULAR_SIN) < 1e-15
    if ik.singular_wrist:
        kept = 0.0 if prev is None else prev[3]
        assert abs(wrap(ik.a[ACTUATED_NAMES.index("wrist_roll")] - kept)) <= 1e-12
    batch = robot.inverse_kinematics_batch(pose.translation[None], pose.rotation[None],
                                           previous=None if prev is None else [prev])
    assert np.allclose(batch.a[0], ik.a, atol=1e-12, rtol=0)
    assert batch.singular_wrist[0] == ik.singular_wrist


def test_rolls_at_the_seam_are_pi_for_one_pose_and_in_a_batch(robots):
    """A roll at ±π comes back as π, one pose or batched (the last bit of a sine differs).

    θ6 = 0 with θ5 < 0 is θ6 = π on the branch θ5 > 0; rounding put it at -π in a batch and
    at π alone for about half such poses.
    """
    robot = robots["II"]
    rng = np.random.default_rng(4)
    n = 400
    s = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 1.2757), rng.uniform(-3.1, 3.1, n),
                         -rng.choice([1e-5, 1e-3, 0.3], n), np.zeros(n)])
    poses = [tool_pose(robot.design, row) for row in s]
    single = np.array([robot.inverse_kinematics(p, check_limits=False).a for p in poses])
    batch = robot.inverse_kinematics_batch(np.array([p.translation for p in poses]),
                                           np.array([p.rotation for p in poses])).a
    roll = ACTUATED_NAMES.index("tool_roll")
    assert (single[:, roll] == math.pi).sum() > n / 2
    assert np.abs(batch - single).max() <= 1e-12
    rolls = batch[:, [ACTUATED_NAMES.index("wrist_roll"), roll]]
    assert (rolls > -math.pi).all() and (rolls <= math.pi).all()


def test_previous_is_validated_and_wrapped_once_for_single_and_batch(robots):
    robot = robots["II"]
    fk = robot.forward_kinematics([1.3, 1.25, 1.35, 0.4, 0.0, -0.5])
    pose = fk.pose
    for bad in ([0, 0, 0, np.nan, 0, 0], [0, 0, 0, 0, np.inf, 0], [0, 0, 0, 1 + 2j, 0, 0]):
        with pytest.raises(InvalidInput, match="previous"):
            robot.inverse_kinematics(pose, previous=bad)
        with pytest.raises(InvalidInput, match="previous"):
            robot.inverse_kinematics_batch(pose.translation[None], pose.rotation[None],
                                           previous=[bad])
    base = [1.3, 1.25, 1.35, 0.4, 0.0, -0.5]
    wound = [1.3, 1.25, 1.35, 0.4 + 4 * math.pi, 0.0, -0.5]
    one = robot.inverse_kinematics(pose, previous=wound)
    many = robot.inverse_kinematics_batch(pose.translation[None], pose.rotation[None],
                                          previous=[wound])
    assert one.singular_wrist
    assert one.a[ACTUATED_NAMES.index("wrist_roll")] == pytest.approx(0.4, abs=1e-12)
    assert np.allclose(many.a[0], one.a, atol=1e-12)
    assert np.allclose(robot.inverse_kinematics(pose, previous=base).a, one.a, atol=1e-12)


@pytest.mark.parametrize("call", [
    lambda r: r.inverse_kinematics_batch(np.zeros((1, 3)) + 1j, np.eye(3)[None]),
    lambda r: r.inverse_kinematics_batch(np.zeros((1, 3)), np.eye(3)[None] + 0j),
    lambda r: r.forward_kinematics_batch(np.full((1, 6), 1.3 + 0j)),
    lambda r: r.forward_kinematics(np.full(6, 1.3 + 0j)),
    lambda r: r.jacobian(r.q0 + 0j),
    lambda r: r.actuator_efforts(r.q0, np.ones(6) + 0j),
    lambda r: r.passive_angles(r.q0.astype(complex)),
])
def test_complex_input_is_refused_not_cast(robots, call):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning: refused before any cast
        with pytest.raises(InvalidInput, match="complex"):
            call(robots["II"])


def test_jacobian_takes_one_configuration(robots):
    r = robots["II"]
    with pytest.raises(InvalidInput, match=r"expected shape \(24,\)"):
        r.jacobian(np.stack([r.q0, r.q0]))


def test_overflowing_efforts_are_an_error_not_inf(robots):
    from pmwm_pin.exceptions import NonFiniteResult

    r = robots["II"]
    with pytest.raises(NonFiniteResult, match="actuator efforts"):
        r.actuator_efforts(r.q0, 1e308 * np.ones(6))
    assert np.isfinite(r.actuator_efforts(r.q0, 1e6 * np.ones(6))).all()


def test_three_legs_in_one_call_give_the_same_values_bit_for_bit(robots):
    """Up to equations.STACKED poses, each leg formula computes the three legs in one numpy
    call ((3, n) arrays); beyond, leg by leg; and one pose at a time in floats. The same
    joint values and leg rates, bit for bit, whichever way (FloatMath as the reference)."""
    from pmwm_pin.model.backends import ArrayMath, FloatMath
    from pmwm_pin.model.equations import STACKED, axis_frame, leg_gradients, platform_joints

    g = robots["II"].geometry
    rng = np.random.default_rng(8)
    n = STACKED + 200
    pts = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n),
                           rng.uniform(1.2, 1.7, n)]).T.copy()
    r = tuple(np.eye(3).ravel())
    whole = np.array(platform_joints(ArrayMath, g, pts, r))  # leg by leg
    parts = np.hstack([np.array(platform_joints(ArrayMath, g, pts[:, s:s + 100], r))
                       for s in range(0, n, 100)])  # three legs at once
    floats = np.array([platform_joints(FloatMath, g, pts[:, i], r)
                       for i in range(0, n, 97)]).T
    assert np.array_equal(whole, parts)
    np.testing.assert_allclose(floats, whole[:, ::97], rtol=0, atol=1e-12)

    def rates(p):
        return np.array(platform_joints(ArrayMath, g, p, r, rates=True)[1])

    assert np.array_equal(rates(pts), np.hstack([rates(pts[:, s:s + 100])
                                                 for s in range(0, n, 100)]))
    # the same K as the formulas of the central axis' Newton solver (_leg_gradients)
    _, _, axes = axis_frame(ArrayMath, *pts)
    newton = [v * (1.0 / np.sqrt(sq)) for *abc, sq in leg_gradients(
        ArrayMath, g, *axes, np.sqrt((pts * pts).sum(axis=0))) for v in abc]
    assert np.array_equal(rates(pts), np.array(newton))


def test_a_batch_of_poses_keeps_at_most_200_bytes_a_pose(robots):
    """The joints (192 bytes) and three one-byte flags: a, s, violated and reason derived on
    access, the same as before (each checked against the joints and the ranges)."""
    robot = robots["II"]
    rng = np.random.default_rng(4)
    n = 2000
    pos = np.column_stack([rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(1.2, 2.2, n)])
    rot = np.broadcast_to(pin.utils.rotate("y", math.pi / 4), (n, 3, 3)).copy()
    res = robot.inverse_kinematics_batch(pos, rot)
    kept = sum(v.nbytes for v in (res.joints, res.reachable, res.first, res.singular_wrist))
    assert kept / n <= 200
    assert np.array_equal(res.a, res.joints[:, [COLUMN[n] for n in ACTUATED_NAMES]])
    out = (res.joints < robot.lower) | (res.joints > robot.upper) | np.isnan(res.joints)
    assert np.array_equal(res.violated, out)
    assert np.array_equal(res.reachable, ~out.any(axis=1)) and 0 < res.reachable.mean() < 1
    names = np.array(JOINT_NAMES)[np.argmax(out, axis=1)]
    assert np.array_equal(res.reason, np.where(res.reachable, "", names))
