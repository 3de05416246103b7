"""Whether the desired cylinder fits at one centre depth: adaptive cells, certified samples."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pmwm_pin.analysis.workspace.measures import (
    CONSTRAINTS,
    Problem,
    evaluate,
    evaluate_serial,
    moved_points,
    point_measures_batch,
    violations,
)
from pmwm_pin.analysis.workspace.sweep import grid_points
from pmwm_pin.model.backends import CHUNK
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.task import DEFAULT_TASK


@dataclass
class CylinderCheck:
    """Whether the desired cylinder at one centre depth fits.

    Attributes:
        depth: centre depth z_c [m].
        fits: the cylinder is verified to fit: every cell is certified (no constraint
            boundary crosses it, to first order, with a safety factor 1.25; see
            :func:`check_cylinder`) and no sample collides. A cylinder with a violation, or
            with a cell of the finest size that could not be certified (``unresolved``),
            does not fit.
        clearance: smallest clearance over the samples [m] (negative: a violation).
        worst_point: (3,) sample with that clearance.
        binding: the constraint giving it.
        samples: number of points evaluated.
        unresolved: cells of the finest spacing whose sample is feasible but closer than the
            cell size to a boundary (a violation, if any, is within that cell).
        distances: per constraint, the smallest first-order distance over the samples [m];
            at the working depth also "self-collision", the smallest distance between the
            bodies of an active collision pair on 40 mm samples [m].
        collision_pair: the links of that smallest distance.
    """

    depth: float
    fits: bool
    clearance: float
    worst_point: np.ndarray
    binding: str
    samples: int
    unresolved: int
    distances: dict[str, float] = field(default_factory=dict)
    collision_pair: tuple[str, str] | None = None


SAFETY = 1.25  #: safety factor on the first-order reach of a cell (see check_cylinder)
#: self-collision is sampled at the samples of cells at least this long [m] (bodies keep
#: centimetres apart: the finest cells near a joint-range boundary add nothing to it)
COLLISION_CELL = 0.005
#: self-collision is sampled at least this densely [m]: a certified cell longer than it
#: gives coal the projected centres of its sub-cells of at most this size
COLLISION_SPACING = 0.04
#: levels of at most this many samples evaluate the gradients' moved points in the same call
#: as the samples (a call's fixed cost, ~0.3 ms, is then paid once; a violating level wastes
#: at most this many gradients)
FUSED = CHUNK // 4


def check_cylinder(robot, prob: Problem, depth: float, *, radius: float = DEFAULT_TASK.radius,
                   height: float = DEFAULT_TASK.height, coarse: float = 0.04,
                   finest: float = DEFAULT_TASK.resolution,
                   collision: bool = True) -> CylinderCheck:
    """Check the cylinder (``radius``, ``height``, axis z0, centre depth ``depth``) [m].

    Adaptive cells: the cylinder's bounding box is cut into cells of about ``coarse`` [m];
    each cell is represented by its centre projected onto the cylinder (every point of the
    cylinder in the cell lies within the cell's half-diagonal ρ of it, and within h_i =
    s_i / 2 + |centre_i - sample_i| of it along axis i). A sample with negative clearance
    is a violation: the cylinder does not fit. A sample certifies its cell when, for every
    constraint, its margin m is at least 1.25 × how far it can fall over the cell to first
    order: either m / |∇m| ≥ 1.25 ρ (the ball) or m ≥ 1.25 Σ_i |∂m/∂x_i| h_i (the box,
    which a thin slab's flat cells pass long before the ball: their height, not their
    width, faces the nearby boundary). Other cells are halved along their long axes
    (:func:`split_cells`), down to ``finest``.
    Self-collision is checked by coal at the samples of every cell of at least 5 mm
    (:data:`COLLISION_CELL`; in one batch, once the joint ranges and singularity thresholds
    hold everywhere); a cell accepted while longer than 40 mm gives coal the samples of its
    sub-cells of at most 40 mm instead (:data:`COLLISION_SPACING`), so coarse cells sample
    self-collision as densely as 40 mm ones.
    """
    return check_cylinders(robot, prob, [(depth, height)], radius=radius, coarse=coarse,
                           finest=finest, collision=collision)[0]


@dataclass
class _Cells:
    """The refinement of one cylinder of :func:`check_cylinders`."""

    depth: float
    centres: np.ndarray
    size: np.ndarray
    total: int = 0
    unresolved: int = 0
    worst: tuple = (math.inf, np.zeros(3), "")
    dmin: np.ndarray = field(default_factory=lambda: np.full(len(CONSTRAINTS) - 1, np.inf))
    checked: list = field(default_factory=list)
    result: CylinderCheck | None = None
    dive: int = 0

    def take(self, samples: np.ndarray, ev, finest: float, radius: float) -> None:
        """Record the evaluation ``ev`` of this level's ``samples``; split the open cells."""
        self.total += len(samples)
        self.dmin = np.minimum(self.dmin, ev.distances.min(axis=1, initial=np.inf))
        k = int(np.argmin(ev.clearance))
        if ev.clearance[k] < self.worst[0]:
            self.worst = (float(ev.clearance[k]), samples[k], CONSTRAINTS[ev.binding[k]])
        rho = 0.5 * float(np.linalg.norm(self.size))
        shut = (ev.clearance >= SAFETY * rho) | (ev.box >= SAFETY)
        open_cells = self.centres[~shut]
        if self.dive:  # a dive splits only its most nearly crossed open cells
            if len(open_cells) > self.dive:
                open_cells = open_cells[np.argpartition(ev.box[~shut], self.dive)[:self.dive]]
        elif self.size.max() > COLLISION_SPACING * (1 + 1e-9):  # the open ones are split
            self.checked.append(sub_samples(self.centres[shut], self.size, radius))
        elif self.size.max() >= COLLISION_CELL * (1 - 1e-9):
            self.checked.append(samples)
        if self.size.max() <= finest * (1 + 1e-9):
            self.unresolved += len(open_cells)
            self.centres = open_cells[:0]
        else:
            self.centres, self.size = split_cells(open_cells, self.size, finest)

    def finish(self, fits: bool) -> None:
        self.result = CylinderCheck(self.depth, fits, *self.worst, self.total, self.unresolved,
                                    named_distances(self.dmin))


