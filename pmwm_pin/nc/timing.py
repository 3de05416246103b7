"""The timed path of a tool path: TOPP-RA under every actuator limit, dwells, slow runs.

The achievable time comes from TOPP-RA (``toppra``) along the path's arc length, under each
actuated joint's velocity limit (the description's ``<limit velocity>``), acceleration limit
(``leg_accel_limit``, ``wrist_accel_limit``) and force limit (``<limit effort>``, with the
closed chain's inverse dynamics and the process wrench), the TCP speed kept at most F on
feed moves and ``rapid_speed`` on rapids; on :data:`FORCE_GRID` gridpoints at most. Dwells
hold the tool at their points. Runs of lines the actuators hold below their programmed
speed are reported with their share of it and their cause (:func:`slow_line`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..kinematics import ACTUATED_COLUMNS, ACTUATED_NAMES

if TYPE_CHECKING:
    from .analysis import NcResult


FORCE_GRID = 1500  #: gridpoints of the time parameterisation when it bounds the efforts
#: the fewest gridpoints: one interval between two rests would have no speed at all
MIN_GRID = 16


def _efforts_along(robot, s: np.ndarray, rapid: np.ndarray, wrench_tool: np.ndarray):
    """``inv_dyn(q, q̇, q̈)`` of the path coordinates (a, s) for TOPP-RA.

    The actuated efforts of the closed chain (gravity, inertia, the process wrench on feed
    moves), and 0 for s. ``s``: the knots' arc lengths; ``rapid``: whether each knot ends a
    rapid move.
    """
    from ..dynamics import complete_motion, inverse_dynamics

    def inv_dyn(q, qd, qdd):
        fk = robot.forward_kinematics(q[:6], check_limits=False)
        k = min(max(int(np.searchsorted(s, q[6], "left")), 1), len(s) - 1)
        w = np.zeros(6)
        if not rapid[k]:
            rot = fk.pose.rotation
            w = np.concatenate([rot @ wrench_tool[:3], rot @ wrench_tool[3:]])
        motion = complete_motion(robot, fk.q, qd[:6], qdd[:6])
        return np.append(inverse_dynamics(robot, motion, wrench=w).efforts, 0.0)

    return inv_dyn


def time_path(robot, res: NcResult, rapid_speed: float, wrench_tool: np.ndarray) -> bool:
    """TOPP-RA along the arc length under the actuators' limits, the TCP speed at most F.

    Velocity, acceleration and force limits (the description's ``effort``). False when no
    timing exists (an effort beyond its limit even at rest).
    """
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    path = res.path
    s = np.cumsum(path.lengths)
    keep = np.concatenate([[True], np.diff(s) > 1e-9])  # strictly increasing knots
    s, a = s[keep], res.joints[keep][:, ACTUATED_COLUMNS]
    if len(s) < 2:
        res.cycle_time, res.times = 0.0, np.zeros(len(res.positions))
        _add_dwells(res)
        return True
    cap = np.where(path.rapid, rapid_speed, path.speed)[keep]
    way = np.column_stack([a, s])  # s itself is a coordinate: its speed is the TCP speed
    spline = ta.SplineInterpolator(s, way)
    vel = np.abs(robot.model.velocityLimit[robot.v_index[ACTUATED_COLUMNS]])
    d = robot.design
    acc = np.array([d.leg_accel_limit] * 3 + [d.wrist_accel_limit] * 3)

    def vlim(x):  # the cap of the moves at arc length x (the smaller one at a junction)
        lo = min(max(int(np.searchsorted(s, x, "left")), 1), len(s) - 1)
        hi = min(max(int(np.searchsorted(s, x, "right")), 1), len(s) - 1)
        c = float(min(cap[lo], cap[hi]))
        return np.column_stack([-np.append(vel, c), np.append(vel, c)])

    effort = np.abs(robot.model.effortLimit[robot.v_index[ACTUATED_COLUMNS]])
    inv_dyn = _efforts_along(robot, s, path.rapid[keep], wrench_tool)
    taulim = np.column_stack([-np.append(effort, 1e12), np.append(effort, 1e12)])
    cons = [constraint.JointVelocityConstraintVarying(vlim),
            constraint.JointAccelerationConstraint(np.column_stack(
                [-np.append(acc, 1e6), np.append(acc, 1e6)])),
            constraint.SecondOrderConstraint.joint_torque_constraint(inv_dyn, taulim,
                                                                     np.zeros(7))]
    grid = s if MIN_GRID <= len(s) <= FORCE_GRID else np.linspace(
        s[0], s[-1], min(max(len(s), MIN_GRID), FORCE_GRID))
    solver = algo.TOPPRA(cons, spline, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    with np.errstate(all="ignore"):
        traj = solver.compute_trajectory()
    if traj is None or not math.isfinite(traj.duration):
        return False
    tt = np.linspace(0, traj.duration, max(2, len(grid)))
    s_t = traj(tt)[:, -1]
    res.cycle_time = float(traj.duration)
    res.times = np.interp(np.cumsum(path.lengths), s_t, tt)
    rates = traj(tt, 1)
    speed = rates[:, -1]
    on = np.clip(np.searchsorted(s, s_t, "left"), 1, len(s) - 1)
    limited = speed < 0.99 * cap[on]
    res.feed_limited = float(np.mean(~limited))
    at_points = np.interp(np.cumsum(path.lengths), s_t, limited.astype(float)) > 0.5
    moving = path.lengths > 0
    res.actuator_limited_lines = sorted({int(x) for x in path.line[at_points & moving]})

    def effort_ratios(samples: np.ndarray) -> np.ndarray:  # (k, 6) |effort| / limit
        q, qd, qdd = traj(tt[samples]), rates[samples], traj(tt[samples], 2)
        return np.array([np.abs(inv_dyn(q[i], qd[i], qdd[i])[:6]) / effort
                         for i in range(len(samples))]).reshape(-1, 6)

    # each actuator's velocity and acceleration over its limit, at each sample
    ratios = np.concatenate([np.abs(rates[:, :6]) / vel, np.abs(traj(tt, 2)[:, :6]) / acc],
                            axis=1)
    res.slow_runs = _slow_runs(res, rapid_speed, path.line[keep][on], limited, ratios,
                               effort_ratios)
    _add_dwells(res)
    return True


#: the columns of the ratios :func:`_slow_runs` reads: velocities, then accelerations
RATIO_NAMES = tuple(f"{n} {kind}" for kind in ("velocity", "acceleration")
                    for n in ACTUATED_NAMES)


def _runs(lines: list[int]) -> list[list[int]]:
    """Consecutive program lines grouped: [2, 3, 7] -> [[2, 3], [7]]."""
    out: list[list[int]] = []
    for line in lines:
        if out and line == out[-1][-1] + 1:
            out[-1].append(line)
        else:
            out.append([line])
    return out


def _slow_runs(res: NcResult, rapid_speed: float, sample_lines: np.ndarray,
               limited: np.ndarray, ratios: np.ndarray, effort_ratios) -> list[dict]:
    """The runs of lines the actuators hold below their programmed speed.

    Each with its share of that speed (programmed time over achieved time of its points)
    and its cause: the actuator velocity, acceleration or effort nearest its limit where the
    speed is held down (efforts at up to 20 of those samples). A run where none comes within
    10 % of its limit is only starting or stopping at rest, as every path does: not listed.
    ``ratios``: (samples, 12), the columns of :data:`RATIO_NAMES`; ``effort_ratios``: the
    (k, 6) efforts over their limits at k given samples. Before the dwells are added.
    """
    path = res.path
    programmed = path.programmed_steps(rapid_speed)
    dt = np.diff(res.times, prepend=0.0)
    out = []
    for run in _runs(res.actuator_limited_lines):
        pts = np.isin(path.line, run) & (path.lengths > 0)
        achieved, planned = float(dt[pts].sum()), float(programmed[pts].sum())
        at = np.flatnonzero(limited & np.isin(sample_lines, run))
        if not len(at) or achieved <= 0:
            continue
        worst = ratios[at].max(axis=0)
        cause = RATIO_NAMES[int(np.argmax(worst))] if worst.max() >= 0.9 else None
        if cause is None:
            pick = at[np.linspace(0, len(at) - 1, min(20, len(at))).astype(int)]
            push = effort_ratios(pick).max(axis=0)
            cause = f"{ACTUATED_NAMES[int(np.argmax(push))]} effort" if push.max() >= 0.9 \
                else None
        if cause is None:
            continue
        words = sorted({str(x) for x in path.n[np.isin(path.line, run)] if str(x)})
        out.append({"lines": [run[0], run[-1]], "n": [words[0], words[-1]] if words else None,
                    "percent": 100.0 * planned / achieved, "cause": cause})
    return out


def slow_line(res: NcResult, most: int = 3) -> str | None:
    """One line saying where and why the program runs slower than programmed, or None."""
    if not res.slow_runs:
        return None
    parts = []
    for run in res.slow_runs[:most]:
        a, b = run["lines"]
        where = f"line {a}" if a == b else f"lines {a}-{b}"
        if run["n"]:
            n0, n1 = run["n"]
            where += f" (N{n0})" if n0 == n1 else f" (N{n0}-N{n1})"
        parts.append(f"{where}: {run['percent']:.0f} % of the programmed speed, {run['cause']}")
    more = len(res.slow_runs) - most
    return ("slower than programmed: " + "; ".join(parts)
            + (f"; and {more} more runs (summary.json)" if more > 0 else ""))


def _add_dwells(res: NcResult) -> None:
    """The dwells into the timed path: each holds the tool at its point, the rest later."""
    dwell = res.path.dwell
    res.times = res.times + np.concatenate([[0.0], np.cumsum(dwell)[:-1]])
    res.cycle_time += float(dwell.sum())
