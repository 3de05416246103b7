"""Positional workspace of the platform centre O3, singularity loci and the desired workspace.

The paper's section 3.3 and Fig. 3 in the conventions of ``shared/design/conventions.md``.
A point is the platform centre O3 in {0} [m]; the platform orientation follows from it (the
central axis points at O3) and the tool is held at the working orientation R06 = Ry(45°), so
every joint of the closed chain, wrist included, is a function of the point.

Constraints of a point (:data:`CONSTRAINTS`): the lower and upper bound of every joint range
(leg lengths, Table II's spherical, universal and central ranges, the central slide, the
wrist), two singularity thresholds, and self-collision:

- ``parallel singularity``: σ_min of the scaled K = ∂(l1, l2, l3)/∂(θ1, θ2, θ3) (the leg part,
  lengths divided by L = d4 + d5 + d6) below ``sigma_threshold``;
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

import math
import multiprocessing as mp
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from . import kinematics as kin
from .exceptions import InvalidInput
from .jacobian import characteristic_length
from .kinematics import JOINT_NAMES, ArrayMath, Geometry, platform_configurations
from .task import DESIRED_HEIGHT, DESIRED_RADIUS, cylinder_grid, working_rotation

#: Names of the constraints, in the order of the ``binding`` indices.
CONSTRAINTS: tuple[str, ...] = tuple(
    f"{name} {side}" for name in JOINT_NAMES for side in ("lower", "upper")
) + ("parallel singularity", "wrist singularity", "self-collision")
COLLISION = CONSTRAINTS.index("self-collision")
SIGMA_THRESHOLD = 0.05  #: default threshold on the scaled smallest singular values
FD_STEP = 1e-5  #: forward-difference step for the margin gradients [m]
CHUNK = 4096


# ---------------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class Problem:
    """Everything a point evaluation needs (picklable, for worker processes).

    Attributes:
        geometry: design geometry.
        lower, upper: (24,) joint ranges in ``JOINT_NAMES`` order.
        tool_rotation: (3, 3) tool orientation R06 held at every point.
        sigma_threshold: singularity threshold on the scaled σ_min (dimensionless).
        length: L, the characteristic length of the scaled measures [m].
    """

    geometry: Geometry
    lower: np.ndarray
    upper: np.ndarray
    tool_rotation: np.ndarray
    sigma_threshold: float = SIGMA_THRESHOLD
    length: float = 0.55

    @classmethod
    def from_robot(cls, robot, *, tool_rotation: np.ndarray | None = None,
                   sigma_threshold: float = SIGMA_THRESHOLD) -> Problem:
        """The problem of a loaded robot at the working orientation (or ``tool_rotation``)."""
        rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation, float)
        return cls(robot.geometry, robot.lower.copy(), robot.upper.copy(), rot,
                   float(sigma_threshold), characteristic_length(robot.geometry, None))


def _sigma_min_3x3(k: Sequence) -> np.ndarray:
    """Smallest singular value of 3×3 matrices given by their 9 entries (row-major arrays).

    The largest eigenvalue λ1 of the Gram matrix A = KᵀK comes from the trigonometric solution
    of its characteristic cubic (accurate to rounding relative to λ1); the other two solve
    λ2 + λ3 = tr A - λ1, λ2 λ3 = det(K)² / λ1, and σ_min = |det K| / √(λ1 λ2). Vectorised,
    no SVD. Error: rounding of σ_max, of σ_min times (σ_max / σ_mid)², and a relative 3e-8
    when σ_mid ≈ σ_min; so it stays accurate when K is nearly singular.
    """
    k00, k01, k02, k10, k11, k12, k20, k21, k22 = k
    a00 = k00 * k00 + k10 * k10 + k20 * k20
    a11 = k01 * k01 + k11 * k11 + k21 * k21
    a22 = k02 * k02 + k12 * k12 + k22 * k22
    a01 = k00 * k01 + k10 * k11 + k20 * k21
    a02 = k00 * k02 + k10 * k12 + k20 * k22
    a12 = k01 * k02 + k11 * k12 + k21 * k22
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)
    p = np.sqrt(p2 / 6.0)
    det_b = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
             + a02 * (a01 * a12 - b11 * a02))
    det_k = (k00 * (k11 * k22 - k12 * k21) - k01 * (k10 * k22 - k12 * k20)
             + k02 * (k10 * k21 - k11 * k20))
    with np.errstate(all="ignore"):
        r = np.where(p > 0, np.clip(det_b / (2.0 * p * p * p), -1.0, 1.0), 0.0)
        l1 = q + 2.0 * p * np.cos(np.arccos(r) / 3.0)
        rest = np.maximum(3.0 * q - l1, 0.0)  # λ2 + λ3
        prod = det_k * det_k / l1  # λ2 λ3
        l2 = 0.5 * (rest + np.sqrt(np.maximum(rest * rest - 4.0 * prod, 0.0)))
        return np.where(l1 * l2 > 0, np.abs(det_k) / np.sqrt(l1 * l2), 0.0)


def _measures(prob: Problem, pts: np.ndarray) -> np.ndarray:
    """The 24 joint values and the two singularity measures (26, n) of points ``pts`` (3, n)."""
    g = prob.geometry
    r = tuple(float(x) for x in prob.tool_rotation.ravel())
    out = np.empty((26, pts.shape[1]))
    out[:24] = kin.platform_joints(ArrayMath, g, pts, r)
    _, _, axes = kin.axis_frame(ArrayMath, pts[0], pts[1], pts[2])
    k = kin.leg_rates(ArrayMath, g, *axes, out[kin.COLUMN["central_slide"]])
    out[24] = _sigma_min_3x3([x / prob.length if j % 3 < 2 else x for j, x in enumerate(k)])
    out[25] = np.sqrt(np.maximum(1.0 - np.abs(np.cos(out[kin.COLUMN["wrist_pitch"]])), 0.0))
    return out


def _margins(prob: Problem, measures: np.ndarray) -> np.ndarray:
    """Raw margins (n_constraints - 1, n) from :func:`_measures`: ≥ 0 where satisfied.

    Joint bounds in m or rad, singularity measures minus the threshold (dimensionless); the
    self-collision row is not included (coal is called separately).
    """
    out = np.empty((len(CONSTRAINTS) - 1, measures.shape[1]))
    out[0:48:2] = measures[:24] - prob.lower[:, None]
    out[1:48:2] = prob.upper[:, None] - measures[:24]
    out[48:50] = measures[24:26] - prob.sigma_threshold
    return out


#: rows of :func:`_measures` that can jump by 2π (the two roll angles, ranges ±π)
_ROLL_ROWS = [kin.COLUMN["wrist_roll"], kin.COLUMN["tool_roll"]]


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
    """

    clearance: np.ndarray
    binding: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray
    sigma_parallel: np.ndarray
    sigma_wrist: np.ndarray
    distances: np.ndarray | None = None

    @property
    def feasible(self) -> np.ndarray:
        """Reachable and away from singularities (self-collision is checked separately)."""
        return self.clearance >= 0

    def binding_names(self) -> np.ndarray:
        """Names of the binding constraints."""
        return np.array(CONSTRAINTS)[self.binding]


