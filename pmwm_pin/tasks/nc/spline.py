"""G5, G5.1 and G5.2 splines as LinuxCNC defines them, sampled to the chordal tolerance.

rs274 prints a spline as ``NURBS_FEED(n, ...)``: the count of its control points, not the
points. So the program's copy carries, before each spline line, assignments of its words
to named parameters and a ``(DEBUG, pmwm-spline …)`` comment that prints them
(:func:`capture_lines`): rs274 itself evaluates every word (expressions, parameters, in
loops and subroutines alike), and the path rebuilds the control points as LinuxCNC's
interpreter does (``convert_spline``, ``convert_nurbs``, LinuxCNC 2.9), in the XY plane of
the program's coordinates:

- G5 X Y I J P Q, a cubic: the start, start + (I, J), end + (P, Q), the end. Without I
  and J the second point is start - (P, Q) of the previous G5 (LinuxCNC's cycle I, J).
- G5.1 X Y I J, a quadratic: the start, start + (I, J), the end.
- G5.2 … G5.3, a NURBS: the start (its weight the first block's P when it has no X, Y;
  else 1), then each block's X, Y with its weight P; order 3, or L when above 3. X and Y
  are absolute, or (G91) from the start.

The curve is the rational B-spline of that order on the clamped uniform knots
``0…0, 1, 2, …, n-k+1, n-k+2…n-k+2`` (LinuxCNC's ``knot_vector_creator``). LinuxCNC's
motion follows it by biarcs through 4 (n+1) of its points; pmwm samples the curve itself
to the chordal ``tolerance``, at most ``step`` apart. A spline whose words cannot be
captured (in a subroutine file, after a G87) is refused, never guessed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.tasks.nc.block import g_codes

TAG = "pmwm-spline"  #: the DEBUG message's first word
#: the words a spline block may carry that the control points need
WORDS = "ijpqxyl"
_PARAM = "#<pmwm_spline_{}>"
def spline_code(words: list[tuple[str, str]]) -> str | None:
    """'5', '5.1', '5.2' or '5.3' when the block has that G code (as a literal), else None."""
    codes = g_codes(words)
    return next((code for code in ("5", "5.1", "5.2", "5.3") if float(code) in codes), None)


def capture_lines(words: list[tuple[str, str]], kind: str, deleted: bool) -> list[str]:
    """The lines to put before a spline line of ``words`` (:func:`.block.block_words`).

    ``kind``: the spline it belongs to (``5``, ``5.1``, ``5.2`` for a G5.2 block or a
    control point after one, ``5.3``). Each of its WORDS into a named parameter, then one
    DEBUG comment printing them, the distance mode and any G90/G91 of the line itself.
    A block-deleted line (``deleted``) gets block-deleted captures (the same lines run).
    """
    slash = "/" if deleted else ""
    out = [f"{slash}{_PARAM.format(w)} = [{v}]" for w, v in words if w in WORDS]
    mode = g_codes(words)
    inc = "1" if 91 in mode else "0" if 90 in mode else "#<_incremental>"
    shown = " ".join(f"{w} {_PARAM.format(w)}" for w, _ in words if w in WORDS)
    out.append(f"{slash}(DEBUG, {TAG} %.9f G{kind} inc {inc} {shown})")
    return out


@dataclass
class Capture:
    """One spline block's words as rs274 evaluated them (program units)."""

    kind: str
    incremental: bool
    words: dict[str, float]


def parse_capture(text: str) -> Capture | None:
    """The capture in a MESSAGE's text, or None when it is not one of pmwm's."""
    parts = text.split()
    if len(parts) < 4 or parts[0] != TAG:
        return None
    kind, inc = parts[1][1:], float(parts[3]) != 0
    rest = parts[4:]
    return Capture(kind, inc, {rest[k]: float(rest[k + 1]) for k in range(0, len(rest), 2)})


