"""The motor vectors of the PMWM's chains: the screws its Jacobians are built of (eq. 4-8).

A *motor vector* is the unit twist [v; ω] that one joint's unit rate gives a reference point
of the distal body: [s × (o - r); s] for a revolute joint of axis s through r, [s; 0] for a
prismatic joint along s (:func:`motor_vectors`, generic). :func:`chains` gives, at N closed
configurations, the points and axes of the central axis, the wrist and the three legs in the
base frame {0} [m]; :func:`sigma_min_3x3` the smallest singular value of 3×3 matrices in
closed form. Used by :mod:`pmwm_pin.model.jacobian`.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.joints import COLUMN

LEG_JOINTS = ("sx", "sy", "sz", "slide", "ux", "uy")  #: a leg's joints, base to platform


# ---------------------------------------------------------------------------- rotations
def rot(axis: int, t: np.ndarray) -> np.ndarray:
    """Rotations about the base axis ``axis`` (0, 1, 2 for x, y, z) by angles (N,) -> (N, 3, 3)."""
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(np.shape(t) + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def sigma_min_3x3(k: Sequence) -> np.ndarray:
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


# ---------------------------------------------------------------------------- motor vectors
def motor_vectors(kinds: Sequence[str], axes: np.ndarray, points: np.ndarray,
                  ref: np.ndarray) -> np.ndarray:
    """Motor vectors [v; ω] at ``ref`` of a chain of joints, batched: (N, 6, n).

    Args:
        kinds: ``"R"`` (revolute) or ``"P"`` (prismatic) per joint, n entries.
        axes: (N, n, 3) unit joint axes, in the frame of the result.
        points: (N, n, 3) a point on each axis (ignored for prismatic joints).
        ref: (N, 3) reference point whose velocity is v.
    """
    revolute = np.array([k == "R" for k in kinds])
    if not np.all(revolute | np.array([k == "P" for k in kinds])):
        raise ValueError(f"joint kinds must be 'R' or 'P', got {list(kinds)}")
    lever = ref[:, None, :] - points
    v = np.where(revolute[None, :, None], np.cross(axes, lever), axes)
    w = np.where(revolute[None, :, None], axes, 0.0)
    return np.concatenate([v, w], axis=2).transpose(0, 2, 1)


# ---------------------------------------------------------------------------- the chains
@dataclass
class Chains:
    """Joint axes of the PMWM at N configurations, from the conventions' closed form.

    Attributes:
        r03: (N, 3, 3) platform rotations; o3, o4, o5, o6: (N, 3) points of the central axis.
        central_axes, central_points: (N, 6, 3) axes and points of θ1 … θ6.
        leg_dirs: (N, 3, 3) unit leg directions u_i = Rz(φ_i) Rx(sx) Ry(sy) e_z;
        leg_ends: (N, 3, 3) P_i = B_i + l_i u_i, the legs' own platform points;
        platform_points: (N, 3, 3) P_i = O3 + R03 p_i in {0} (the same points when the
            configuration is closed).
        joints: (N, 24) the configurations.

    ``leg_axes`` and ``leg_points`` (N, 3 legs, 6, 3), the axes and points of each leg's
    joints, are computed when first asked for (only the leg motor vectors need them).
    """

    r03: np.ndarray
    o3: np.ndarray
    o4: np.ndarray
    o5: np.ndarray
    o6: np.ndarray
    central_axes: np.ndarray
    central_points: np.ndarray
    leg_dirs: np.ndarray
    leg_ends: np.ndarray
    platform_points: np.ndarray
    joints: np.ndarray = field(repr=False)
    geometry: Geometry = field(repr=False)

    @functools.cached_property
    def _leg_frames(self) -> tuple[np.ndarray, np.ndarray]:
        n, base = len(self.joints), self.geometry.base_points
        leg_axes, leg_points = np.empty((n, 3, 6, 3)), np.empty((n, 3, 6, 3))
        for i in range(3):
            sx, sy, sz, _, ux, _ = (self.joints[:, COLUMN[f"leg{i + 1}_{k}"]] for k in LEG_JOINTS)
            mount = rot(2, np.full(n, np.arctan2(self.geometry.sin_phi[i],
                                                 self.geometry.cos_phi[i])))
            a1 = mount @ rot(0, sx)
            a3 = a1 @ rot(1, sy) @ rot(2, sz)
            u, b, p = self.leg_dirs[:, i], np.broadcast_to(base[i], (n, 3)), self.leg_ends[:, i]
            leg_axes[:, i] = np.stack([mount[:, :, 0], a1[:, :, 1], u, u, a3[:, :, 0],
                                       (a3 @ rot(0, ux))[:, :, 1]], axis=1)
            leg_points[:, i] = np.stack([b, b, b, b, p, p], axis=1)
        return leg_axes, leg_points

    @property
    def leg_axes(self) -> np.ndarray:
        """(N, 3, 6, 3) the axes of each leg's joints (sx, sy, sz, slide, ux, uy) in {0}."""
        return self._leg_frames[0]

    @property
    def leg_points(self) -> np.ndarray:
        """(N, 3, 6, 3) a point on each of those axes: B_i for the first four, P_i after."""
        return self._leg_frames[1]


