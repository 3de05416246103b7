"""Tool paths: canonical calls or CAM points, discretised, in the workpiece frame {P} [m].

Lines are sampled every ``step`` (their interior matters: the joints move nonlinearly along a
straight TCP line); arcs and helices to a chordal ``tolerance`` as well. Every point keeps
the program line and N word it comes from, whether it is a rapid or a feed move, and the
programmed speed of the move that reaches it [m/s].

Canonical ``ARC_FEED(first_end, second_end, first_axis, second_axis, rotation, axis_end, …)``
is in the plane's own axis order: XY (G17) first X, second Y, axis Z; XZ (G18) first Z,
second X, axis Y; YZ (G19) first Y, second Z, axis X. ``rotation`` -1 is clockwise (G2), +1
counter-clockwise (G3); a magnitude k > 1 adds k - 1 full turns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.tasks.nc import spline
from pmwm_pin.tasks.nc.canon import INERT, MOTIONS, REFUSED, ROTARY_ZERO, SPLINES, STATE, Canon
from pmwm_pin.tasks.nc.interpreter import Call
from pmwm_pin.validation import MAX_FEED, MAX_LENGTH, MAX_SAMPLES, MIN_FEED

#: plane -> indices (in x, y, z) of its first, second and normal axes
PLANES = {"CANON_PLANE_XY": (0, 1, 2), "CANON_PLANE_XZ": (2, 0, 1), "CANON_PLANE_YZ": (1, 2, 0),
          "CANON_PLANE_YX": (1, 0, 2), "CANON_PLANE_ZX": (0, 2, 1), "CANON_PLANE_ZY": (2, 1, 0)}


@dataclass
class ToolPath:
    """N points of a tool path in {P} (SI).

    Attributes:
        points: (N, 3) TCP positions in {P} [m].
        axes: (N, 3) tool axes z6 in {P} (unit; -z_P for a 3-axis program).
        line, n: (N,) the program line of each point, and its N word ('' if none).
        rapid: (N,) reached by a rapid move.
        speed: (N,) programmed speed of the move reaching the point [m/s] (nan: rapid).
        moves: number of moves (blocks that move).
        source: the program's path.
        dwell: (N,) seconds the tool stays at each point (G4, the dwell of G82/G89).
        move: (N,) the index of the move reaching each point (a CSV: of its row's line);
            the first point, program zero, counts as the first move's.
    """

    points: np.ndarray
    axes: np.ndarray
    line: np.ndarray
    n: np.ndarray
    rapid: np.ndarray
    speed: np.ndarray
    moves: int
    source: str = ""
    dwell: np.ndarray | None = None
    move: np.ndarray | None = None
    lengths: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.lengths = np.concatenate([[0.0], seg])  # length of the segment ending at each point
        if self.dwell is None:
            self.dwell = np.zeros(len(self.points))
        if self.move is None:  # one move a line
            self.move = np.cumsum(np.concatenate([[0], np.diff(self.line) != 0]))

    def programmed_steps(self, rapid_speed: float) -> np.ndarray:
        """(N,) time [s] of the segment ending at each point at its programmed speed."""
        speed = np.where(self.rapid, rapid_speed, self.speed)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.lengths > 0, self.lengths / speed, 0.0)

    def programmed_time(self, rapid_speed: float) -> float:
        """Time [s] at the programmed speeds (rapids at ``rapid_speed`` [m/s]), dwells too."""
        return float(self.programmed_steps(rapid_speed).sum() + self.dwell.sum())


def feed_wrenches(rotations: np.ndarray, rapid: np.ndarray, wrench_tool: np.ndarray):
    """(N, 6) the process wrench [F; M] at N points, in base axes.

    ``wrench_tool`` (tool frame) turned by each point's R06 ``rotations`` (N, 3, 3) on feed
    moves; zero where ``rapid``.
    """
    feed = ~np.asarray(rapid, bool)
    w = np.zeros((len(rotations), 6))
    w[feed, :3] = np.einsum("nij,j->ni", rotations[feed], wrench_tool[:3])
    w[feed, 3:] = np.einsum("nij,j->ni", rotations[feed], wrench_tool[3:])
    return w


#: The largest |i|, |j|, |k| of a CAM tool axis (it is normalised; beyond this, a typo).
MAX_AXIS_COMPONENT = 1e3


def check_feed(feed: float, where: str, given: str) -> None:
    """A feed [m/s] within [MIN_FEED, MAX_FEED]; ``given`` is the value as written."""
    if not MIN_FEED <= feed <= MAX_FEED:
        raise InvalidInput(where, f"feed {given} is outside [{MIN_FEED * 6e4:g}, "
                           f"{MAX_FEED * 6e4:g}] mm/min")


def within_reach(pts: np.ndarray, where: str, first_row: int | None = None) -> np.ndarray:
    """``pts`` (N, 3) [m] in {P}, when every coordinate is within MAX_LENGTH of program zero.

    ``first_row``: the CSV row of ``pts[0]``, to name the row of a point beyond it.
    """
    bad = ~(np.abs(pts) <= MAX_LENGTH)  # NaN too
    if bad.any():
        k, j = np.argwhere(bad)[0]
        if first_row is not None:
            where = f"{where}: row {first_row + k}"
        raise InvalidInput(where, f"{'xyz'[j]} = {pts[k, j] * 1e3:.6g} mm is beyond "
                                  f"{MAX_LENGTH:g} m of program zero")
    return pts


def _too_many(length: float, where: str, step: float) -> InvalidInput:
    """The error of a move of ``length`` [m] that would take the path past its budget."""
    return InvalidInput(where, f"a move of {length:.6g} m: the path would need more than "
                               f"{MAX_SAMPLES:,} points ({step * 1e3:g} mm apart)")


def budget(count: float, done: int, length: float, where: str, step: float) -> int:
    """The number of points of a move (``count``, rounded up), within the path's budget."""
    if not done + count <= MAX_SAMPLES:
        raise _too_many(length, where, step)
    return max(1, math.ceil(count))


class _Builder:
    """Canonical calls into points in {P}, through LinuxCNC's canonical layer (:mod:`.canon`)."""

    def __init__(self, tolerance: float, step: float, source: str):
        self.tolerance, self.step, self.source = tolerance, step, source
        self.canon = Canon()
        self.pos = np.zeros(3)  # in {P} (the machine's coordinates)
        self.plane = PLANES["CANON_PLANE_XY"]
        self.out: list[tuple] = []
        self.dwell: dict[int, float] = {}  # point index -> seconds spent there
        self.moves = 0
        self.splines = spline.Splines()

    def where(self, call: Call) -> str:
        """The program and line of ``call``, for an error."""
        return f"{self.source}: line {call.line}" if self.source else f"line {call.line}"

    def _emit(self, pts: np.ndarray, call: Call, rapid: bool, speed: float) -> None:
        pts = within_reach(pts, self.where(call))
        for p in pts:
            self.out.append((p, call.line, call.n or "", rapid, speed, self.moves))
        self.pos = pts[-1].copy()
        self.moves += 1

    def line(self, end: np.ndarray, call: Call, rapid: bool, speed: float) -> None:
        where = self.where(call)
        length = float(np.linalg.norm(within_reach(end[None], where)[0] - self.pos))
        n = budget(length / self.step, len(self.out), length, where, self.step)
        s = np.arange(1, n + 1)[:, None] / n
        self._emit(self.pos + s * (end - self.pos), call, rapid, speed)

    def arc(self, call: Call, speed: float) -> None:
        """An arc or helix, in the program's plane and coordinates, then into {P}."""
        a = [float(x) for x in call.args[:6]]
        scale = self.canon.scale
        i1, i2, i3 = self.plane
        start = self.canon.program(self.pos)
        e1, e2, c1, c2, rot, axis_end = a[0], a[1], a[2], a[3], int(a[4]), a[5]
        s1, s2, s3 = start[i1], start[i2], start[i3]
        c1, c2, e1, e2, axis_end = (x * scale for x in (c1, c2, e1, e2, axis_end))
        r0 = math.hypot(s1 - c1, s2 - c2)
        r1 = math.hypot(e1 - c1, e2 - c2)
        t0, t1 = math.atan2(s2 - c2, s1 - c1), math.atan2(e2 - c2, e1 - c1)
        sweep = t1 - t0
        if rot < 0:  # clockwise
            sweep = sweep - 2 * math.pi if sweep >= 0 else sweep
            sweep -= 2 * math.pi * (abs(rot) - 1)
        else:
            sweep = sweep + 2 * math.pi if sweep <= 0 else sweep
            sweep += 2 * math.pi * (abs(rot) - 1)
        r = max(r0, r1, 1e-12)
        dtheta = 2 * math.acos(max(-1.0, 1 - self.tolerance / r)) if self.tolerance < r else math.pi
        length = abs(sweep) * r
        n = budget(max(abs(sweep) / dtheta if dtheta > 0 else math.inf, length / self.step),
                    len(self.out), length, self.where(call), self.step)
        s = np.arange(1, n + 1) / n
        theta = t0 + sweep * s
        radius = r0 + (r1 - r0) * s  # rs274 gives a true arc; this absorbs its rounding
        pts = np.empty((n, 3))
        pts[:, i1] = c1 + radius * np.cos(theta)
        pts[:, i2] = c2 + radius * np.sin(theta)
        pts[:, i3] = s3 + (axis_end - s3) * s
        self._emit(self.canon.machine(pts), call, False, speed)

    def _feed(self, call: Call) -> float:
        """The feed [m/s] of a feed move, checked (a G95 move needs a spindle speed)."""
        speed, given = self.canon.feed_speed()
        if self.canon.per_rev and not self.canon.spindle > 0:
            raise InvalidInput(self.where(call), "G95 feed per revolution with no spindle "
                               "speed (S)")
        if not speed > 0:
            raise InvalidInput(self.where(call), "a feed move without a feed rate F")
        check_feed(speed, self.where(call), given)
        return speed

    def _motion(self, call: Call) -> None:
        values = [float(x) for x in call.args]
        abc = values[3:6] if call.name != "ARC_FEED" else values[6:9]
        if abc and self.canon.rotary(abc) > ROTARY_ZERO:
            raise InvalidInput(self.where(call), "A, B and C words cannot be used: the PMWM "
                               "has no rotary axes (give 5-axis work as a CAM CSV with i, j, k)")
        if call.name == "STRAIGHT_TRAVERSE":
            end = self.canon.machine(np.array(values[:3]) * self.canon.scale)
            self.line(end, call, True, math.nan)
        elif call.name == "STRAIGHT_FEED":
            speed = self._feed(call)
            self.line(self.canon.machine(np.array(values[:3]) * self.canon.scale), call, False,
                      speed)
        else:
            self.arc(call, self._feed(call))

    def spline(self, call: Call) -> None:
        """A G5, G5.1 or G5.2 spline (``NURBS_FEED``) from its captured words (:mod:`.spline`)."""
        scale = self.canon.scale
        start = self.canon.program(self.pos) / scale  # program coordinates and units
        pts, weights, order = self.splines.control_points(int(float(call.args[0])),
                                                          start[:2], self.where(call))
        speed = self._feed(call)
        where = self.where(call)
        within_reach(self.canon.machine(np.column_stack(  # the curve lies in their hull
            [pts, np.full(len(pts), start[2])]) * scale), f"{where}: a control point")
        try:
            xy = spline.sample(pts, weights, order, self.tolerance / scale, self.step / scale,
                               most=MAX_SAMPLES - len(self.out))
        except ValueError as exc:  # more points than the path may have: refused, named
            raise _too_many(exc.args[1] * scale, where, self.step) from None
        prog = np.column_stack([xy, np.full(len(xy), start[2])]) * scale
        self._emit(self.canon.machine(prog), call, False, speed)

    def _message(self, call: Call) -> None:
        capture = spline.parse_capture(call.args[0].strip('" ') if call.args else "")
        if capture is not None:
            self.splines.take(capture)

    def run(self, calls: list[Call]) -> None:
        for call in calls:
            if call.name in MOTIONS:
                self._motion(call)
            elif call.name in SPLINES:
                self.spline(call)
            elif call.name == "MESSAGE":
                self._message(call)
            elif call.name == "SELECT_PLANE":
                self.plane = PLANES.get(call.args[0], self.plane)
            elif call.name in STATE:
                seconds = self.canon.set(call.name, call.args)
                if seconds > 0:  # a dwell where the tool is (at program zero: point 0)
                    k = len(self.out)
                    self.dwell[k] = self.dwell.get(k, 0.0) + seconds
            elif call.name in REFUSED:
                raise InvalidInput(self.where(call), REFUSED[call.name])
            elif call.name not in INERT:
                raise InvalidInput(self.where(call), f"rs274 printed {call.name}, which "
                                   "pmwm does not know: refused rather than ignored")


def from_calls(calls: list[Call], *, tolerance: float = 1e-5, step: float = 0.002,
               source: str = "") -> ToolPath:
    """The tool path of canonical calls (3-axis: the tool along -z_P), starting at zero.

    The first point is program zero itself (where the interpreter starts), so the first
    move's length and time count like every other's.
    """
    b = _Builder(tolerance, step, source)
    b.run(calls)
    if not b.out:
        raise InvalidInput(source or "program", "no motion: nothing to analyse")
    _, line, n, rapid, speed, move = b.out[0]  # the path starts at zero, in its first move
    b.out.insert(0, (np.zeros(3), line, n, rapid, speed, move))
    pts = np.array([o[0] for o in b.out])
    axes = np.tile([0.0, 0.0, -1.0], (len(pts), 1))
    dwell = np.zeros(len(pts))
    for k, seconds in b.dwell.items():  # after k points of the moves: at point k (0 is zero)
        dwell[k] += seconds
    return ToolPath(pts, axes, np.array([o[1] for o in b.out]), np.array([o[2] for o in b.out]),
                    np.array([o[3] for o in b.out]), np.array([o[4] for o in b.out], float),
                    b.moves, source, dwell, np.array([o[5] for o in b.out]))
