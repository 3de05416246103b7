"""Validation of TCP poses: positions [m] and rotation matrices, one pose or (N, ...) arrays."""

from __future__ import annotations

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.validation import real_array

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
        InvalidInput: not real numbers, wrong size, non-finite value, or not a rotation matrix.
    """
    p = real_array("position", position, (3,)).tolist()
    r = real_array("rotation", rotation, (3, 3)).ravel().tolist()
    err = rotation_error(r)
    if err > ROTATION_TOL:
        raise InvalidInput("rotation", f"not a rotation matrix (error {err:.1e} from SO(3))")
    return p, r


def check_poses(positions, rotations) -> tuple[np.ndarray, np.ndarray]:
    """Validate the shapes and finiteness of (N, 3) positions and (N, 3, 3) rotations.

    The SO(3) test of each rotation (:func:`rotation_error`) is made chunk by chunk by the
    caller, where the entries are already in cache; see :func:`raise_bad_rotation`.
    """
    p = real_array("positions", positions, (None, 3))
    r = real_array("rotations", rotations, (len(p), 3, 3))
    return p, r


def raise_bad_rotation(err: np.ndarray, offset: int) -> None:
    """Raise for the first entry of ``err`` (rotation errors of a chunk) above the tolerance."""
    bad = err > ROTATION_TOL
    if bad.any():
        k = int(np.argmax(bad))
        raise InvalidInput("rotations", f"pose {offset + k} is not a rotation matrix "
                           f"(error {err[k]:.1e} from SO(3))")
