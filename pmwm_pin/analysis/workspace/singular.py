"""Singularities against the workspace: the paper's claim "no singular points in it".

Both measures of :mod:`.measures` (the legs' ∂l/∂O3 for parallel singularities, the wrist's
axes for serial ones, each a dimensionless σ_min) over the desired cylinder and over the
swept box, and how far the nearest parallel singularity lies from the cylinder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis.workspace.measures import PARALLEL, WRIST, Problem, point_measures_batch
from pmwm_pin.analysis.workspace.sweep import Sweep
from pmwm_pin.model.backends import ArrayMath
from pmwm_pin.model.equations import platform_joints
from pmwm_pin.model.jacobian import singularity
from pmwm_pin.task import DEFAULT_TASK, cylinder_grid


@dataclass
class SingularityReport:
    """Where the singularity measures are small, for one design (SI units, frame {0}).

    Attributes:
        threshold: the σ_min threshold below which a point is singular.
        depth: the centre depth of the desired cylinder examined [m].
        min_sigma_parallel_desired, min_sigma_serial_desired: smallest σ_min over it.
        where_min_parallel, where_min_serial: the points O3 [m] where they occur.
        singular_points_desired: samples of the cylinder (every 10 mm) below the threshold.
        singular_points_workspace: reachable points of the sweep below it.
        nearest_parallel: the swept-box point (reachable or not) with σ_min of ∂l/∂O3 below
            the threshold nearest to the cylinder, or None when the box holds none.
        nearest_parallel_distance: its distance from the cylinder [m] (None: none in the box).
        min_sigma_parallel_box, where_min_parallel_box: the smallest parallel σ_min anywhere in
            the box (reachable or not) and its point.
        samples_desired: number of cylinder samples.
        min_sigma_J_desired, max_cond_J_desired: of the whole 6×6 J made dimensionless
            (:class:`pmwm_pin.model.jacobian.Singularity`), over the cylinder every 20 mm.
    """

    threshold: float
    depth: float
    min_sigma_parallel_desired: float
    min_sigma_serial_desired: float
    where_min_parallel: list[float]
    where_min_serial: list[float]
    singular_points_desired: int
    singular_points_workspace: int
    nearest_parallel: list[float] | None
    nearest_parallel_distance: float | None
    min_sigma_parallel_box: float
    where_min_parallel_box: list[float]
    samples_desired: int
    min_sigma_J_desired: float
    max_cond_J_desired: float

    def as_dict(self) -> dict:
        """The JSON-ready fields (``summary.json``'s ``singularity``)."""
        return dict(vars(self))


def distance_to_cylinder(points: np.ndarray, depth: float, radius: float,
                         height: float) -> np.ndarray:
    """Distance [m] of points (N, 3) from the solid cylinder on z0 centred at ``depth``."""
    radial = np.maximum(np.hypot(points[:, 0], points[:, 1]) - radius, 0.0)
    axial = np.maximum(np.abs(points[:, 2] - depth) - height / 2, 0.0)
    return np.hypot(radial, axial)


def singularity_report(prob: Problem, sweep: Sweep, depth: float, *,
                       radius: float = DEFAULT_TASK.radius, height: float = DEFAULT_TASK.height,
                       spacing: float = DEFAULT_TASK.peak_spacing) -> SingularityReport:
    """The singularity figures of the cylinder at ``depth`` and of the sweep ``sweep``."""
    pts = cylinder_grid(depth, radius, height, spacing)
    m = point_measures_batch(prob, pts.T.copy())
    par, ser = m[PARALLEL], m[WRIST]
    kp, ks = int(np.nanargmin(par)), int(np.nanargmin(ser))
    below = (par < prob.sigma_threshold) | (ser < prob.sigma_threshold)
    ev = sweep.evaluation
    box = sweep.points
    sig = np.where(np.isfinite(ev.sigma_parallel), ev.sigma_parallel, np.inf)
    singular = sig < prob.sigma_threshold
    nearest = dist = None
    if singular.any():
        d = distance_to_cylinder(box[singular], depth, radius, height)
        k = int(np.argmin(d))
        nearest, dist = box[singular][k].tolist(), float(d[k])
    kb = int(np.argmin(sig))
    coarse = cylinder_grid(depth, radius, height, 2 * spacing)
    rot = tuple(float(x) for x in prob.tool_rotation.ravel())
    with np.errstate(all="ignore"):
        joints = np.stack(platform_joints(ArrayMath, prob.geometry, coarse.T.copy(), rot), axis=1)
    whole = singularity(prob.geometry, joints)
    return SingularityReport(
        prob.sigma_threshold, float(depth), float(par[kp]), float(ser[ks]), pts[kp].tolist(),
        pts[ks].tolist(), int(below.sum()), int((ev.singular & ev.reachable).sum()), nearest,
        dist, float(sig[kb]) if math.isfinite(sig[kb]) else math.nan, box[kb].tolist(),
        len(pts), float(np.nanmin(whole.sigma_min_J)), float(np.max(whole.cond_J)))
