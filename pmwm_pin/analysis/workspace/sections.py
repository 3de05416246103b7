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
    return [_section(prob, float(z), psi, radii, tol) for z in depths]


def _on_rays(r: np.ndarray, psi: np.ndarray, z: float) -> np.ndarray:
    """Points (3, N) at radii ``r`` on the rays of angles ``psi`` at depth ``z``."""
    return np.stack([r * np.cos(psi), r * np.sin(psi), np.full_like(r, z)])


def _section(prob: Problem, z: float, psi: np.ndarray, radii: np.ndarray,
             tol: float) -> Section:
    """The section at depth ``z``: each ray's feasible intervals, their binding, the area."""
    n_rays, samples, r_max = len(psi), len(radii), radii[-1]
    rr, pp = np.meshgrid(radii, psi)  # (n_rays, samples)
    f, _ = feasibility(prob, _on_rays(rr, pp, z).reshape(3, -1))
    ok = (f >= 0).reshape(n_rays, samples)
    change = np.flatnonzero((ok[:, 1:] != ok[:, :-1]).ravel())
    ray, k = np.divmod(change, samples - 1)
    root, names = _roots(prob, z, psi[ray], radii[k], radii[k + 1], ok[ray, k],
                         int(math.ceil(math.log2(max(r_max / samples / tol, 2)))))
    rays = [_ray(list(root[ray == j]), list(names[ray == j]), ok[j, 0], ok[j, -1], r_max)
            for j in range(n_rays)]
    intervals, binding = [iv for iv, _ in rays], [tg for _, tg in rays]
    return Section(z, psi, intervals, binding, *_area_and_extent(intervals, psi))


def _roots(prob: Problem, z: float, psi: np.ndarray, a: np.ndarray, b: np.ndarray,
           inside_a: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Each sign change between radii ``a`` and ``b`` bisected ``steps`` times [m].

    With the constraint binding there (evaluated just outside the feasible side).
    """
    for _ in range(steps):
        mid = 0.5 * (a + b)
        fm, _ = feasibility(prob, _on_rays(mid, psi, z))
        same = (fm >= 0) == inside_a
        a, b = np.where(same, mid, a), np.where(same, b, mid)
    _, arg = feasibility(prob, _on_rays(np.where(inside_a, b, a), psi, z))
    return 0.5 * (a + b), np.array(CONSTRAINTS)[arg]


def _area_and_extent(intervals: list, psi: np.ndarray) -> tuple[float, tuple]:
    """The section's area [m²] and its x, y extent [m] from the rays' intervals."""
    n_rays = len(psi)
    area = sum(0.5 * (r1 * r1 - r0 * r0) * (2 * math.pi / n_rays)
               for ivs in intervals for r0, r1 in ivs)
    ends = [(r, psi[j]) for j, ivs in enumerate(intervals) for iv in ivs for r in iv]
    xs, ys = [r * math.cos(t) for r, t in ends], [r * math.sin(t) for r, t in ends]
    return area, (min(xs), max(xs), min(ys), max(ys)) if xs else (math.nan,) * 4


def _ray(ends: list, tags: list, start_ok: bool, end_ok: bool, r_max: float):
    """One ray's feasible intervals [m] and the constraints binding at their ends."""
    if start_ok:
        ends, tags = [0.0, *ends], ["", *tags]
    if end_ok:
        ends, tags = [*ends, r_max], [*tags, "candidate region"]
    return ([(ends[i], ends[i + 1]) for i in range(0, len(ends) - 1, 2)],
            [(tags[i], tags[i + 1]) for i in range(0, len(tags) - 1, 2)])


def volume_from_sections(secs: Sequence[Section]) -> float:
    """Volume [m³] by the trapezoidal rule over equally spaced sections."""
    z = np.array([s.z for s in secs])
    a = np.array([s.area for s in secs])
    return float(np.trapezoid(a, z)) if len(secs) > 1 else 0.0
