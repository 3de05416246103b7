"""The dense sweep: a grid over the region that holds every reachable O3, classified."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis.workspace.measures import (
    COLLISION,
    Evaluation,
    Problem,
    concatenate,
    evaluate,
)
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.task import DEFAULT_TASK


@dataclass
class Sweep:
    """A dense grid over the candidate region, classified.

    Attributes:
        axes: the grid's x, y, z coordinates [m] (1-D arrays).
        spacing: grid spacing [m].
        evaluation: per-point evaluation, in C order of (x, y, z).
        collision: per-point self-collision (False where not checked: unreachable points).
        volume: volume of the feasible set (reachable, not singular, no collision) [m³].
    """

    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    spacing: float
    evaluation: Evaluation
    collision: np.ndarray
    volume: float

    @property
    def points(self) -> np.ndarray:
        """(N, 3) grid points."""
        return grid_points(self.axes)

    @property
    def feasible(self) -> np.ndarray:
        """Feasible points: reachable, not singular, collision-free."""
        return self.evaluation.feasible & ~self.collision


def candidate_box(design) -> tuple[tuple[float, float], tuple[float, float]]:
    """Bounds ((-R, R), (z_lo, z_hi)) [m] that contain every reachable O3 of ``design``.

    P_i lies within l_max of B_i (in the base plane, |B_i| = r_B) and O3 within r_P of P_i, so
    the depth of O3 is at most l_max + r_P and |O3| ≤ r_B + l_max + r_P; the central U joint
    keeps |θ1|, |θ2| in its range, so |x|, |y| ≤ |O3| sin(max |central U|).
    """
    depth = design.l_max + design.r_P
    tilt = max(abs(a) for a in design.central_u_range)
    half = (depth + design.r_B) * math.sin(min(tilt, math.pi / 2)) + 0.02
    return (-half, half), (0.0, depth)


MAX_SWEEP_POINTS = 20_000_000  #: largest dense sweep (about 2 GB of results)


def sweep_axes(design, spacing: float, name: str = "spacing") -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
    """The x, y, z axes [m] of the dense sweep of ``design`` at ``spacing`` [m], checked.

    Raises:
        InvalidInput: ``spacing`` is not a positive number, leaves fewer than 2 points on an
            axis of :func:`candidate_box`, or gives more than :data:`MAX_SWEEP_POINTS`
            (the count is estimated before anything is allocated).
    """
    from pmwm_pin.validation import real

    spacing = real(name, spacing, 0.0, math.inf, lo_open=True)
    (lo, hi), (zlo, zhi) = candidate_box(design)
    largest = min(hi - lo, zhi - zlo) / 2
    if spacing > largest:
        raise InvalidInput(name, f"{spacing:g} m leaves fewer than 2 grid points on an "
                           f"axis of the {hi - lo:.2f} x {hi - lo:.2f} x {zhi - zlo:.2f} m "
                           f"box; at most {largest:.3f} m")
    n_xy, n_z = math.floor((hi - lo) / spacing) + 1, math.ceil((zhi - zlo) / spacing)
    count = n_xy * n_xy * n_z
    if count > MAX_SWEEP_POINTS:
        finest = ((hi - lo) ** 2 * (zhi - zlo) / MAX_SWEEP_POINTS) ** (1 / 3)
        raise InvalidInput(name, f"{spacing:g} m gives {count:.3g} grid points, more than "
                           f"{MAX_SWEEP_POINTS:.0e}; use a spacing of at least {finest:.4f} m")
    return (np.arange(lo, hi + 1e-12, spacing), np.arange(lo, hi + 1e-12, spacing),
            np.arange(zlo + spacing / 2, zhi, spacing))


def grid_points(axes) -> np.ndarray:
    """(N, 3) points of the grid with 1-D ``axes`` (x, y, z), C order."""
    x, y, z = np.meshgrid(*axes, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def sweep(robot, *, spacing: float = DEFAULT_TASK.sweep_spacing, collision: bool = True,
          sigma_threshold: float = DEFAULT_TASK.sigma_threshold, workers: int | None = None,
          progress: bool = False) -> Sweep:
    """Classify a dense grid of spacing ``spacing`` [m] over :func:`candidate_box`.

    Self-collision (coal, both cores) is checked at the reachable, non-singular points.
    """
    from pmwm_pin.model.collision import in_collision_batch

    axes = sweep_axes(robot.design, spacing)
    pts = grid_points(axes)
    prob = Problem.from_robot(robot, sigma_threshold=sigma_threshold)
    from tqdm import tqdm

    blocks = tqdm(range(0, len(pts), 500_000), desc="workspace sweep", unit="block",
                  leave=False, disable=not progress)
    ev = concatenate([evaluate(prob, pts[s:s + 500_000], workers=workers) for s in blocks])
    coll = np.zeros(len(pts), dtype=bool)
    if collision:
        idx = np.flatnonzero(ev.feasible)
        coll[idx] = in_collision_batch(robot, platform_configurations(robot, pts[idx]),
                                       progress=progress)
        ev.binding[coll] = COLLISION
    feasible = ev.feasible & ~coll
    return Sweep(axes, spacing, ev, coll, float(feasible.sum()) * spacing**3)
