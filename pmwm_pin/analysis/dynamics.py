"""Dynamics of the closed chain: inverse and forward, gravity, inertia, payload, process load.

The paper's future work, with Pinocchio's constraint models.
Units SI; gravity +9.81 m/s² along z_W, in {0} through the mount tilt (the model's gravity).

Inverse dynamics (:func:`inverse_dynamics`). The loops give ``Jc q̇ = 0`` and
``Jc q̈ + γ = 0`` (``Jc = [J_a J_p]``, γ the constraint acceleration at q̈ = 0). From the
actuated rates: ``q̇_p = -J_p⁻¹ J_a q̇_a`` and ``q̈_p = -J_p⁻¹ (J_a q̈_a + γ)``. Then
``τ = rnea(q, q̇, q̈, f_ext)`` (f_ext: the work's reaction -w on the tool) is balanced by the
actuators and the closure forces: ``[S_a  Jcᵀ] [τ_a; λ] = τ``. With q̇ = q̈ = 0, no gravity and
no payload, τ_a is the statics of eq. (12) exactly.

Forward dynamics (:func:`forward_dynamics`): ``pin.constraintDynamics`` (legacy constraint
models); :func:`kkt_forward_dynamics` solves the same system densely, as a check.

Simulation (:func:`simulate`): classical RK4 (:func:`rk4_step`) on (q, q̇) with the
accelerations of constraintDynamics, and after every step a projection back onto the
constraints (Gauss-Newton on the positions, then the velocities onto the null space of Jc).
The drift removed by each projection and the energy are reported. Controllers are in
:mod:`pmwm_pin.analysis.control`; the sampled closed loop in :mod:`pmwm_pin.tasks.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.exceptions import NoConvergence
from pmwm_pin.model import closure
from pmwm_pin.validation import MAX_MASS, real, real_array


@dataclass(frozen=True)
class Payload:
    """A rigid payload on the tool.

    Mass [kg], centre of mass in the tool frame [m], and rotational inertia about the centre of
    mass in tool axes [kg·m²] as (xx, yy, zz, xy, xz, yz).
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6  # xx yy zz xy xz yz

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", real("payload mass", self.mass, 0.0, MAX_MASS))
        object.__setattr__(self, "com", tuple(real_array("payload com", self.com, (3,))))
        object.__setattr__(self, "inertia", tuple(real_array("payload inertia (xx yy zz xy xz yz)",
                                                             self.inertia, (6,))))

    def spatial_inertia(self) -> pin.Inertia:
        """The payload as a ``pin.Inertia`` in the tool frame."""
        xx, yy, zz, xy, xz, yz = self.inertia
        rot = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        return pin.Inertia(float(self.mass), np.array(self.com, float), rot)


def with_payload(model: pin.Model, payload: Payload | None, tool_frame: int) -> pin.Model:
    """A copy of ``model`` whose tool body carries ``payload`` (the model itself if None)."""
    if payload is None or payload.mass == 0:
        return model
    out = model.copy()
    frame = out.frames[tool_frame]
    out.inertias[frame.parentJoint] = out.inertias[frame.parentJoint] + \
        frame.placement.act(payload.spatial_inertia())
    return out