def check_cylinders(robot, prob: Problem, cylinders, *, radius: float = DEFAULT_TASK.radius,
                    coarse: float = 0.04, finest: float = DEFAULT_TASK.resolution,
                    collision: bool = True,
                    dive: int | Sequence[int] = 0) -> list[CylinderCheck]:
    """:func:`check_cylinder` of several cylinders ((depth, height) pairs [m]) at once.

    Their cells are refined level by level together, in one evaluation a level (a level's
    fixed cost is paid once), and their self-collision samples go to coal in one batch;
    each result is the one :func:`check_cylinder` gives alone (but for a dive's, below).

    ``dive`` (an int, or one per cylinder): a cylinder with dive k > 0 is first refined
    through only the k open cells of smallest box ratio a level. A dive that meets a
    violation, or a cell of the finest size it cannot certify, is the check: the full
    refinement would split the same cells down to it, so the cylinder does not fit (its
    worst sample is the dive's). Otherwise the cylinder is checked in full, from the level
    after its dive ended, in step with the others. Cheap where a check is likely to fail (a
    band end's last slabs), wasted where it fits.
    """
    dives = [dive] * len(cylinders) if isinstance(dive, int) else list(dive)
    states = [_start(d, h, radius, coarse, k) for (d, h), k in zip(cylinders, dives, strict=True)]
    # the dives and the full refinements go level by level together; a dive that ends
    # undecided starts its cylinder's full refinement at the next level
    while live := _live(states):
        _level(prob, live, radius, finest)
        for i in _undecided_dives(states):
            states[i] = _start(*cylinders[i], radius, coarse)
    _conclude(robot, prob, states, collision)
    return [c.result for c in states]


def _start(depth: float, height: float, radius: float, coarse: float, dive: int = 0) -> _Cells:
    """The first cells of the cylinder at ``depth`` [m] of ``height`` [m]."""
    return _Cells(float(depth), *cylinder_cells(depth, radius, height, coarse), dive=dive)


def _conclude(robot, prob: Problem, states: list[_Cells], collision: bool) -> None:
    """The verdict of every cylinder the refinement left open: unresolved, colliding or fit."""
    for c in _open(states):
        if c.unresolved:  # not verified: the worst cell may violate
            c.finish(False)
    if collision:
        _collide(robot, prob, [c for c in _open(states) if c.checked])
    for c in _open(states):
        c.finish(True)


