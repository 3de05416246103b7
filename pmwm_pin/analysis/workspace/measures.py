"""Evaluation of workspace points: every joint range, both singularity measures, clearances.

The paper's section 3.3 and Fig. 3.
A point is the platform centre O3 in {0} [m]; the platform orientation follows from it (the
central axis points at O3) and the tool is held at the working orientation R06 = Ry(45°), so
every joint of the closed chain, wrist included, is a function of the point.

Constraints of a point (:data:`CONSTRAINTS`): the lower and upper bound of every joint range
(leg lengths, Table II's spherical, universal and central ranges, the central slide, the
wrist), two singularity thresholds, and self-collision:

- ``parallel singularity``: σ_min of the legs' positional Jacobian ∂(l1, l2, l3)/∂O3
  (dimensionless: the smallest leg-length rate per unit speed of O3; 1/σ_min bounds how
  much a force on the platform is amplified in the legs) below ``sigma_threshold``;
- ``wrist singularity``: σ_min of the matrix of the three wrist axes, √(1 - |cos θ5|), below
  ``sigma_threshold`` (J_c is singular exactly when this vanishes: det J_c ∝ sin θ5);
- ``self-collision``: coal through Pinocchio with the SRDF pairs, at the closed configuration.

Margins are made comparable as *first-order distances* to each constraint's boundary:
``margin / |∇ margin|`` [m], the gradient by forward differences (step 10 µm). The smallest is
the point's *clearance*; the constraint that gives it *binds* there (negative: violated).

Two independent routes for the workspace: :func:`sweep` classifies a dense grid of points,
:func:`sections` follows Gosselin: in each plane, along rays from the z0 axis, the boundary of
the intersection of all constraint regions is found by bisection (to 1e-9 m).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmwm_pin.model.backends import CHUNK, ArrayMath, wrap
from pmwm_pin.model.equations import Geometry, platform_joints
from pmwm_pin.model.joints import COLUMN, JOINT_NAMES
from pmwm_pin.model.screws import sigma_min_3x3
from pmwm_pin.support.processes import signals_deferred, worker_init
from pmwm_pin.task import DEFAULT_TASK, working_rotation

#: Names of the constraints, in the order of the ``binding`` indices.
CONSTRAINTS: tuple[str, ...] = tuple(
    f"{name} {side}" for name in JOINT_NAMES for side in ("lower", "upper")
) + ("parallel singularity", "wrist singularity", "self-collision")
COLLISION = CONSTRAINTS.index("self-collision")
#: Rows of :func:`point_measures`: the joints in ``JOINT_NAMES`` order, then the two measures.
N_JOINTS = len(JOINT_NAMES)
PARALLEL, WRIST = N_JOINTS, N_JOINTS + 1
N_MEASURES = N_JOINTS + 2
#: Rows of :func:`raw_margins` (the constraints but self-collision, in CONSTRAINTS order).
LOWER = slice(CONSTRAINTS.index(f"{JOINT_NAMES[0]} lower"), 2 * N_JOINTS, 2)
UPPER = slice(CONSTRAINTS.index(f"{JOINT_NAMES[0]} upper"), 2 * N_JOINTS, 2)
JOINT_ROWS = slice(0, 2 * N_JOINTS)
PARALLEL_ROW = CONSTRAINTS.index("parallel singularity")
WRIST_ROW = CONSTRAINTS.index("wrist singularity")
FD_STEP = 1e-5  #: forward-difference step for the margin gradients [m]


# ---------------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class Problem:
    """Everything a point evaluation needs (picklable, for worker processes).

    Attributes:
        geometry: design geometry.
        lower, upper: (24,) joint ranges in ``JOINT_NAMES`` order.
        tool_rotation: (3, 3) tool orientation R06 held at every point.
        sigma_threshold: singularity threshold on the scaled σ_min (dimensionless).
    """

    geometry: Geometry
    lower: np.ndarray
    upper: np.ndarray
    tool_rotation: np.ndarray
    sigma_threshold: float = DEFAULT_TASK.sigma_threshold

    @classmethod
    def from_robot(cls, robot, *, tool_rotation: np.ndarray | None = None,
                   sigma_threshold: float = DEFAULT_TASK.sigma_threshold) -> Problem:
        """The problem of a loaded robot at the working orientation (or ``tool_rotation``)."""
        rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation, float)
        return cls(robot.geometry, robot.lower.copy(), robot.upper.copy(), rot,
                   float(sigma_threshold))


def point_measures(prob: Problem, pts: np.ndarray) -> np.ndarray:
    """The joint values and the two singularity measures (N_MEASURES, n) of points (3, n)."""
    g = prob.geometry
    r = tuple(float(x) for x in prob.tool_rotation.ravel())
    out = np.empty((N_MEASURES, pts.shape[1]))
    out[:N_JOINTS], k = platform_joints(ArrayMath, g, pts, r, rates=True)
    t3 = out[COLUMN["central_slide"]]
    # σ_min of ∂l/∂O3 (dimensionless): K's θ1 column over θ3 cos θ2, its θ2 column over θ3
    scale = (t3 * np.cos(out[COLUMN["central_uy"]]), t3, 1.0)
    out[PARALLEL] = sigma_min_3x3([x / scale[j % 3] for j, x in enumerate(k)])
    out[WRIST] = np.sqrt(np.maximum(1.0 - np.abs(np.cos(out[COLUMN["wrist_pitch"]])), 0.0))
    return out


def raw_margins(prob: Problem, measures: np.ndarray) -> np.ndarray:
    """Raw margins (n_constraints - 1, n) from :func:`point_measures`: ≥ 0 where satisfied.

    Joint bounds in m or rad, singularity measures minus the threshold (dimensionless); the
    self-collision row is not included (coal is called separately).
    """
    out = np.empty((len(CONSTRAINTS) - 1, measures.shape[1]))
    out[LOWER] = measures[:N_JOINTS] - prob.lower[:, None]
    out[UPPER] = prob.upper[:, None] - measures[:N_JOINTS]
    out[PARALLEL_ROW] = measures[PARALLEL] - prob.sigma_threshold
    out[WRIST_ROW] = measures[WRIST] - prob.sigma_threshold
    return out


#: rows of :func:`point_measures` that can jump by 2π (the two roll angles, ranges ±π)
_ROLL_ROWS = [COLUMN["wrist_roll"], COLUMN["tool_roll"]]


@dataclass
class Evaluation:
    """Evaluation of N points (arrays of shape (N,), except ``distances``).

    Attributes:
        clearance: smallest first-order distance to a constraint boundary [m]; < 0: violated.
        binding: index in :data:`CONSTRAINTS` of the constraint giving the clearance.
        reachable: every joint within its range.
        singular: below a singularity threshold (parallel or wrist).
        sigma_parallel, sigma_wrist: the two scaled singularity measures.
        distances: (n_constraints - 1, N) first-order distances per constraint [m], when asked.
        box: when the points are samples of boxes (``half``), the smallest over the
            constraints of margin / Σ_i |∂margin/∂x_i| h_i (dimensionless): the first-order
            fraction of the way to a boundary that the box's farthest corner goes.
    """

    clearance: np.ndarray
    binding: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray
    sigma_parallel: np.ndarray
    sigma_wrist: np.ndarray
    distances: np.ndarray | None = None
    box: np.ndarray | None = None

    @property
    def feasible(self) -> np.ndarray:
        """Reachable and away from singularities (self-collision is checked separately)."""
        return self.clearance >= 0

    def part(self, which) -> Evaluation:
        """The evaluation of the points ``which`` (an index or a slice of them)."""
        return Evaluation(*(None if (v := getattr(self, f)) is None else v[..., which]
                            for f in Evaluation.__dataclass_fields__))

    def binding_names(self) -> np.ndarray:
        """Names of the binding constraints."""
        return np.array(CONSTRAINTS)[self.binding]


def moved_points(pts: np.ndarray) -> np.ndarray:
    """Points (3, n) moved by FD_STEP along x, then y, then z: (3, 3n), for one call."""
    n = pts.shape[1]
    shifted = np.tile(pts, 3)
    for axis in range(3):
        shifted[axis, axis * n:(axis + 1) * n] += FD_STEP
    return shifted


def _evaluate_chunk(prob: Problem, pts: np.ndarray, keep: bool,
                    v0: np.ndarray | None = None, half: np.ndarray | None = None,
                    moved: np.ndarray | None = None) -> tuple:
    with np.errstate(all="ignore"):
        v0 = point_measures(prob, pts) if v0 is None else v0
        n = pts.shape[1]
        if moved is None:
            moved = point_measures(prob, moved_points(pts))
        diff = moved.reshape(N_MEASURES, 3, n) - v0[:, None, :]
        diff[_ROLL_ROWS] = wrap(diff[_ROLL_ROWS])  # a jump of 2π is not motion
        norm = np.sqrt(np.einsum("mkn,mkn->mn", diff, diff)) / FD_STEP
        m0 = raw_margins(prob, v0)
        dist = _first_order(m0, norm)
        box = None
        if half is not None:  # Σ_i |∂v/∂x_i| h_i per measure: how far the box's corners go
            reach = np.einsum("mkn,kn->mn", np.abs(diff), half) / FD_STEP
            box = _first_order(m0, reach).min(axis=0, initial=np.inf)
    clearance, binding = column_min(dist)
    reachable = (m0[JOINT_ROWS] >= 0).all(axis=0)
    return (clearance, binding.astype(np.int16), reachable,
            (m0[PARALLEL_ROW] < 0) | (m0[WRIST_ROW] < 0), v0[PARALLEL], v0[WRIST],
            dist.astype(np.float32) if keep else None, box)


def _first_order(margins: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """First-order distances margins / rate (NaN margins -inf, 0/0 +inf).

    ``margins``: rows of :func:`raw_margins`; ``rate``: rows of :func:`point_measures` (a
    joint's two bounds share its rate).
    """
    n = margins.shape[1]
    out = np.empty(margins.shape)  # C order: the views below write into it
    np.divide(margins[JOINT_ROWS].reshape(N_JOINTS, 2, n), rate[:N_JOINTS, None],
              out=out[JOINT_ROWS].reshape(N_JOINTS, 2, n))
    np.divide(margins[PARALLEL_ROW:WRIST_ROW + 1], rate[PARALLEL:WRIST + 1],
              out=out[PARALLEL_ROW:WRIST_ROW + 1])
    out[~np.isfinite(margins)] = -np.inf  # NaN joint values: outside every range
    out[np.isnan(out)] = np.inf  # 0/0: a constraint the point does not move
    return out


def evaluate_serial(prob: Problem, points: np.ndarray, keep: bool,
                    measures: np.ndarray | None = None, half: np.ndarray | None = None,
                    moved: np.ndarray | None = None) -> Evaluation:
    """:func:`evaluate` in one process; ``measures`` (N_MEASURES, N) of the points, if known.

    ``half`` (N, 3): the half-extents [m] of boxes about the points, to return
    :attr:`Evaluation.box`. ``moved`` (N_MEASURES, 3N): the measures of
    :func:`moved_points` of the points, if known.
    """
    n = len(points)

    def chunk(s: int) -> Evaluation:
        e = min(s + CHUNK, n)
        return Evaluation(*_evaluate_chunk(
            prob, points[s:e].T.copy(), keep,
            None if measures is None else measures[:, s:e],
            None if half is None else half[s:e].T.copy(),
            None if moved is None else np.hstack([moved[:, k * n + s:k * n + e]
                                                  for k in range(3)])))

    parts = [chunk(s) for s in range(0, len(points), CHUNK)]
    if len(parts) == 1:
        return parts[0]
    return concatenate(parts or [Evaluation(*_evaluate_chunk(
        prob, np.zeros((3, 0)), keep, None, None if half is None else np.zeros((3, 0))))])


def _worker(args):
    prob, points, keep = args
    return evaluate_serial(prob, points, keep)


def evaluate(prob: Problem, points: np.ndarray, *, distances: bool = False,
             workers: int | None = None) -> Evaluation:
    """Evaluate every constraint but self-collision at points ``points`` (N, 3) [m].

    Args:
        prob: the problem (design, ranges, tool orientation, thresholds).
        points: (N, 3) platform centres O3 in {0}.
        distances: also return the per-constraint distances (memory: 200 bytes a point).
        workers: processes to use (default: every core for N ≥ 200,000, else one).
    """
    pts = np.ascontiguousarray(points, dtype=float)
    n = len(pts)
    if workers is None:
        workers = (os.cpu_count() or 1) if n >= 200_000 else 1
    if workers <= 1 or n < 2 * CHUNK:
        return evaluate_serial(prob, pts, distances)
    bounds = np.linspace(0, n, workers + 1).astype(int)
    jobs = [(prob, pts[a:b], distances) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    # workers ignore Ctrl-C and die with this process; leaving the block ends them at once.
    # The forks run Python's at-fork callbacks, where a signal is printed, not raised: held.
    with signals_deferred():
        pool = mp.get_context("fork").Pool(workers, initializer=worker_init,
                                           initargs=(os.getpid(),))
    with pool:
        return concatenate(pool.map(_worker, jobs))


def concatenate(parts: Sequence[Evaluation]) -> Evaluation:
    """One evaluation from the evaluations of consecutive blocks of points."""
    return Evaluation(*(np.concatenate([getattr(p, f) for p in parts], axis=-1)
                        if getattr(parts[0], f) is not None else None
                        for f in Evaluation.__dataclass_fields__))


def point_measures_batch(prob: Problem, pts: np.ndarray) -> np.ndarray:
    """:func:`point_measures` of points ``pts`` (3, n), in cache-sized chunks."""
    out = np.empty((N_MEASURES, pts.shape[1]))
    with np.errstate(all="ignore"):
        for s in range(0, pts.shape[1], CHUNK):
            out[:, s:s + CHUNK] = point_measures(prob, np.ascontiguousarray(pts[:, s:s + CHUNK]))
    return out


def feasibility(prob: Problem, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest raw margin (continuous; ≥ 0 where feasible) and its constraint.

    Of points ``pts`` (3, n).
    """
    return smallest_margin(prob, point_measures_batch(prob, pts))


def violated(prob: Problem, measures: np.ndarray) -> np.ndarray:
    """(n,) bools from :func:`point_measures`: a constraint but self-collision is violated.

    Exactly where :func:`smallest_margin` is negative (a joint outside its range, a
    singularity measure below its threshold, or a value that is not finite), by comparisons
    alone: the joint ranges are finite (a design's validation), so no margin is formed.
    """
    j = measures[:N_JOINTS]
    ok = ((j >= prob.lower[:, None]) & (j <= prob.upper[:, None])).all(axis=0)
    s = measures[PARALLEL:WRIST + 1]
    return ~(ok & ((s >= prob.sigma_threshold) & (s < np.inf)).all(axis=0))


def violations(prob: Problem, measures: np.ndarray) -> np.ndarray:
    """(n,) the smallest raw margin where a constraint is violated (< 0), +inf elsewhere.

    :func:`smallest_margin` of the violating points only (the others are never compared:
    a violation is looked for, and the most violated point).
    """
    bad = violated(prob, measures)
    out = np.full(measures.shape[1], np.inf)
    if bad.any():
        out[bad] = smallest_margin(prob, measures[:, bad])[0]
    return out


def smallest_margin(prob: Problem, measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`feasibility` from the :func:`point_measures` of the points."""
    m = raw_margins(prob, measures)
    m[~np.isfinite(m)] = -np.inf
    return column_min(m)


def column_min(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest entry of each column of ``a`` (no NaN) and the first row holding it.

    ``np.argmin(a, axis=0)``'s answer, at a third less time for this module's (rows, N)
    arrays (a column reduction, then a first-true search, instead of a strided argmin).
    """
    low = a.min(axis=0)
    return low, (a == low).argmax(axis=0)
