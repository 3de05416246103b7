"""The closed chain's inverse dynamics as a linear function of its parameters (identification).

Units SI. For a motion of the closed chain (q, q̇, q̈ of the whole tree, the loops closed) the
six actuated efforts are linear in the dynamic parameters:

``τ_a = Y_a(q, q̇, q̈) π``, ``Y_a = [Sᵀ Y_tree | Sᵀ Y_tree,tool T_payload | friction | rotors]``

- ``Y_tree``: Pinocchio's joint-torque regressor of the tree (``computeJointTorqueRegressor``,
  gravity the model's), ten parameters a body in Pinocchio's order (m, m·c_x, m·c_y, m·c_z,
  I_xx, I_xy, I_yy, I_xz, I_yz, I_zz: about the joint's origin, in its axes) [kg, kg·m,
  kg·m²];
- ``S`` (nv, 6): the loops' map from the actuated rates to all rates
  (:func:`pmwm_pin.analysis.dynamics.actuated_map`); ``τ_a = Sᵀ τ`` is the projection the
  inverse dynamics use (:func:`pmwm_pin.analysis.dynamics.inverse_dynamics` solves
  ``[S_a Jcᵀ][τ_a; λ] = τ``, and Sᵀ S_a = I, Jc S = 0);
- a payload at the tool: ten parameters in the tool frame, moved to the tool joint's body
  by the linear map ``T_payload`` of the frame's placement (:func:`moved_parameters`);
- per actuator, viscous and Coulomb friction (``f_v ȧ``, ``f_c sign(ȧ)``) [N·s/m, N;
  N·m·s/rad, N·m], and the rotor's reflected inertia (``J_r ä``) [kg, kg·m²].

Parameters are named ``<link>.<quantity>``, ``payload.<quantity>``, ``<joint>.fv``,
``<joint>.fc``, ``<joint>.rotor``. Not all are identifiable from actuated efforts: the base
parameters (:func:`base_parameters`) are the independent combinations, found by QR with
column pivoting of a regressor stacked over random closed motions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.model import drives
from pmwm_pin.model.joints import ACTUATED_NAMES

QUANTITIES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def body_names(model: pin.Model) -> list[str]:
    """The link carried by each joint 1..njoints-1 (the first body frame on it)."""
    out = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint > 0:
            out.setdefault(f.parentJoint, f.name)
    return [out[j] for j in range(1, model.njoints)]


def parameter_names(robot) -> list[str]:
    """The names of the columns of :func:`regressor`, in order."""
    bodies = [f"{b}.{k}" for b in body_names(robot.model) for k in QUANTITIES]
    payload = [f"payload.{k}" for k in QUANTITIES]
    friction = [f"{n}.{k}" for n in ACTUATED_NAMES for k in ("fv", "fc")]
    return bodies + payload + friction + [f"{n}.rotor" for n in ACTUATED_NAMES]


def nominal_parameters(robot, *, fv=0.0, fc=0.0, payload=None) -> np.ndarray:
    """The parameter vector of ``robot`` as drawn, in :func:`parameter_names`' order.

    Its bodies, ``payload`` (a :class:`pmwm_pin.analysis.dynamics.Payload` or None), friction
    ``fv``, ``fc`` (scalars or (6,)) and the design's rotors.
    """
    model = robot.model
    bodies = [model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)]
    load = np.zeros(10) if payload is None else \
        payload.spatial_inertia().toDynamicParameters()
    friction = np.column_stack([np.broadcast_to(fv, 6), np.broadcast_to(fc, 6)]).ravel()
    return np.concatenate([*bodies, load, friction, drives.reflected_inertias(robot.design)])


def moved_parameters(placement: pin.SE3) -> np.ndarray:
    """(10, 10) T: a body's parameters in a frame F from those in G (``placement`` = F M_G).

    m' = m; h' = R h + m p; I'_O = R I_G Rᵀ - m [p]×² - [p]×[R h]× - [R h]×[p]× (the
    rotational inertia about F's origin), all linear in (m, h, I_G).
    """
    rot, p = placement.rotation, placement.translation
    out = np.empty((10, 10))
    for k in range(10):
        e = np.zeros(10)
        e[k] = 1.0
        m, h = e[0], e[1:4]
        inertia = inertia_matrix(e[4:])
        rh = rot @ h
        px, rhx = pin.skew(p), pin.skew(rh)
        moved = rot @ inertia @ rot.T - m * px @ px - px @ rhx - rhx @ px
        out[:, k] = np.r_[m, rh + m * p, moved[0, 0], moved[0, 1], moved[1, 1], moved[0, 2],
                          moved[1, 2], moved[2, 2]]
    return out


def inertia_matrix(i6: np.ndarray) -> np.ndarray:
    """The 3×3 rotational inertia of its six entries in Pinocchio's order.

    The order is (xx, xy, yy, xz, yz, zz).
    """
    xx, xy, yy, xz, yz, zz = i6
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def regressor(robot, motion: dyn.Motion) -> np.ndarray:
    """Y_a (6, P) at a closed motion (:func:`pmwm_pin.analysis.dynamics.complete_motion`)."""
    model = robot.model
    data = model.createData()
    tree = pin.computeJointTorqueRegressor(model, data, motion.q, motion.v, motion.a)
    s = dyn.actuated_map(robot, motion.q)
    projected = s.T @ tree
    tool = model.frames[model.getFrameId("tool")]
    j = tool.parentJoint - 1
    payload = projected[:, 10 * j:10 * j + 10] @ moved_parameters(tool.placement)
    rates, accel = motion.v[robot.actuated_v], motion.a[robot.actuated_v]
    friction = np.zeros((6, 12))
    friction[np.arange(6), 2 * np.arange(6)] = rates
    friction[np.arange(6), 2 * np.arange(6) + 1] = np.sign(rates)
    return np.hstack([projected, payload, friction, np.diag(accel)])


def stacked(robot, motions) -> np.ndarray:
    """The regressors of ``motions`` stacked (6 N, P)."""
    return np.vstack([regressor(robot, m) for m in motions])


@dataclass(frozen=True)
class BaseParameters:
    """The identifiable combinations of the parameters.

    Attributes:
        independent: (r,) indices of the parameters kept (the QR's first r pivots).
        combination: (r, P) each base parameter as a combination of all parameters
            (β = combination @ π): its own parameter plus the dependent ones it absorbs.
        names: (r,) each base parameter written out (``a + 0.5 b - c``).
        unidentifiable: the parameters that no actuated effort depends on.
    """

    independent: np.ndarray
    combination: np.ndarray
    names: list[str]
    unidentifiable: list[str]

    @property
    def count(self) -> int:
        """The number of base parameters."""
        return len(self.independent)

    def reduce(self, stacked: np.ndarray) -> np.ndarray:
        """The base regressor: the columns of a regressor that the base parameters multiply."""
        return stacked[:, self.independent]


def sample_motions(robot, count: int, *, seed: int = 0, rate: float = 0.5,
                   accel: float = 2.0) -> list[dyn.Motion]:
    """``count`` random closed motions.

    Actuated positions uniform in their ranges (those that assemble), rates and
    accelerations normal with these scales [m/s or rad/s, per s²].
    """
    from pmwm_pin.model import kinematics as kin
    from pmwm_pin.model.joints import ACTUATED_COLUMNS

    rng = np.random.default_rng(seed)
    lo, hi = robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS]
    out = []
    while len(out) < count:
        fk = kin.forward_batch(robot.geometry, lo + (hi - lo) * rng.random((2 * count, 6)))
        for joints in fk.joints[fk.converged][:count - len(out)]:
            q = robot.q_from_joints(joints)
            out.append(dyn.complete_motion(robot, q, rng.normal(0, rate, 6),
                                           rng.normal(0, accel, 6)))
    return out


def base_parameters(robot, stacked: np.ndarray, *, tol: float = 1e-8) -> BaseParameters:
    """The base parameters of a regressor ``stacked`` over many motions (N·6, P).

    QR with column pivoting: the first r pivots (|R_kk| > tol·|R_00|) are independent, the
    rest are combinations of them, ``Y_D = Y_B K`` with ``K = R_11⁻¹ R_12``; then
    ``Y π = Y_B (π_B + K π_D)``.
    """
    import scipy.linalg

    names = parameter_names(robot)
    _, r, piv = scipy.linalg.qr(stacked, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int((diag > tol * diag[0]).sum())
    ind, dep = piv[:rank], piv[rank:]
    k = scipy.linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:])
    combo = np.zeros((rank, stacked.shape[1]))
    combo[np.arange(rank), ind] = 1.0
    combo[:, dep] = k
    column_norms = np.linalg.norm(stacked, axis=0)
    zero = [names[i] for i in dep if column_norms[i] <= tol * column_norms.max()]
    return BaseParameters(ind, combo, [_written(row, names) for row in combo], zero)


def _written(row: np.ndarray, names: list[str]) -> str:
    terms = [(c, names[i]) for i, c in enumerate(row) if abs(c) > 1e-9]
    terms.sort(key=lambda t: -abs(t[0]))
    out = []
    for c, name in terms:
        sign = "-" if c < 0 else "+"
        coef = "" if abs(abs(c) - 1.0) < 1e-12 else f"{abs(c):.6g} "
        out.append(f"{sign} {coef}{name}")
    text = " ".join(out)
    return text[2:] if text.startswith("+ ") else text


def mechanism_base(robot) -> BaseParameters:
    """The base parameters of the mechanism itself.

    Those that 60 random closed motions (seed 1) excite; a plan or a log is measured
    against them.
    """
    return base_parameters(robot, stacked(robot, sample_motions(robot, 60, seed=1)))
