"""The PMWM robot: Pinocchio model, geometry, loop closures and kinematics in one object.

``pmwm_pin.load("II")`` follows the shape of ``example_robot_data.load``: it returns a
:class:`Robot`, a ``pinocchio.RobotWrapper`` with ``.model``, ``.data``, ``.visual_model``,
``.collision_model`` (SRDF pairs applied), ``.constraint_models`` (legacy 6D, one per leg),
``.anchor_constraint_models`` (Pinocchio-4 ``FrameAnchorConstraintModel``), ``.q0``, ``.urdf``,
``.srdf`` and ``.design``.

Frames and units: every pose is of the TCP frame ``tool`` in the base frame {0} (``base_link``,
Pinocchio's universe), in m and rad. The model's gravity is +9.81 m/s² along z_W, expressed in
{0} through the ``world`` frame of the description.

Configurations: ``q`` is Pinocchio's configuration of the whole tree (24 one-DOF joints), always
mapped by joint name; ``a`` = (l1, l2, l3, θ4, θ5, θ6) the actuated coordinates and
``s`` = (θ1 … θ6) the serial coordinates of the central axis and wrist.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from pinocchio.robot_wrapper import RobotWrapper

from . import closure, collision, description, statics
from . import jacobian as jac
from . import kinematics as kin
from .design import Design
from .exceptions import (
    InvalidInput,
    NoConvergence,
    SingularConfiguration,
    Unreachable,
    Violation,
)
from .poses import check_pose, check_poses
from .validation import finite_result, real_array, wrap_previous

GRAVITY_W = np.array([0.0, 0.0, 9.81])  # m/s², along z_W (working plane horizontal)


@dataclass
class InverseResult:
    """Inverse kinematics of one pose.

    Attributes:
        a: (6,) actuated coordinates (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        s: (6,) serial coordinates (θ1, θ2 [rad], θ3 [m], θ4, θ5, θ6 [rad]).
        q: (nq,) Pinocchio configuration, loops closed.
        singular_wrist: True when |sin θ5| < ``kinematics.SINGULAR_SIN`` (θ4 was kept by the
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
        a: (N, 6) actuated coordinates (valid where ``reachable``).
        s: (N, 6) serial coordinates.
        joints: (N, 24) every joint value in the order of :data:`pmwm_pin.kinematics.JOINT_NAMES`.
        reachable: (N,) True where every joint is within its range.
        reason: (N,) first violated joint of each unreachable pose ('' where reachable).
        violated: (N, 24) which joints are out of range.
        singular_wrist: (N,) |sin θ5| < ``kinematics.SINGULAR_SIN`` (θ4 kept by the branch rule).
    """

    a: np.ndarray
    s: np.ndarray
    joints: np.ndarray
    reachable: np.ndarray
    reason: np.ndarray
    violated: np.ndarray
    singular_wrist: np.ndarray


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


class Robot(RobotWrapper):
    """A loaded PMWM design. Build with :func:`load`.

    Beyond ``RobotWrapper``: ``design``, ``urdf``, ``srdf``, ``geometry`` (closed-form
    kinematics constants), ``closures`` (both constraint APIs), ``anchor_constraint_models``,
    ``constraint_datas``, ``actuated_joint_ids``, ``reference_configurations``.
    """

    def __init__(self, design: Design):
        urdf_xml = description.urdf(design)
        srdf_xml = description.srdf(design)
        model = pin.buildModelFromXML(urdf_xml)
        collision_model = collision.build_collision_model(model, urdf_xml, srdf_xml)
        world = model.frames[model.getFrameId("world")]
        model.gravity = pin.Motion(world.placement.rotation @ GRAVITY_W, np.zeros(3))
        closures = closure.build_closures(model, description.loop_closures(urdf_xml))
        self.urdf = urdf_xml
        super().__init__(model, collision_model, None, closures.rigid_models)
        collision.independent(self.collision_data)
        self.design = design
        self.srdf = srdf_xml
        self.closures = closures
        self.constraint_datas = closures.rigid_datas
        self.anchor_constraint_models = closures.anchor_models
        self.geometry = kin.Geometry.from_design(design)
        ids = [model.getJointId(n) for n in kin.JOINT_NAMES]
        if min(ids) < 1 or max(ids) >= model.njoints or model.nq != len(ids):
            raise InvalidInput("description", "joints do not match the conventions")
        #: index in q of each joint of ``JOINT_NAMES``
        self.q_index = np.array([model.idx_qs[j] for j in ids])
        self.v_index = np.array([model.idx_vs[j] for j in ids])
        self._from_joints = np.argsort(self.q_index)  # q = joints[..., _from_joints]
        self.actuated_joint_ids = [model.getJointId(n) for n in kin.ACTUATED_NAMES]
        self.actuated_v = self.v_index[kin.ACTUATED_COLUMNS]
        self.passive_v = np.setdiff1d(np.arange(model.nv), self.actuated_v)
        self.lower = model.lowerPositionLimit[self.q_index].copy()
        self.upper = model.upperPositionLimit[self.q_index].copy()
        self._lower, self._upper = self.lower.tolist(), self.upper.tolist()
        self.reference_configurations = {
            name: self.forward_kinematics(
                np.array([state[n] for n in kin.ACTUATED_NAMES])).q
            for name, state in description.reference_states(srdf_xml).items()
        }
        self.q0 = self.reference_configurations["q0"].copy()
        self.q0_source = "reference q0 of the SRDF (legs at mid-stroke)"

    # the visual meshes are loaded on first use (a design search never needs them)
    @property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (the description's meshes), built on first access."""
        if self.__dict__.get("_visual_model") is None:
            self._visual_model = pin.buildGeomFromUrdfString(
                self.model, self.urdf, pin.GeometryType.VISUAL,
                package_dirs=[str(description.MESH_DIR)])
        return self._visual_model

    @visual_model.setter
    def visual_model(self, value) -> None:
        self._visual_model = value
        self._visual_data = None

    @property
    def visual_data(self) -> pin.GeometryData:
        """Data of :attr:`visual_model`."""
        if self.__dict__.get("_visual_data") is None:
            self._visual_data = self.visual_model.createData()
        return self._visual_data

    @visual_data.setter
    def visual_data(self, value) -> None:
        self._visual_data = value

    @property
    def q0_depth(self) -> float:
        """Depth of the platform centre O3 at ``q0`` [m] (|O0 O3|, on z0)."""
        return float(self.joints_from_q(self.q0)[kin.COLUMN["central_slide"]])

    # ------------------------------------------------------------------ configurations
    def q_from_joints(self, joints: np.ndarray) -> np.ndarray:
        """Pinocchio configurations from joint values in ``JOINT_NAMES`` order, (24,) or (N, 24)."""
        return np.asarray(joints, dtype=float)[..., self._from_joints]

    def joints_from_q(self, q: np.ndarray) -> np.ndarray:
        """Joint values in ``JOINT_NAMES`` order from Pinocchio configurations."""
        return np.asarray(q, dtype=float)[..., self.q_index]

    def _check_q(self, q: np.ndarray) -> np.ndarray:
        return real_array("q", q, (self.model.nq,))

    def passive_angles(self, q: np.ndarray) -> dict[str, float]:
        """Every passive joint value of ``q`` by URDF name (rad; central_slide in m)."""
        joints = self.joints_from_q(self._check_q(q))
        actuated = set(kin.ACTUATED_NAMES)
        return {n: float(joints[k]) for k, n in enumerate(kin.JOINT_NAMES) if n not in actuated}

    def closure_residual(self, q: np.ndarray) -> float:
        """Largest loop-closure error at ``q`` (max-norm of the stacked log6, m or rad)."""
        return closure.closure_residual(self.model, self.data, self.closures, self._check_q(q))

    def violations(self, joints) -> list[Violation]:
        """Joint-range violations of one joint vector in ``JOINT_NAMES`` order (NaN violates)."""
        out = []
        for name, v, lo, hi in zip(kin.JOINT_NAMES, joints, self._lower, self._upper,
                                   strict=True):
            if not lo <= v <= hi:
                out.append(Violation(name, float(v), lo, hi))
        return out

    # ------------------------------------------------------------------ inverse kinematics
    def inverse_kinematics(self, pose: pin.SE3, *, previous: np.ndarray | None = None,
                           check_limits: bool = True) -> InverseResult:
        """Closed-form inverse kinematics of a TCP pose in {0} (see :mod:`pmwm_pin.kinematics`).

        Args:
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
            joints, singular = kin.inverse_one(self.geometry, p, r, prev)
        except ZeroDivisionError:
            raise Unreachable([], "degenerate pose: the wrist centre lies in the base plane "
                              "or a leg has zero length") from None
        if check_limits:
            bad = self.violations(joints)
            if bad:
                raise Unreachable(bad)
        joints = np.array(joints)
        return InverseResult(joints[kin.ACTUATED_COLUMNS], joints[kin.SERIAL_COLUMNS],
                             self.q_from_joints(joints), singular)

    def inverse_kinematics_batch(self, positions: np.ndarray, rotations: np.ndarray, *,
                                 previous: np.ndarray | None = None) -> InverseBatch:
        """Vectorised inverse kinematics of N poses with joint-range checks (no Python loop).

        Args:
            positions: (N, 3) TCP positions in {0} [m].
            rotations: (N, 3, 3) tool rotations R06.
            previous: optional (N, 6) actuated coordinates of nearby solutions.
        """
        p, r = check_poses(positions, rotations)
        if previous is not None:
            previous = check_previous(previous, len(p))
        res = kin.inverse_batch(self.geometry, p, r, previous, lower=self.lower,
                                upper=self.upper)
        reason = np.array(kin.JOINT_NAMES + ("",))[res.first]
        return InverseBatch(res.joints[:, kin.ACTUATED_COLUMNS],
                            res.joints[:, kin.SERIAL_COLUMNS], res.joints, res.reachable,
                            reason, res.violated, res.singular)

    # ------------------------------------------------------------------ forward kinematics
    def forward_kinematics(self, a: np.ndarray, *, guess: np.ndarray | None = None,
                           check_limits: bool = True) -> ForwardResult:
        """Forward kinematics of actuated coordinates ``a`` (Newton on eq. 2, then closed form).

        Args:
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
            cols = kin.ACTUATED_COLUMNS
            bad = [Violation(kin.ACTUATED_NAMES[k], v, self._lower[c], self._upper[c])
                   for k, (v, c) in enumerate(zip(a, cols, strict=True))
                   if not self._lower[c] <= v <= self._upper[c]]
            if bad:
                raise Unreachable(bad)
        try:
            joints, pos, rot, residual, it = kin.forward_one(self.geometry, a, g)
        except ZeroDivisionError:
            raise NoConvergence(0, math.inf, what="forward kinematics (singular Newton "
                                "Jacobian)") from None
        if not (residual < 1e-12 and joints[kin.COLUMN["central_slide"]] > 0):
            raise NoConvergence(it, float(residual), what="forward kinematics (Newton on eq. 2)")
        if check_limits:
            bad = self.violations(joints)
            if bad:
                raise Unreachable(bad)
        joints = np.array(joints)
        return ForwardResult(pin.SE3(np.array(rot).reshape(3, 3), np.array(pos)), np.array(a),
                             joints[kin.SERIAL_COLUMNS], self.q_from_joints(joints), it)

    def forward_kinematics_batch(self, a: np.ndarray, *,
                                 guess: np.ndarray | None = None) -> ForwardBatch:
        """Vectorised forward kinematics of N actuated coordinate vectors (N, 6).

        ``guess``: optional (N, 3) central-axis coordinates to start Newton from. Rows that do
        not converge are flagged in ``converged`` and hold NaN. No joint-range checks.
        """
        a = real_array("a", a, (None, 6))
        if guess is not None:
            guess = real_array("guess", guess, (len(a), 3))
        res = kin.forward_batch(self.geometry, a, guess)
        return ForwardBatch(res.positions, res.rotations, res.joints[:, kin.SERIAL_COLUMNS],
                            res.joints, res.converged, res.residual)

    def close_loops(self, q: np.ndarray, **kwargs) -> np.ndarray:
        """Close the loops from ``q`` with Pinocchio's constraint Jacobian (actuated held).

        The generic route (damped Gauss-Newton, :func:`pmwm_pin.closure.close_loops`); the
        closed form of :meth:`forward_kinematics` gives the same configuration.
        """
        q, _ = closure.close_loops(self.model, self.data, self.closures, self._check_q(q),
                                   self.passive_v, **kwargs)
        return q

    # ------------------------------------------------------------------ Jacobian and statics
    def closed_joints(self, q: np.ndarray, *, tol: float = 1e-8) -> np.ndarray:
        """Joint values (N, 24) of configurations ``q`` ((24,) or (N, 24)) that close the loops.

        Raises:
            InvalidInput: a configuration is malformed or does not close the loops (its leg
                joints differ from the closed form by more than ``tol``, m or rad).
        """
        q = real_array("q", q, (self.model.nq,) if np.ndim(q) == 1 else (None, self.model.nq))
        if q.ndim == 1:
            q = q[None]
        joints = self.joints_from_q(q)
        err = kin.leg_mismatch(self.geometry, joints)
        if not (err <= tol).all():
            k = int(np.argmax(~(err <= tol)))
            raise InvalidInput("q", f"configuration {k} does not close the loops (leg joints "
                               f"off by {err[k]:.2e}); close them with forward_kinematics")
        return joints

    def jacobian(self, q: np.ndarray, *, method: str = "paper") -> np.ndarray:
        """The 6×6 Jacobian J with ȧ = J ξ at a closed configuration ``q``.

        ξ = [v; ω] of the TCP in base axes (LOCAL_WORLD_ALIGNED). ``method``: ``"paper"``
        (motor vectors, J = A B J_c⁻¹) or ``"pinocchio"`` (constraint Jacobian null space and
        the tool frame Jacobian).

        Raises:
            SingularConfiguration: J is unbounded (serial singularity, e.g. wrist_pitch = 0)
                or undefined (parallel singularity).
        """
        joints = self.closed_joints(self._check_q(q))
        if method == "paper":
            j, serial = jac.paper_jacobian(self.geometry, joints)
            if serial[0]:
                raise SingularConfiguration(float(self.singularity(q).sigma_min_serial),
                                            "serial")
            return j[0]
        if method == "pinocchio":
            return jac.pinocchio_jacobian(self.model, self.data, self.closures,
                                          np.asarray(q, float), self.actuated_v, self.passive_v,
                                          self.model.getFrameId("tool"),
                                          jac.characteristic_length(self.geometry, None))
        raise InvalidInput("method", f"{method!r} is not 'paper' or 'pinocchio'")

    def jacobian_batch(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J at N closed configurations (N, 24).

        Returns ``(J, serial)``: J (N, 6, 6), NaN where serial singular, and that (N,) mask.
        """
        return jac.paper_jacobian(self.geometry, self.closed_joints(q))

    def singularity(self, q: np.ndarray) -> jac.Singularity:
        """Singularity measures at ``q`` ((24,): scalar fields; (N, 24): arrays).

        See :class:`pmwm_pin.jacobian.Singularity`: det J, and the smallest singular value and
        condition number of the scaled serial part J_c and parallel part K (lengths divided
        by L = d4 + d5 + d6).
        """
        res = jac.singularity(self.geometry, self.closed_joints(q))
        if np.ndim(q) == 1:
            for name, value in vars(res).items():
                if isinstance(value, np.ndarray):
                    setattr(res, name, value[0].item())
        return res

    def actuator_efforts(self, q: np.ndarray, wrench: np.ndarray) -> np.ndarray:
        """Efforts τ (leg forces N, wrist torques N·m) that balance the tool wrench, eq. (12).

        ``wrench`` = [F; N] the tool applies to the work, at O6 in base axes. With ``q`` of
        shape (N, 24) the result is (N, 6) (``wrench`` (6,) or (N, 6)).

        Raises:
            SingularConfiguration: at a parallel singularity.
        """
        w = real_array("wrench", wrench, (6,) if np.ndim(wrench) == 1 else (None, 6))
        tau = finite_result("actuator efforts", statics.efforts(self.geometry,
                                                                self.closed_joints(q), w))
        return tau[0] if np.ndim(q) == 1 else tau

    def tool_wrench(self, q: np.ndarray, efforts: np.ndarray) -> np.ndarray:
        """The tool wrench [F; N] = Jᵀ τ (at O6, base axes) balanced by ``efforts``.

        Raises:
            SingularConfiguration: at a serial singularity (the wrench is not unique).
        """
        tau = real_array("efforts", efforts, (6,) if np.ndim(efforts) == 1 else (None, 6))
        w = finite_result("tool wrench", statics.tool_wrench(self.geometry,
                                                             self.closed_joints(q), tau))
        return w[0] if np.ndim(q) == 1 else w

    def central_axis_wrench(self, q: np.ndarray,
                            wrench: np.ndarray) -> statics.CentralAxisWrench:
        """The wrench the central axis applies to the platform under a tool wrench.

        At O3 in axes {3}: shear, bending and torsion, to size the central axis.
        """
        w = real_array("wrench", wrench, (6,) if np.ndim(wrench) == 1 else (None, 6))
        return statics.central_axis_wrench(self.geometry, self.closed_joints(q), w)

    def equilibrium(self, q: np.ndarray, wrench: np.ndarray):
        """Static equilibrium of the full Pinocchio tree under a tool wrench, no gravity.

        Efforts, closure forces and the central wrench (an
        :class:`pmwm_pin.dynamics.InverseDynamics` at rest): the independent check of
        :meth:`actuator_efforts`.
        """
        from . import dynamics

        self.closed_joints(q)
        q = np.asarray(q, float)
        rest = dynamics.Motion(q, np.zeros(self.model.nv), np.zeros(self.model.nv))
        return dynamics.inverse_dynamics(self, rest, wrench=_check_vector("wrench", wrench, 6),
                                         gravity=False)

    # ------------------------------------------------------------------ placements
    def tool_placement(self, q: np.ndarray) -> pin.SE3:
        """Placement of the ``tool`` frame in {0} at ``q`` (Pinocchio forward kinematics)."""
        return self.framePlacement(self._check_q(q), self.model.getFrameId("tool"))

    def in_collision(self, q: np.ndarray) -> bool:
        """True when any active collision pair intersects at ``q``."""
        return collision.in_collision(self.model, self.data, self.collision_model,
                                      self.collision_data, self._check_q(q))

    def contacts(self, q: np.ndarray) -> list[collision.Contact]:
        """The intersecting link pairs at ``q`` with their signed distances [m]."""
        return collision.contacts(self.model, self.data, self.collision_model,
                                  self.collision_data, self._check_q(q))


def _check_vector(name: str, value, n: int) -> list[float]:
    """``value`` as a list of ``n`` finite floats, or :class:`InvalidInput`."""
    return real_array(name, value, (n,)).tolist()


def check_previous(previous, n: int | None) -> np.ndarray:
    """Validated ``previous`` actuated coordinates: (6,) (``n`` None) or (n, 6).

    Finite reals, wrist angles wrapped to (-π, π]: the one check of single and batched
    inverse kinematics.
    """
    shape = (6,) if n is None else (n, 6)
    return wrap_previous(real_array("previous", previous, shape))


@functools.lru_cache(maxsize=32)
def working_depth(design: Design) -> float | None:
    """The working depth [m] of ``design``: middle of its desired-fit band (None: no band)."""
    from .workspace import desired_fit

    return desired_fit(Robot(design)).working_depth


def load(case_or_design: str | Design = "II", *, q0: str = "working") -> Robot:
    """Load a design case (``"I"``, ``"II"``, ``"III"``) or a :class:`Design` as a :class:`Robot`.

    ``q0``: ``"working"`` (default) puts ``robot.q0`` at the working placement: the platform
    centre on z0 at the working depth of the desired fit (about 0.5 s the first time for a
    design, then cached), the tool at the working orientation; a design that does not meet
    the desired workspace keeps the reference ``q0`` (legs at mid-stroke). ``"reference"``
    keeps the SRDF's ``q0`` (legs at mid-stroke, wrist (0, 45°, 0)) without the fit.
    ``robot.q0_depth`` [m] and ``robot.q0_source`` say which. Each call returns a new
    :class:`Robot` with its own datas; the rendered XML is cached per design.
    """
    if q0 not in ("working", "reference"):
        raise InvalidInput("q0", f"{q0!r} is not 'working' or 'reference'")
    design = case_or_design if isinstance(case_or_design, Design) else Design.case(case_or_design)
    robot = Robot(design)
    depth = working_depth(design) if q0 == "working" else None
    if depth is not None:
        from .kinematics import platform_configurations

        robot.q0 = platform_configurations(robot, np.array([[0.0, 0.0, depth]]))[0]
        robot.q0_source = "working depth of the desired fit"
    return robot