def chains(g: Geometry, joints: np.ndarray) -> Chains:
    """Joint axes and points of closed configurations ``joints`` (N, 24), in {0}."""
    j = np.asarray(joints, dtype=float)
    n = len(j)
    t1, t2, t3, t4, t5, t6 = (j[:, COLUMN[c]] for c in (
        "central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll"))
    if any(g.zeros):  # the true angles of a built machine's wrist
        t4, t5, t6 = t4 + g.zeros[0], t5 + g.zeros[1], t6 + g.zeros[2]
    rx1 = rot(0, t1)
    r03 = rx1 @ rot(1, t2)
    z3 = r03[:, :, 2]
    o3 = t3[:, None] * z3
    o4 = o3 + g.d4 * z3
    o5 = o4 + g.d5 * z3
    r04 = r03 @ rot(2, t4)
    r06 = r04 @ rot(1, t5) @ rot(2, t6)
    o6 = o5 + g.d6 * r06[:, :, 2]
    zero = np.zeros((n, 3))
    ex = np.broadcast_to([1.0, 0.0, 0.0], (n, 3))
    central_axes = np.stack([ex, rx1[:, :, 1], z3, z3, r04[:, :, 1], r06[:, :, 2]], axis=1)
    central_points = np.stack([zero, zero, o3, o4, o5, o5], axis=1)
    dirs = np.empty((n, 3, 3))
    for i in range(3):  # Rx(sx) Ry(sy) e_z = (sin sy, -sin sx cos sy, cos sx cos sy), turned by φ_i
        sx, sy = j[:, COLUMN[f"leg{i + 1}_sx"]], j[:, COLUMN[f"leg{i + 1}_sy"]]
        a, b = np.sin(sy), -np.sin(sx) * np.cos(sy)
        dirs[:, i, 0] = g.cos_phi[i] * a - g.sin_phi[i] * b
        dirs[:, i, 1] = g.sin_phi[i] * a + g.cos_phi[i] * b
        dirs[:, i, 2] = np.cos(sx) * np.cos(sy)
    lengths = j[:, [COLUMN[f"leg{i}_slide"] for i in (1, 2, 3)]]
    if g.errors is not None:  # a built machine's true lengths
        lengths = lengths + g.length_offsets
    ends = g.base_points[None] + lengths[:, :, None] * dirs
    platform = o3[:, None, :] + np.einsum("nij,kj->nki", r03, g.platform_points)
    return Chains(r03, o3, o4, o5, o6, central_axes, central_points, dirs, ends, platform, j, g)