class Splines:
    """The captures of a run, turned into control points at each ``NURBS_FEED``."""

    def __init__(self):
        self.pending: list[Capture] = []
        self.cycle: tuple[float, float] | None = (0.0, 0.0)  # LinuxCNC's cycle I, J

    def control_points(self, count: int, start: np.ndarray, where: str):
        """(points (n, 2) in program units, weights (n,), order) of the spline at hand.

        ``start``: the tool's XY in program coordinates and units. Raises InvalidInput when
        the captures do not make ``count`` points (a spline pmwm could not capture).
        """
        caps, self.pending = self.pending, []
        if not caps:
            raise InvalidInput(where, "a spline whose words pmwm could not read (in a "
                               "subroutine file?): refused rather than guessed")
        last = caps[-1]
        if last.kind in ("5", "5.1"):
            pts, weights, order = self._bezier(last, start, where)
        else:
            pts, weights, order = _nurbs(caps, start, where)
        if len(pts) != count:
            raise InvalidInput(where, f"rs274 made a spline of {count} control points, pmwm "
                               f"read {len(pts)}: refused rather than guessed")
        return pts, weights, order

    def _bezier(self, cap: Capture, start: np.ndarray, where: str):
        w = cap.words
        end = start.copy()
        for k, axis in enumerate("xy"):
            if axis in w:
                end[k] = start[k] + w[axis] if cap.incremental else w[axis]
        if "i" in w and "j" in w:
            first = start + (w["i"], w["j"])
        elif cap.kind == "5" and self.cycle is not None:
            first = start + self.cycle
        else:
            raise InvalidInput(where, "G5 without I and J takes LinuxCNC's cycle I, J (the "
                               "previous G5's -P, -Q, or a G87's): give I and J")
        if cap.kind == "5.1":
            return np.array([start, first, end]), np.ones(3), 3
        second = end + (w.get("p", 0.0), w.get("q", 0.0))
        self.cycle = (-w.get("p", 0.0), -w.get("q", 0.0))
        return np.array([start, first, second, end]), np.ones(4), 4

    def take(self, capture: Capture) -> None:
        """A capture printed by rs274, in the order it ran.

        A G87 sets the cycle I, J to values pmwm does not read: a later G5 needs I, J.
        """
        if capture.kind == "87":
            self.cycle = None
        else:
            self.pending.append(capture)


def _nurbs(caps: list[Capture], start: np.ndarray, where: str):
    """G5.2 blocks up to G5.3: control points, weights and order (``convert_nurbs``)."""
    blocks = _nurbs_blocks(caps, where)
    points = [c for c in blocks if "x" in c.words and "y" in c.words]  # control points
    pts = [start] + [_point_of(c, start) for c in points]
    weights = [_first_weight(blocks[0].words)] + [c.words.get("p", 1.0) for c in points]
    return np.array(pts), np.array(weights), _order(blocks)


def _point_of(c: Capture, start: np.ndarray) -> np.ndarray:
    """The control point of a G5.2 block with X and Y (G91: from the start point)."""
    p = np.array([c.words["x"], c.words["y"]])
    return start + p if c.incremental else p


def _nurbs_blocks(caps: list[Capture], where: str) -> list[Capture]:
    """The G5.2 blocks of a NURBS that ends in G5.3; else it is refused."""
    first = next((k for k, c in enumerate(caps) if c.kind == "5.2"), None)
    if first is None or caps[-1].kind != "5.3":
        raise InvalidInput(where, "a G5.2 NURBS pmwm could not read: refused")
    return [c for c in caps[first:] if c.kind == "5.2"]


def _first_weight(words: dict[str, float]) -> float:
    """The start point's weight: a first block's P without X Y (positive), else 1."""
    if "x" not in words and "y" not in words and words.get("p", 0) > 0:
        return words["p"]
    return 1.0


def _order(blocks: list[Capture]) -> int:
    """The NURBS order: the last L above 3 of its blocks, else 3."""
    orders = [int(c.words["l"]) for c in blocks if c.words.get("l", -1) > 3]
    return orders[-1] if orders else 3


def knots(count: int, order: int) -> np.ndarray:
    """LinuxCNC's clamped uniform knots of ``count`` control points and ``order``."""
    n, k = count - 1, order
    i = np.arange(n + k + 1)
    return np.where(i < k, 0, np.where(i <= n, i - k + 1, n - k + 2)).astype(float)


