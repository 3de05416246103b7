"""The time law of a tool path: s̈ constant on each interval between knots, evaluated.

The actuated coordinates follow, between knots, the cubic Hermite curve of their values and
slopes (:func:`hermite`); the path acceleration u is constant on each interval, so with
x = ṡ²: ``x`` is linear in s, ``ȧ = a' ṡ`` and ``ä = a' u + a'' x``. :mod:`.timing` builds
the law under the limits; this module evaluates it (:meth:`TimeLaw.state`) and samples it
for trajectory.csv (:meth:`TimeLaw.rows`). SI units; the TCP in {0}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the time step [s] of the finite differences trajectory.csv's rows are spaced for
ROW_GAP = 0.010
#: the share of an acceleration limit that linear interpolation of the rows may add to a
#: finite difference of the file over ROW_GAP (:meth:`TimeLaw.rows`)
ROW_ERROR = 0.02


def hermite(h, d, m0, m1, sigma):
    """Value offset, first and second derivative of the Hermite curve at σ ∈ [0, h].

    Returns the offset from the left value, a', a''; arrays broadcast over the intervals.
    """
    c2 = (3 * d - 2 * m0 - m1) / h
    c3 = (m0 + m1 - 2 * d) / h**2
    value = sigma * (m0 + sigma * (c2 + sigma * c3))
    return value, m0 + sigma * (2 * c2 + 3 * sigma * c3), 2 * c2 + 6 * sigma * c3


@dataclass
class TimeLaw:
    """A piecewise constant path acceleration along the knots of a path.

    Attributes:
        s: (K,) the knots' arc lengths [m], strictly increasing.
        a: (K, 6) the actuated coordinates at the knots [m, rad].
        xyz: (K, 3) the TCP at the knots, in {0} [m].
        line: (K,) the program line of each knot.
        m0, m1: (K-1, 6) the Hermite slopes at each interval's ends [1, rad/m].
        x: (K,) ṡ² at the knots [m²/s²].
        hold: (K,) the dwell at each knot [s].
        arrive: (K,) when the TCP reaches each knot [s] (it leaves at ``arrive + hold``).
        knot: (N,) the knot of each point of the path.
        accel_limit: (6,) the actuators' acceleration limits [m/s², rad/s²].
        cap: (K-1,) the TCP speed each interval may not exceed (F, or the rapid speed) [m/s].
        feed: (K-1,) whether each interval is a feed move (the process wrench acts), not a
            rapid.
    """

    s: np.ndarray
    a: np.ndarray
    xyz: np.ndarray
    line: np.ndarray
    m0: np.ndarray
    m1: np.ndarray
    x: np.ndarray
    hold: np.ndarray
    arrive: np.ndarray
    knot: np.ndarray
    accel_limit: np.ndarray
    cap: np.ndarray
    feed: np.ndarray

    @property
    def duration(self) -> float:
        """The cycle time [s], dwells included."""
        return float(self.arrive[-1] + self.hold[-1])

    @property
    def u(self) -> np.ndarray:
        """(K-1,) the path acceleration s̈ on each interval [m/s²]."""
        return np.diff(self.x) / (2 * np.diff(self.s))

    def state(self, t: np.ndarray):
        """The state at times ``t`` [s] (M,): s, ṡ, s̈ and a, ȧ, ä (M, 6), and the TCP (M, 3).

        Inside a dwell the tool is at its knot, at rest.
        """
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        leave = self.arrive + self.hold
        i = np.clip(np.searchsorted(leave, t, "right") - 1, 0, len(self.s) - 2)
        sigma_t = np.maximum(t - leave[i], 0.0)
        u = self.u[i]
        sd0 = np.sqrt(self.x[i])
        dt = self.arrive[i + 1] - leave[i]
        sigma_t = np.minimum(sigma_t, dt)
        h = np.diff(self.s)[i]
        ds = np.clip(sd0 * sigma_t + 0.5 * u * sigma_t**2, 0.0, h)
        sd = np.sqrt(np.maximum(self.x[i] + 2 * u * ds, 0.0))
        d = (self.a[i + 1] - self.a[i]) / h[:, None]
        off, d1, d2 = hermite(h[:, None], d, self.m0[i], self.m1[i], ds[:, None])
        rates = d1 * sd[:, None]
        accel = d1 * u[:, None] + d2 * (sd**2)[:, None]
        w = (ds / h)[:, None]
        xyz = self.xyz[i] + w * (self.xyz[i + 1] - self.xyz[i])
        return self.s[i] + ds, sd, u, self.a[i] + off, rates, accel, xyz

    def at_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, 6) rates and accelerations at the knots.

        Each knot's acceleration is that of the interval leaving it; the last knot's, of the
        one reaching it.
        """
        sd = np.sqrt(self.x)
        m = np.vstack([self.m0, self.m1[-1:]])
        h = np.diff(self.s)[:, None]
        d = np.diff(self.a, axis=0) / h
        _, _, d2 = hermite(h, d, self.m0, self.m1, np.zeros_like(h))
        _, _, d2_end = hermite(h[-1:], d[-1:], self.m0[-1:], self.m1[-1:], h[-1:])
        d2 = np.vstack([d2, d2_end])
        u = np.append(self.u, self.u[-1])
        return m * sd[:, None], m * u[:, None] + d2 * self.x[:, None]

    def rows(self) -> np.ndarray:
        """trajectory.csv's samples of the law: (R, 12) t, a (6), TCP (3), line, feed.

        ``feed`` is 1 on a row reached by a feed move (the interval before it cuts), 0 on
        one reached by a rapid or leaving a dwell; the first row takes its interval's.

        Every knot (twice at a dwell: arriving and leaving), and between knots rows at most
        ``ROW_GAP · sqrt(2·ROW_ERROR / r)`` apart (1 ms at least), r·A_j the largest
        acceleration on the interval: linear interpolation between rows h apart errs by
        h²|ä|/8, which a second difference over ROW_GAP turns into at most
        (h/ROW_GAP)²·|ä|/2, so the file's 10 ms finite differences exceed the law's
        accelerations by at most ROW_ERROR of the limit. Where the actuators barely
        accelerate (cruising along a line) the knots alone are enough.
        """
        leave = self.arrive + self.hold
        dt = self.arrive[1:] - leave[:-1]
        _, accel = self.at_knots()
        r = np.maximum(np.abs(accel[:-1]), np.abs(accel[1:])) / self.accel_limit
        r = r.max(axis=1)
        with np.errstate(divide="ignore"):
            gap = np.maximum(ROW_GAP * np.sqrt(2 * ROW_ERROR / r), 1e-3)
        extra = np.maximum(np.ceil(dt / gap), 1).astype(int) - 1  # rows inside each interval
        owner = np.repeat(np.arange(len(dt)), extra)
        first = np.cumsum(extra) - extra  # the first extra row of each interval
        frac = (np.arange(len(owner)) - first[owner] + 1) / (extra[owner] + 1)
        t_extra = leave[owner] + frac * dt[owner]
        times = np.concatenate([self.arrive, leave[self.hold > 0], t_extra])
        lines = np.concatenate([self.line, self.line[self.hold > 0], self.line[owner + 1]])
        feeds = np.concatenate([self.feed[:1], self.feed, np.zeros(int((self.hold > 0).sum())),
                                self.feed[owner]]).astype(float)
        order = np.argsort(times, kind="stable")
        times, lines, feeds = times[order], lines[order], feeds[order]
        _, _, _, a, _, _, xyz = self.state(times)
        at_knot = order < len(self.s)  # the knots themselves: their exact values
        a[at_knot], xyz[at_knot] = self.a[order[at_knot]], self.xyz[order[at_knot]]
        return np.column_stack([times, a, xyz, lines, feeds])


def point_rates(law: TimeLaw | None, points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The actuated rates and accelerations of ``law`` at a path's distinct points.

    Returns the indices of those points (M,), their rates (M, 6) and accelerations (M, 6);
    a path of one point (no law, ``points`` its count) is at rest.
    """
    if law is None:
        kept = np.zeros(min(1, points), int)
        zero = np.zeros((len(kept), 6))
        return kept, zero, zero
    kept = np.flatnonzero(np.concatenate([[True], np.diff(law.knot) > 0]))
    rates, accel = law.at_knots()
    return kept, rates[law.knot[kept]], accel[law.knot[kept]]
