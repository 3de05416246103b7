"""Closed-form inverse and Newton forward kinematics of the PMWM, one pose or millions.

The paper's section 3.1 (eq. 1-2) in the conventions of ``docs/conventions.md``.
Everything is expressed in the base frame {0}; lengths in m, angles in rad.

Inverse kinematics (closed form):

1. wrist centre ``O5 = O6 - d6 z6``; the central axis passes through it, so
   ``R03 = Rx(θ1) Ry(θ2)`` with ``z3 = O5 / |O5|`` and ``θ3 = |O5| - d4 - d5``;
2. wrist angles: ``R03ᵀ R06 = Rz(θ4) Ry(θ5) Rz(θ6)`` (ZYZ Euler angles);
3. legs, eq. (2): ``l_i = |O3 + R03 p_i - b_i|``;
4. passive leg angles from the closure ``Rz(φ_i) Rx(sx) Ry(sy) Rz(sz) Rx(ux) Ry(uy) = R03 Rz(φ_i)``:
   the leg direction ``u`` in the mount frame fixes ``sy = asin(u_x)``, ``sx = atan2(-u_y, u_z)``;
   the remaining rotation ``M = Rz(sz) Rx(ux) Ry(uy)`` is decomposed as ZXY Euler angles,
   ``ux = asin(M21)``, ``sz = atan2(-M01, M11)``, ``uy = atan2(-M20, M22)``.

Forward kinematics: Newton's method on eq. (2) in (θ1, θ2, θ3) with the analytic 3×3 Jacobian
(solved by Cramer's rule), then the same closed forms for the wrist and the passive angles.

Wrist branch (deterministic): the roll-pitch-roll wrist has two solutions
``(θ4, θ5, θ6)`` and ``(θ4 ± π, -θ5, θ6 ± π)``. Without a previous solution the branch with
``θ5 ≥ 0`` is taken. With a previous solution (the six actuated coordinates of a nearby pose),
the branch nearest to it in wrapped angle distance is taken. At ``θ5 = 0`` (the wrist
singularity) only ``θ4 + θ6`` is defined: ``θ4`` is kept at its previous value (0 without one)
and ``θ6`` takes the rest; likewise ``θ4 - θ6`` at ``θ5 = π``. The two rolls lie in
(-π, π]: within :data:`SEAM` of -π they are returned as π, so that the last bit of a sine,
which differs between :mod:`math` and numpy, cannot put one pose's θ6 at π and the same
pose's in a batch at -π.

Implementation: the formulas are written once, on components (scalars or arrays), against a
small math namespace. One pose runs them on Python floats with :mod:`math` (a few µs); a batch
runs them on numpy arrays in cache-sized chunks (no Python loop over poses).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmwm_pin.model.backends import CHUNK, ArrayMath, FloatMath, wrap
from pmwm_pin.model.equations import (
    Geometry,
    central_axis,
    inverse,
    leg_joints,
    platform_axes,
    platform_joints,
    tcp,
)
from pmwm_pin.model.joints import COLUMN, JOINT_NAMES
from pmwm_pin.model.poses import raise_bad_rotation, rotation_error


# ---------------------------------------------------------------------------- one pose
def inverse_one(g: Geometry, position, rotation, previous=None) -> tuple[list[float], bool]:
    """The 24 joint values (``JOINT_NAMES`` order) of one TCP pose in {0} (no limit checks).

    Also returns whether the wrist is singular (|sin θ5| < :data:`SINGULAR_SIN`: θ4 kept).

    Args:
        g: design geometry.
        position: TCP position O6 in {0} [m], 3 numbers.
        rotation: R06, a 3×3 array.
        previous: optional actuated coordinates (6) of a nearby solution (wrist branch),
            finite, wrist angles wrapped to (-π, π] (see :mod:`pmwm_pin.validation`).

    Raises:
        ZeroDivisionError: the wrist centre is at O0 or a leg has zero length.
    """
    p = np.asarray(position, dtype=float).ravel().tolist()
    r = np.asarray(rotation, dtype=float).ravel().tolist()
    prev = None if previous is None else tuple(float(x) for x in previous[3:6])
    joints, singular = inverse(FloatMath, g, p, r, prev)
    return joints, bool(singular)


def central_axis_guess(xp, g: Geometry, lengths) -> tuple:
    """Newton's starting point: platform parallel to the base at the mean leg length."""
    mean = (lengths[0] + lengths[1] + lengths[2]) / 3.0
    t3 = xp.sqrt(xp.maximum(mean * mean - (g.r_B - g.r_P) ** 2, 1e-6))
    return 0.0 * t3, 0.0 * t3, t3


