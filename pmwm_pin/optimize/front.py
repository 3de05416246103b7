"""The Pareto front of a search's records and its hypervolume."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .space import OBJECTIVES


def minimized(records: Sequence[dict]) -> np.ndarray:
    """(N, 4) objectives of successful records in minimisation form (a maximum negated)."""
    sign = np.array([-1.0 if s == "max" else 1.0 for s in OBJECTIVES.values()])
    rows = [[r["objectives"][k] for k in OBJECTIVES] for r in records]
    return np.array(rows, float).reshape(-1, len(OBJECTIVES)) * sign


def nondominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``points`` (N, k) that no other row dominates (minimisation)."""
    keep = np.ones(len(points), bool)
    for i, p in enumerate(points):
        if keep[i]:
            dominated = np.all(p <= points, axis=1) & np.any(p < points, axis=1)
            keep &= ~dominated
    return keep


def pareto(records: Sequence[dict]) -> list[dict]:
    """The non-dominated successful records over every objective, by id."""
    ok = [r for r in records if r["status"] == "ok"]
    if not ok:
        return []
    mask = nondominated(minimized(ok))
    return sorted((r for r, m in zip(ok, mask, strict=True) if m), key=lambda r: r["id"])


def scaled(points: np.ndarray, ideal: Mapping[str, float],
           reference: Mapping[str, float]) -> np.ndarray:
    """Minimisation-form objectives scaled so that ``ideal`` is 0 and ``reference`` 1."""
    lo, hi = minimized([{"objectives": ideal}, {"objectives": reference}])
    return (points - lo) / (hi - lo)


def hypervolume(records: Sequence[dict], ideal: Mapping[str, float],
                reference: Mapping[str, float]) -> float:
    """The hypervolume of the successful records in the scaled box [0, 1]^4 (0 … 1).

    Designs no better than the reference point on some objective add nothing.
    """
    from pymoo.indicators.hv import HV

    ok = [r for r in records if r["status"] == "ok"]
    if not ok:
        return 0.0
    pts = np.maximum(scaled(minimized(ok), ideal, reference), 0.0)  # beyond the ideal: at it
    pts = pts[np.all(pts < 1.0, axis=1)]
    if not len(pts):
        return 0.0
    pts = pts[nondominated(pts)]
    return float(HV(ref_point=np.ones(pts.shape[1]))(pts))


def history(records: Sequence[dict], ideal: Mapping[str, float],
            reference: Mapping[str, float], every: int = 100) -> list[dict]:
    """The hypervolume after every ``every`` evaluations (records in evaluation order)."""
    marks = list(range(every, len(records), every)) + [len(records)]
    return [{"evaluations": n, "hypervolume": hypervolume(records[:n], ideal, reference)}
            for n in marks if n]
