"""The first look at many depths: discs of the desired radius sampled without gradients.

:func:`prescreen` tells, cheaply, which discs z = const hold a violation (a real one: a
violating sample is never a false alarm); :func:`best_attempt` finds where the cylinder
misses least when it fits nowhere. :mod:`pmwm_pin.analysis.workspace.desired` uses both
before the certified checks of :mod:`pmwm_pin.analysis.workspace.cylinder`.
"""

from __future__ import annotations

import numpy as np

from pmwm_pin.analysis.workspace.cylinder import (
    CylinderCheck,
    cylinder_cells,
    named_distances,
    project_cells,
    violation_checks,
)
from pmwm_pin.analysis.workspace.measures import (
    CONSTRAINTS,
    Problem,
    evaluate,
    point_measures_batch,
    violations,
)
from pmwm_pin.task import cylinder_grid

#: The prescreen samples every FIRST_PASS-th sample of each disc first: a disc that violates
#: there is bad whatever its other samples hold (they are evaluated when its check is asked)
FIRST_PASS = 8


class Screen:
    """Discs z = const of the desired radius sampled without gradients (:func:`prescreen`).

    Attributes:
        levels: (L,) disc heights [m].
        bad: (L,) a sample of that disc violates a constraint.

    The check of a bad disc, its most violated sample evaluated with distances (depth: the
    level), is made when first asked for (:meth:`checks_of`; :attr:`checks`, every one).
    """

    def __init__(self, prob: Problem, pts: np.ndarray, raw: np.ndarray):
        """The discs' samples ``pts`` (L, M, 3) and what :func:`prescreen` found of them.

        ``raw`` (L, M): a sample's raw margin where violated, +inf where not, NaN where not
        yet sampled.
        """
        self.levels = pts[:, 0, 2].copy()
        self.bad = (raw < 0).any(axis=1)  # NaN (not yet sampled) is not a violation
        self._prob, self._pts, self._raw = prob, pts, raw
        self._checks: dict[int, CylinderCheck] = {}

    @property
    def checks(self) -> dict[int, CylinderCheck]:
        """The check of every bad disc, by level index."""
        return self.checks_of(np.flatnonzero(self.bad).tolist())

    def checks_of(self, indices) -> dict[int, CylinderCheck]:
        """The checks of the bad discs among level ``indices``, by index."""
        want = [k for k in indices if self.bad[k] and k not in self._checks]
        if want:
            rest = [k for k in want if np.isnan(self._raw[k]).any()]
            if rest:  # the samples the first pass left out (the same ones on every disc)
                cols = np.isnan(self._raw[rest[0]])
                self._raw[np.ix_(rest, cols)] = _violations(
                    self._prob, self._pts[rest][:, cols]).reshape(len(rest), -1)
            worst = np.argmin(self._raw[want], axis=1)
            checks = violation_checks(self._prob, self.levels[want], self._pts[want, worst],
                                      self._pts.shape[1], 0)
            self._checks.update(zip(want, checks, strict=True))
        return {k: self._checks[k] for k in indices if self.bad[k]}


def prescreen(prob: Problem, levels: np.ndarray, radius: float,
              coarse: float = 0.06) -> Screen:
    """Sample the discs at heights ``levels`` [m], all at once, for their violations.

    At the projected centres of ``coarse`` [m] cells, without gradients: a violating sample
    is a real violation; a clean disc may still hold one between its samples. Every
    :data:`FIRST_PASS`-th sample of every disc first, then the others of the discs still
    clean (a bad disc's others when its check is asked for).
    """
    levels = np.asarray(levels, float)
    cells, size = cylinder_cells(0.0, radius, coarse, coarse)
    _, disc = project_cells(cells, size, radius)
    pts = np.repeat(disc[None], len(levels), axis=0)
    pts[:, :, 2] = levels[:, None]
    raw = np.full((len(levels), len(disc)), np.nan)
    first = np.zeros(len(disc), dtype=bool)
    first[::FIRST_PASS] = True
    raw[:, first] = _violations(prob, pts[:, first]).reshape(len(levels), -1)
    clean = ~(raw[:, first] < 0).any(axis=1)
    if clean.any():
        raw[np.ix_(clean, ~first)] = _violations(prob, pts[clean][:, ~first]).reshape(
            clean.sum(), -1)
    return Screen(prob, pts, raw)


def _violations(prob: Problem, pts: np.ndarray) -> np.ndarray:
    """:func:`~pmwm_pin.analysis.workspace.measures.violations` of points (..., 3), flattened."""
    return violations(prob, point_measures_batch(prob, pts.reshape(-1, 3).T.copy()))


def best_attempt(prob: Problem, depths: np.ndarray, radius: float,
                  height: float, spacing: float = 0.02) -> CylinderCheck:
    """The depth where the cylinder misses least.

    The largest smallest clearance over a fixed grid of samples (every ``spacing`` [m], rim
    and faces included), without stopping at the first violation.
    """
    best = None
    for depth in depths:
        pts = cylinder_grid(depth, radius, height, spacing)
        ev = evaluate(prob, pts, distances=True, workers=1)
        k = int(np.argmin(ev.clearance))
        if best is None or ev.clearance[k] > best.clearance:
            best = CylinderCheck(float(depth), False, float(ev.clearance[k]), pts[k],
                                 CONSTRAINTS[ev.binding[k]], len(pts), 0,
                                 named_distances(ev.distances.min(axis=1)))
    return best
