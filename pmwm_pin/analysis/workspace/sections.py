"""Gosselin's sections of the workspace: along rays in a plane, boundaries by bisection."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis.workspace.measures import CONSTRAINTS, Problem, feasibility
from pmwm_pin.analysis.workspace.sweep import candidate_box
from pmwm_pin.task import DEFAULT_TASK


@dataclass
class Section:
    """A horizontal section z = const of the workspace, by rays (Gosselin's method).

    Attributes:
        z: plane depth [m].
        angles: (n_rays,) ray directions ψ from x0 [rad].
        intervals: per ray, a list of (r_in, r_out) feasible radial intervals [m].
        binding: per ray, the constraint names binding at each interval end.
        area: section area [m²].
        extents: (x_min, x_max, y_min, y_max) of the section [m] (NaN if empty).
    """

    z: float
    angles: np.ndarray
    intervals: list[list[tuple[float, float]]]
    binding: list[list[tuple[str, str]]]
    area: float
    extents: tuple[float, float, float, float]

    def boundary_points(self) -> np.ndarray:
        """(M, 3) points of the section's boundary (every interval end)."""
        out = []
        for psi, ivs in zip(self.angles, self.intervals, strict=True):
            for a, b in ivs:
                for r in (a, b):
                    out.append((r * math.cos(psi), r * math.sin(psi), self.z))
        return np.array(out).reshape(-1, 3)


def sections(robot, depths: Sequence[float], *, n_rays: int = 360, samples: int = 400,
             r_max: float | None = None, sigma_threshold: float = DEFAULT_TASK.sigma_threshold,
             tol: float = 1e-9) -> list[Section]:
    """Sections of the workspace at the planes z = ``depths`` [m], by rays and bisection.

    Along each ray the feasibility function (the smallest raw margin, continuous) is sampled
    at ``samples`` radii in [0, r_max]; each sign change is refined by bisection to ``tol`` [m].
    Self-collision is not part of the sections (it is checked by :func:`sweep`).
    """
    prob = Problem.from_robot(robot, sigma_threshold=sigma_threshold)
    (lo, hi), _ = candidate_box(robot.design)
    r_max = hi if r_max is None else r_max
    psi = np.linspace(0.0, 2 * math.pi, n_rays, endpoint=False)
    radii = np.linspace(0.0, r_max, samples)
    out = []
    for z in depths:
        rr, pp = np.meshgrid(radii, psi)  # (n_rays, samples)
        pts = np.stack([rr * np.cos(pp), rr * np.sin(pp), np.full_like(rr, z)]).reshape(3, -1)
        f, _ = feasibility(prob, pts)
        ok = (f >= 0).reshape(n_rays, samples)
        change = np.flatnonzero((ok[:, 1:] != ok[:, :-1]).ravel())
        ray, k = np.divmod(change, samples - 1)
        a, b = radii[k], radii[k + 1]
        inside_a = ok[ray, k]
        for _ in range(int(math.ceil(math.log2(max(r_max / samples / tol, 2))))):
            mid = 0.5 * (a + b)
            fm, _ = feasibility(prob, np.stack([mid * np.cos(psi[ray]), mid * np.sin(psi[ray]),
                                                 np.full_like(mid, z)]))
            same = (fm >= 0) == inside_a
            a, b = np.where(same, mid, a), np.where(same, b, mid)
        root = 0.5 * (a + b)
        # the constraint binding at each root: evaluated just outside the feasible side
        out_r = np.where(inside_a, b, a)
        _, arg = feasibility(prob, np.stack([out_r * np.cos(psi[ray]),
                                              out_r * np.sin(psi[ray]), np.full_like(out_r, z)]))
        names = np.array(CONSTRAINTS)[arg]
        intervals, binding = [], []
        area = 0.0
        xs, ys = [], []
        for j in range(n_rays):
            sel = np.flatnonzero(ray == j)
            ends = list(root[sel])
            tags = list(names[sel])
            start_ok, end_ok = ok[j, 0], ok[j, -1]
            if start_ok:
                ends.insert(0, 0.0)
                tags.insert(0, "")
            if end_ok:
                ends.append(r_max)
                tags.append("candidate region")
            ivs = [(ends[i], ends[i + 1]) for i in range(0, len(ends) - 1, 2)]
            tg = [(tags[i], tags[i + 1]) for i in range(0, len(tags) - 1, 2)]
            intervals.append(ivs)
            binding.append(tg)
            for r0, r1 in ivs:
                area += 0.5 * (r1 * r1 - r0 * r0) * (2 * math.pi / n_rays)
                for r in (r0, r1):
                    xs.append(r * math.cos(psi[j]))
                    ys.append(r * math.sin(psi[j]))
        ext = (min(xs), max(xs), min(ys), max(ys)) if xs else (math.nan,) * 4
        out.append(Section(float(z), psi, intervals, binding, area, ext))
    return out


def volume_from_sections(secs: Sequence[Section]) -> float:
    """Volume [m³] by the trapezoidal rule over equally spaced sections."""
    z = np.array([s.z for s in secs])
    a = np.array([s.area for s in secs])
    return float(np.trapezoid(a, z)) if len(secs) > 1 else 0.0
