"""The desired workspace: the bands of centre depths at which the desired cylinder fits."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from pmwm_pin.analysis.workspace import band
from pmwm_pin.analysis.workspace.cylinder import (
    CylinderCheck,
    check_cylinder,
    check_cylinders,
    cylinder_cells,
    project_cells,
)
from pmwm_pin.analysis.workspace.measures import Problem
from pmwm_pin.analysis.workspace.screen import best_attempt, prescreen
from pmwm_pin.design.parameters import Design
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.task import DEFAULT_TASK

#: the band search's checks start from cells of about this size [m]: most of a band's volume
#: is certified by them (the working check keeps 40 mm cells: its margins are objectives)
BAND_CELL = 0.08
#: slabs at most DIVE_HEIGHT [m] tall (a band end's last steps, most of which fail) are
#: first checked by a dive through DIVE cells a level (:func:`check_cylinders`' ``dive``)
DIVE, DIVE_HEIGHT = 4, 0.01


@dataclass
class DesiredFit:
    """Whether the desired workspace fits a design, and where.

    Attributes:
        meets: some centre depth z_c lets the whole cylinder fit.
        depth_band: (lo, hi) of the centre depths verified to fit [m] (the widest band,
            rounded inward to ``resolution``), or None.
        bands: every feasible band found.
        working_depth: middle of ``depth_band`` [m], or None.
        resolution: resolution of the band ends [m].
        working: the check at the working depth (margins per constraint), or None; its
            self-collision entry is the smallest body distance there (coal's collision test
            is not repeated on its samples: the band's checks sampled that volume; with
            ``smallest_margin``, only where it is the smallest margin).
        limits: the checks just outside the band ends (what stops it), or the best failing
            check when the cylinder never fits.
        radius, height: the cylinder [m].
    """

    meets: bool
    depth_band: tuple[float, float] | None
    bands: list[tuple[float, float]]
    working_depth: float | None
    resolution: float
    working: CylinderCheck | None
    limits: list[CylinderCheck]
    radius: float = DEFAULT_TASK.radius
    height: float = DEFAULT_TASK.height

    @property
    def shown_depth(self) -> float:
        """The centre depth to show the cylinder at [m].

        The working depth, or, when the design has no band, the depth where it misses least
        (the one the report cites).
        """
        return self.working_depth if self.meets else self.limits[0].depth

    def margins(self) -> dict[str, float]:
        """Smallest distance [m] to each constraint over the cylinder at the working depth."""
        return dict(sorted(self.working.distances.items(), key=lambda kv: kv[1])) \
            if self.working else {}


def out_of_scan(height: float, radius: float, why: str) -> CylinderCheck:
    """The bound of the scanned disc heights, as a failing check (no sample violates there)."""
    return CylinderCheck(height, False, -math.inf, np.array([radius, 0.0, height]), why, 0, 0)


def _scan(prob: Problem, design, radius: float, height: float, resolution: float,
          scan_step: float):
    """The prescreen of disc heights, its runs, and the scanned centre depths."""
    half = height / 2
    if scan_step > resolution:  # rounded down to resolution x 2^k: bisection ends on it
        scan_step = resolution * 2.0 ** math.floor(math.log2(scan_step / resolution) + 1e-9)
    z_lo = half + 0.05  # the top face 50 mm below the base plane
    z_hi = design.l_max + design.r_P - half  # the bottom face at the deepest reachable O3
    depths = np.arange(z_lo, z_hi + 1e-12, scan_step)
    window = int(math.floor(height / scan_step + 1e-9)) + 1  # discs in one cylinder
    screen = prescreen(prob, depths[0] - half + scan_step * np.arange(len(depths) + window - 1),
                       radius)
    levels = screen.levels.tolist()
    bad = np.flatnonzero(screen.bad).tolist()
    heights = [levels[0] - scan_step] + [levels[k] for k in bad] + [levels[-1] + scan_step]
    # only the bad discs that bound a run need their checks (band.initial_runs' test)
    bounding = [i for i in range(len(heights) - 1)
                if heights[i + 1] - heights[i] > height + resolution]
    checks = screen.checks_of(sorted({bad[j - 1] for i in bounding for j in (i, i + 1)
                                      if 0 < j <= len(bad)}))
    edges = [(heights[0], out_of_scan(heights[0], radius,
                                      "top face within 50 mm of the base plane"))]
    edges += [(levels[k], checks.get(k)) for k in bad]  # the bad discs
    edges.append((heights[-1], out_of_scan(
        heights[-1], radius, "bottom face beyond the deepest reachable platform")))
    return screen, band.initial_runs(edges, scan_step, height, resolution), depths, window, \
        scan_step


def _least_violated(screen, depths: np.ndarray, window: int,
                    failed: list[CylinderCheck]) -> CylinderCheck:
    """The least violated depth among the prescreen's checks and ``failed`` (no band).

    Cheap: the prescreen's bad discs get their other samples, no new depths are checked.
    """
    checks = screen.checks
    clear = np.full(len(screen.levels), np.inf)
    for k, c in checks.items():
        clear[k] = c.clearance
    k = np.lib.stride_tricks.sliding_window_view(clear, window).argmin(axis=1) \
        + np.arange(len(depths))
    options = [replace(checks[int(j)], depth=float(z))
               for j, z in zip(k, depths, strict=True) if int(j) in checks]
    return max(options + failed, key=lambda c: c.clearance)


def desired_fit(design_or_model, *, radius: float = DEFAULT_TASK.radius,
                height: float = DEFAULT_TASK.height,
                resolution: float = DEFAULT_TASK.resolution,
                scan_step: float = DEFAULT_TASK.scan_step,
                sigma_threshold: float = DEFAULT_TASK.sigma_threshold,
                collision: bool = True, progress: bool = False,
                explain: bool = True, smallest_margin: bool = False,
                margins: bool = True) -> DesiredFit:
    """Find the bands of centre depths at which the desired cylinder fits.

    ``design_or_model``: a :class:`~pmwm_pin.model.core.PmwmModel`, a :class:`Design` or a case
    name. The discs every ``scan_step`` [m] are first sampled at once on 60 mm cells without
    gradients (:func:`prescreen`; the step is rounded down to ``resolution`` times a power of
    two, 10 mm -> 8 mm); the violating discs cut the heights into runs, searched by
    :func:`pmwm_pin.analysis.workspace.band.search` with :func:`check_cylinder` as its checker. So
    every band wider than ``resolution`` is found whatever its width. Every check refines its
    cells to ``resolution`` from cells of about :data:`BAND_CELL` (80 mm) and samples
    self-collision with coal (``collision``) at least every 40 mm; the thin slabs of a band
    end's last steps, which mostly fail, are first dived into (:data:`DIVE`). A band end
    moves only over slabs *verified* to fit (every cell certified, none merely unresolved),
    and the ends are rounded inward to ``resolution``: every centre depth of a reported band
    is verified. The widest band is reported, with the checks beyond its ends (a violation,
    or a cell of the finest size within reach of a boundary). When the cylinder fits
    nowhere, ``explain`` finds the depth where it misses least on fixed grids (otherwise the
    least violated depth among the checks is reported, which is cheaper).
    ``smallest_margin``: only the smallest of the working margins is wanted (the design
    search): self-collision's distance is then found only where it is below every other
    margin, and left out of ``working.distances`` elsewhere (it is at least their smallest).
    ``margins``: False when only the bands are wanted (the working depth): no working check.
    """
    from tqdm import tqdm

    model = _model(design_or_model)
    prob = Problem.from_robot(model, sigma_threshold=sigma_threshold)
    screen, runs, depths, window, step = _scan(prob, model.design, radius, height, resolution,
                                               scan_step)

    def check_many(cylinders: list[tuple[float, float]]) -> list[CylinderCheck]:
        return check_cylinders(model, prob, cylinders, radius=radius, coarse=BAND_CELL,
                               finest=resolution, collision=collision,
                               dive=[DIVE if h <= DIVE_HEIGHT else 0 for _, h in cylinders])

    with tqdm(total=len(runs), desc=f"desired fit {model.design.name}", unit="run",
              leave=False, disable=not progress) as bar:
        found = band.search(None, runs, height=height, resolution=resolution, bar=bar,
                            check_many=check_many)
    if not found.found:
        if not explain:
            best = _least_violated(screen, depths, window, found.failed)
        else:  # where does it miss least? coarse over every depth, then finer near it
            best = best_attempt(prob, depths, radius, height, spacing=0.08)
            near = depths[np.abs(depths - best.depth) <= 3.5 * step]
            best = best_attempt(prob, near, radius, height, spacing=0.02)
        return DesiredFit(False, None, [], None, resolution, None, [best], radius, height)
    bands = sorted(found.found)
    widest = max(bands, key=lambda b: b[1] - b[0])
    mid = 0.5 * (widest[0] + widest[1])
    if not margins:
        return DesiredFit(True, widest, bands, mid, resolution, None, found.found[widest],
                          radius, height)
    # the band is verified, self-collision included: the working check is for the margins,
    # and self-collision's margin is the smallest body distance (which coal finds anyway)
    working = check_cylinder(model, prob, mid, radius=radius, height=height,
                             finest=resolution, collision=False)
    if collision:
        below = min(working.distances.values(), default=math.inf) if smallest_margin \
            else math.inf
        distance, pair = _collision_distance(model, prob, mid, radius, height, below)
        if pair is not None:
            working.distances["self-collision"], working.collision_pair = distance, pair
    return DesiredFit(True, widest, bands, mid, resolution, working, found.found[widest],
                      radius, height)


def _collision_distance(model, prob: Problem, depth: float, radius: float, height: float,
                        below: float) -> tuple[float, tuple[str, str] | None]:
    """The smallest distance between active collision pairs over the cylinder, 40 mm samples.

    ``(inf, None)`` when no pair comes nearer than ``below`` [m]
    (:func:`~pmwm_pin.model.collision.min_distance`).
    """
    from pmwm_pin.model.collision import min_distance

    cells, size = cylinder_cells(depth, radius, height, 0.04)
    _, samples = project_cells(cells, size, radius)
    return min_distance(model, platform_configurations(model, samples,
                                                       tool_rotation=prob.tool_rotation),
                        below=below)


def _model(design_or_model):
    """A model from a model, a :class:`Design` or a case name (built without a facade)."""
    from pmwm_pin.model.core import PmwmModel

    if isinstance(design_or_model, str):
        design_or_model = Design.case(design_or_model)
    if isinstance(design_or_model, Design):
        return PmwmModel(design_or_model)
    return design_or_model


_DEPTHS: dict[Design, float | None] = {}  #: working depth per design (a Design is hashable)


def working_depth(model) -> float | None:
    """The working depth [m] of ``model``'s design, or None when it has no band.

    The middle of its desired-fit band, on the drawing. Cached per design; the first call
    runs :func:`desired_fit` on ``model`` itself (no other model is built), or, for a
    calibrated model, on the drawing's: a built machine works where its drawing does, so
    that its working placement puts O3 at the same point and an NC part's zero stays put.
    """
    if model.design not in _DEPTHS:
        from pmwm_pin.model.core import PmwmModel

        drawn = model if getattr(model, "calibration", None) is None else PmwmModel(model.design)
        _DEPTHS[model.design] = desired_fit(drawn, margins=False).working_depth
    return _DEPTHS[model.design]


def working_placement(model) -> np.ndarray | None:
    """The working placement of ``model``: a closed configuration (nq,), or None.

    O3 on z0 at the working depth, the tool at the working orientation; None when the
    design does not meet the desired workspace.
    """
    depth = working_depth(model)
    if depth is None:
        return None
    return platform_configurations(model, np.array([[0.0, 0.0, depth]]))[0]
