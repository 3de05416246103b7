"""The Pareto front of a search's records and its hypervolume."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pmwm_pin.tasks.optimize.space import OBJECTIVES


def minimized(records: Sequence[dict]) -> np.ndarray:
    """(N, 4) objectives of successful records in minimisation form (a maximum negated)."""
    sign = np.array([-1.0 if s == "max" else 1.0 for s in OBJECTIVES.values()])
    rows = [[r["objectives"][k] for k in OBJECTIVES] for r in records]
    return np.array(rows, float).reshape(-1, len(OBJECTIVES)) * sign


def nondominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``points`` (N, k) that no other row dominates (minimisation).

    In lexicographic order a row can be dominated only by rows before it, and a row
    dominated by a dominated row is dominated by what dominates that one: so each row is
    compared with the front kept so far alone (N × front comparisons, not N²).
    """
    points = np.asarray(points, float)
    keep = np.zeros(len(points), bool)
    front = np.empty_like(points)
    size = 0
    for i in np.lexsort(points.T[::-1]):
        p, f = points[i], front[:size]
        if not (np.all(f <= p, axis=1) & np.any(f < p, axis=1)).any():
            keep[i] = True
            front[size] = p
            size += 1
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


def _inside(records: Sequence[dict], ideal: Mapping[str, float],
            reference: Mapping[str, float]) -> np.ndarray:
    """Scaled points (N, 4) of the successful records that beat the reference everywhere."""
    ok = [r for r in records if r["status"] == "ok"]
    pts = np.maximum(scaled(minimized(ok), ideal, reference), 0.0)  # beyond the ideal: at it
    return pts[np.all(pts < 1.0, axis=1)]


def hypervolumes(records: Sequence[dict], marks: Sequence[int], ideal: Mapping[str, float],
                 reference: Mapping[str, float]) -> dict[int, float]:
    """The hypervolume of the first n records, for each n of ``marks``, in the scaled box.

    One front grows through the records (a point dominated once stays dominated), so each
    record is screened once, not once per mark. Values in [0, 1]; designs no better than
    the reference point on some objective add nothing.
    """
    from pymoo.indicators.hv import HV

    indicator = HV(ref_point=np.ones(len(OBJECTIVES)))
    front = np.zeros((0, len(OBJECTIVES)))
    out, done = {}, 0
    for n in sorted(set(marks)):
        front = np.vstack([front, _inside(records[done:n], ideal, reference)])
        front = front[nondominated(front)]
        done = n
        out[n] = float(indicator(front)) if len(front) else 0.0
    return out


def hypervolume(records: Sequence[dict], ideal: Mapping[str, float],
                reference: Mapping[str, float]) -> float:
    """The hypervolume of the successful records in the scaled box [0, 1]^4 (0 … 1)."""
    return hypervolumes(records, [len(records)], ideal, reference)[len(records)]


def history_marks(count: int, every: int = 100) -> list[int]:
    """Every ``every`` evaluations up to ``count``, and ``count`` itself (none for 0)."""
    return [n for n in [*range(every, count, every), count] if n]