def evaluate(points: np.ndarray, weights: np.ndarray, order: int, u: np.ndarray):
    """Points (M, 2) of the rational B-spline at parameters ``u`` (M,) in [0, n-k+2].

    Cox-de Boor on half-open knot spans, the last span closed at the end.
    """
    t = knots(len(points), order)
    u = np.asarray(u, float)
    top = t[-1]
    basis = ((t[:-1][None] <= u[:, None]) & (u[:, None] < t[1:][None])).astype(float)
    last = np.flatnonzero(t[:-1] < t[1:])[-1]
    basis[u >= top, :] = 0.0
    basis[u >= top, last] = 1.0
    for k in range(2, order + 1):
        new = np.zeros((len(u), len(t) - k))
        for i in range(len(t) - k):
            d1, d2 = t[i + k - 1] - t[i], t[i + k] - t[i + 1]
            if d1 > 0:
                new[:, i] += (u - t[i]) / d1 * basis[:, i]
            if d2 > 0:
                new[:, i] += (t[i + k] - u) / d2 * basis[:, i + 1]
        basis = new
    wb = basis * weights[None]
    return (wb @ points) / wb.sum(axis=1, keepdims=True)


#: parameter samples a knot span gets to measure the curve before it is sampled
PROBE = 512


def _chord_errors(probe: np.ndarray, u: np.ndarray, at: np.ndarray, ends: np.ndarray):
    """The largest distance of the probe points from each chord (m,).

    The chords join the points ``ends`` (m+1, 2) at parameters ``at`` (m+1,).
    """
    chord = np.clip(np.searchsorted(at, u, "right") - 1, 0, len(at) - 2)
    a, b = ends[chord], ends[chord + 1]
    d = b - a
    dd = np.maximum(np.sum(d * d, axis=1), 1e-300)
    s = np.clip(np.sum((probe - a) * d, axis=1) / dd, 0.0, 1.0)
    dist = np.linalg.norm(probe - (a + s[:, None] * d), axis=1)
    out = np.zeros(len(at) - 1)
    np.maximum.at(out, chord, dist)
    return out


def sample(points: np.ndarray, weights: np.ndarray, order: int, tolerance: float,
           step: float, most: int) -> np.ndarray:
    """Points (m, 2) on the curve after its start, up to its end, to the chordal tolerance.

    The spacing first follows the curvature κ along the curve (h = sqrt(8 tolerance / κ),
    at most ``step``, from a dense probe of PROBE parameter values a knot span); then every
    chord the probe finds farther than ``tolerance`` from the curve is halved in its
    parameter until none is. The points are exactly on the curve. Lengths in the points'
    units. More than ``most`` points raise ValueError(count, length) before they are made.
    """
    top = knots(len(points), order)[-1]
    u = np.linspace(0.0, top, max(2, int(PROBE * top)) + 1)
    probe = evaluate(points, weights, order, u)
    seg = np.linalg.norm(np.diff(probe, axis=0), axis=1)
    if seg.sum() == 0.0:
        return probe[-1:]
    d1 = np.gradient(probe, u, axis=0)
    d2 = np.gradient(d1, u, axis=0)
    speed = np.linalg.norm(d1, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    kappa = np.nan_to_num(kappa, nan=0.0, posinf=0.0)
    kappa = np.maximum(kappa[:-1], kappa[1:])  # the larger at each probe segment's ends
    with np.errstate(divide="ignore"):
        h = np.minimum(step, np.sqrt(8 * tolerance / kappa))
    needed = np.concatenate([[0.0], np.cumsum(seg / h)])  # chords needed up to each probe
    count = max(1, math.ceil(needed[-1]))
    length = float(seg.sum())
    if count > most:
        raise ValueError(count, length)
    at = np.concatenate([[0.0], np.interp(np.arange(1, count + 1) * needed[-1] / count,
                                          needed, u)])
    at[-1] = top
    while True:  # halve the chords still too far or too long (one without probes is not)
        ends = evaluate(points, weights, order, at)
        bad = (_chord_errors(probe, u, at, ends) > tolerance) \
            | (np.linalg.norm(np.diff(ends, axis=0), axis=1) > step)
        if not bad.any():
            return ends[1:]
        k = np.flatnonzero(bad)
        if len(at) - 1 + len(k) > most:
            raise ValueError(len(at) - 1 + len(k), length)
        at = np.insert(at, k + 1, 0.5 * (at[k] + at[k + 1]))
