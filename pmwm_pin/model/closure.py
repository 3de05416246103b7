"""Loop closures of the PMWM in Pinocchio: constraint models, residuals, closing the loops.

The loops come from the ``<loop_closure>`` elements of the URDF (see
:func:`pmwm_pin.design.description.loop_closures`); nothing about them is hard-coded here. Each loop
says that the frame ``frame1`` (end of a leg) coincides with ``frame2`` (fixed on the platform).

Two constraint APIs of Pinocchio 4 are built for each loop:

- legacy ``pin.RigidConstraintModel`` (``CONTACT_6D``, ``LOCAL``), used by
  ``constraintDynamics`` and the other legacy dynamics algorithms;
- ``pin.FrameAnchorConstraintModel``, used by the new constraint solvers.

The generic closing routine (:func:`close_loops`) is the "per-pose closing with Pinocchio's
constraint Jacobian" a closed-chain toolbox does: damped Gauss-Newton on the stacked residuals
``log6(c1Mc2)`` over the passive joints, the actuated joints held.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.design.description import LoopClosure
from pmwm_pin.exceptions import DescriptionError, NoConvergence


@dataclass
class Closures:
    """The loop closures of a model, in both constraint APIs.

    Attributes:
        loops: the declarations, in document order.
        rigid_models: legacy ``RigidConstraintModel`` (6D, LOCAL), one per loop.
        rigid_datas: their datas.
        anchor_models: ``FrameAnchorConstraintModel``, one per loop.
        size: number of scalar constraints (6 per 6D loop).
    """

    loops: tuple[LoopClosure, ...]
    rigid_models: pin.StdVec_RigidConstraintModel
    rigid_datas: pin.StdVec_RigidConstraintData
    anchor_models: pin.StdVec_FrameAnchorConstraintModel

    @property
    def size(self) -> int:
        """Number of scalar constraints."""
        return sum(int(cm.size()) for cm in self.rigid_models)


def _frame(model: pin.Model, name: str, loop: str) -> pin.Frame:
    if not model.existFrame(name):
        raise DescriptionError(f"loop {loop}: frame {name!r} is not in the model")
    return model.frames[model.getFrameId(name)]


def build_closures(model: pin.Model, loops: Sequence[LoopClosure]) -> Closures:
    """Constraint models of ``loops`` on ``model`` (both frames must exist as frames)."""
    rigid = pin.StdVec_RigidConstraintModel()
    anchors = pin.StdVec_FrameAnchorConstraintModel()
    for loop in loops:
        f1, f2 = _frame(model, loop.frame1, loop.name), _frame(model, loop.frame2, loop.name)
        if loop.kind != "6D":
            raise DescriptionError(f"loop {loop.name}: only 6D closures are supported")
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, model, f1.parentJoint,
                                      f1.placement, f2.parentJoint, f2.placement,
                                      pin.ReferenceFrame.LOCAL)
        cm.name = loop.name
        rigid.append(cm)
        am = pin.FrameAnchorConstraintModel(model, f1.parentJoint, f1.placement,
                                            f2.parentJoint, f2.placement)
        am.name = loop.name
        anchors.append(am)
    return Closures(tuple(loops), rigid, _datas(rigid), anchors)


def _datas(rigid: pin.StdVec_RigidConstraintModel) -> pin.StdVec_RigidConstraintData:
    out = pin.StdVec_RigidConstraintData()
    for cm in rigid:
        out.append(cm.createData())
    return out


def new_datas(closures: Closures) -> pin.StdVec_RigidConstraintData:
    """Fresh datas of the rigid constraint models (for a solver that keeps its own)."""
    return _datas(closures.rigid_models)


def residuals(model: pin.Model, data: pin.Data, closures: Closures, q: np.ndarray,
              *, update: bool = True) -> np.ndarray:
    """Stacked closure errors ``log6(c1Mc2)`` ([linear; angular] in frame c1), (6 × loops,).

    ``c1Mc2`` is the placement of the platform-side frame in the leg-side frame: zero when the
    loop is closed. Units: m and rad. With ``update=False`` the joint placements of ``data``
    must already be those of ``q``.
    """
    if update:
        pin.forwardKinematics(model, data, q)
    out = np.empty(6 * len(closures.rigid_models))
    for k, cm in enumerate(closures.rigid_models):
        o_m1 = data.oMi[cm.joint1_id] * cm.joint1_placement
        o_m2 = data.oMi[cm.joint2_id] * cm.joint2_placement
        out[6 * k: 6 * k + 6] = pin.log6(o_m1.actInv(o_m2)).vector
    return out


def closure_residual(model: pin.Model, data: pin.Data, closures: Closures,
                     q: np.ndarray) -> float:
    """Largest closure error over the loops (max norm of :func:`residuals`, m or rad)."""
    return float(np.abs(residuals(model, data, closures, q)).max(initial=0.0))


def constraint_jacobian(model: pin.Model, data: pin.Data, closures: Closures,
                        q: np.ndarray) -> np.ndarray:
    """Legacy constraint Jacobian (6 × loops, nv) at ``q`` (``J1 - c1Xc2 J2`` in frame c1).

    ``computeJointJacobians`` is called first: ``getConstraintsJacobian`` is silently wrong
    after ``forwardKinematics`` alone.
    """
    pin.computeJointJacobians(model, data, q)
    for cm, cd in zip(closures.rigid_models, closures.rigid_datas, strict=True):
        cm.calc(model, data, cd)
    return pin.getConstraintsJacobian(model, data, closures.rigid_models, closures.rigid_datas)


def close_loops(model: pin.Model, data: pin.Data, closures: Closures, q: np.ndarray,
                passive_v: np.ndarray, *, tol: float = 1e-12, max_iter: int = 50,
                damping: float = 1e-12) -> tuple[np.ndarray, int]:
    """Close the loops from ``q`` by moving the passive joints only (damped Gauss-Newton).

    Args:
        model: the Pinocchio model.
        data: a data of ``model`` (overwritten).
        closures: the loop closures.
        q: starting configuration; its actuated joints are held.
        passive_v: indices (in the tangent space) of the passive joints.
        tol: tolerance on the max-norm closure error (m, rad).
        max_iter: iteration cap.
        damping: Levenberg damping added to the normal equations.

    Returns:
        The closed configuration and the number of iterations.

    Raises:
        NoConvergence: the residual is still above ``tol`` after ``max_iter`` iterations.
    """
    q = np.array(q, dtype=float)
    err = np.inf
    for it in range(max_iter + 1):
        jac = constraint_jacobian(model, data, closures, q)
        res = residuals(model, data, closures, q, update=False)
        err = float(np.abs(res).max(initial=0.0))
        if err < tol:
            return q, it
        jp = jac[:, passive_v]
        h = jp.T @ jp + damping * np.eye(jp.shape[1])
        dv = np.zeros(model.nv)
        dv[passive_v] = np.linalg.solve(h, jp.T @ res)
        q = pin.integrate(model, q, dv)
    raise NoConvergence(max_iter, err, what="loop closing (Gauss-Newton)")
