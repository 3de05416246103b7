"""``load()`` and :class:`Robot`: the convenience facade over the core model and its analyses.

``pmwm_pin.load("II")`` follows the shape of ``example_robot_data.load``: it returns a
:class:`Robot`, a :class:`pmwm_pin.model.core.PmwmModel` (a ``pinocchio.RobotWrapper``)
whose methods delegate to the analysis modules: :mod:`~pmwm_pin.model.position` (inverse
and forward kinematics), :mod:`~pmwm_pin.model.jacobian`, :mod:`~pmwm_pin.model.statics`,
:mod:`~pmwm_pin.model.collision` and :mod:`~pmwm_pin.analysis.dynamics`. Nothing is
computed here; no analysis imports this module (it is the top, with the CLI and the
example-robot-data loaders).

Frames and units: every pose is of the TCP frame ``tool`` in the base frame {0} (``base_link``,
Pinocchio's universe), in m and rad; ``q`` is Pinocchio's configuration of the whole tree,
mapped by joint name; ``a`` = (l1, l2, l3, θ4, θ5, θ6) the actuated coordinates.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pmwm_pin.design.parameters import Design
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model import collision, position, statics
from pmwm_pin.model import jacobian as jac
from pmwm_pin.model.core import PmwmModel
from pmwm_pin.model.position import ForwardBatch, ForwardResult, InverseBatch, InverseResult

_REFERENCE = "reference q0 of the SRDF (legs at mid-stroke)"

__all__ = ["ForwardBatch", "ForwardResult", "InverseBatch", "InverseResult", "Robot", "load",
           "load_bundle"]


class Robot(PmwmModel):
    """A loaded PMWM design with the analyses as methods. Build with :func:`load`.

    ``q0`` is the working placement (the platform centre on z0 at the working depth of the
    desired fit, the tool at the working orientation), found on first access and cached per
    design; or the SRDF's reference ``q0`` (legs at mid-stroke) when loaded with
    ``q0="reference"`` or when the design does not meet the desired workspace.
    ``q0_source`` says which, ``q0_depth`` gives the depth of O3 there [m].
    ``identified``: the parameters of ``pmwm identify fit`` the robot was loaded with
    (:func:`load`), or None.
    """

    identified: np.ndarray | None = None

    def __init__(self, design: Design, *, q0: str = "working", **xml):
        if q0 not in ("working", "reference"):
            raise InvalidInput("q0", f"{q0!r} is not 'working' or 'reference'")
        self._q0_pending = False
        super().__init__(design, **xml)  # q0 is the SRDF's reference until set
        self._q0_pending = q0 == "working"
        self._q0_source = _REFERENCE

    @property
    def q0(self) -> np.ndarray:
        """The configuration the robot starts from (see the class docstring)."""
        if self._q0_pending:
            from pmwm_pin.analysis.workspace import working_placement

            self._q0_pending = False
            q = working_placement(self)
            if q is None:
                self._q0_source = f"{_REFERENCE}; the design does not meet the desired workspace"
            else:
                self._q0, self._q0_source = q, "working depth of the desired fit"
        return PmwmModel.q0.fget(self)  # the reference q0 when none is set

    @q0.setter
    def q0(self, value: np.ndarray) -> None:
        self._q0 = np.asarray(value, dtype=float)
        self._q0_pending = False
        self._q0_source = "set by the user"

    @property
    def q0_source(self) -> str:
        """Where ``q0`` comes from."""
        self.q0  # noqa: B018 - resolves a pending working placement
        return self._q0_source

    @property
    def q0_depth(self) -> float:
        """Depth of the platform centre O3 at ``q0`` [m] (|O0 O3|, on z0)."""
        return self.depth_of(self.q0)

    # ------------------------------------------------------------------ position
    def inverse_kinematics(self, pose: pin.SE3, *, previous: np.ndarray | None = None,
                           check_limits: bool = True) -> InverseResult:
        """See :func:`pmwm_pin.model.position.inverse_kinematics`."""
        return position.inverse_kinematics(self, pose, previous=previous,
                                           check_limits=check_limits)

    def inverse_kinematics_batch(self, positions: np.ndarray, rotations: np.ndarray, *,
                                 previous: np.ndarray | None = None) -> InverseBatch:
        """See :func:`pmwm_pin.model.position.inverse_kinematics_batch`."""
        return position.inverse_kinematics_batch(self, positions, rotations, previous=previous)

    def forward_kinematics(self, a: np.ndarray, *, guess: np.ndarray | None = None,
                           check_limits: bool = True) -> ForwardResult:
        """See :func:`pmwm_pin.model.position.forward_kinematics`."""
        return position.forward_kinematics(self, a, guess=guess, check_limits=check_limits)

    def forward_kinematics_batch(self, a: np.ndarray, *,
                                 guess: np.ndarray | None = None) -> ForwardBatch:
        """See :func:`pmwm_pin.model.position.forward_kinematics_batch`."""
        return position.forward_kinematics_batch(self, a, guess=guess)

    def close_loops(self, q: np.ndarray, **kwargs) -> np.ndarray:
        """See :func:`pmwm_pin.model.position.close_loops`."""
        return position.close_loops(self, q, **kwargs)

    # ------------------------------------------------------------------ Jacobian and statics
    def jacobian(self, q: np.ndarray, *, method: str = "paper") -> np.ndarray:
        """See :func:`pmwm_pin.model.jacobian.jacobian_at`."""
        return jac.jacobian_at(self, q, method=method)

    def jacobian_batch(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J (N, 6, 6) at N closed configurations, NaN where serial singular, and that mask."""
        return jac.paper_jacobian(self.geometry, self.closed_joints(q))

    def singularity(self, q: np.ndarray) -> jac.Singularity:
        """See :func:`pmwm_pin.model.jacobian.singularity_at`."""
        return jac.singularity_at(self, q)

    def actuator_efforts(self, q: np.ndarray, wrench: np.ndarray) -> np.ndarray:
        """See :func:`pmwm_pin.model.statics.actuator_efforts_at`."""
        return statics.actuator_efforts_at(self, q, wrench)

    def tool_wrench(self, q: np.ndarray, efforts: np.ndarray) -> np.ndarray:
        """See :func:`pmwm_pin.model.statics.tool_wrench_at`."""
        return statics.tool_wrench_at(self, q, efforts)

    def central_axis_wrench(self, q: np.ndarray,
                            wrench: np.ndarray) -> statics.CentralAxisWrench:
        """See :func:`pmwm_pin.model.statics.central_axis_wrench_at`."""
        return statics.central_axis_wrench_at(self, q, wrench)

    def equilibrium(self, q: np.ndarray, wrench: np.ndarray):
        """See :func:`pmwm_pin.analysis.dynamics.equilibrium` (checks :meth:`actuator_efforts`)."""
        from pmwm_pin.analysis import dynamics

        return dynamics.equilibrium(self, q, wrench)

    # ------------------------------------------------------------------ collision
    def identified_efforts(self, a: np.ndarray, v: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """(N, 6) the identified model's efforts [N, N·m].

        At actuated positions, rates and accelerations
        (:func:`pmwm_pin.analysis.identification.identified_efforts`).
        """
        from pmwm_pin.analysis import identification

        return identification.identified_efforts(self, a, v, acc)

    def in_collision(self, q: np.ndarray) -> bool:
        """True when any active collision pair intersects at ``q``."""
        return collision.in_collision(self.model, self.data, self.collision_model,
                                      self.collision_data, self.check_q(q))

    def contacts(self, q: np.ndarray) -> list[collision.Contact]:
        """The intersecting link pairs at ``q`` with their signed distances [m]."""
        return collision.contacts(self.model, self.data, self.collision_model,
                                  self.collision_data, self.check_q(q))


def load(case_or_design: str | Design = "II", *, q0: str = "working",
         identified: str | None = None, calibration: str | None = None) -> Robot:
    """Load a design case (``"I"``, ``"II"``, ``"III"``) or a :class:`Design` as a :class:`Robot`.

    Builds one Robot and runs no analysis: with ``q0="working"`` (default) the working
    placement is found when ``robot.q0`` is first read (the desired fit, about 0.3 s the
    first time for a design, then cached); ``"reference"`` keeps the SRDF's ``q0`` (legs at
    mid-stroke, wrist (0, 45°, 0)). Each call returns a new :class:`Robot` with its own
    datas; the rendered XML is cached per design. ``identified``: an ``identified.json`` of
    ``pmwm identify fit``; the robot's bodies are then the identified ones (its dynamics
    use them) and :meth:`Robot.identified_efforts` adds friction and rotors.
    ``calibration``: a ``calibration.json`` of ``pmwm calibrate fit``; the robot is then the
    machine as built (its URDF, and the closed form of its IK and FK, take the calibrated
    joint centres, offsets and zeros), so its IK gives the encoder readings that put the
    real tool where it is asked.
    """
    design = case_or_design if isinstance(case_or_design, Design) else Design.case(case_or_design)
    built = None
    if calibration is not None:
        from pmwm_pin.design.calibration import read_calibration

        built = read_calibration(calibration, design)
    robot = Robot(design, q0=q0, calibration=built)
    if identified is not None:
        from pmwm_pin.analysis import identification

        robot.identified = identification.read_identified(robot, identified)
        identification.apply_identified(robot.model, robot.identified)
        robot.data = robot.model.createData()
    return robot


def load_bundle(folder, *, q0: str = "working") -> Robot:
    """The :class:`Robot` of a bundle written by :func:`pmwm_pin.outputs.bundle.export`.

    The bundle may have been moved.

    The bundle is checked whole first (:func:`pmwm_pin.outputs.bundle.read_bundle`), then built.

    Raises:
        DescriptionError: naming the file and what is wrong with it; no other exception.
    """
    from pmwm_pin.exceptions import DescriptionError, PmwmError
    from pmwm_pin.outputs.bundle import read_bundle

    design, urdf_xml, srdf_xml, root = read_bundle(folder)
    try:
        return Robot(design, q0=q0, urdf_xml=urdf_xml, srdf_xml=srdf_xml, mesh_dir=str(root))
    except PmwmError as exc:
        raise DescriptionError(f"{root}: the bundle does not build a PMWM: {exc}") from None
    except Exception as exc:  # Pinocchio's and urdfdom's own errors on a foreign description
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        raise DescriptionError(f"{root}: the bundle does not build a PMWM "
                               f"({type(exc).__name__}: {first})") from None
