"""Validation of TCP poses: positions [m] and rotation matrices, one pose or (N, ...) arrays."""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInput

ROTATION_TOL = 1e-9  #: largest accepted :func:`rotation_error`


def rotation_error(r):
    """Distance of a matrix from SO(3), from its 9 row-major entries (floats or arrays).

    Sum of |‖c0‖² - 1|, |‖c1‖² - 1|, |c0·c1| and |c0 × c1 - c2| over the columns c0, c1, c2:
    zero exactly for a rotation matrix (orthonormal and right-handed).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return (abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0)
            + abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0)
            + abs(r00 * r01 + r10 * r11 + r20 * r21)
            + abs(r10 * r21 - r20 * r11 - r02)
            + abs(r20 * r01 - r00 * r21 - r12)
            + abs(r00 * r11 - r10 * r01 - r22))


def check_pose(position, rotation) -> tuple[list[float], list[float]]:
    """Validate one pose; return its position (3) and rotation (9, row-major) as floats.

    Raises:
        InvalidInput: wrong size, non-finite value, or not a rotation matrix.
    """
    try:
        p = np.asarray(position, dtype=float).ravel().tolist()
        r = np.asarray(rotation, dtype=float).ravel().tolist()
    except (TypeError, ValueError) as exc:
        raise InvalidInput("pose", f"not numeric: {exc}") from None
    if len(p) != 3:
        raise InvalidInput("position", f"expected 3 values, got {len(p)}")
    if len(r) != 9:
        raise InvalidInput("rotation", f"expected a 3×3 matrix, got {len(r)} values")
    if not all(math.isfinite(x) for x in p):
        raise InvalidInput("position", f"non-finite value in {p}")
    if not all(math.isfinite(x) for x in r):
        raise InvalidInput("rotation", "non-finite value")
    err = rotation_error(r)
    if err > ROTATION_TOL:
        raise InvalidInput("rotation", f"not a rotation matrix (error {err:.1e} from SO(3))")
    return p, r


def check_poses(positions, rotations) -> tuple[np.ndarray, np.ndarray]:
    """Validate the shapes and finiteness of (N, 3) positions and (N, 3, 3) rotations.

    The SO(3) test of each rotation (:func:`rotation_error`) is made chunk by chunk by the
    caller, where the entries are already in cache; see :func:`raise_bad_rotation`.
    """
    p = np.asarray(positions, dtype=float)
    r = np.asarray(rotations, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInput("positions", f"expected shape (N, 3), got {p.shape}")
    if r.shape != (p.shape[0], 3, 3):
        raise InvalidInput("rotations", f"expected shape ({p.shape[0]}, 3, 3), got {r.shape}")
    for name, arr in (("positions", p), ("rotations", r)):
        if not np.isfinite(arr).all():
            k = int(np.argmax(~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1)))
            raise InvalidInput(name, f"non-finite value in pose {k}")
    return p, r


def raise_bad_rotation(err: np.ndarray, offset: int) -> None:
    """Raise for the first entry of ``err`` (rotation errors of a chunk) above the tolerance."""
    bad = err > ROTATION_TOL
    if bad.any():
        k = int(np.argmax(bad))
        raise InvalidInput("rotations", f"pose {offset + k} is not a rotation matrix "
                           f"(error {err[k]:.1e} from SO(3))")