def forward_one(g: Geometry, a, guess=None, *, tol: float = 1e-12, max_iter: int = 30):
    """Forward kinematics of one actuated vector ``a`` (6): Newton, then the closed forms.

    Args:
        g: design geometry.
        a: (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        guess: (θ1, θ2, θ3) to start Newton from; default :func:`central_axis_guess`.
        tol: tolerance on the leg-length residual [m].
        max_iter: Newton iteration cap.

    Returns:
        ``(joints, position, rotation, residual, iterations)``: the 24 joint values, the TCP
        position (3) and R06 (9 entries, row-major), the final residual [m] and iterations.
        The caller checks ``residual < tol`` and ``θ3 > 0``.

    Raises:
        ZeroDivisionError: Newton met a singular Jacobian.
    """
    a = [float(x) for x in a]
    start = (central_axis_guess(FloatMath, g, a[:3]) if guess is None
             else tuple(float(x) for x in guess))
    t1, t2, t3, residual, it = central_axis(FloatMath, g, a[:3], start, tol, max_iter)
    x3, y3, z3 = platform_axes(FloatMath, t1, t2)
    joints = leg_joints(FloatMath, g, x3, y3, z3, t3) + [t1, t2, t3, *a[3:6]]
    pos, rot = tcp(FloatMath, g, t1, t2, t3, *a[3:6])
    return joints, pos, rot, residual, it


# ---------------------------------------------------------------------------- batches
@dataclass
class ClosedFormInverse:
    """Inverse kinematics of N poses.

    Attributes:
        joints: (N, 24) joint values in ``JOINT_NAMES`` order.
        reachable: (N,) no joint out of range (NaN counts as out), or None without ranges.
        first: (N,) int8 index in ``JOINT_NAMES`` of the first violated joint (-1:
            reachable), or None without ranges.
        singular: (N,) the wrist is singular (|sin θ5| < SINGULAR_SIN; θ4 kept).

    The joints take 192 bytes a pose, the flags 3: nothing else is kept.
    """

    joints: np.ndarray
    singular: np.ndarray
    reachable: np.ndarray | None
    first: np.ndarray | None


def inverse_batch(g: Geometry, positions: np.ndarray, rotations: np.ndarray,
                  previous: np.ndarray | None = None, *, lower: np.ndarray | None = None,
                  upper: np.ndarray | None = None) -> ClosedFormInverse:
    """Inverse kinematics of N TCP poses, with range checks when ranges are given.

    Args:
        g: design geometry.
        positions: (N, 3) finite TCP positions in {0} [m].
        rotations: (N, 3, 3) finite tool rotations R06, each checked to be in SO(3).
        previous: optional (N, 6) actuated coordinates of nearby solutions.
        lower: optional (24,) lower joint bounds in ``JOINT_NAMES`` order.
        upper: optional (24,) upper joint bounds, given with ``lower``.

    Raises:
        InvalidInput: a rotation is not in SO(3) (the first such pose is named).
    """
    n = len(positions)
    joints = np.empty((n, len(JOINT_NAMES)))
    singular = np.empty(n, dtype=bool)
    checked = lower is not None
    reachable = np.empty(n, dtype=bool) if checked else None
    first = np.empty(n, dtype=np.int8) if checked else None
    flat = rotations.reshape(n, 9)
    if checked:
        lo, hi = np.asarray(lower)[:, None], np.asarray(upper)[:, None]
    with np.errstate(all="ignore"):
        for s in range(0, n, CHUNK):
            e = min(s + CHUNK, n)
            r = flat[s:e].T.copy()
            raise_bad_rotation(rotation_error(r), s)
            prev = None if previous is None else previous[s:e, 3:6].T.copy()
            out, singular[s:e] = inverse(ArrayMath, g, positions[s:e].T.copy(), r, prev)
            out = np.stack(out)
            joints[s:e] = out.T
            if checked:
                bad = ~((out >= lo) & (out <= hi))
                ok = ~bad.any(axis=0)
                reachable[s:e] = ok
                first[s:e] = np.where(ok, -1, np.argmax(bad, axis=0))
    return ClosedFormInverse(joints, singular, reachable, first)