def _open(states: list[_Cells]) -> list[_Cells]:
    """The cylinders not decided yet."""
    return [c for c in states if c.result is None]


def _live(states: list[_Cells]) -> list[_Cells]:
    """The undecided cylinders that still have cells to refine."""
    return [c for c in _open(states) if len(c.centres)]


def _undecided_dives(states: list[_Cells]) -> list[int]:
    """Indices of the dives that ran out of cells without a verdict."""
    return [i for i, c in enumerate(states)
            if c.dive and c.result is None and not len(c.centres) and not c.unresolved]


def _level(prob: Problem, live: list[_Cells], radius: float, finest: float) -> None:
    """One level of refinement of every live cylinder, in one evaluation."""
    parts = []
    for c in live:
        c.centres, samples = project_cells(c.centres, c.size, radius)
        parts.append(samples)
    samples = np.vstack(parts)
    measures, moved = _measured(prob, samples)
    raw = violations(prob, measures)  # cheap: no gradients, margins only where violated
    ends = np.cumsum([0] + [len(p) for p in parts])
    spans = list(zip(live, ends[:-1], ends[1:], strict=True))
    bad = [(c, a + int(np.argmin(raw[a:b])), b - a) for c, a, b in spans if (raw[a:b] < 0).any()]
    keep = [(c, a, b) for c, a, b in spans if b > a and not (raw[a:b] < 0).any()]
    if bad:  # a violating sample: no need to refine; evaluated together, measures known
        _settle(prob, samples, measures, moved, bad)
    if keep:
        _refine(prob, samples, measures, moved, keep, finest, radius)


def _measured(prob: Problem, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """The measures of ``samples`` and, for few of them, of their moved copies (one call)."""
    n, pts = len(samples), samples.T.copy()
    if n > FUSED:
        return point_measures_batch(prob, pts), None
    both = point_measures_batch(prob, np.hstack([pts, moved_points(pts)]))
    return both[:, :n], both[:, n:]


def _moved_of(moved: np.ndarray | None, n: int, idx: np.ndarray) -> np.ndarray | None:
    """The moved copies of samples ``idx`` among ``n`` (None when they were not measured)."""
    return None if moved is None else moved[:, np.concatenate([idx, idx + n, idx + 2 * n])]


def _settle(prob: Problem, samples: np.ndarray, measures: np.ndarray, moved, bad: list) -> None:
    """The cylinders that met a violating sample: each its violation, evaluated together."""
    k = np.array([j for _, j, _ in bad])
    ev = evaluate_serial(prob, samples[k], True, measures[:, k],
                         moved=_moved_of(moved, len(samples), k))
    for j, (c, _, count) in enumerate(bad):
        c.result = _violation(c.depth, samples[k[j]], ev.part(j), c.total + count,
                              c.unresolved)


def _refine(prob: Problem, samples: np.ndarray, measures: np.ndarray, moved, keep: list,
            finest: float, radius: float) -> None:
    """The clean cylinders: their samples evaluated with reaches, their cells split or kept."""
    idx = np.concatenate([np.arange(a, b) for _, a, b in keep])
    # each point of the cylinder in a cell lies within the cell's half-size, plus the
    # sample's offset from the centre, of the sample along each axis
    half = np.vstack([c.size / 2 + np.abs(c.centres - samples[a:b]) for c, a, b in keep])
    ev = evaluate_serial(prob, samples[idx], True, measures[:, idx], half=half,
                         moved=_moved_of(moved, len(samples), idx))
    start = 0
    for c, a, b in keep:
        c.take(samples[a:b], ev.part(slice(start, start + b - a)), finest, radius)
        start += b - a


def _collide(robot, prob: Problem, cylinders: list[_Cells]) -> None:
    """Self-collision at the samples of the cells ≥ 5 mm of ``cylinders``, in one coal batch."""
    from pmwm_pin.model.collision import in_collision_batch

    if not cylinders:
        return
    samples = [np.vstack(c.checked) for c in cylinders]
    hit = in_collision_batch(robot, platform_configurations(
        robot, np.vstack(samples), tool_rotation=prob.tool_rotation))
    ends = np.cumsum([0] + [len(p) for p in samples])
    for c, p, a, b in zip(cylinders, samples, ends[:-1], ends[1:], strict=True):
        if hit[a:b].any():
            c.worst = (-math.inf, p[int(np.argmax(hit[a:b]))], "self-collision")
            c.finish(False)


def split_cells(centres: np.ndarray, size: np.ndarray,
           finest: float) -> tuple[np.ndarray, np.ndarray]:
    """Halve cells (centres (M, 3), common size (3,)) along their long axes.

    An axis is cut when it is longer than ``finest`` and than half the longest one (a thin
    slab's cells are cut in x and y only, until they are about as tall as wide).
    """
    cut = (size > finest * (1 + 1e-9)) & (size > 0.5 * size.max() * (1 + 1e-9))
    size = np.where(cut, size / 2, size)
    return (centres[:, None, :] + (_signs(*cut.tolist()) * size / 2)[None]).reshape(-1, 3), size


@functools.cache
def _signs(*cut: bool) -> np.ndarray:
    """The (children, 3) sign patterns of a cell's children: ±1 along the axes ``cut``."""
    return np.array(np.meshgrid(*[(-1.0, 1.0) if c else (0.0,) for c in cut],
                                indexing="ij")).reshape(3, -1).T


def sub_samples(centres: np.ndarray, size: np.ndarray, radius: float) -> np.ndarray:
    """The samples of the sub-cells of at most :data:`COLLISION_SPACING` of cells (M, 3)."""
    n = np.maximum(np.ceil(size / COLLISION_SPACING - 1e-9), 1).astype(int)
    sub = size / n
    offsets = grid_points(tuple((np.arange(k) + 0.5) * d - s / 2
                                for k, d, s in zip(n, sub, size, strict=True)))
    return project_cells((centres[:, None, :] + offsets[None]).reshape(-1, 3), sub, radius)[1]


def cylinder_cells(depth: float, radius: float, height: float,
                    coarse: float) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, 3) and size (3,) of cells of about ``coarse`` [m] tiling the cylinder's box."""
    n_xy = max(1, math.ceil(2 * radius / coarse))
    n_z = max(1, math.ceil(height / coarse))
    size = np.array([2 * radius / n_xy, 2 * radius / n_xy, height / n_z])
    c = (np.arange(n_xy) + 0.5) * size[0] - radius
    cz = (np.arange(n_z) + 0.5) * size[2] + depth - height / 2
    return grid_points((c, c, cz)), size


