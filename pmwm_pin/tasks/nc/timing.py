"""The time law of a tool path (:mod:`.law`), built so that every limit holds at every instant.

The path. Between the points of a path, each actuated coordinate a_j(s) (s the TCP's arc
length) follows the cubic Hermite curve through the points' exact inverse kinematics, with
the slopes of the three-point differences: C¹, its second derivative linear on each
interval. A junction of two moves that turns the TCP, or the actuators' scaled rates, by more
than :data:`CORNER_ANGLE` is an exact stop (LinuxCNC's G61; its G64 blending would round the
corner off the programmed path); a dwell, the start and the end are stops too. Smaller turns
(a CAM path of short lines) are passed, the Hermite curve rounding them by about h·θ/8
(h the points' spacing, 2 mm on lines: ≤ 5 µm).

The law. On each interval the path acceleration s̈ = u is constant. With x = ṡ²:
``ȧ_j = a_j' ṡ`` and ``ä_j = a_j' u + a_j'' x``; the efforts are
``τ = c + (M_a a') u + (M_a a'') x`` (c: the process wrench's statics and gravity, M_a the
actuated inertia of :func:`~pmwm_pin.analysis.dynamics.actuated_inertia`). On each interval, bounds
B_j ≥ |a_j'| and Q_j ≥ |a_j''| that hold at every s of it (Q_j exactly: a_j'' is linear)
give a ceiling X on x and a bound U on |u| under which every limit holds at every instant:
``x ≤ F²`` (``--rapid`` on rapids), ``B_j² x ≤ V_j²``, ``Q_j X + B_j U ≤ A_j`` and the same
for the efforts with the headroom ``E_j - |c_j|``; X takes at most :data:`CURVE_SHARE` of
each acceleration and effort headroom, U the rest. The fastest x under the ceilings and
``|Δx| ≤ 2 U Δs`` is the minimum of a forward and a backward pass, each a running minimum
(``x = D + minimum.accumulate(C - D)``, D the cumulated ``2 U Δs``): closed form, O(n).
Where a ramp meets its ceiling inside an interval a knot is put there (:func:`_refine`,
REFINE_PASSES times), so a short move loses only its ramps. Where the law runs slower than
programmed, :mod:`.slow` says where and why.
The efforts neglect the velocity-product (Coriolis) terms and take M_a and gravity at
:data:`INERTIA_SAMPLES` points at most, held between them: :data:`EFFORT_SHARE` of the
headroom is used for that reason.

The law is the fastest under these bounds, not the time-optimal one: the split of each
headroom between X and U costs time where the path curves in joint space at speed. It is
never faster than programmed: x ≤ F² everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES
from pmwm_pin.model.statics import actuator_efforts_at
from pmwm_pin.tasks.nc.law import TimeLaw, hermite
from pmwm_pin.tasks.nc.slow import slow_runs
from pmwm_pin.tasks.nc.toolpath import feed_wrenches

if TYPE_CHECKING:
    from pmwm_pin.tasks.nc.analysis import NcResult

#: a junction turning the TCP or the actuators' scaled rates by more than this is a stop [rad]
CORNER_ANGLE = 0.02
#: the share of each acceleration and effort headroom the ceiling on ṡ² may take
CURVE_SHARE = 0.8
#: the share of each limit the law uses: the rest absorbs rounding [1]
LIMIT_SHARE = 0.999
#: the share of the effort headroom used: M_a and gravity held between samples, no Coriolis
EFFORT_SHARE = 0.9
#: the most points M_a and gravity are computed at (one every 500 points, 8 at least)
INERTIA_SAMPLES = 64


def _slopes(s: np.ndarray, a: np.ndarray, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hermite slopes at each interval's two ends, (n-1, k) each, by three-point differences.

    Interior knots take the centred weighted difference (the same on both sides); a stop
    (``rest``, the first and last knot) takes one-sided differences within its own section.
    """
    h = np.diff(s)
    d = np.diff(a, axis=0) / h[:, None]
    n = len(s)
    left = d.copy()  # slope at each interval's left end
    right = d.copy()  # at its right end
    if n >= 3:
        h0, h1, d0, d1 = h[:-1, None], h[1:, None], d[:-1], d[1:]
        centred = (h0 * d1 + h1 * d0) / (h0 + h1)
        inner = ~rest[1:-1]
        right[:-1][inner] = centred[inner]
        left[1:][inner] = centred[inner]
        # one-sided second-order slopes at the stops, where the section goes on
        start = rest[:-2] & inner  # knot k is a stop, k+1 interior
        ends = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        left[:-1][start] = ends[start]
        stop = rest[2:] & inner  # knot k+2 a stop, k+1 interior
        back = ((2 * h1 + h0) * d1 - h1 * d0) / (h0 + h1)
        right[1:][stop] = back[stop]
    return left, right