# ---------------------------------------------------------------------------- kinematics
def constraint_drift(model: pin.Model, data: pin.Data, closures: closure.Closures,
                     q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """γ = J̇c q̇ (legacy sign, (6 × loops,)): the constraint acceleration at q̈ = 0.

    For a closed loop with zero relative velocity, the relative spatial acceleration of the two
    frames in frame c1 is ``a1 - c1Xc2 a2`` (local spatial accelerations of the frames).
    """
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    out = np.empty(6 * len(closures.rigid_models))
    for k, cm in enumerate(closures.rigid_models):
        o_m1 = data.oMi[cm.joint1_id] * cm.joint1_placement
        o_m2 = data.oMi[cm.joint2_id] * cm.joint2_placement
        a1 = cm.joint1_placement.actInv(data.a[cm.joint1_id])
        a2 = cm.joint2_placement.actInv(data.a[cm.joint2_id])
        c1_m_c2 = o_m1.actInv(o_m2)
        out[6 * k: 6 * k + 6] = (a1 - c1_m_c2.act(a2)).vector
    return out


@dataclass
class Motion:
    """A closed-chain motion state: q, q̇, q̈ of the whole tree from the actuated ones."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def complete_motion(robot, q: np.ndarray, v_a: np.ndarray, a_a: np.ndarray) -> Motion:
    """Full q̇ and q̈ of a closed configuration ``q`` from actuated rates and accelerations."""
    model, data = robot.model, robot.data
    jc = closure.constraint_jacobian(model, data, robot.closures, q)
    jp, ja = jc[:, robot.passive_v], jc[:, robot.actuated_v]
    v = np.zeros(model.nv)
    v[robot.actuated_v] = v_a
    v[robot.passive_v] = -np.linalg.solve(jp, ja @ v_a)
    gamma = constraint_drift(model, data, robot.closures, q, v)
    a = np.zeros(model.nv)
    a[robot.actuated_v] = a_a
    a[robot.passive_v] = -np.linalg.solve(jp, ja @ a_a + gamma)
    return Motion(np.asarray(q, float).copy(), v, a)


def actuated_map(robot, q: np.ndarray) -> np.ndarray:
    """S (nv, 6): the whole tree's rates from the actuated ones at ``q``, ``q̇ = S q̇_a``.

    ``S = [I; -J_p⁻¹ J_a]`` (the loops' constraint Jacobian split into its actuated and
    passive columns), in Pinocchio's v order.
    """
    model, data = robot.model, robot.data
    jc = closure.constraint_jacobian(model, data, robot.closures, q)
    s = np.zeros((model.nv, 6))
    s[robot.actuated_v] = np.eye(6)
    s[robot.passive_v] = -np.linalg.solve(jc[:, robot.passive_v], jc[:, robot.actuated_v])
    return s


def actuated_gravity(robot, q: np.ndarray) -> np.ndarray:
    """g_a = Sᵀ g (6,): the efforts that hold the closed chain at rest at ``q`` [N, N·m]."""
    return actuated_map(robot, q).T @ pin.computeGeneralizedGravity(robot.model, robot.data, q)


def actuated_inertia(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed chain's inertia and gravity seen by the actuators at ``q``.

    ``M_a = Sᵀ M S`` (6, 6) [kg, kg·m, kg·m²] and ``g_a = Sᵀ g`` (6,) [N, N·m]
    (:func:`actuated_map`), so at rest the efforts that accelerate the actuators by ``q̈_a``
    are ``M_a q̈_a + g_a``: :func:`inverse_dynamics` without the velocity terms.
    """
    s = actuated_map(robot, q)
    mass = pin.crba(robot.model, robot.data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    return s.T @ mass @ s, s.T @ pin.computeGeneralizedGravity(robot.model, robot.data, q)


# ---------------------------------------------------------------------------- inverse
@dataclass
class InverseDynamics:
    """Efforts and constraint forces of one state.

    Attributes:
        efforts: (6,) leg forces [N] and wrist torques [N·m].
        multipliers: (18,) closure forces λ (per loop [force; moment] on the leg end, in its
            frame; the platform receives the opposite).
        central_wrench: (6,) spatial force of the central tube on the platform (at O3, {3}).
        passive_residual: max |generalized force| left at the passive joints (consistency).
    """

    efforts: np.ndarray
    multipliers: np.ndarray
    central_wrench: np.ndarray
    passive_residual: float


def _tool_force(model, data, tool_frame: int, wrench: np.ndarray) -> tuple[int, pin.Force]:
    """The work's reaction -w on the tool as a force in the tool joint's frame."""
    frame = model.frames[tool_frame]
    at_tool = pin.SE3(np.eye(3), data.oMf[tool_frame].translation)
    return frame.parentJoint, data.oMi[frame.parentJoint].actInv(
        at_tool.act(pin.Force(-np.asarray(wrench, float))))


def inverse_dynamics(robot, motion: Motion, *, wrench: np.ndarray | None = None,
                     payload: Payload | None = None, gravity: bool = True) -> InverseDynamics:
    """Efforts, closure forces and the central-axis wrench that realise ``motion``."""
    tool = robot.model.getFrameId("tool")
    model = with_payload(robot.model, payload, tool)
    data = model.createData()
    q, v, a = motion.q, motion.v, motion.a
    jc = closure.constraint_jacobian(model, data, robot.closures, q)
    pin.framesForwardKinematics(model, data, q)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    if wrench is not None:
        joint, force = _tool_force(model, data, tool, wrench)
        fext[joint] += force
    if not gravity:  # on a copy: the robot's model is shared and keeps its gravity
        model = model.copy() if model is robot.model else model
        model.gravity = pin.Motion.Zero()
    tau = pin.rnea(model, data, q, v, a, fext).copy()
    sel = np.zeros((model.nv, 6))
    sel[robot.actuated_v] = np.eye(6)
    sol = np.linalg.solve(np.hstack([sel, jc.T]), tau)
    lam = sol[6:]
    for k, cm in enumerate(robot.closures.rigid_models):
        f = pin.Force(lam[6 * k: 6 * k + 6])
        fext[cm.joint1_id] += cm.joint1_placement.act(f)
        fext[cm.joint2_id] += cm.joint2_placement.act(-f)
    check = pin.rnea(model, data, q, v, a, fext)
    jid = model.getJointId("central_slide")
    return InverseDynamics(sol[:6], lam, data.f[jid].vector.copy(),
                           float(np.abs(check[robot.passive_v]).max()))


def equilibrium(model, q: np.ndarray, wrench: np.ndarray) -> InverseDynamics:
    """Static equilibrium of the full Pinocchio tree under a tool wrench, no gravity.

    Efforts, closure forces and the central wrench at rest: the independent check of
    :func:`pmwm_pin.model.statics.actuator_efforts_at`.
    """
    q = model.check_q(q)
    model.closed_joints(q)
    rest = Motion(q, np.zeros(model.model.nv), np.zeros(model.model.nv))
    return inverse_dynamics(model, rest, wrench=real_array("wrench", wrench, (6,)),
                            gravity=False)


# ---------------------------------------------------------------------------- forward
def full_effort(robot, efforts: np.ndarray) -> np.ndarray:
    """The generalized force vector (nv,) with ``efforts`` on the actuated joints."""
    tau = np.zeros(robot.model.nv)
    tau[robot.actuated_v] = efforts
    return tau


def forward_dynamics(robot, q: np.ndarray, v: np.ndarray, efforts: np.ndarray, *,
                     data: pin.Data | None = None,
                     datas: pin.StdVec_RigidConstraintData | None = None,
                     accuracy: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """q̈ and the closure forces under actuator ``efforts`` (6,), by ``pin.constraintDynamics``.

    No Baumgarte correction (pure acceleration constraint); joint limits are not enforced.
    """
    model = robot.model
    data = model.createData() if data is None else data
    if datas is None:
        datas = closure.new_datas(robot.closures)
        pin.initConstraintDynamics(model, data, robot.closures.rigid_models, datas)
    prox = pin.ProximalSettings(accuracy, 1e-12, 50)
    ddq = pin.constraintDynamics(model, data, q, v, full_effort(robot, efforts),
                                 robot.closures.rigid_models, datas, prox)
    forces = np.concatenate([cd.contact_force.vector for cd in datas])
    return ddq.copy(), forces


def kkt_forward_dynamics(robot, q: np.ndarray, v: np.ndarray,
                         efforts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same accelerations by a dense KKT solve: M q̈ - Jcᵀ λ = τ - h, Jc q̈ = -γ."""
    model, data = robot.model, robot.model.createData()
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    jc = closure.constraint_jacobian(model, data, robot.closures, q)
    gamma = constraint_drift(model, data, robot.closures, q, v)
    n, c = model.nv, jc.shape[0]
    kkt = np.block([[m, -jc.T], [jc, np.zeros((c, c))]])
    rhs = np.concatenate([full_effort(robot, efforts) - h, -gamma])
    sol = np.linalg.solve(kkt, rhs)
    return sol[:n], sol[n:]


# ---------------------------------------------------------------------------- simulation
@dataclass
class Simulation:
    """A simulated trajectory.

    Attributes:
        t: (N,) times [s]; q, v: (N, nv) states.
        energy: (N,) kinetic + potential energy [J].
        drift: (N,) closure error removed by each projection (max norm, m or rad).
        dt: the step [s].
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    energy: np.ndarray
    drift: np.ndarray
    dt: float


def project(robot, q: np.ndarray, v: np.ndarray, *, tol: float = 1e-12,
            max_iter: int = 20) -> tuple[np.ndarray, np.ndarray, float]:
    """Project (q, q̇) onto the constraints.

    Minimum-norm Gauss-Newton on every joint, then q̇ onto the null space of Jc. Returns
    (q, q̇, closure error before projection).
    """
    model, data = robot.model, robot.data
    q = np.array(q, float)
    before = closure.closure_residual(model, data, robot.closures, q)
    for _ in range(max_iter):
        res = closure.residuals(model, data, robot.closures, q)
        if np.abs(res).max() < tol:
            break
        jc = closure.constraint_jacobian(model, data, robot.closures, q)
        q = pin.integrate(model, q, jc.T @ np.linalg.solve(jc @ jc.T, res))
    else:
        raise NoConvergence(max_iter, float(np.abs(res).max()), what="constraint projection")
    jc = closure.constraint_jacobian(model, data, robot.closures, q)
    v = v - jc.T @ np.linalg.solve(jc @ jc.T, jc @ v)
    return q, v, before


def energy(robot, q: np.ndarray, v: np.ndarray) -> float:
    """Kinetic plus potential energy [J] (potential from the model's gravity)."""
    model, data = robot.model, robot.model.createData()
    return float(pin.computeKineticEnergy(model, data, q, v)
                 + pin.computePotentialEnergy(model, data, q))


def rk4_step(model: pin.Model, q: np.ndarray, v: np.ndarray, h: float,
             accel) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of (q, q̇) over ``h`` [s]; ``accel(t_offset, q, v)`` gives q̈."""
    k1v, k1a = v, accel(0.0, q, v)
    k2v = v + 0.5 * h * k1a
    k2a = accel(0.5 * h, pin.integrate(model, q, 0.5 * h * k1v), k2v)
    k3v = v + 0.5 * h * k2a
    k3a = accel(0.5 * h, pin.integrate(model, q, 0.5 * h * k2v), k3v)
    k4v = v + h * k3a
    k4a = accel(h, pin.integrate(model, q, h * k3v), k4v)
    return (pin.integrate(model, q, h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)),
            v + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a))


def with_armature(robot, armature: np.ndarray | None) -> pin.Model:
    """The robot's model, or a copy whose actuated joints carry ``armature`` (6,).

    The rotors' inertias reflected to the joints [kg, kg·m²]: crba and constraintDynamics
    add them to the mass matrix's diagonal.
    """
    if armature is None:
        return robot.model
    model = robot.model.copy()
    model.armature[robot.actuated_v] = armature
    return model


def simulate(robot, q0: np.ndarray, v0: np.ndarray, *, duration: float, dt: float = 1e-3,
             efforts=None, armature: np.ndarray | None = None) -> Simulation:
    """Integrate the closed chain from (q0, q̇0) for ``duration`` [s] with RK4 and projection.

    ``efforts``: None (motors off), a (6,) constant effort vector, or a callable
    ``f(t, q, v) -> (6,)`` evaluated at every RK4 stage (a continuous controller, e.g.
    :class:`pmwm_pin.analysis.control.Controller`). ``armature``: the rotors' reflected
    inertias (6,) on the actuated joints (:func:`pmwm_pin.model.drives.reflected_inertias`),
    None for the bare mechanism. The energy reported is the mechanism's.
    """
    model = with_armature(robot, armature)
    data = model.createData()
    datas = closure.new_datas(robot.closures)
    pin.initConstraintDynamics(model, data, robot.closures.rigid_models, datas)
    prox = pin.ProximalSettings(1e-12, 1e-12, 50)

    def effort(t, q, v):
        if efforts is None:
            return np.zeros(6)
        return np.asarray(efforts(t, q, v) if callable(efforts) else efforts, float)

    steps = int(round(duration / dt))
    q, v, _ = project(robot, q0, v0)
    ts, qs, vs, es, ds = [0.0], [q], [v], [energy(robot, q, v)], [0.0]
    for k in range(steps):
        t = k * dt

        def accel(offset, qq, vv, t=t):
            return pin.constraintDynamics(model, data, qq, vv,
                                          full_effort(robot, effort(t + offset, qq, vv)),
                                          robot.closures.rigid_models, datas, prox).copy()

        q, v = rk4_step(model, q, v, dt, accel)
        q, v, drift = project(robot, q, v)
        ts.append(t + dt)
        qs.append(q)
        vs.append(v)
        es.append(energy(robot, q, v))
        ds.append(drift)
    return Simulation(np.array(ts), np.array(qs), np.array(vs), np.array(es), np.array(ds), dt)
