"""The core of a loaded PMWM design: the Pinocchio model and the names of its joints.

:class:`PmwmModel` is what every analysis takes. It is a ``pinocchio.RobotWrapper`` with
``.model``, ``.data``, ``.collision_model`` (the SRDF's disabled pairs removed),
``.visual_model`` (built on first use), ``.constraint_models`` (legacy 6D, one per leg),
``.anchor_constraint_models`` (Pinocchio-4 ``FrameAnchorConstraintModel``), ``.urdf``,
``.srdf`` and ``.design``, plus the mapping between Pinocchio's configuration ``q`` and the
joint names of :data:`pmwm_pin.model.joints.JOINT_NAMES`. It imports no analysis; the
analyses (position, jacobian, statics, dynamics, collision, workspace, ...) take it, and
:class:`pmwm_pin.robot.Robot` adds their convenience methods on top.

Frames and units: ``base_link`` is the base frame {0} and Pinocchio's universe (the
description's root ``ground`` above it is dropped, :func:`pmwm_pin.design.description.
rooted_at_base`), in m and rad. The model's gravity is +9.81 m/s² along z_W, expressed in {0}
through the ``world`` frame of the description (R_W0 = Ry(-mount_tilt)).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from pinocchio.robot_wrapper import RobotWrapper

from pmwm_pin.design import description
from pmwm_pin.design.calibration import Calibration
from pmwm_pin.design.parameters import Design
from pmwm_pin.exceptions import DescriptionError, InvalidInput, Violation
from pmwm_pin.model import closure, collision
from pmwm_pin.model import kinematics as kin
from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES, COLUMN, JOINT_NAMES
from pmwm_pin.model.template import redimension
from pmwm_pin.validation import real_array

GRAVITY_W = np.array([0.0, 0.0, 9.81])  #: gravity in the world frame [m/s²], along z_W


def _check_template(template: object, urdf_xml, srdf_xml, mesh_dir) -> None:
    """A template is a :class:`PmwmModel`, given without XML."""
    if not isinstance(template, PmwmModel):
        raise InvalidInput("template", f"expected a PmwmModel, got {type(template).__name__}")
    if urdf_xml is not None or srdf_xml is not None or mesh_dir is not None:
        raise InvalidInput("template", "give a template or XML, not both")


class PmwmModel(RobotWrapper):
    """A loaded PMWM design: model, geometry, closures and the joint-name mapping.

    Attributes (beyond ``RobotWrapper``'s):
        design: the :class:`Design`.
        urdf, srdf: the XML (rendered on first use when re-dimensioned from a template).
        geometry: closed-form kinematics constants (:class:`pmwm_pin.model.equations.Geometry`).
        calibration: the :class:`~pmwm_pin.design.calibration.Calibration` it was built
            with, or None (the drawing).
        closures: both constraint APIs (:class:`pmwm_pin.model.closure.Closures`).
        constraint_datas, anchor_constraint_models: as Pinocchio names them.
        q_index, v_index: index in q and v of each joint of ``JOINT_NAMES``.
        actuated_v, passive_v: indices in v of the actuated and the passive joints.
        lower, upper: joint ranges in ``JOINT_NAMES`` order (m, rad).
        reference_configurations: the SRDF's named states as closed configurations.
    """

    def __init__(self, design: Design, *, urdf_xml: str | None = None,
                 srdf_xml: str | None = None, mesh_dir: str | None = None,
                 template: PmwmModel | None = None, calibration: Calibration | None = None):
        """Build ``design`` from its xacro, from given XML, or from a ``template``.

        ``calibration``: the design as built (:mod:`pmwm_pin.design.calibration`); its URDF
        is rendered with the built geometry, and the closed form uses it.

        Given XML is a bundle's of that design; a ``template`` model is re-dimensioned
        (:mod:`pmwm_pin.model.template`, no xacro). ``mesh_dir``: the folder relative mesh paths
        of ``urdf_xml`` resolve against (default the package's meshes). A re-dimensioned
        model renders its URDF and SRDF, and closes its reference configurations, only when
        they are first asked for.
        """
        if not isinstance(design, Design):
            raise InvalidInput("design", f"expected a Design, got {type(design).__name__}")
        self.mesh_dir = str(description.MESH_DIR if mesh_dir is None else mesh_dir)
        if template is not None:
            _check_template(template, urdf_xml, srdf_xml, mesh_dir)
            if calibration is not None:
                raise InvalidInput("calibration", "a template is re-dimensioned as drawn")
            model, collision_model = pin.Model(template.model), template.collision_model.copy()
            redimension(model, collision_model, design)
            loops = template.closures.loops
        else:
            urdf_xml = (description.urdf(design, calibration=calibration) if urdf_xml is None
                        else urdf_xml)
            srdf_xml = description.srdf(design) if srdf_xml is None else srdf_xml
            in_base = description.rooted_at_base(urdf_xml)
            model = pin.buildModelFromXML(in_base)
            collision_model = collision.build_collision_model(model, in_base, srdf_xml,
                                                              self.mesh_dir)
            loops = description.loop_closures(urdf_xml)
        world = model.frames[model.getFrameId("world")]
        model.gravity = pin.Motion(world.placement.rotation @ GRAVITY_W, np.zeros(3))
        closures = closure.build_closures(model, loops)
        self._urdf, self._srdf = urdf_xml, srdf_xml
        super().__init__(model, collision_model, None, closures.rigid_models)
        collision.independent(self.collision_data)
        self.design = design
        self.closures = closures
        self.constraint_datas = closures.rigid_datas
        self.anchor_constraint_models = closures.anchor_models
        self.calibration = calibration
        self.geometry = Geometry.from_design(design, calibration)
        self._index_joints(model)
        self._references: dict[str, np.ndarray] | None = None
        self._q0 = None  # RobotWrapper set the neutral configuration

    def _index_joints(self, model: pin.Model) -> None:
        """Where each joint of ``JOINT_NAMES`` sits in q and v, and the joints' ranges."""
        ids = [model.getJointId(n) for n in JOINT_NAMES]
        if min(ids) < 1 or max(ids) >= model.njoints or model.nq != len(ids):
            raise DescriptionError("the description's joints do not match the conventions")
        self.q_index = np.array([model.idx_qs[j] for j in ids])
        self.v_index = np.array([model.idx_vs[j] for j in ids])
        self._from_joints = np.argsort(self.q_index)  # q = joints[..., _from_joints]
        self.actuated_joint_ids = [model.getJointId(n) for n in ACTUATED_NAMES]
        self.actuated_v = self.v_index[ACTUATED_COLUMNS]
        self.passive_v = np.setdiff1d(np.arange(model.nv), self.actuated_v)
        self.lower = model.lowerPositionLimit[self.q_index].copy()
        self.upper = model.upperPositionLimit[self.q_index].copy()
        self._lower, self._upper = self.lower.tolist(), self.upper.tolist()

    @property
    def urdf(self) -> str:
        """The URDF of the design (rendered on first use for a re-dimensioned model)."""
        if self._urdf is None:
            self._urdf = description.urdf(self.design)
        return self._urdf

    @property
    def srdf(self) -> str:
        """The SRDF of the design (rendered on first use for a re-dimensioned model)."""
        if self._srdf is None:
            self._srdf = description.srdf(self.design)
        return self._srdf

    @property
    def reference_configurations(self) -> dict[str, np.ndarray]:
        """The SRDF's named states as closed configurations (closed on first use).

        Raises:
            DescriptionError: a state does not assemble (legs at mid-stroke cannot reach a
                platform parallel to the base in a design of very unequal radii).
        """
        if self._references is None:
            self._references = {
                name: self._assemble([state[n] for n in ACTUATED_NAMES], name)
                for name, state in description.reference_states(self.srdf).items()}
        return self._references

    @property
    def q0(self) -> np.ndarray:
        """The SRDF's reference ``q0`` (legs at mid-stroke), unless set."""
        if self._q0 is None:
            self._q0 = self.reference_configurations["q0"].copy()
        return self._q0

    @q0.setter
    def q0(self, value: np.ndarray) -> None:
        self._q0 = np.asarray(value, dtype=float)

    def _assemble(self, a: list[float], name: str) -> np.ndarray:
        joints, _, _, residual, it = kin.forward_one(self.geometry, a)
        if not residual < 1e-12:
            raise DescriptionError(f"SRDF state {name!r} does not assemble (residual "
                                   f"{residual:.1e} after {it} iterations)")
        return self.q_from_joints(np.array(joints))

    # the visual meshes are loaded on first use (a design search never needs them)
    @property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (the description's meshes), built on first access."""
        if self.__dict__.get("_visual_model") is None:
            self._visual_model = pin.buildGeomFromUrdfString(
                self.model, description.rooted_at_base(self.urdf), pin.GeometryType.VISUAL,
                package_dirs=[self.mesh_dir])
        return self._visual_model

    @visual_model.setter
    def visual_model(self, value) -> None:
        self._visual_model = value
        self._visual_data = None

    @property
    def visual_loaded(self) -> bool:
        """Whether the visual meshes have been loaded yet."""
        return self.__dict__.get("_visual_model") is not None

    @property
    def visual_data(self) -> pin.GeometryData:
        """Data of :attr:`visual_model`."""
        if self.__dict__.get("_visual_data") is None:
            self._visual_data = self.visual_model.createData()
        return self._visual_data

    @visual_data.setter
    def visual_data(self, value) -> None:
        self._visual_data = value

    # ------------------------------------------------------------------ configurations
    def q_from_joints(self, joints: np.ndarray) -> np.ndarray:
        """Pinocchio configurations from joint values in ``JOINT_NAMES`` order, (24,) or (N, 24)."""
        return np.asarray(joints, dtype=float)[..., self._from_joints]

    def joints_from_q(self, q: np.ndarray) -> np.ndarray:
        """Joint values in ``JOINT_NAMES`` order from Pinocchio configurations."""
        return np.asarray(q, dtype=float)[..., self.q_index]

    def check_q(self, q: np.ndarray) -> np.ndarray:
        """``q`` as one finite real configuration (nq,), or :class:`InvalidInput`."""
        return real_array("q", q, (self.model.nq,))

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

    def violations(self, joints) -> list[Violation]:
        """Joint-range violations of one joint vector in ``JOINT_NAMES`` order (NaN violates)."""
        return [Violation(name, float(v), lo, hi)
                for name, v, lo, hi in zip(JOINT_NAMES, joints, self._lower, self._upper,
                                           strict=True)
                if not lo <= v <= hi]

    def passive_angles(self, q: np.ndarray) -> dict[str, float]:
        """Every passive joint value of ``q`` by URDF name (rad; central_slide in m)."""
        joints = self.joints_from_q(self.check_q(q))
        actuated = set(ACTUATED_NAMES)
        return {n: float(joints[k]) for k, n in enumerate(JOINT_NAMES) if n not in actuated}

    def closure_residual(self, q: np.ndarray) -> float:
        """Largest loop-closure error at ``q`` (max-norm of the stacked log6, m or rad)."""
        return closure.closure_residual(self.model, self.data, self.closures, self.check_q(q))

    def tool_placement(self, q: np.ndarray) -> pin.SE3:
        """Placement of the ``tool`` frame in {0} at ``q`` (Pinocchio forward kinematics)."""
        return self.framePlacement(self.check_q(q), self.model.getFrameId("tool"))

    def depth_of(self, q: np.ndarray) -> float:
        """Depth of the platform centre O3 at ``q`` [m] (|O0 O3| = central_slide)."""
        return float(self.joints_from_q(self.check_q(q))[COLUMN["central_slide"]])