@dataclass
class ClosedFormForward:
    """Forward kinematics of N actuated vectors.

    Attributes:
        joints: (N, 24) joint values (``JOINT_NAMES`` order; NaN where not converged).
        positions: (N, 3) TCP positions in {0} [m] (NaN where not converged).
        rotations: (N, 3, 3) tool rotations R06 (NaN where not converged).
        converged: (N,) Newton reached ``tol`` at an assembly with θ3 > 0.
        residual: (N,) leg-length residual at the last iterate [m].
        iterations: most Newton iterations any chunk needed.
    """

    joints: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: int


def forward_batch(g: Geometry, actuated: np.ndarray, guess: np.ndarray | None = None, *,
                  tol: float = 1e-12, max_iter: int = 30) -> ClosedFormForward:
    """Forward kinematics of N actuated vectors (N, 6), vectorised (see :func:`forward_one`)."""
    n = len(actuated)
    joints = np.empty((n, len(JOINT_NAMES)))
    positions = np.empty((n, 3))
    rotations = np.empty((n, 9))
    residual = np.empty(n)
    iterations = 0
    with np.errstate(all="ignore"):
        for s in range(0, n, CHUNK):
            e = min(s + CHUNK, n)
            a = actuated[s:e].T.copy()
            start = (central_axis_guess(ArrayMath, g, a[:3]) if guess is None
                     else guess[s:e].T.copy())
            t1, t2, t3, res, it = central_axis(ArrayMath, g, a[:3], start, tol, max_iter)
            iterations = max(iterations, it)
            x3, y3, z3 = platform_axes(ArrayMath, t1, t2)
            joints[s:e] = np.stack(leg_joints(ArrayMath, g, x3, y3, z3, t3)
                                   + [t1, t2, t3, *a[3:6]], 1)
            pos, rot = tcp(ArrayMath, g, t1, t2, t3, *a[3:6])
            positions[s:e] = np.stack(pos, 1)
            rotations[s:e] = np.stack(rot, 1)
            residual[s:e] = res
    converged = (residual < tol) & (joints[:, COLUMN["central_slide"]] > 0)
    converged &= np.isfinite(joints).all(axis=1)
    joints[~converged] = np.nan
    positions[~converged] = np.nan
    rotations[~converged] = np.nan
    return ClosedFormForward(joints, positions, rotations.reshape(n, 3, 3), converged, residual,
                        iterations)


def platform_configurations(model, points: np.ndarray, *,
                            tool_rotation: np.ndarray | None = None) -> np.ndarray:
    """Closed configurations q (N, nq) of ``model`` with O3 at ``points`` (N, 3) [m] in {0}.

    The tool is held at R06 = ``tool_rotation`` (default the working orientation of
    :mod:`pmwm_pin.task`); ``model`` is a :class:`pmwm_pin.model.core.PmwmModel` (its geometry and
    its joint-name mapping). No range checks.
    """
    from pmwm_pin.task import working_rotation

    rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation, float)
    r = tuple(float(x) for x in rot.ravel())
    pts = np.asarray(points, dtype=float).T.copy()
    with np.errstate(all="ignore"):
        joints = np.stack(platform_joints(ArrayMath, model.geometry, pts, r), axis=1)
    return model.q_from_joints(joints)


def leg_mismatch(g: Geometry, joints: np.ndarray) -> np.ndarray:
    """How far the leg joints of ``joints`` (N, 24) are from closing the loops, (N,).

    The largest difference between each leg's joint values and those the closed form gives
    for the same central axis (m or rad, angles wrapped): zero for a closed configuration.
    """
    j = np.asarray(joints, dtype=float)
    t1, t2, t3 = j[:, COLUMN["central_ux"]], j[:, COLUMN["central_uy"]], \
        j[:, COLUMN["central_slide"]]
    with np.errstate(all="ignore"):
        legs = np.stack(leg_joints(ArrayMath, g, *platform_axes(ArrayMath, t1, t2), t3), axis=1)
        return np.abs(wrap(legs - j[:, :18])).max(axis=1)
