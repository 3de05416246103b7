"""The time law of a tool path (:mod:`pmwm_pin.tasks.nc.timing`): every limit at every instant.

Checked three ways: the law evaluated every millisecond (rates and accelerations from the
law itself, and second differences of its positions), trajectory.csv resampled every 10 ms
(the file a user reads), and the closed chain's exact inverse dynamics (Coriolis terms
and the process wrench included) at samples of the law. A straight move against the
trapezoid derived by hand; random programs of lines, arcs, rapids, dwells and feeds with
hypothesis.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis.dynamics import complete_motion, inverse_dynamics
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.task import Task
from pmwm_pin.tasks import nc
from pmwm_pin.tasks.nc.analysis import process_wrenches
from pmwm_pin.tasks.nc.interpreter import Call


def limits(robot):
    """Velocity, acceleration and effort limits of the actuators (6,) each."""
    d = robot.design
    index = robot.v_index[ACTUATED_COLUMNS]
    return (np.abs(robot.model.velocityLimit[index]),
            np.array([d.leg_accel_limit] * 3 + [d.wrist_accel_limit] * 3),
            np.abs(robot.model.effortLimit[index]))


def assert_law_keeps_limits(robot, res, dt=1e-3):
    """Every millisecond: the law's rates, accelerations and TCP speed within their limits,
    and the second differences of its positions too (a check on the law's own derivatives)."""
    vel, acc, _ = limits(robot)
    law = res.law
    t = np.arange(0.0, law.duration, dt)
    s, sd, _, a, rates, accel, _ = law.state(t)
    assert (np.abs(rates) <= vel * (1 + 1e-9)).all()
    assert (np.abs(accel) <= acc * (1 + 1e-9)).all()
    interval = np.clip(np.searchsorted(law.s, s, "right") - 1, 0, len(law.cap) - 1)
    assert (sd <= law.cap[interval] * (1 + 1e-9)).all()
    second = np.diff(a, 2, axis=0) / dt**2
    assert (np.abs(second) <= acc * 1.01).all()
    assert res.cycle_time >= res.programmed_time * (1 - 1e-12)


def calls_path(moves, source="random"):
    """A tool path of canonical calls written here (no interpreter)."""
    return nc.from_calls(moves, tolerance=1e-5, source=source)


def test_a_short_move_takes_its_programmed_time_plus_its_ramps(robots):
    """5 mm at F600 from rest to rest: the trapezoid's L/F + F/a, a the TCP acceleration the
    legs allow (a_j' from the single-pose inverse kinematics at both ends), within 1 %."""
    import pinocchio as pin

    robot = robots["II"]
    path = calls_path([Call("SET_FEED_RATE", ("600",), 1, None),
                       Call("STRAIGHT_FEED", ("5", "0", "0"), 2, None)])
    res = nc.analyse(robot, path, task=Task(collision=False))
    feed = 0.01
    _, acc, _ = limits(robot)
    slope = []
    for k in (0, -1):
        pose = pin.SE3(res.rotations[k], res.positions[k])
        step = pin.SE3(res.rotations[k], res.positions[k] + 1e-6 * (res.positions[-1]
                                                                   - res.positions[0]) / 5e-3)
        a0 = robot.inverse_kinematics(pose).a
        slope.append(np.abs(robot.inverse_kinematics(step).a - a0) / 1e-6)
    slope = np.max(slope, axis=0)
    tcp_acc = float(np.min(acc[slope > 0] / slope[slope > 0]))
    expected = 5e-3 / feed + feed / tcp_acc
    assert res.cycle_time == pytest.approx(expected, rel=0.01)
    assert res.cycle_time >= res.programmed_time
    assert not res.slow_runs  # the ramps alone: 0.5 s + 2 ms
    assert_law_keeps_limits(robot, res)


def test_a_sharp_corner_is_an_exact_stop_and_a_tangent_arc_is_not(robots):
    robot = robots["II"]
    f = Call("SET_FEED_RATE", ("3000",), 1, None)
    corner = calls_path([f, Call("STRAIGHT_FEED", ("10", "0", "0"), 2, None),
                         Call("STRAIGHT_FEED", ("10", "10", "0"), 3, None)])
    res = nc.analyse(robot, corner, task=Task(collision=False))
    at = res.times[np.flatnonzero(corner.line == 2)[-1]]
    assert res.law.state(np.array([at]))[1][0] == pytest.approx(0.0, abs=1e-9)
    # a line into the arc it is tangent to (centre (10, 5): the arc starts along +x)
    tangent = calls_path([f, Call("STRAIGHT_FEED", ("10", "0", "0"), 2, None),
                          Call("ARC_FEED", ("15", "5", "10", "5", "1", "0"), 3, None)])
    res = nc.analyse(robot, tangent, task=Task(collision=False))
    at = res.times[np.flatnonzero(tangent.line == 2)[-1]]
    assert res.law.state(np.array([at]))[1][0] == pytest.approx(0.05, rel=0.01)
    assert_law_keeps_limits(robot, res)


def test_trajectory_csv_keeps_every_limit_at_10_ms(tmp_path, robots):
    """The file itself, resampled every 10 ms: accelerations within 1.05x their limits, the
    TCP within 1.02x the fastest speed allowed over each 10 ms, dwells held in place."""
    robot = robots["II"]
    vel, acc, _ = limits(robot)
    moves = [Call("STRAIGHT_TRAVERSE", ("0", "0", "5"), 1, None),
             Call("SET_FEED_RATE", ("1200",), 2, None),
             Call("STRAIGHT_FEED", ("0", "0", "-2"), 3, None),
             Call("DWELL", ("0.5",), 4, None),
             Call("ARC_FEED", ("20", "0", "10", "0", "-1", "-2"), 5, None),
             Call("SET_FEED_RATE", ("30000",), 6, None),
             Call("STRAIGHT_FEED", ("-40", "10", "-2"), 7, None),
             Call("STRAIGHT_TRAVERSE", ("-40", "10", "20"), 8, None)]
    res = nc.analyse(robot, calls_path(moves), task=Task(collision=False))
    nc.write_results(res, tmp_path / "out")
    rows = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    t = np.arange(0.0, rows[-1, 0], 0.01)
    assert len(t) > 100
    q = np.column_stack([np.interp(t, rows[:, 0], rows[:, j]) for j in range(1, 10)])
    assert (np.abs(np.diff(q[:, :6], 2, axis=0)) / 1e-4 <= 1.05 * acc).all()
    assert (np.abs(np.diff(q[:, :6], axis=0)) / 0.01 <= 1.02 * vel).all()
    law = res.law
    s0, s1 = law.state(t[:-1])[0], law.state(t[1:])[0]
    i0 = np.clip(np.searchsorted(law.s, s0, "right") - 1, 0, len(law.cap) - 1)
    i1 = np.maximum(np.clip(np.searchsorted(law.s, s1, "left") - 1, 0, len(law.cap) - 1), i0)
    fastest = np.array([law.cap[a:b + 1].max() for a, b in zip(i0, i1, strict=True)])
    tcp = np.linalg.norm(np.diff(q[:, 6:], axis=0), axis=1) / 0.01
    assert (tcp <= 1.02 * fastest).all()
    # the dwell: one row arriving at the end of line 3, one leaving it 0.5 s later
    k = int(np.argmax(np.diff(rows[:, 0])))
    assert rows[k + 1, 0] - rows[k, 0] == pytest.approx(0.5) and rows[k, 10] == 3
    assert np.abs(rows[k + 1, 1:10] - rows[k, 1:10]).max() == 0.0
    assert res.cycle_time == pytest.approx(rows[-1, 0])
    assert_law_keeps_limits(robot, res)


def test_the_efforts_stay_within_their_limits_by_the_exact_dynamics(robots):
    """A heavy push and fast feeds: the closed chain's inverse dynamics (Coriolis and the
    process wrench included) at 300 instants of the law, within the effort limits."""
    robot = robots["II"]
    _, _, effort = limits(robot)
    moves = [Call("SET_FEED_RATE", ("20000",), 1, None),
             Call("STRAIGHT_FEED", ("30", "0", "0"), 2, None),
             Call("ARC_FEED", ("-30", "0", "0", "0", "1", "0"), 3, None)]
    wrench = (0.0, 0.0, 14_500.0, 0.0, 0.0, 0.0)
    res = nc.analyse(robot, calls_path(moves), wrench=wrench, task=Task(collision=False))
    assert res.reachable
    law = res.law
    t = np.linspace(0.0, law.duration, 300)
    s, _, _, a, rates, accel, xyz = law.state(t)
    point = np.clip(np.searchsorted(np.cumsum(res.path.lengths), s), 0, len(res.q) - 1)
    w = process_wrenches(res, np.asarray(wrench))
    worst = 0.0
    for k in range(len(t)):
        q = robot.inverse_kinematics(
            __import__("pinocchio").SE3(res.rotations[point[k]], xyz[k])).q
        tau = inverse_dynamics(robot, complete_motion(robot, q, rates[k], accel[k]),
                               wrench=w[point[k]]).efforts
        worst = max(worst, float((np.abs(tau) / effort).max()))
    assert 0.5 < worst <= 1.0


def test_a_slow_run_names_the_effort_that_holds_it(robots):
    """A push near the legs' effort limit: their headroom, not F, sets the pace."""
    robot = robots["II"]
    moves = [Call("SET_FEED_RATE", ("60000",), 1, None),
             Call("STRAIGHT_FEED", ("40", "0", "0"), 2, None)]
    res = nc.analyse(robot, calls_path(moves), wrench=(0, 0, 15_000.0, 0, 0, 0),
                     task=Task(collision=False))
    assert res.reachable and res.slow_runs
    assert res.slow_runs[0]["cause"].endswith("effort")
    assert_law_keeps_limits(robot, res)


@st.composite
def programs(draw):
    """Random canonical programs near program zero: lines, arcs, rapids, dwells, feeds."""
    calls = [Call("SET_FEED_RATE", (f"{draw(st.floats(60, 30000)):.3f}",), 1, None)]
    pos = np.zeros(3)
    coord = st.floats(-25, 25, allow_nan=False)
    for line in range(2, draw(st.integers(2, 7)) + 2):
        kind = draw(st.sampled_from(["line", "rapid", "arc", "dwell", "feed"]))
        if kind in ("line", "rapid"):
            end = np.array([draw(coord), draw(coord), draw(st.floats(-10, 10))])
            name = "STRAIGHT_FEED" if kind == "line" else "STRAIGHT_TRAVERSE"
            calls.append(Call(name, tuple(f"{v:.4f}" for v in end), line, None))
            pos = end
        elif kind == "arc":
            r = draw(st.floats(0.5, 15))
            angle0 = math.atan2(-pos[1], -pos[0]) if pos[:2].any() else 0.0
            centre = pos[:2] + r * np.array([math.cos(angle0), math.sin(angle0)])
            turn = draw(st.floats(0.1, 6.0))
            rot = draw(st.sampled_from([-1, 1]))
            back = angle0 + math.pi
            end = centre + r * np.array([math.cos(back + rot * turn),
                                         math.sin(back + rot * turn)])
            z = draw(st.floats(-10, 10))
            calls.append(Call("ARC_FEED", (f"{end[0]:.6f}", f"{end[1]:.6f}", f"{centre[0]:.6f}",
                                           f"{centre[1]:.6f}", str(rot), f"{z:.4f}"), line,
                              None))
            pos = np.array([end[0], end[1], z])
        elif kind == "dwell":
            calls.append(Call("DWELL", (f"{draw(st.floats(0.01, 2)):.3f}",), line, None))
        else:
            calls.append(Call("SET_FEED_RATE", (f"{draw(st.floats(60, 30000)):.3f}",), line,
                              None))
    if not any(c.name in ("STRAIGHT_FEED", "STRAIGHT_TRAVERSE", "ARC_FEED") for c in calls):
        calls.append(Call("STRAIGHT_FEED", ("1", "0", "0"), len(calls) + 1, None))
    return calls


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(programs())
def test_random_programs_keep_every_limit_and_never_beat_the_programmed_time(robots, calls):
    res = nc.analyse(robots["II"], calls_path(calls), task=Task(collision=False))
    assert res.reachable, res.failures  # 25 mm about program zero: inside the workspace
    assert res.cycle_time >= res.programmed_time * (1 - 1e-12)
    if res.law is not None:  # None: no motion at all (only dwells, or zero-length moves)
        assert_law_keeps_limits(robots["II"], res)
        assert np.all(np.diff(res.times) >= 0)
