"""Closed-form inverse and Newton forward kinematics of the PMWM, vectorised over poses.

This is the paper's section 3.1 (eq. 1-2) in the conventions of
``shared/design/conventions.md``. Everything is expressed in the base frame {0}; lengths in m,
angles in rad. Arrays carry a leading batch axis ``N``.

Inverse kinematics (closed form):

1. wrist centre ``O5 = O6 - d6 z6``; the central axis passes through it, so
   ``R03 = Rx(θ1) Ry(θ2)`` with ``z3 = O5 / |O5|`` and ``θ3 = |O5| - d4 - d5``;
2. wrist angles: ``R03ᵀ R06 = Rz(θ4) Ry(θ5) Rz(θ6)`` (ZYZ Euler angles);
3. legs, eq. (2): ``l_i = |O3 + R03 p_i - b_i|``;
4. passive leg angles from the closure ``Rz(φ_i) Rx(sx) Ry(sy) Rz(sz) Rx(ux) Ry(uy) = R03 Rz(φ_i)``:
   the leg direction fixes ``sx, sy``; the remaining rotation ``Rz(sz) Rx(ux) Ry(uy)`` is
   decomposed as ZXY Euler angles.

Forward kinematics: Newton's method on eq. (2) in (θ1, θ2, θ3) with the analytic 3×3 Jacobian,
then the same closed forms for the wrist and the passive angles.

Wrist branch (deterministic): the roll-pitch-roll wrist has two solutions
``(θ4, θ5, θ6)`` and ``(θ4 ± π, -θ5, θ6 ± π)``. Without a previous solution the branch with
``θ5 ≥ 0`` is taken. With a previous solution (``previous`` argument: the six actuated
coordinates of a nearby pose), the branch nearest to it in wrapped angle distance is taken.
At ``θ5 = 0`` (the wrist singularity) only ``θ4 + θ6`` is defined: ``θ4`` is kept at its
previous value (0 without one) and ``θ6`` takes the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from .exceptions import InvalidInput

#: The joints of the PMWM in the order used by the closed-form code (24 one-DOF joints).
JOINT_NAMES: tuple[str, ...] = tuple(
    [f"leg{i}_{j}" for i in (1, 2, 3) for j in ("sx", "sy", "sz", "slide", "ux", "uy")]
    + ["central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll"]
)
#: Actuated coordinates a = (l1, l2, l3, θ4, θ5, θ6), by joint name.
ACTUATED_NAMES: tuple[str, ...] = (
    "leg1_slide", "leg2_slide", "leg3_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Serial coordinates s = (θ1 … θ6) of the central axis and wrist, by joint name.
SERIAL_NAMES: tuple[str, ...] = (
    "central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Column of each name of :data:`JOINT_NAMES`.
COLUMN = {name: k for k, name in enumerate(JOINT_NAMES)}
ACTUATED_COLUMNS = np.array([COLUMN[n] for n in ACTUATED_NAMES])
SERIAL_COLUMNS = np.array([COLUMN[n] for n in SERIAL_NAMES])
LEG_COLUMNS = np.array([[COLUMN[f"leg{i}_{j}"] for j in ("sx", "sy", "sz", "slide", "ux", "uy")]
                        for i in (1, 2, 3)])

_SINGULAR_SIN = 1e-12  # |sin θ5| below which the wrist is treated as exactly singular


# ---------------------------------------------------------------------------- rotations
def rot_x(t: np.ndarray) -> np.ndarray:
    """Rotations about x by angles ``t`` (N,) -> (N, 3, 3)."""
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(*np.shape(t), 3, 3)


def rot_y(t: np.ndarray) -> np.ndarray:
    """Rotations about y by angles ``t`` (N,) -> (N, 3, 3)."""
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(*np.shape(t), 3, 3)


def rot_z(t: np.ndarray) -> np.ndarray:
    """Rotations about z by angles ``t`` (N,) -> (N, 3, 3)."""
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(*np.shape(t), 3, 3)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-π, π]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


# ---------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Geometry:
    """Constant geometry of a design, in the frames of the conventions (metres, radians).

    Attributes:
        base_points: (3, 3) rows B_i in {0}.
        platform_points: (3, 3) rows P_i in {3}.
        phi: (3,) leg angles φ_i.
        mount_rotations: (3, 3, 3) Rz(φ_i).
        d4, d5, d6: wrist offsets.
    """

    base_points: np.ndarray
    platform_points: np.ndarray
    phi: np.ndarray
    mount_rotations: np.ndarray
    d4: float
    d5: float
    d6: float

    @classmethod
    def from_design(cls, design: Design) -> Geometry:
        """Geometry of ``design``."""
        phi = np.radians([0.0, 120.0, 240.0])
        ring = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)
        return cls(design.r_B * ring, design.r_P * ring, phi, rot_z(phi),
                   design.d4, design.d5, design.d6)


# ---------------------------------------------------------------------------- pieces
def central_axis_from_o3(o3: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ1, θ2, θ3) with ``O3 = θ3 Rx(θ1) Ry(θ2) e_z`` for platform centres ``o3`` (N, 3)."""
    x, y, z = o3[:, 0], o3[:, 1], o3[:, 2]
    t3 = np.sqrt(x * x + y * y + z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        t2 = np.arcsin(np.clip(x / t3, -1.0, 1.0))
    t1 = np.arctan2(-y, z)
    return t1, t2, t3


def platform_rotation(t1: np.ndarray, t2: np.ndarray) -> np.ndarray:
    """R03 = Rx(θ1) Ry(θ2), (N, 3, 3)."""
    c1, s1, c2, s2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    z = np.zeros_like(t1)
    return np.stack([c2, z, s2, s1 * s2, c1, -s1 * c2, -c1 * s2, s1, c1 * c2],
                    axis=-1).reshape(-1, 3, 3)


def wrist_rotation(t4: np.ndarray, t5: np.ndarray, t6: np.ndarray) -> np.ndarray:
    """R36 = Rz(θ4) Ry(θ5) Rz(θ6), (N, 3, 3)."""
    return rot_z(t4) @ rot_y(t5) @ rot_z(t6)


def wrist_angles(r36: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """ZYZ angles (θ4, θ5, θ6) of R36 (N, 3, 3) -> (N, 3), branch as in the module doc.

    ``previous``: (N, 3) wrist angles of nearby solutions, or None.
    """
    r02, r12, r22 = r36[:, 0, 2], r36[:, 1, 2], r36[:, 2, 2]
    r20, r21 = r36[:, 2, 0], r36[:, 2, 1]
    sb = np.hypot(r02, r12)
    t5 = np.arctan2(sb, r22)
    t4 = np.arctan2(r12, r02)
    t6 = np.arctan2(r21, -r20)
    if previous is not None:
        alt4, alt6 = wrap(t4 + np.pi), wrap(t6 + np.pi)
        d_main = (wrap(t4 - previous[:, 0]) ** 2 + (t5 - previous[:, 1]) ** 2
                  + wrap(t6 - previous[:, 2]) ** 2)
        d_alt = (wrap(alt4 - previous[:, 0]) ** 2 + (t5 + previous[:, 1]) ** 2
                 + wrap(alt6 - previous[:, 2]) ** 2)
        flip = d_alt < d_main
        t4 = np.where(flip, alt4, t4)
        t5 = np.where(flip, -t5, t5)
        t6 = np.where(flip, alt6, t6)
    singular = sb < _SINGULAR_SIN
    if np.any(singular):
        # Rz(θ4) Ry(0 or π) Rz(θ6): only θ4 ± θ6 is defined; keep θ4.
        keep4 = np.zeros_like(t4) if previous is None else previous[:, 0]
        up = r22 > 0  # θ5 = 0: R = Rz(θ4 + θ6)
        total = np.arctan2(r36[:, 1, 0], r36[:, 0, 0])
        t4 = np.where(singular, keep4, t4)
        t6 = np.where(singular & up, wrap(total - keep4), t6)
        t5 = np.where(singular & up, 0.0, t5)
    return np.stack([t4, t5, t6], axis=1)


def leg_vectors(geometry: Geometry, o3: np.ndarray, r03: np.ndarray) -> np.ndarray:
    """Vectors B_i -> P_i in {0}, (N, 3 legs, 3): eq. (2) before the norm."""
    p0 = np.einsum("nij,kj->nki", r03, geometry.platform_points)
    return o3[:, None, :] + p0 - geometry.base_points[None, :, :]


def leg_joint_values(geometry: Geometry, r03: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """Joint values (sx, sy, sz, slide, ux, uy) of the three legs, (N, 3, 6).

    ``legs`` are the vectors B_i -> P_i (N, 3, 3) in {0} and ``r03`` the platform rotations.
    """
    length = np.sqrt(np.einsum("nki,nki->nk", legs, legs))
    # leg direction in each mount frame Rz(φ_i): u' = Rz(φ_i)ᵀ u
    u = np.einsum("kji,nkj->nki", geometry.mount_rotations, legs) / length[..., None]
    sy = np.arcsin(np.clip(u[..., 0], -1.0, 1.0))
    sx = np.arctan2(-u[..., 1], u[..., 2])
    # M = (Rx(sx) Ry(sy))ᵀ Rz(φ)ᵀ R03 Rz(φ) = Rz(sz) Rx(ux) Ry(uy)
    rel = np.einsum("kji,njl,klm->nkim", geometry.mount_rotations, r03, geometry.mount_rotations)
    cx, sxs, cy, sys_ = np.cos(sx), np.sin(sx), np.cos(sy), np.sin(sy)
    # columns of A = Rx(sx) Ry(sy) = [[cy, 0, sy], [sx sy, cx, -sx cy], [-cx sy, sx, cx cy]]
    a0 = np.stack([cy, sxs * sys_, -cx * sys_], axis=-1)
    a1 = np.stack([np.zeros_like(cy), cx, sxs], axis=-1)
    a2 = np.stack([sys_, -sxs * cy, cx * cy], axis=-1)
    # M[i, j] = A[:, i] · rel[:, j]
    m01 = np.einsum("nki,nki->nk", a0, rel[..., :, 1])
    m11 = np.einsum("nki,nki->nk", a1, rel[..., :, 1])
    m21 = np.einsum("nki,nki->nk", a2, rel[..., :, 1])
    m20 = np.einsum("nki,nki->nk", a2, rel[..., :, 0])
    m22 = np.einsum("nki,nki->nk", a2, rel[..., :, 2])
    ux = np.arcsin(np.clip(m21, -1.0, 1.0))
    sz = np.arctan2(-m01, m11)
    uy = np.arctan2(-m20, m22)
    return np.stack([sx, sy, sz, length, ux, uy], axis=-1)


# ---------------------------------------------------------------------------- results
@dataclass
class Solution:
    """Joint values of N closed configurations, in the column order of :data:`JOINT_NAMES`.

    Attributes:
        joints: (N, 24) joint values (m for prismatic joints, rad for revolute ones).
        o3: (N, 3) platform centres in {0} [m].
        r03: (N, 3, 3) platform rotations.
        singular_wrist: (N,) True where θ5 = 0 exactly (θ4 was fixed by convention).
    """

    joints: np.ndarray
    o3: np.ndarray
    r03: np.ndarray
    singular_wrist: np.ndarray

    @property
    def a(self) -> np.ndarray:
        """Actuated coordinates (l1, l2, l3, θ4, θ5, θ6), (N, 6)."""
        return self.joints[:, ACTUATED_COLUMNS]

    @property
    def s(self) -> np.ndarray:
        """Serial coordinates (θ1 … θ6) of the central axis and wrist, (N, 6)."""
        return self.joints[:, SERIAL_COLUMNS]


def _assemble(geometry: Geometry, theta: np.ndarray, wrist: np.ndarray) -> Solution:
    """Closed configurations from central-axis coordinates (N, 3) and wrist angles (N, 3)."""
    r03 = platform_rotation(theta[:, 0], theta[:, 1])
    o3 = theta[:, 2:3] * r03[:, :, 2]
    legs = leg_joint_values(geometry, r03, leg_vectors(geometry, o3, r03))
    n = o3.shape[0]
    joints = np.empty((n, len(JOINT_NAMES)))
    joints[:, :18] = legs.reshape(n, 18)
    joints[:, 18:21] = theta
    joints[:, 21:24] = wrist
    return Solution(joints, o3, r03, np.abs(np.sin(wrist[:, 1])) < _SINGULAR_SIN)


# ---------------------------------------------------------------------------- inverse
def check_poses(positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate (N, 3) positions and (N, 3, 3) rotation matrices; return them as float arrays."""
    p = np.asarray(positions, dtype=float)
    r = np.asarray(rotations, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInput("positions", f"expected shape (N, 3), got {p.shape}")
    if r.shape != (p.shape[0], 3, 3):
        raise InvalidInput("rotations", f"expected shape ({p.shape[0]}, 3, 3), got {r.shape}")
    if not np.all(np.isfinite(p)):
        raise InvalidInput("positions", "non-finite value")
    if not np.all(np.isfinite(r)):
        raise InvalidInput("rotations", "non-finite value")
    err = np.abs(np.einsum("nji,njk->nik", r, r) - np.eye(3)).max(axis=(1, 2), initial=0.0)
    det = np.linalg.det(r) if len(r) else np.ones(0)
    bad = (err > 1e-9) | (det < 0)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InvalidInput("rotations", f"pose {k} is not a rotation matrix "
                           f"(|RᵀR - I| = {err[k]:.1e}, det = {det[k]:.6f})")
    return p, r


def inverse(geometry: Geometry, positions: np.ndarray, rotations: np.ndarray,
            previous: np.ndarray | None = None) -> Solution:
    """Closed-form inverse kinematics of N TCP poses in {0} (no limit checks).

    Args:
        geometry: design geometry.
        positions: (N, 3) TCP positions O6 [m].
        rotations: (N, 3, 3) tool orientations R06.
        previous: optional (N, 6) actuated coordinates of nearby solutions (wrist branch).
    """
    o5 = positions - geometry.d6 * rotations[:, :, 2]
    t1, t2, dist = central_axis_from_o3(o5)
    r03 = platform_rotation(t1, t2)
    r36 = np.einsum("nji,njk->nik", r03, rotations)
    wrist = wrist_angles(r36, None if previous is None else np.asarray(previous)[:, 3:6])
    # θ3 = |O5| - d4 - d5 is negative when the wrist centre is too close to O0: the limit
    # check of central_slide then reports it.
    return _assemble(geometry, np.stack([t1, t2, dist - (geometry.d4 + geometry.d5)], 1), wrist)


def platform_inverse(geometry: Geometry, o3: np.ndarray) -> Solution:
    """Closed configurations for platform centres ``o3`` (N, 3) with the wrist at zero."""
    return _assemble(geometry, np.stack(central_axis_from_o3(o3), 1), np.zeros((len(o3), 3)))


# ---------------------------------------------------------------------------- forward
@dataclass
class CentralAxis:
    """Result of Newton's method on eq. (2).

    Attributes:
        theta: (N, 3) central-axis coordinates (θ1, θ2, θ3).
        converged: (N,) True where the leg-length residual fell below the tolerance.
        residual: (N,) max |(|B_i P_i| - l_i)| at the last iterate [m].
        iterations: iterations performed (for the slowest pose).
    """

    theta: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: int


def central_axis_guess(geometry: Geometry, lengths: np.ndarray) -> np.ndarray:
    """Starting point for Newton: platform parallel to the base at the mean leg length."""
    rb = np.linalg.norm(geometry.base_points[0])
    rp = np.linalg.norm(geometry.platform_points[0])
    mean = lengths.mean(axis=1)
    t3 = np.sqrt(np.maximum(mean * mean - (rb - rp) ** 2, 1e-6))
    return np.stack([np.zeros_like(t3), np.zeros_like(t3), t3], axis=1)


def solve_central_axis(geometry: Geometry, lengths: np.ndarray, guess: np.ndarray | None = None,
                       *, tol: float = 1e-12, max_iter: int = 30) -> CentralAxis:
    """Newton's method on eq. (2): find (θ1, θ2, θ3) with |O3 + R03 p_i - b_i| = l_i.

    Residual ``f_i = |c_i|² - l_i²`` with ``c_i = R03 (θ3 e_z + p_i) - b_i``; its Jacobian is
    ``∂f_i/∂θ = 2 c_iᵀ [e_x × R w_i, (Rx e_y) × R w_i, R e_z]`` with ``w_i = θ3 e_z + p_i``.

    Args:
        geometry: design geometry.
        lengths: (N, 3) leg lengths [m].
        guess: (N, 3) starting points (warm start); default :func:`central_axis_guess`.
        tol: convergence tolerance on the leg-length residual [m].
        max_iter: iteration cap; poses not converged by then are flagged, not returned as
            solutions.
    """
    theta = central_axis_guess(geometry, lengths) if guess is None else np.array(guess, float)
    b, p = geometry.base_points, geometry.platform_points
    n = len(lengths)
    active = np.arange(n)
    residual = np.full(n, np.inf)
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 - `it` is reported
        th = theta[active]
        r = platform_rotation(th[:, 0], th[:, 1])
        w = p[None, :, :] + np.stack([np.zeros_like(th[:, 2])] * 2 + [th[:, 2]], 1)[:, None, :]
        rw = np.einsum("nij,nkj->nki", r, w)
        c = rw - b[None]
        norm = np.sqrt(np.einsum("nki,nki->nk", c, c))
        res = np.abs(norm - lengths[active]).max(axis=1)
        residual[active] = res
        done = res < tol
        if np.all(done):
            active = active[:0]
            break
        ex = np.array([1.0, 0.0, 0.0])
        # Rx(θ1) e_y is the second column of Rx(θ1) = (0, cos θ1, sin θ1)
        axis_y = np.stack([np.zeros_like(th[:, 0]), np.cos(th[:, 0]), np.sin(th[:, 0])], 1)
        j1 = np.cross(ex, rw)
        j2 = np.cross(axis_y[:, None, :], rw)
        j3 = np.broadcast_to(r[:, None, :, 2], rw.shape)
        jac = 2.0 * np.stack([np.einsum("nki,nki->nk", c, jj) for jj in (j1, j2, j3)], axis=-1)
        f = norm * norm - lengths[active] ** 2
        keep = ~done
        with np.errstate(all="ignore"):
            step = np.linalg.solve(jac[keep], f[keep][..., None])[..., 0]
        idx = active[keep]
        theta[idx] = th[keep] - step
        active = idx
        bad = ~np.all(np.isfinite(theta[active]), axis=1)
        if np.any(bad):
            residual[active[bad]] = np.inf
            theta[active[bad]] = np.nan
            active = active[~bad]
    converged = np.isfinite(residual) & (residual < tol)
    converged &= theta[:, 2] > 0
    return CentralAxis(theta, converged, residual, it)


def forward(geometry: Geometry, actuated: np.ndarray, guess: np.ndarray | None = None,
            **newton) -> tuple[Solution, CentralAxis]:
    """Forward kinematics of N actuated coordinate vectors (N, 6) (no limit checks).

    Returns the closed configurations and the Newton report; rows whose Newton did not
    converge contain NaN.
    """
    a = np.asarray(actuated, dtype=float)
    axis = solve_central_axis(geometry, a[:, :3], guess, **newton)
    sol = _assemble(geometry, axis.theta, a[:, 3:6])
    sol.joints[~axis.converged] = np.nan
    return sol, axis


def tcp_pose(geometry: Geometry, sol: Solution) -> tuple[np.ndarray, np.ndarray]:
    """TCP positions (N, 3) and tool rotations (N, 3, 3) in {0} of closed configurations."""
    w = sol.joints[:, 21:24]
    r06 = sol.r03 @ wrist_rotation(w[:, 0], w[:, 1], w[:, 2])
    o6 = sol.o3 + (geometry.d4 + geometry.d5) * sol.r03[:, :, 2] + geometry.d6 * r06[:, :, 2]
    return o6, r06


# ---------------------------------------------------------------------------- limits
@dataclass
class LimitCheck:
    """Joint-range check of N configurations.

    Attributes:
        violated: (N, 24) True where a joint of :data:`JOINT_NAMES` is out of its range.
        reachable: (N,) True where no joint is out of range (and the values are finite).
        reason: (N,) name of the first violated joint ('' where reachable).
    """

    violated: np.ndarray
    reachable: np.ndarray
    reason: np.ndarray


def check_limits(joints: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> LimitCheck:
    """Compare (N, 24) joint values with ranges ``lower``/``upper`` (24,); NaN counts as out."""
    violated = ~((joints >= lower) & (joints <= upper))
    reachable = ~violated.any(axis=1)
    names = np.array(("",) + JOINT_NAMES)
    first = np.where(reachable, 0, np.argmax(violated, axis=1) + 1)
    return LimitCheck(violated, reachable, names[first])