def _evaluate_chunk(prob: Problem, pts: np.ndarray, keep: bool,
                    v0: np.ndarray | None = None) -> tuple:
    with np.errstate(all="ignore"):
        v0 = _measures(prob, pts) if v0 is None else v0
        n = pts.shape[1]
        shifted = np.tile(pts, 3)  # the points moved by FD_STEP along x, y and z: one call
        for axis in range(3):
            shifted[axis, axis * n:(axis + 1) * n] += FD_STEP
        diff = _measures(prob, shifted).reshape(26, 3, n) - v0[:, None, :]
        diff[_ROLL_ROWS] = kin.wrap(diff[_ROLL_ROWS])  # a jump of 2π is not motion
        norm = np.sqrt((diff * diff).sum(axis=1)) / FD_STEP
        m0 = _margins(prob, v0)
        dist = m0 / np.concatenate([np.repeat(norm[:24], 2, axis=0), norm[24:]])
        dist[~np.isfinite(m0)] = -np.inf  # NaN joint values: outside every range
        dist[np.isnan(dist)] = np.inf  # 0/0: a constraint the point does not move
    binding = np.argmin(dist, axis=0)
    clearance = dist[binding, np.arange(dist.shape[1])]
    reachable = (m0[:48] >= 0).all(axis=0)
    return (clearance, binding.astype(np.int16), reachable,
            (m0[48] < 0) | (m0[49] < 0), v0[24], v0[25],
            dist.astype(np.float32) if keep else None)