def project_cells(centres: np.ndarray, size: np.ndarray,
             radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Keep the cells that meet the cylinder; their centres projected onto it (samples)."""
    # the nearest point of a cell's xy-rectangle must lie within the radius
    nx = np.maximum(np.abs(centres[:, 0]) - size[0] / 2, 0.0)
    ny = np.maximum(np.abs(centres[:, 1]) - size[1] / 2, 0.0)
    centres = centres[nx * nx + ny * ny <= radius * radius]
    r = np.hypot(centres[:, 0], centres[:, 1])
    scale = np.where(r > radius, radius / np.maximum(r, 1e-300), 1.0)
    return centres, centres * np.column_stack([scale, scale, np.ones_like(scale)])


def violation_checks(prob: Problem, depths, samples: np.ndarray, total: int,
                     unresolved: int) -> list[CylinderCheck]:
    """The failed checks of cylinders whose ``samples`` (K, 3) violate, in one evaluation."""
    ev = evaluate(prob, samples, distances=True, workers=1)
    return [_violation(depth, samples[j], ev.part(j), total, unresolved)
            for j, depth in enumerate(depths)]


def _violation(depth: float, sample: np.ndarray, ev, total: int,
               unresolved: int) -> CylinderCheck:
    """The failed check whose violating ``sample`` has the evaluation ``ev`` (one point)."""
    return CylinderCheck(float(depth), False, float(min(ev.clearance, -0.0)), sample,
                         CONSTRAINTS[ev.binding], total, unresolved,
                         named_distances(ev.distances))


def named_distances(dmin: np.ndarray) -> dict[str, float]:
    """Per-constraint distances (an array in :data:`CONSTRAINTS` order) by name, finite ones."""
    values = np.asarray(dmin, float).tolist()  # without self-collision, or with it
    return {name: v for name, v in zip(CONSTRAINTS, values, strict=False) if math.isfinite(v)}
