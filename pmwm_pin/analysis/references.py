"""What a controller tracks: a hold, the screw motion, or a table of timed actuated positions.

A reference gives, at a time t [s], the actuated positions, rates and accelerations
(:meth:`actuated`: m, rad; m/s, rad/s; m/s², rad/s²), the process wrench the tool applies to
the work (:meth:`wrench`: [F; N] at the TCP O6 in base axes, N and N·m, zero on no feed), its
start state, how long it lasts, and the TCP path it stands for (positions in {0}, m).

- :class:`Hold`: a closed configuration held still, no process load.
- :class:`Screw`: the screw motion (:class:`pmwm_pin.analysis.screw.HelixTrajectory`) at a
  feed, the tool pushing ``force`` along its axis all along (it is one feed move).
- :class:`Table`: rows ``t,l1,l2,l3,theta4,theta5,theta6`` (``pmwm nc``'s trajectory.csv;
  its columns ``x,y,z,line`` are allowed and not used, as are the rates and accelerations
  ``v_l1`` … ``a_theta6`` of ``pmwm identify plan``'s trajectory.csv; an optional ``feed``
  column of 0/1 says where the push acts, along the tool axis z6 of the table's own configuration),
  interpolated by cubic splines in time.
"""

from __future__ import annotations

import math
import os

import numpy as np

from pmwm_pin.analysis.screw import HelixTrajectory
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.support.tables import check_ranges, read_columns, read_text
from pmwm_pin.task import DEFAULT_TASK, helix_length, working_rotation, working_wrench

NO_WRENCH = np.zeros(6)


class _Reference:
    """What the three references share: the start state, the TCP path, cached samples."""

    kind = ""
    end = math.inf  #: the time [s] the reference lasts

    def __init__(self, robot):
        self.robot = robot
        self._cache: dict[float, tuple] = {}

    def actuated(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, ȧ, ä) at time ``t`` [s], each (6,)."""
        if t not in self._cache:
            a, v, acc = self.sampled(np.array([t]))
            self._cache[t] = (a[0], v[0], acc[0])
        return self._cache[t]

    def prepare(self, times: np.ndarray) -> None:
        """Evaluate the reference at ``times`` [s] at once (the samples a run asks for)."""
        a, v, acc = self.sampled(np.asarray(times, float))
        self._cache.update({float(t): (a[k], v[k], acc[k]) for k, t in enumerate(times)})

    def start(self) -> tuple[np.ndarray, np.ndarray]:
        """The closed (q, q̇) the run starts from: on the reference, at its rate."""
        from pmwm_pin.analysis.control import state_of

        a, v, _ = self.actuated(0.0)
        return state_of(self.robot, a, v)

    def wrench(self, t: float) -> np.ndarray:
        """(6,) the process wrench on the work at ``t`` (zero: none)."""
        return NO_WRENCH

    def tcp(self, times: np.ndarray) -> np.ndarray:
        """(N, 3) the reference's TCP positions in {0} [m] at ``times``."""
        from pmwm_pin.model import kinematics as kin

        a = self.sampled(np.asarray(times, float))[0]
        return kin.forward_batch(self.robot.geometry, a).positions

    def sampled(self, times: np.ndarray):  # pragma: no cover - each reference has its own
        raise NotImplementedError


class Hold(_Reference):
    """The closed configuration ``q`` held still."""

    kind = "hold"

    def __init__(self, robot, q: np.ndarray):
        super().__init__(robot)
        self.a = robot.joints_from_q(robot.check_q(q))[ACTUATED_COLUMNS]

    def sampled(self, times):
        """(a, ȧ, ä) at ``times``, each (N, 6): the held positions, at rest."""
        n = len(times)
        return np.tile(self.a, (n, 1)), np.zeros((n, 6)), np.zeros((n, 6))


class Screw(_Reference):
    """The screw motion at centre depth ``depth`` [m], ``feed`` [m/s], pushing ``force`` [N]."""

    kind = "screw"

    def __init__(self, robot, depth: float, *, feed: float = DEFAULT_TASK.feed,
                 force: float = DEFAULT_TASK.force, radius: float = DEFAULT_TASK.radius,
                 height: float = DEFAULT_TASK.height, turns: float = DEFAULT_TASK.turns):
        super().__init__(robot)
        self.trajectory = HelixTrajectory(robot, depth, feed, radius=radius, height=height,
                                          turns=turns)
        self.end = helix_length(radius=radius, height=height, turns=turns) / feed
        self._wrench = working_wrench(working_rotation(), force)

    def sampled(self, times):
        """(a, ȧ, ä) at ``times``, each (N, 6), of the timed helix."""
        return self.trajectory.actuated(times)

    def wrench(self, t):
        """The push along the tool axis, on the whole helix."""
        return self._wrench if t <= self.end else NO_WRENCH