def _one_sided(v: np.ndarray, at: np.ndarray, step: int, far: np.ndarray) -> np.ndarray:
    """Tangents (M, k) of the curve through the rows of ``v`` at ``at``, towards ``at + step``.

    ``step`` ±1. Three-point (second order, so a sampled arc's true tangent) where ``far``
    (the second row out is on the same move), else the chord.
    """
    p0, p1 = v[at], v[at + step]
    out = p1 - p0
    if far.any():
        p2 = v[at[far] + 2 * step]
        out[far] = 4 * p1[far] - 3 * p0[far] - p2
    return out * step


def _stops(path, keep: np.ndarray, a: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """(K,) which knots are stops: start, end, dwells and the sharp junctions of moves.

    A junction is sharp when the TCP's tangent, or the actuators' rates scaled by their
    limits, turn by more than CORNER_ANGLE across it (each side's tangent of second order).
    """
    pts = path.points[keep]
    move = path.move[keep]
    n = len(pts)
    rest = np.zeros(n, bool)
    rest[[0, -1]] = True
    rest |= path.dwell[keep] > 0
    if n < 3:
        return rest
    junction = np.flatnonzero(move[1:-1] != move[2:]) + 1  # the last knot of a move
    pad = np.append(move, -1)
    back_far = (junction >= 2) & (move[np.maximum(junction - 2, 0)] == move[junction])
    ahead_far = pad[np.minimum(junction + 2, n)] == move[junction + 1]
    for v in (pts, a / vel):
        before = _one_sided(v, junction, -1, back_far)
        after = _one_sided(v, junction, 1, ahead_far)
        nb, na = np.linalg.norm(before, axis=1), np.linalg.norm(after, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.sum(before * after, axis=1) / (nb * na)
        rest[junction[~(cos >= math.cos(CORNER_ANGLE))]] = True
    return rest


def _effort_terms(robot, rapid, q, wrench_tool, rotations):
    """|c| (K, 6) and the actuated inertia M_a (K, 6, 6) at each knot.

    c: the statics of the process wrench (none on ``rapid`` knots) and gravity. M_a and
    gravity at INERTIA_SAMPLES knots at most, each knot taking its nearest sample's.
    """
    from pmwm_pin.analysis.dynamics import actuated_inertia

    k = len(q)
    count = min(k, max(8, min(INERTIA_SAMPLES, k // 500)))
    picks = np.unique(np.linspace(0, k - 1, count).round().astype(int))
    pairs = [actuated_inertia(robot, q[i]) for i in picks]
    m = np.array([p[0] for p in pairs])
    g = np.array([p[1] for p in pairs])
    nearest = np.searchsorted(0.5 * (picks[1:] + picks[:-1]), np.arange(k))
    static = actuator_efforts_at(robot, q, feed_wrenches(rotations, rapid, wrench_tool))
    return np.abs(static + g[nearest]), m[nearest]


def _causes(terms: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The smallest of named bounds (n,) each: the bound and its name's index."""
    names = list(terms)
    stack = np.vstack([terms[n] for n in names])
    which = np.argmin(stack, axis=0)
    return stack[which, np.arange(stack.shape[1])], which


@dataclass
class _Knots:
    """The knots of a law being built, and the data of the intervals between them.

    Per knot (K,): s, a (K, 6), xyz (K, 3), line, rest (a stop), hold. Per interval (K-1,):
    m0, m1 (Hermite slopes), c (the effort headroom's |c| bound, (K-1, 6)), mass (the
    inertia used, (K-1, 6, 6)), cap (the F or rapid speed), feed (a feed move, not a rapid).
    """

    s: np.ndarray
    a: np.ndarray
    xyz: np.ndarray
    line: np.ndarray
    rest: np.ndarray
    hold: np.ndarray
    m0: np.ndarray
    m1: np.ndarray
    c: np.ndarray
    mass: np.ndarray
    cap: np.ndarray
    feed: np.ndarray

    def split(self, where: np.ndarray, at: np.ndarray) -> np.ndarray:
        """Split intervals ``where`` at arc lengths ``at`` on the Hermite curve itself.

        ``where`` ascending, each ``at`` inside its interval. Returns where the old knots went.
        """
        h = np.diff(self.s)[where]
        sigma = (at - self.s[where])[:, None]
        d = (self.a[where + 1] - self.a[where]) / h[:, None]
        off, slope, _ = hermite(h[:, None], d, self.m0[where], self.m1[where], sigma)
        w = sigma / h[:, None]
        pos = where + 1
        old = np.arange(len(self.s)) + np.searchsorted(where, np.arange(len(self.s)), "left")
        self.s = np.insert(self.s, pos, at)
        self.a = np.insert(self.a, pos, self.a[where] + off, axis=0)
        self.xyz = np.insert(self.xyz, pos, self.xyz[where] + w * (self.xyz[where + 1]
                                                                  - self.xyz[where]), axis=0)
        self.line = np.insert(self.line, pos, self.line[where + 1])
        self.rest = np.insert(self.rest, pos, False)
        self.hold = np.insert(self.hold, pos, 0.0)
        m1 = self.m1.copy()
        m1[where] = slope  # the left part ends at the split, with the curve's slope
        self.m1 = np.insert(m1, pos, self.m1[where], axis=0)
        self.m0 = np.insert(self.m0, pos, slope, axis=0)
        for name in ("c", "mass", "cap", "feed"):  # the parent's bounds hold on both parts
            v = getattr(self, name)
            setattr(self, name, np.insert(v, pos, v[where], axis=0))
        return old


def _limits(k: _Knots, vel, acc, effort):
    """Each interval's ceiling on ṡ² and bound on |s̈|, with the names of what sets them."""
    h = np.diff(k.s)
    d = np.diff(k.a, axis=0) / h[:, None]
    _, _, q0 = hermite(h[:, None], d, k.m0, k.m1, 0.0)
    _, _, q1 = hermite(h[:, None], d, k.m0, k.m1, h[:, None])
    big_q = np.maximum(np.abs(q0), np.abs(q1))  # |a''| on the interval: it is linear
    big_b = np.maximum(np.abs(k.m0), np.abs(k.m1)) + 0.5 * h[:, None] * big_q  # ≥ |a'|
    room = EFFORT_SHARE * (effort - k.c)  # the effort headroom
    a_eff = np.einsum("nij,nj->ni", np.abs(k.mass), big_b)  # ≥ |M_a a'|
    b_eff = np.einsum("nij,nj->ni", np.abs(k.mass), big_q)  # ≥ |M_a a''|
    names = list(ACTUATED_NAMES)
    with np.errstate(divide="ignore", invalid="ignore"):
        ceilings = {"feed": k.cap**2}
        for j, n in enumerate(names):
            ceilings[f"{n} velocity"] = (vel[j] / big_b[:, j]) ** 2
            ceilings[f"{n} acceleration"] = CURVE_SHARE * acc[j] / big_q[:, j]
            ceilings[f"{n} effort"] = CURVE_SHARE * room[:, j] / b_eff[:, j]
        ceiling, ceiling_cause = _causes(ceilings)
        ramps = {}
        for j, n in enumerate(names):
            ramps[f"{n} acceleration"] = (acc[j] - big_q[:, j] * ceiling) / big_b[:, j]
            ramps[f"{n} effort"] = (room[:, j] - b_eff[:, j] * ceiling) / a_eff[:, j]
        ramp, ramp_cause = _causes(ramps)
    return ceiling, ramp, ceiling_cause, len(ceilings) + ramp_cause, \
        np.array(list(ceilings) + list(ramps))


def _profile(k: _Knots, ceiling: np.ndarray, ramp: np.ndarray) -> np.ndarray:
    """The fastest ṡ² (K,) under the ceilings, with |Δx| ≤ 2 U Δs, at rest at the stops."""
    top = np.minimum(np.append(ceiling, 0.0), np.insert(ceiling, 0, 0.0))
    top[k.rest] = 0.0
    steps = 2 * ramp * np.diff(k.s)
    forward = np.concatenate([[0.0], np.cumsum(steps)])
    fwd = forward + np.minimum.accumulate(top - forward)
    backward = np.concatenate([[0.0], np.cumsum(steps[::-1])])
    bwd = (backward + np.minimum.accumulate(top[::-1] - backward))[::-1]
    return np.clip(np.minimum(fwd, bwd), 0.0, top)


#: passes of :func:`_refine`: each puts a knot where a ramp meets its ceiling inside an interval
REFINE_PASSES = 3


def _refine(k: _Knots, x, ceiling, ramp) -> np.ndarray | None:
    """Where ramps meet their ceilings inside intervals: the intervals and arc lengths.

    With ṡ² linear in s on an interval, a ramp that reaches its ceiling part way loses the
    rest of the interval; a knot there makes the profile the exact continuous one.
    """
    h = np.diff(k.s)
    fill = 0.98 * ceiling
    rise = (x[:-1] < fill) | (x[1:] < fill)  # not cruising at the ceiling
    s_up = k.s[:-1] + (ceiling - x[:-1]) / (2 * ramp)  # accelerating from the left end
    s_dn = k.s[1:] - (ceiling - x[1:]) / (2 * ramp)  # braking into the right end
    pick = []
    for cand in (s_up, s_dn):
        ok = rise & (cand > k.s[:-1] + 1e-3 * h) & (cand < k.s[1:] - 1e-3 * h)
        pick.append((np.flatnonzero(ok), cand[ok]))
    where = np.concatenate([pick[0][0], pick[1][0]])
    at = np.concatenate([pick[0][1], pick[1][1]])
    if not len(where):
        return None
    order = np.lexsort((at, where))
    where, at = where[order], at[order]
    first = np.concatenate([[True], where[1:] != where[:-1]])  # one split an interval a pass
    return where[first], at[first]


def time_path(robot, res: NcResult, rapid_speed: float, wrench_tool: np.ndarray) -> bool:
    """The time law of ``res``'s path under every actuator limit, the TCP speed at most F.

    Sets ``res.law``, ``res.times`` (each point's arrival), ``res.cycle_time``, the share of
    the path F sets the speed on, the slow lines and their runs. False when no law exists
    (an effort beyond its limit at rest).
    """
    path = res.path
    s_all = np.cumsum(path.lengths)
    keep = np.concatenate([[True], np.diff(s_all) > 1e-9])  # one knot a distinct point
    knot_of_point = np.cumsum(keep) - 1
    s, a = s_all[keep], res.joints[keep][:, ACTUATED_COLUMNS]
    hold = np.bincount(knot_of_point, weights=path.dwell, minlength=len(s))
    if len(s) < 2:
        res.law = None
        res.cycle_time, res.times = float(hold.sum()), np.zeros(len(res.positions))
        res.feed_limited, res.actuator_limited_lines, res.slow_runs = 1.0, [], []
        return True
    vel = LIMIT_SHARE * np.abs(robot.model.velocityLimit[robot.v_index[ACTUATED_COLUMNS]])
    d = robot.design
    acc = LIMIT_SHARE * np.array([d.leg_accel_limit] * 3 + [d.wrist_accel_limit] * 3)
    effort = np.abs(robot.model.effortLimit[robot.v_index[ACTUATED_COLUMNS]])
    rest = _stops(path, keep, a, vel)
    m0, m1 = _slopes(s, a, rest)
    c_abs, mass = _effort_terms(robot, path.rapid[keep], res.q[keep], wrench_tool,
                                res.rotations[keep])
    cap = np.where(path.rapid, rapid_speed, path.speed)[keep][1:]
    k = _Knots(s, a, res.positions[keep], path.line[keep], rest, hold, m0, m1,
               np.maximum(c_abs[:-1], c_abs[1:]), mass[1:], cap, ~path.rapid[keep][1:])
    if not (k.c < effort).all():
        return False
    # a section of one interval between two stops gets a midpoint: it needs room to ramp
    lone = np.flatnonzero(rest[:-1] & rest[1:])
    if len(lone):
        knot_of_point = k.split(lone, 0.5 * (s[lone] + s[lone + 1]))[knot_of_point]
    for attempt in range(REFINE_PASSES + 1):
        ceiling, ramp, ceiling_cause, ramp_cause, cause_names = _limits(k, vel, acc, effort)
        if not (np.isfinite(ceiling).all() and (ramp > 0).all()):
            return False
        ramp = np.minimum(ramp, 1e9)
        x = _profile(k, ceiling, ramp)
        more = _refine(k, x, ceiling, ramp) if attempt < REFINE_PASSES else None
        if more is None:
            break
        knot_of_point = k.split(*more)[knot_of_point]
    h = np.diff(k.s)
    sd = np.sqrt(x)
    dt = 2 * h / (sd[:-1] + sd[1:])
    arrive = np.concatenate([[0.0], np.cumsum(dt + k.hold[:-1])])
    res.law = TimeLaw(k.s, k.a, k.xyz, k.line, k.m0, k.m1, x, k.hold, arrive, knot_of_point,
                      acc / LIMIT_SHARE, k.cap, k.feed)
    res.cycle_time = res.law.duration
    res.times = arrive[knot_of_point]
    at_cap = np.minimum(sd[:-1], sd[1:]) >= 0.99 * k.cap
    res.feed_limited = float(dt[at_cap].sum() / dt.sum())
    near_top = np.maximum(x[:-1], x[1:]) >= 0.98 * ceiling
    cause = np.where(near_top & (ceiling_cause > 0), ceiling_cause, ramp_cause)  # 0: F
    res.slow_runs = slow_runs(res, rapid_speed, k.line[1:], dt, at_cap, cause_names[cause])
    return True
