"""The position problems of a loaded design, with every joint-range check.

Inverse (pose -> joints) and direct (actuated -> pose), on a :class:`pmwm_pin.model.core.PmwmModel`.

Frames and units: every pose is of the TCP frame ``tool`` in the base frame {0}, in m and rad.
``q`` is Pinocchio's configuration of the whole tree (24 one-DOF joints), always mapped by
joint name; ``a`` = (l1, l2, l3, θ4, θ5, θ6) the actuated coordinates and ``s`` = (θ1 … θ6)
the serial coordinates of the central axis and wrist. The closed forms are those of
:mod:`pmwm_pin.model.kinematics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pmwm_pin.exceptions import InvalidInput, NoConvergence, Unreachable, Violation
from pmwm_pin.model import closure
from pmwm_pin.model import kinematics as kin
from pmwm_pin.model.backends import wrap
from pmwm_pin.model.joints import (
    ACTUATED_COLUMNS,
    ACTUATED_NAMES,
    COLUMN,
    JOINT_NAMES,
    SERIAL_COLUMNS,
)
from pmwm_pin.model.poses import check_pose, check_poses
from pmwm_pin.validation import real_array


@dataclass
class InverseResult:
    """Inverse kinematics of one pose.

    Attributes:
        a: (6,) actuated coordinates (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        s: (6,) serial coordinates (θ1, θ2 [rad], θ3 [m], θ4, θ5, θ6 [rad]).
        q: (nq,) Pinocchio configuration, loops closed.
        singular_wrist: True when |sin θ5| < ``equations.SINGULAR_SIN`` (θ4 was kept by the
            branch rule; the pose is still reproduced to 1e-10).
    """

    a: np.ndarray
    s: np.ndarray
    q: np.ndarray
    singular_wrist: bool


@dataclass
class ForwardResult:
    """Forward kinematics of one actuated coordinate vector.

    Attributes:
        pose: TCP placement in {0}.
        a: (6,) actuated coordinates, as given.
        s: (6,) serial coordinates.
        q: (nq,) Pinocchio configuration, loops closed.
        iterations: Newton iterations used.
    """

    pose: pin.SE3
    a: np.ndarray
    s: np.ndarray
    q: np.ndarray
    iterations: int


@dataclass
class InverseBatch:
    """Inverse kinematics of N poses.

    Attributes:
        joints: (N, 24) every joint value in the order of
            :data:`pmwm_pin.model.joints.JOINT_NAMES`.
        reachable: (N,) True where every joint is within its range.
        first: (N,) int8 index in ``JOINT_NAMES`` of the first violated joint (-1 where
            reachable).
        singular_wrist: (N,) |sin θ5| < ``equations.SINGULAR_SIN`` (θ4 kept by the branch rule).
        lower, upper: (24,) the joint ranges checked.

    Derived on each access (a batch keeps 195 bytes a pose): ``a`` (N, 6) the actuated
    coordinates (valid where ``reachable``), ``s`` (N, 6) the serial coordinates,
    ``violated`` (N, 24) which joints are out of range, ``reason`` (N,) the first violated
    joint's name ('' where reachable).
    """

    joints: np.ndarray
    reachable: np.ndarray
    first: np.ndarray
    singular_wrist: np.ndarray
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)

    @property
    def a(self) -> np.ndarray:
        """(N, 6) the actuated coordinates."""
        return self.joints[:, ACTUATED_COLUMNS]

    @property
    def s(self) -> np.ndarray:
        """(N, 6) the serial coordinates."""
        return self.joints[:, SERIAL_COLUMNS]

    @property
    def violated(self) -> np.ndarray:
        """(N, 24) which joints are out of their range (NaN counts as out)."""
        return ~((self.joints >= self.lower) & (self.joints <= self.upper))

    @property
    def reason(self) -> np.ndarray:
        """(N,) the first violated joint of each pose ('' where reachable)."""
        return np.array(JOINT_NAMES + ("",))[self.first]


@dataclass
class ForwardBatch:
    """Forward kinematics of N actuated coordinate vectors.

    Attributes:
        positions: (N, 3) TCP positions in {0} [m] (NaN where not converged).
        rotations: (N, 3, 3) tool rotations R06.
        s: (N, 6) serial coordinates.
        joints: (N, 24) every joint value (order of ``JOINT_NAMES``).
        converged: (N,) True where Newton converged to an assembly with θ3 > 0.
        residual: (N,) leg-length residual at the last Newton iterate [m].
    """

    positions: np.ndarray
    rotations: np.ndarray
    s: np.ndarray
    joints: np.ndarray
    converged: np.ndarray
    residual: np.ndarray


def inverse_kinematics(model, pose: pin.SE3, *, previous: np.ndarray | None = None,
                       check_limits: bool = True) -> InverseResult:
    """Closed-form inverse kinematics of a TCP pose in {0} (see :mod:`pmwm_pin.model.kinematics`).

    Args:
        model: the loaded design.
        pose: placement of the ``tool`` frame in {0}.
        previous: actuated coordinates (6,) of a nearby solution, for wrist-branch
            continuity.
        check_limits: raise :class:`Unreachable` when a joint is out of range.

    Raises:
        Unreachable: naming every violated joint, its value and its range.
        InvalidInput: the pose is not finite or its rotation is not a rotation matrix.
    """
    if not isinstance(pose, pin.SE3):
        raise InvalidInput("pose", f"expected a pinocchio.SE3, got {type(pose).__name__}")
    p, r = check_pose(pose.translation, pose.rotation)
    prev = None if previous is None else check_previous(previous, None)
    try:
        joints, singular = kin.inverse_one(model.geometry, p, r, prev)
    except ZeroDivisionError:
        raise Unreachable([], "degenerate pose: the wrist centre lies in the base plane "
                          "or a leg has zero length") from None
    if check_limits:
        bad = model.violations(joints)
        if bad:
            raise Unreachable(bad)
    joints = np.array(joints)
    return InverseResult(joints[ACTUATED_COLUMNS], joints[SERIAL_COLUMNS],
                         model.q_from_joints(joints), singular)


def inverse_kinematics_batch(model, positions: np.ndarray, rotations: np.ndarray, *,
                             previous: np.ndarray | None = None) -> InverseBatch:
    """Vectorised inverse kinematics of N poses with joint-range checks (no Python loop).

    Args:
        model: the loaded design.
        positions: (N, 3) TCP positions in {0} [m].
        rotations: (N, 3, 3) tool rotations R06.
        previous: optional (N, 6) actuated coordinates of nearby solutions.
    """
    p, r = check_poses(positions, rotations)
    if previous is not None:
        previous = check_previous(previous, len(p))
    res = kin.inverse_batch(model.geometry, p, r, previous, lower=model.lower,
                            upper=model.upper)
    return InverseBatch(res.joints, res.reachable, res.first, res.singular, model.lower,
                        model.upper)

# ------------------------------------------------------------------ forward kinematics


def _check_actuated(model, a: np.ndarray) -> None:
    """Each actuated coordinate within its range; else :class:`Unreachable`, naming them."""
    lo, hi = model.lower[ACTUATED_COLUMNS], model.upper[ACTUATED_COLUMNS]
    bad = [Violation(name, v, float(lo[k]), float(hi[k]))
           for k, (name, v) in enumerate(zip(ACTUATED_NAMES, a, strict=True))
           if not lo[k] <= v <= hi[k]]
    if bad:
        raise Unreachable(bad)


def forward_kinematics(model, a: np.ndarray, *, guess: np.ndarray | None = None,
                       check_limits: bool = True) -> ForwardResult:
    """Forward kinematics of actuated coordinates ``a`` (Newton on eq. 2, then closed form).

    Args:
        model: the loaded design.
        a: (6,) actuated coordinates (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        guess: (3,) starting central-axis coordinates (θ1, θ2, θ3) (warm start).
        check_limits: raise :class:`Unreachable` when a joint is out of range.

    Raises:
        NoConvergence: Newton did not reach the tolerance (iterations and residual given).
        Unreachable: a joint of the assembled configuration is out of its range.
    """
    a = _check_vector("a", a, 6)
    g = None if guess is None else _check_vector("guess", guess, 3)
    if check_limits:  # the actuated ranges first: no Newton on impossible lengths
        _check_actuated(model, a)
    try:
        joints, pos, rot, residual, it = kin.forward_one(model.geometry, a, g)
    except ZeroDivisionError:
        raise NoConvergence(0, math.inf, what="forward kinematics (singular Newton "
                            "Jacobian)") from None
    if not (residual < 1e-12 and joints[COLUMN["central_slide"]] > 0):
        raise NoConvergence(it, float(residual), what="forward kinematics (Newton on eq. 2)")
    if check_limits:
        bad = model.violations(joints)
        if bad:
            raise Unreachable(bad)
    joints = np.array(joints)
    return ForwardResult(pin.SE3(np.array(rot).reshape(3, 3), np.array(pos)), np.array(a),
                         joints[SERIAL_COLUMNS], model.q_from_joints(joints), it)


def forward_kinematics_batch(model, a: np.ndarray, *,
                             guess: np.ndarray | None = None) -> ForwardBatch:
    """Vectorised forward kinematics of N actuated coordinate vectors (N, 6).

    ``guess``: optional (N, 3) central-axis coordinates to start Newton from. Rows that do
    not converge are flagged in ``converged`` and hold NaN. No joint-range checks.
    """
    a = real_array("a", a, (None, 6))
    if guess is not None:
        guess = real_array("guess", guess, (len(a), 3))
    res = kin.forward_batch(model.geometry, a, guess)
    return ForwardBatch(res.positions, res.rotations, res.joints[:, SERIAL_COLUMNS],
                        res.joints, res.converged, res.residual)


def close_loops(model, q: np.ndarray, **kwargs) -> np.ndarray:
    """Close the loops from ``q`` with Pinocchio's constraint Jacobian (actuated held).

    The generic route (damped Gauss-Newton, :func:`pmwm_pin.model.closure.close_loops`); the
    closed form of :meth:`forward_kinematics` gives the same configuration.
    """
    q, _ = closure.close_loops(model.model, model.data, model.closures, model.check_q(q),
                               model.passive_v, **kwargs)
    return q

# ------------------------------------------------------------------ Jacobian and statics


def _check_vector(name: str, value, n: int) -> list[float]:
    """``value`` as a list of ``n`` finite floats, or :class:`InvalidInput`."""
    return real_array(name, value, (n,)).tolist()


def check_previous(previous, n: int | None) -> np.ndarray:
    """Validated ``previous`` actuated coordinates: (6,) (``n`` None) or (n, 6).

    Finite reals, wrist angles wrapped to (-π, π]: the one check of single and batched
    inverse kinematics.
    """
    shape = (6,) if n is None else (n, 6)
    out = real_array("previous", previous, shape).copy()
    out[..., 3:6] = wrap(out[..., 3:6])
    return out