#: the columns of a table reference: those it needs, and those it allows
TABLE_COLUMNS = ("t", "l1", "l2", "l3", "theta4", "theta5", "theta6")
TABLE_OPTIONAL = ("x", "y", "z", "line", "feed",
                  *(f"{d}_{c}" for d in ("v", "a")
                    for c in ("l1", "l2", "l3", "theta4", "theta5", "theta6")))


class Table(_Reference):
    """Timed actuated positions from a CSV table (see the module doc), spline-interpolated.

    Raises:
        InvalidInput: a missing or unknown column, a value that is not a finite number, times
            that do not start at 0 or do not increase, a position outside its joint's range
            (naming row, column, value and range), fewer than 4 rows.
    """

    kind = "table"

    def __init__(self, robot, text: str, *, source: str = "reference", force: float = 0.0):
        super().__init__(robot)
        from scipy.interpolate import CubicSpline

        self.source = source
        header, rows = read_columns(text, source, TABLE_COLUMNS, TABLE_OPTIONAL,
                                    what="reference table", min_rows=4)
        times = rows[:, 0]
        a = rows[:, 1:7]
        _check_times(times, source)
        _check_limits(robot, a, source)
        self.end = float(times[-1])
        try:
            with np.errstate(all="raise"):
                self._splines = CubicSpline(times, np.unwrap(a, axis=0), axis=0)
        except (FloatingPointError, ValueError) as exc:
            raise InvalidInput(source, f"its rows cannot be interpolated ({exc})") from None
        self._feed = rows[:, header.index("feed")] if "feed" in header else None
        self._times, self._force = times, force

    def sampled(self, times):
        """(a, ȧ, ä) at ``times``, each (N, 6), of the splines (held at the ends)."""
        t = np.clip(times, 0.0, self.end)
        return self._splines(t), self._splines(t, 1), self._splines(t, 2)

    @property
    def has_feed(self) -> bool:
        """Whether the table says where the feed moves are (a ``feed`` column)."""
        return self._feed is not None

    def wrench(self, t):
        """The push along the tool's axis at ``t``, where the ``feed`` column marks a feed.

        A row marked 1 is reached by a feed move: the interval before it is cut.
        """
        if self._feed is None or t > self.end:
            return NO_WRENCH
        k = max(int(np.searchsorted(self._times, t, side="right")) - 1, 0)
        if not self._feed[min(k + 1, len(self._feed) - 1)]:
            return NO_WRENCH
        from pmwm_pin.model import kinematics as kin

        rotation = kin.forward_batch(self.robot.geometry, self.actuated(t)[0][None]).rotations[0]
        return working_wrench(rotation, self._force)


#: the longest table [s] and the shortest step between its rows [s]
MAX_TABLE_TIME, MIN_TABLE_STEP = 1e5, 1e-9


def _check_times(times: np.ndarray, source: str) -> None:
    if times[-1] > MAX_TABLE_TIME:
        raise InvalidInput(source, f"line {len(times) + 1}, column t: {times[-1]:g} s is "
                           f"beyond {MAX_TABLE_TIME:g} s")
    if times[0] != 0.0:
        raise InvalidInput(source, f"line 2, column t: starts at {times[0]:g} s, not 0")
    steps = np.diff(times)
    if (steps < MIN_TABLE_STEP).any():
        k = int(np.argmax(steps < MIN_TABLE_STEP))
        raise InvalidInput(source, f"line {k + 3}, column t: {times[k + 1]:.12g} s does not "
                           f"follow {times[k]:.12g} s by {MIN_TABLE_STEP:g} s at least")


def _check_limits(robot, a: np.ndarray, source: str) -> None:
    check_ranges(a, robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS], source,
                 TABLE_COLUMNS[1:], slack=1e-9)


def read_table(robot, path: str | os.PathLike, *, force: float = 0.0) -> Table:
    """A :class:`Table` reference from the CSV file ``path`` (read with the input bounds)."""
    return Table(robot, read_text(path, "reference table"), source=str(path), force=force)