def _evaluate_serial(prob: Problem, points: np.ndarray, keep: bool,
                     measures: np.ndarray | None = None) -> Evaluation:
    """:func:`evaluate` in one process; ``measures`` (26, N): those of the points, if known."""
    parts = [Evaluation(*_evaluate_chunk(prob, points[s:s + CHUNK].T.copy(), keep,
                                         None if measures is None else measures[:, s:s + CHUNK]))
             for s in range(0, len(points), CHUNK)]
    return _concatenate(parts or [Evaluation(*_evaluate_chunk(prob, np.zeros((3, 0)), keep))])


def _worker(args):
    prob, points, keep = args
    return _evaluate_serial(prob, points, keep)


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
        return _evaluate_serial(prob, pts, distances)
    bounds = np.linspace(0, n, workers + 1).astype(int)
    jobs = [(prob, pts[a:b], distances) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as pool:
        return _concatenate(list(pool.map(_worker, jobs)))


def _concatenate(parts: Sequence[Evaluation]) -> Evaluation:
    """One evaluation from the evaluations of consecutive blocks of points."""
    return Evaluation(*(np.concatenate([getattr(p, f) for p in parts], axis=-1)
                        if getattr(parts[0], f) is not None else None
                        for f in Evaluation.__dataclass_fields__))


# ---------------------------------------------------------------------------- dense sweep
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
    from .validation import real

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


def sweep(robot, *, spacing: float = 0.02, collision: bool = True,
          sigma_threshold: float = SIGMA_THRESHOLD, workers: int | None = None,
          progress: bool = False) -> Sweep:
    """Classify a dense grid of spacing ``spacing`` [m] over :func:`candidate_box`.

    Self-collision (coal, both cores) is checked at the reachable, non-singular points.
    """
    from .collision import in_collision_batch

    axes = sweep_axes(robot.design, spacing)
    pts = grid_points(axes)
    prob = Problem.from_robot(robot, sigma_threshold=sigma_threshold)
    blocks = range(0, len(pts), 500_000)
    if progress:
        from tqdm import tqdm

        blocks = tqdm(blocks, desc="workspace sweep", unit="block", leave=False)
    ev = _concatenate([evaluate(prob, pts[s:s + 500_000], workers=workers) for s in blocks])
    coll = np.zeros(len(pts), dtype=bool)
    if collision:
        idx = np.flatnonzero(ev.feasible)
        coll[idx] = in_collision_batch(robot, platform_configurations(robot, pts[idx]),
                                       progress=progress)
        ev.binding[coll] = COLLISION
    feasible = ev.feasible & ~coll
    return Sweep(axes, spacing, ev, coll, float(feasible.sum()) * spacing**3)


# ---------------------------------------------------------------------------- sections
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


def _measures_batch(prob: Problem, pts: np.ndarray) -> np.ndarray:
    """:func:`_measures` (26, n) of points ``pts`` (3, n), in cache-sized chunks."""
    out = np.empty((26, pts.shape[1]))
    with np.errstate(all="ignore"):
        for s in range(0, pts.shape[1], CHUNK):
            out[:, s:s + CHUNK] = _measures(prob, np.ascontiguousarray(pts[:, s:s + CHUNK]))
    return out


def _feasibility(prob: Problem, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest raw margin (continuous; ≥ 0 where feasible) and its constraint.

    Of points ``pts`` (3, n).
    """
    return _smallest_margin(prob, _measures_batch(prob, pts))


def _smallest_margin(prob: Problem, measures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_feasibility` from the :func:`_measures` (26, n) of the points."""
    m = _margins(prob, measures)
    m[~np.isfinite(m)] = -np.inf
    arg = np.argmin(m, axis=0)
    return m[arg, np.arange(m.shape[1])], arg


def sections(robot, depths: Sequence[float], *, n_rays: int = 360, samples: int = 400,
             r_max: float | None = None, sigma_threshold: float = SIGMA_THRESHOLD,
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
        f, _ = _feasibility(prob, pts)
        ok = (f >= 0).reshape(n_rays, samples)
        change = np.flatnonzero((ok[:, 1:] != ok[:, :-1]).ravel())
        ray, k = np.divmod(change, samples - 1)
        a, b = radii[k], radii[k + 1]
        inside_a = ok[ray, k]
        for _ in range(int(math.ceil(math.log2(max(r_max / samples / tol, 2))))):
            mid = 0.5 * (a + b)
            fm, _ = _feasibility(prob, np.stack([mid * np.cos(psi[ray]), mid * np.sin(psi[ray]),
                                                 np.full_like(mid, z)]))
            same = (fm >= 0) == inside_a
            a, b = np.where(same, mid, a), np.where(same, b, mid)
        root = 0.5 * (a + b)
        # the constraint binding at each root: evaluated just outside the feasible side
        out_r = np.where(inside_a, b, a)
        _, arg = _feasibility(prob, np.stack([out_r * np.cos(psi[ray]),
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


# ---------------------------------------------------------------------------- desired fit
@dataclass
class CylinderCheck:
    """Whether the desired cylinder at one centre depth fits.

    Attributes:
        depth: centre depth z_c [m].
        fits: the cylinder is verified to fit: every cell is certified (its sample's clearance
            is at least 1.25 × its half-diagonal, so no constraint boundary crosses it, to
            first order) and no sample collides. A cylinder with a violation, or with a cell
            of the finest size that could not be certified (``unresolved``), does not fit.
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


SAFETY = 1.25  #: a cell is certified when its sample's clearance ≥ SAFETY × half-diagonal
#: self-collision is sampled at the samples of cells at least this long [m] (bodies keep
#: centimetres apart: the finest cells near a joint-range boundary add nothing to it)
COLLISION_CELL = 0.005


def check_cylinder(robot, prob: Problem, depth: float, *, radius: float = DESIRED_RADIUS,
                   height: float = DESIRED_HEIGHT, coarse: float = 0.04,
                   finest: float = 0.001, collision: bool = True) -> CylinderCheck:
    """Check the cylinder (``radius``, ``height``, axis z0, centre depth ``depth``) [m].

    Adaptive cells: the cylinder's bounding box is cut into cells of about ``coarse`` [m];
    each cell is represented by its centre projected onto the cylinder (every point of the
    cylinder in the cell lies within the cell's half-diagonal ρ of it). A sample with
    negative clearance is a violation: the cylinder does not fit. A sample whose clearance
    is at least 1.25 ρ certifies its cell (the clearance is a first-order distance to the
    nearest constraint boundary). Other cells are halved along their long axes (:func:`_split`),
    down to ``finest``.
    Self-collision is checked by coal at the samples of every cell of at least 5 mm
    (:data:`COLLISION_CELL`; in one batch, once the joint ranges and singularity thresholds
    hold everywhere).
    """
    from .collision import in_collision_batch

    centres, size = _cylinder_cells(depth, radius, height, coarse)
    total, unresolved = 0, 0
    worst = (math.inf, np.zeros(3), "")
    dmin = np.full(len(CONSTRAINTS) - 1, np.inf)
    checked: list[np.ndarray] = []
    while len(centres):
        centres, samples = _project(centres, size, radius)
        measures = _measures_batch(prob, samples.T.copy())
        raw, _ = _smallest_margin(prob, measures)  # cheap: no gradients
        if (raw < 0).any():  # a violating sample: no need to refine
            k = int(np.argmin(raw))
            return _violation(prob, depth, samples[k], total + len(samples), unresolved)
        ev = _evaluate_serial(prob, samples, True, measures)
        total += len(samples)
        dmin = np.minimum(dmin, ev.distances.min(axis=1, initial=np.inf))
        k = int(np.argmin(ev.clearance))
        if ev.clearance[k] < worst[0]:
            worst = (float(ev.clearance[k]), samples[k], CONSTRAINTS[ev.binding[k]])
        if size.max() >= COLLISION_CELL * (1 - 1e-9):
            checked.append(samples)
        rho = 0.5 * float(np.linalg.norm(size))
        open_cells = centres[ev.clearance < SAFETY * rho]
        if size.max() <= finest * (1 + 1e-9):
            unresolved += len(open_cells)
            break
        centres, size = _split(open_cells, size, finest)
    if unresolved:  # not verified: the worst sample's cell may hold a violation
        return CylinderCheck(depth, False, worst[0], worst[1], worst[2], total, unresolved,
                             _named(dmin))
    if collision and checked:  # the samples of the cells ≥ 5 mm, in one coal batch
        samples = np.vstack(checked)
        hit = in_collision_batch(robot, platform_configurations(
            robot, samples, tool_rotation=prob.tool_rotation))
        if hit.any():
            k = int(np.argmax(hit))
            return CylinderCheck(depth, False, -math.inf, samples[k], "self-collision",
                                 total, unresolved, _named(dmin))
    return CylinderCheck(depth, True, worst[0], worst[1], worst[2], total, unresolved,
                         _named(dmin))


def _split(centres: np.ndarray, size: np.ndarray,
           finest: float) -> tuple[np.ndarray, np.ndarray]:
    """Halve cells (centres (M, 3), common size (3,)) along their long axes.

    An axis is cut when it is longer than ``finest`` and than half the longest one (a thin
    slab's cells are cut in x and y only, until they are about as tall as wide).
    """
    cut = (size > finest * (1 + 1e-9)) & (size > 0.5 * size.max() * (1 + 1e-9))
    size = np.where(cut, size / 2, size)
    signs = np.array(np.meshgrid(*[(-1.0, 1.0) if c else (0.0,) for c in cut],
                                 indexing="ij")).reshape(3, -1).T
    return (centres[:, None, :] + (signs * size / 2)[None]).reshape(-1, 3), size


def _cylinder_cells(depth: float, radius: float, height: float,
                    coarse: float) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, 3) and size (3,) of cells of about ``coarse`` [m] tiling the cylinder's box."""
    n_xy = max(1, math.ceil(2 * radius / coarse))
    n_z = max(1, math.ceil(height / coarse))
    size = np.array([2 * radius / n_xy, 2 * radius / n_xy, height / n_z])
    c = (np.arange(n_xy) + 0.5) * size[0] - radius
    cz = (np.arange(n_z) + 0.5) * size[2] + depth - height / 2
    return grid_points((c, c, cz)), size


def _project(centres: np.ndarray, size: np.ndarray,
             radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Keep the cells that meet the cylinder; their centres projected onto it (samples)."""
    # the nearest point of a cell's xy-rectangle must lie within the radius
    nx = np.maximum(np.abs(centres[:, 0]) - size[0] / 2, 0.0)
    ny = np.maximum(np.abs(centres[:, 1]) - size[1] / 2, 0.0)
    centres = centres[nx * nx + ny * ny <= radius * radius]
    r = np.hypot(centres[:, 0], centres[:, 1])
    scale = np.where(r > radius, radius / np.maximum(r, 1e-300), 1.0)
    return centres, centres * np.column_stack([scale, scale, np.ones_like(scale)])


def _violation(prob: Problem, depth: float, sample: np.ndarray, total: int,
               unresolved: int) -> CylinderCheck:
    """The failed check of a cylinder whose ``sample`` violates a constraint."""
    ev = evaluate(prob, sample[None], distances=True, workers=1)
    return CylinderCheck(depth, False, float(min(ev.clearance[0], -0.0)), sample,
                         CONSTRAINTS[ev.binding[0]], total, unresolved,
                         _named(ev.distances[:, 0]))


@dataclass
class _Screen:
    """Discs z = const of the desired radius sampled without gradients (:func:`_prescreen`).

    Attributes:
        levels: (L,) disc heights [m].
        checks: per index of a level where a sample violates a constraint, the most
            violated sample evaluated (depth: the level).
    """

    levels: np.ndarray
    checks: dict[int, CylinderCheck]


def _prescreen(prob: Problem, levels: np.ndarray, radius: float,
               coarse: float = 0.06) -> _Screen:
    """Sample the discs at heights ``levels`` [m], all at once, with raw margins.

    At the projected centres of ``coarse`` [m] cells, without gradients: a violating sample
    is a real violation; a clean disc may still hold one between its samples.
    """
    levels = np.asarray(levels, float)
    cells, size = _cylinder_cells(0.0, radius, coarse, coarse)
    _, disc = _project(cells, size, radius)
    pts = np.repeat(disc[None], len(levels), axis=0)
    pts[:, :, 2] = levels[:, None]
    raw, _ = _feasibility(prob, pts.reshape(-1, 3).T.copy())
    raw = raw.reshape(len(levels), len(disc))
    worst = np.argmin(raw, axis=1)
    idx = np.flatnonzero(raw[np.arange(len(levels)), worst] < 0)
    checks = {}
    if len(idx):  # one batched evaluation of every bad disc's worst sample
        samples = pts[idx, worst[idx]]
        ev = evaluate(prob, samples, distances=True, workers=1)
        for j, k in enumerate(idx):
            checks[int(k)] = CylinderCheck(float(levels[k]), False,
                                           float(min(ev.clearance[j], -0.0)), samples[j],
                                           CONSTRAINTS[ev.binding[j]], len(disc), 0,
                                           _named(ev.distances[:, j]))
    return _Screen(levels, checks)


def _best_attempt(prob: Problem, depths: np.ndarray, radius: float,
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
                                 _named(ev.distances.min(axis=1)))
    return best


def _named(dmin: np.ndarray) -> dict[str, float]:
    return {CONSTRAINTS[i]: float(v) for i, v in enumerate(dmin) if math.isfinite(v)}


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
        working: the check at the working depth (margins per constraint), or None.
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
    radius: float = DESIRED_RADIUS
    height: float = DESIRED_HEIGHT

    def margins(self) -> dict[str, float]:
        """Smallest distance [m] to each constraint over the cylinder at the working depth."""
        return dict(sorted(self.working.distances.items(), key=lambda kv: kv[1])) \
            if self.working else {}


def _out_of_scan(height: float, radius: float, why: str) -> CylinderCheck:
    """The bound of the scanned disc heights, as a failing check (no sample violates there)."""
    return CylinderCheck(height, False, -math.inf, np.array([radius, 0.0, height]), why, 0, 0)


@dataclass
class _Run:
    """Disc heights (lo, hi) strictly between two known violations, which may hold a band.

    ``lo_check``, ``hi_check``: the checks holding the violating samples at lo and hi;
    ``lo_guess``, ``hi_guess``: the prescreen's outermost clean discs inside, if known.
    """

    lo: float
    hi: float
    lo_check: CylinderCheck
    hi_check: CylinderCheck
    lo_guess: float | None = None
    hi_guess: float | None = None


def _round_inward(band: tuple[float, float], resolution: float) -> tuple[float, float] | None:
    """A verified band's ends rounded inward to multiples of ``resolution`` [m], or None.

    Rounding noise below 1e-9 m (a nanometre) is not counted as outward.
    """
    lo = resolution * math.ceil(band[0] / resolution - 1e-9 / resolution)
    hi = resolution * math.floor(band[1] / resolution + 1e-9 / resolution)
    return (lo, hi) if lo <= hi else None


def desired_fit(design_or_robot, *, radius: float = DESIRED_RADIUS,
                height: float = DESIRED_HEIGHT, resolution: float = 0.001,
                scan_step: float = 0.01, sigma_threshold: float = SIGMA_THRESHOLD,
                collision: bool = True, progress: bool = False,
                explain: bool = True) -> DesiredFit:
    """Find the bands of centre depths at which the desired cylinder fits.

    The cylinder at centre depth z fits iff every disc z' = const of it, z' in
    [z - height/2, z + height/2], fits; so a violating sample at height ζ rules out every
    centre depth within ``height / 2`` of ζ, and the cylinders of all centre depths in
    [a, b] together fill one cylinder of height ``height + b - a``: a band end moves from a
    to b by a check of the *slab* that union gains. The search:

    1. the discs every ``scan_step`` [m] are sampled at once on 60 mm cells without
       gradients (:func:`_prescreen`); the step is rounded down to ``resolution`` times a
       power of two (10 mm -> 8 mm), so that bisecting a step ends on the resolution. The
       violating discs cut the heights into runs;
    2. a run (lo, hi) longer than ``height + resolution`` is tested by the cylinder at its
       middle; a violating sample ζ splits it into (lo, ζ) and (ζ, hi), each tested again;
    3. when that cylinder fits, each end of the band grows outwards by slab checks: first up
       to the prescreen's last clean disc, then by bisection to ``resolution`` (a violating
       sample ζ bounds the end by ζ ∓ height / 2 at once); what lies beyond the violation
       that stops the band is a run again.

    So every band wider than ``resolution`` is found whatever its width. Every check refines
    its cells to ``resolution`` and samples self-collision with coal (``collision``;
    :func:`check_cylinder`). A band end moves only over slabs *verified* to fit (every cell
    certified, none merely unresolved), and the ends are rounded inward to ``resolution``:
    every centre depth of a reported band is verified. The widest band is reported, with
    the checks beyond its ends (a violation, or a cell of the finest size within reach of a
    boundary).
    When the cylinder fits nowhere, ``explain`` finds the depth where it misses least on
    fixed grids (otherwise the least violated depth among the checks is reported, which is
    cheaper).
    """
    from .design import Design
    from .robot import load

    robot = load(design_or_robot, q0="reference") if isinstance(design_or_robot, Design | str) \
        else design_or_robot
    prob = Problem.from_robot(robot, sigma_threshold=sigma_threshold)
    d = robot.design
    half = height / 2
    if scan_step > resolution:
        scan_step = resolution * 2.0 ** math.floor(math.log2(scan_step / resolution) + 1e-9)
    z_lo = half + 0.05  # the top face 50 mm below the base plane
    z_hi = d.l_max + d.r_P - half  # the bottom face at the deepest reachable O3
    depths = np.arange(z_lo, z_hi + 1e-12, scan_step)
    window = int(math.floor(height / scan_step + 1e-9)) + 1  # discs in one cylinder
    screen = _prescreen(prob, depths[0] - half + scan_step * np.arange(len(depths) + window - 1),
                        radius)
    levels = screen.levels.tolist()
    edges = [(levels[0] - scan_step, _out_of_scan(
        levels[0] - scan_step, radius, "top face within 50 mm of the base plane"))]
    edges += [(levels[k], c) for k, c in sorted(screen.checks.items())]  # the bad discs
    edges.append((levels[-1] + scan_step, _out_of_scan(
        levels[-1] + scan_step, radius, "bottom face beyond the deepest reachable platform")))
    runs = [_Run(a, b, ca, cb, a + scan_step, b - scan_step)
            for (a, ca), (b, cb) in zip(edges[:-1], edges[1:], strict=True)
            if b - a > height + resolution]  # shorter ones hold no band wider than resolution

    def cylinder(z: float) -> CylinderCheck:
        return check_cylinder(robot, prob, z, radius=radius, height=height, finest=resolution,
                              collision=collision)

    def slab(a: float, b: float, sign: int) -> CylinderCheck:
        """The check of what the union of cylinders gains when its end moves from a to b."""
        near, far = a + sign * half, b + sign * half
        return check_cylinder(robot, prob, 0.5 * (near + far), radius=radius,
                              height=abs(far - near), finest=resolution, collision=collision)

    def extend(a: float, bad: float, check: CylinderCheck, guess: float | None,
               sign: int) -> tuple[float, float, CylinderCheck]:
        """Move the band end a (its cylinder fits) outwards to ``resolution``.

        Towards the violation at height ``bad`` (in ``check``); returns the end, and the
        height and check of the violation beyond it.
        """
        b = bad - sign * half  # the nearest centre depth whose cylinder holds the violation
        mid = None if guess is None else guess - sign * half
        while abs(b - a) > resolution * (1 + 1e-9):
            if mid is None or not 0 < sign * (mid - a) < abs(b - a):
                mid = 0.5 * (a + b)
            res = slab(a, mid, sign)
            if res.fits:
                a = mid
            else:  # the sample ζ lies in every cylinder centred between ζ ∓ h/2 and b
                b = a + sign * min(max(sign * (float(res.worst_point[2]) - sign * half - a),
                                       0.0), abs(mid - a))
                bad, check = b + sign * half, res
            mid = None
        return a, bad, check

    found: dict[tuple[float, float], list[CylinderCheck]] = {}  # band -> the checks beyond
    failed: list[CylinderCheck] = []
    from tqdm import tqdm

    bar = tqdm(total=len(runs), desc=f"desired fit {d.name}", unit="run", leave=False,
               disable=not progress)
    def explore(run: _Run) -> list[_Run]:
        """Test a run; record the band it holds, if any; return the runs left to test."""
        centre = 0.5 * (run.lo + run.hi)
        res = cylinder(centre)
        if not res.fits:
            zeta = float(res.worst_point[2])
            failed.append(res)
            return [_Run(run.lo, zeta, run.lo_check, res, run.lo_guess, None),
                    _Run(zeta, run.hi, res, run.hi_check, None, run.hi_guess)]
        lo, lo_bad, lo_check = extend(centre, run.lo, run.lo_check, run.lo_guess, -1)
        hi, hi_bad, hi_check = extend(centre, run.hi, run.hi_check, run.hi_guess, +1)
        found[(lo, hi)] = [replace(lo_check, depth=lo_bad + half),
                           replace(hi_check, depth=hi_bad - half)]
        beyond = []  # what lies beyond the violations that stop the band
        if lo_bad > run.lo:
            beyond.append(_Run(run.lo, lo_bad, run.lo_check, lo_check, run.lo_guess, None))
        if hi_bad < run.hi:
            beyond.append(_Run(hi_bad, run.hi, hi_check, run.hi_check, None, run.hi_guess))
        return beyond

    while runs:
        run = runs.pop(0)
        if run.hi - run.lo > height + resolution:  # a shorter one holds no band wider than it
            runs += explore(run)
        bar.total = bar.n + 1 + len(runs)
        bar.update()
    bar.refresh()
    bar.close()
    found = {inward: found[band] for band in found
             if (inward := _round_inward(band, resolution)) is not None}
    bands = sorted(found)
    if not bands and not explain:  # the least violated depth among the checks
        clear = np.full(len(screen.levels), np.inf)
        for k, c in screen.checks.items():
            clear[k] = c.clearance
        k = np.lib.stride_tricks.sliding_window_view(clear, window).argmin(axis=1) \
            + np.arange(len(depths))
        options = [replace(screen.checks[int(j)], depth=float(z))
                   for j, z in zip(k, depths, strict=True) if int(j) in screen.checks]
        best = max(options + failed, key=lambda c: c.clearance)
        return DesiredFit(False, None, [], None, resolution, None, [best], radius, height)
    if not bands:  # where does it miss least? coarse over every depth, then finer near it
        best = _best_attempt(prob, depths, radius, height, spacing=0.08)
        near = depths[np.abs(depths - best.depth) <= 3.5 * scan_step]
        best = _best_attempt(prob, near, radius, height, spacing=0.02)
        return DesiredFit(False, None, [], None, resolution, None, [best], radius, height)
    band = max(bands, key=lambda b: b[1] - b[0])
    mid = 0.5 * (band[0] + band[1])
    working = cylinder(mid)
    if collision:  # the distance to self-collision at the working depth, on 40 mm samples
        from .collision import min_distance

        cells, size = _cylinder_cells(mid, radius, height, 0.04)
        _, samples = _project(cells, size, radius)
        dist, pair = min_distance(robot, platform_configurations(
            robot, samples, tool_rotation=prob.tool_rotation))
        working.distances["self-collision"] = dist
        working.collision_pair = pair
    return DesiredFit(True, band, bands, mid, resolution, working, found[band], radius, height)
