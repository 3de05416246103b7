"""The 6×6 Jacobian of the PMWM, ȧ = J ξ, by the paper's motor vectors and by Pinocchio.

Conventions (``docs/conventions.md``): ξ = [v; ω] is the twist of the TCP, v the
velocity of O6 and ω the angular velocity, both in base axes {0} (Pinocchio's
``LOCAL_WORLD_ALIGNED`` at the ``tool`` frame); ȧ = (l̇1, l̇2, l̇3 [m/s], θ̇4, θ̇5, θ̇6 [rad/s]).

Paper route (section 3.2, eq. 3-11). A *motor vector* is the unit twist [v; ω] that one joint's
unit rate gives a reference point of the distal body: [s × (o - r); s] for a revolute joint of
axis s through r, [s; 0] for a prismatic joint along s (:func:`motor_vectors`, generic).

- ``J_c`` (eq. 4-5): motor vectors of the central axis and wrist (θ1 … θ6) at O6, so that
  ξ = J_c ṡ.
- ``O4J_c`` (eq. 6-7): the motor vectors of θ1, θ2, θ3 at O4 (platform twist at O4).
- ``O4J_i`` (eq. 8): the motor vectors of the six joints of leg i at O4; the platform twist is
  also ``O4J_i`` times the leg's joint rates, so the slide rate is ``S_i3 · V_O4`` with
  ``S_i3`` the slide row of ``O4J_i⁻¹`` (eq. 9): the leg's line ``[u_i; (P_i - O4) × u_i]``
  (:func:`slide_rows`; the tests check it against the inverse).
- ``A`` (6×21) places the ``S_i3`` rows and the wrist identity, ``B`` (21×6) stacks ``O4J_c``
  three times beside the wrist identity, and ``J = A B J_c⁻¹`` (eq. 10-11).

``A B`` is block diagonal: ``blockdiag(K, I3)`` with the 3×3 ``K = [S_i3 O4J_c]``, so
``ȧ_legs = K (θ̇1, θ̇2, θ̇3)``. Hence two kinds of singularity:

- *serial*: ``J_c`` singular (the wrist at θ5 = 0, the paper's "θ4 = 0"; cos θ2 = 0; or the
  wrist centre at O0). ``det J_c = -ρ² cos θ2 sin θ5`` with ρ = θ3 + d4 + d5. There J is
  unbounded.
- *parallel*: ``K`` singular: the platform moves with the actuators locked.

Pinocchio route: the constraint Jacobian of the three loop closures ``[J_a  J_p]`` (actuated
and passive columns) gives ``q̇ = S ȧ`` with ``S_p = -J_p⁻¹ J_a``; the tool frame Jacobian
``J_tool`` (LOCAL_WORLD_ALIGNED) gives ``ξ = J_tool S ȧ`` and ``J = (J_tool S)⁻¹``.

Dimensionally consistent measures: lengths are divided by a characteristic length L (default
``d4 + d5 + d6``, the platform-to-TCP distance): ``J_c`` and ``K`` are scaled to
``diag(1/L, 1/L, 1/L, 1, 1, 1) J_c diag(1, 1, 1/L, 1, 1, 1)`` … see :func:`scaled`; their
smallest singular values and condition numbers are dimensionless.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.exceptions import InvalidInput, SingularConfiguration
from pmwm_pin.model import closure
from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.joints import COLUMN
from pmwm_pin.model.screws import Chains, chains, motor_vectors

SINGULAR_TOL = 1e-9  #: smallest scaled singular value below which a matrix is singular


# ---------------------------------------------------------------------------- paper route
@dataclass
class PaperJacobian:
    """The matrices of eq. (4)-(11) at N configurations.

    Attributes:
        J_c: (N, 6, 6) central axis and wrist motor vectors at O6, ξ = J_c ṡ.
        O4J_c: (N, 6, 3) motor vectors of θ1, θ2, θ3 at O4.
        S: (N, 3, 6) slide rows S_i3 of O4J_i⁻¹ (:func:`slide_rows`).
        K: (N, 3, 3) = [S_i3 O4J_c]: leg rates from central-axis rates.
        chains: the configurations' :func:`chains`.

    ``O4J_legs`` (N, 3, 6, 6), the motor vectors of each leg's joints at O4, and ``A``
    (N, 6, 21) and ``B`` (N, 21, 6) of eq. (10) are computed when first asked for (statics
    and stiffness need only J_c and K).
    """

    J_c: np.ndarray
    O4J_c: np.ndarray
    S: np.ndarray
    K: np.ndarray
    chains: Chains

    @functools.cached_property
    def O4J_legs(self) -> np.ndarray:
        """(N, 3, 6, 6) motor vectors of each leg's joints at O4, eq. (8)."""
        c = self.chains
        return np.stack([motor_vectors(LEG_KINDS, c.leg_axes[:, i], c.leg_points[:, i], c.o4)
                         for i in range(3)], axis=1)

    @functools.cached_property
    def A(self) -> np.ndarray:
        """(N, 6, 21): the slide rows S_i3 and the wrist identity, eq. (10)."""
        a = np.zeros((len(self.S), 6, 21))
        for i in range(3):
            a[:, i, 6 * i: 6 * i + 6] = self.S[:, i]
        a[:, 3:, 18:] = np.eye(3)
        return a

    @functools.cached_property
    def B(self) -> np.ndarray:
        """(N, 21, 6): O4J_c three times beside the wrist identity, eq. (10)."""
        b = np.zeros((len(self.S), 21, 6))
        for i in range(3):
            b[:, 6 * i: 6 * i + 6, :3] = self.O4J_c
        b[:, 18:, 3:] = np.eye(3)
        return b


CENTRAL_KINDS = ("R", "R", "P", "R", "R", "R")
LEG_KINDS = ("R", "R", "R", "P", "R", "R")


def slide_rows(c: Chains) -> np.ndarray:
    """S_i3 (N, 3, 6): the slide rows of O4J_i⁻¹, eq. (9), in closed form.

    ``S_i3 = [u_i; (P_i - O4) × u_i]`` with P_i = B_i + l_i u_i, so that
    ``S_i3 · [v_O4; ω] = u_i · v_Pi``: the slide rate is the speed of P_i along the leg.
    It is the row of O4J_i⁻¹ because it annihilates the motor vectors of the five other
    joints of the leg (the spherical joint's axes pass through B_i and the universal
    joint's through P_i, so each moves P_i across u_i or not at all) and gives
    u_i · u_i = 1 for the slide; it stays finite where O4J_i itself is singular (a
    spherical joint at its gimbal lock).
    """
    u = c.leg_dirs
    return np.concatenate([u, np.cross(c.leg_ends - c.o4[:, None, :], u)], axis=2)


def paper_matrices(g: Geometry, joints: np.ndarray, c: Chains | None = None) -> PaperJacobian:
    """Motor-vector matrices of eq. (4)-(10) at closed configurations ``joints`` (N, 24).

    ``c``: their :func:`chains`, when known.
    """
    c = chains(g, joints) if c is None else c
    j_c = motor_vectors(CENTRAL_KINDS, c.central_axes, c.central_points, c.o6)
    o4j_c = motor_vectors(CENTRAL_KINDS[:3], c.central_axes[:, :3], c.central_points[:, :3], c.o4)
    s = slide_rows(c)
    return PaperJacobian(j_c, o4j_c, s, np.einsum("nik,nkj->nij", s, o4j_c), c)


def paper_jacobian(g: Geometry, joints: np.ndarray, *, length: float | None = None,
                   tol: float = SINGULAR_TOL) -> tuple[np.ndarray, np.ndarray]:
    """J = A B J_c⁻¹ (eq. 11) at N closed configurations.

    Returns:
        ``(J, serial)``: J (N, 6, 6), NaN where J_c is singular, and that (N,) mask (smallest
        singular value of the scaled J_c below ``tol``; ``length`` as in :func:`scaled`).
    """
    m = paper_matrices(g, joints)
    jcs, _ = scaled(m.J_c, m.K, characteristic_length(g, length), joints)
    serial = ~(np.linalg.svd(jcs, compute_uv=False)[:, -1] >= tol)
    j_c = np.where(serial[:, None, None], np.eye(6), m.J_c)
    with np.errstate(all="ignore"):
        jac = np.swapaxes(np.linalg.solve(np.swapaxes(j_c, -1, -2),
                                          np.swapaxes(m.A @ m.B, -1, -2)), -1, -2)
    jac[serial] = np.nan
    return jac, serial


def characteristic_length(g: Geometry, length: float | None) -> float:
    """The characteristic length L [m]: ``length`` or, by default, d4 + d5 + d6."""
    return float(g.d4 + g.d5 + g.d6 if length is None else length)


# ---------------------------------------------------------------------------- pinocchio route
def pinocchio_forward_jacobian(model: pin.Model, data: pin.Data, closures: closure.Closures,
                               q: np.ndarray, actuated_v: np.ndarray, passive_v: np.ndarray,
                               tool_frame: int) -> np.ndarray:
    """G = J_tool S: the TCP twist (LOCAL_WORLD_ALIGNED) from the actuated rates, ξ = G ȧ.

    ``S`` spans the null space of the constraint Jacobian: ``S_a = I``, ``S_p = -J_p⁻¹ J_a``.

    Raises:
        SingularConfiguration: the passive block J_p is singular (a parallel singularity).
    """
    jc = closure.constraint_jacobian(model, data, closures, q)  # also computeJointJacobians
    jp, ja = jc[:, passive_v], jc[:, actuated_v]
    sv = np.linalg.svd(jp, compute_uv=False)
    if sv[-1] < SINGULAR_TOL * max(sv[0], 1.0):
        raise SingularConfiguration(float(sv[-1]), "parallel")
    s = np.zeros((model.nv, len(actuated_v)))
    s[actuated_v] = np.eye(len(actuated_v))
    s[passive_v] = -np.linalg.solve(jp, ja)
    pin.updateFramePlacements(model, data)
    j_tool = pin.getFrameJacobian(model, data, tool_frame, pin.LOCAL_WORLD_ALIGNED)
    return j_tool @ s


def pinocchio_jacobian(model: pin.Model, data: pin.Data, closures: closure.Closures,
                       q: np.ndarray, actuated_v: np.ndarray, passive_v: np.ndarray,
                       tool_frame: int, length: float, tol: float = SINGULAR_TOL) -> np.ndarray:
    """J = (J_tool S)⁻¹ by Pinocchio (see :func:`pinocchio_forward_jacobian`).

    Raises:
        SingularConfiguration: the scaled ``G = J_tool S`` (v rows and leg columns divided and
            multiplied by ``length``) has a singular value below ``tol`` (serial singularity),
            or the passive block of the constraint Jacobian is singular (parallel).
    """
    g = pinocchio_forward_jacobian(model, data, closures, q, actuated_v, passive_v, tool_frame)
    d = np.array([length] * 3 + [1.0] * 3)
    sv = np.linalg.svd(g * d[None, :] / d[:, None], compute_uv=False)
    if sv[-1] < tol:
        raise SingularConfiguration(float(sv[-1]), "serial")
    return np.linalg.inv(g)


# ---------------------------------------------------------------------------- measures
def scaled(j_c: np.ndarray, k: np.ndarray, length: float,
           joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dimensionless ``J_c`` and ``K`` at closed configurations ``joints`` (N, 24).

    ``J_c`` maps (rad/s, rad/s, m/s, rad/s …) to (m/s, rad/s): its v rows and its θ3 column
    are divided by the characteristic length L [m] (the wrist's reach).
    ``K`` maps (θ̇1, θ̇2, θ̇3) to the leg rates; it is turned into the legs' positional
    Jacobian ∂l/∂O3 (m/m, dimensionless): O3 = θ3 z3(θ1, θ2), and ∂O3/∂θ1, ∂O3/∂θ2, ∂O3/∂θ3
    are orthogonal with lengths θ3 cos θ2, θ3 and 1, so ``K diag(1/(θ3 cos θ2), 1/θ3, 1)``
    has the singular values of ∂l/∂O3. Its σ_min is the smallest leg-length rate per unit
    speed of the platform centre: 1/σ_min bounds how much a force on the platform is
    amplified in the legs.
    """
    jcs = j_c.copy()
    jcs[..., :3, :] /= length
    jcs[..., :, 2] *= length
    j = np.asarray(joints, float)
    t2, t3 = j[..., COLUMN["central_uy"]], j[..., COLUMN["central_slide"]]
    ks = k.copy()
    with np.errstate(all="ignore"):
        ks[..., :, 0] /= (t3 * np.cos(t2))[..., None]
        ks[..., :, 1] /= t3[..., None]
    return jcs, ks


@dataclass
class Singularity:
    """Singularity measures at N configurations (arrays of shape (N,)).

    Attributes:
        det_J: det J (mixed units; ±inf where J_c is singular).
        det_J_c, det_K: determinants of the serial and parallel parts (unscaled).
        sigma_min_serial, cond_serial: smallest singular value and condition number of the
            scaled J_c (dimensionless).
        sigma_min_parallel, cond_parallel: the same for the legs' positional Jacobian
            ∂l/∂O3 (dimensionless; see :func:`scaled`).
        sigma_min: the smaller of the two; ``singular`` where it is below the tolerance.
        kind: "serial", "parallel", "serial+parallel" or "" per configuration.
        length_scale: L [m].
        sigma_min_J, cond_J: of the whole J made dimensionless, diag(1, 1, 1, L, L, L) J
            diag(1, 1, 1, 1/L, 1/L, 1/L) (NaN and inf where J_c is singular).
    """

    det_J: np.ndarray
    det_J_c: np.ndarray
    det_K: np.ndarray
    sigma_min_serial: np.ndarray
    cond_serial: np.ndarray
    sigma_min_parallel: np.ndarray
    cond_parallel: np.ndarray
    sigma_min: np.ndarray
    singular: np.ndarray
    kind: np.ndarray
    length_scale: float
    sigma_min_J: np.ndarray
    cond_J: np.ndarray

    def near(self, threshold: float) -> dict:
        """How near one configuration is to each singularity, against ``threshold``.

        The scaled σ_min of the serial and parallel parts and whether each is below it (the
        workspace's test, :attr:`pmwm_pin.task.Task.sigma_threshold`).
        """
        serial, parallel = float(self.sigma_min_serial), float(self.sigma_min_parallel)
        return {"threshold": threshold, "sigma_min_serial": serial,
                "sigma_min_parallel": parallel, "serial": bool(serial < threshold),
                "parallel": bool(parallel < threshold)}


def singularity(g: Geometry, joints: np.ndarray, *, length: float | None = None,
                tol: float = SINGULAR_TOL) -> Singularity:
    """Singularity measures of closed configurations ``joints`` (N, 24) (see module doc)."""
    length = characteristic_length(g, length)
    m = paper_matrices(g, joints)
    jcs, ks = scaled(m.J_c, m.K, length, joints)
    sv_s = np.linalg.svd(jcs, compute_uv=False)
    sv_p = np.linalg.svd(ks, compute_uv=False)
    det_jc, det_k = np.linalg.det(m.J_c), np.linalg.det(m.K)
    with np.errstate(all="ignore"):
        det_j = np.where(det_jc == 0, np.copysign(np.inf, det_k), det_k / det_jc)
        cond_s = sv_s[:, 0] / sv_s[:, -1]
        cond_p = sv_p[:, 0] / sv_p[:, -1]
    ser, par = sv_s[:, -1] < tol, sv_p[:, -1] < tol
    kind = np.array(["", "serial", "parallel", "serial+parallel"])[ser + 2 * par]
    smin = np.minimum(sv_s[:, -1], sv_p[:, -1])
    j, serial = paper_jacobian(g, joints, length=length, tol=tol)
    d = np.array([1.0] * 3 + [length] * 3)
    js = np.where(serial[:, None, None], 0.0, j) * d[None, :, None] / d[None, None, :]
    sv_j = np.linalg.svd(js, compute_uv=False)
    with np.errstate(all="ignore"):
        smin_j = np.where(serial, np.nan, sv_j[:, -1])
        cond_j = np.where(serial, np.inf, sv_j[:, 0] / sv_j[:, -1])
    return Singularity(det_j, det_jc, det_k, sv_s[:, -1], cond_s, sv_p[:, -1], cond_p, smin,
                       ser | par, kind, length, smin_j, cond_j)


# ---------------------------------------------------------------------------- on a model
def jacobian_at(model, q: np.ndarray, *, method: str = "paper") -> np.ndarray:
    """The 6×6 Jacobian J with ȧ = J ξ at one closed configuration ``q`` of ``model``.

    ξ = [v; ω] of the TCP in base axes (LOCAL_WORLD_ALIGNED). ``method``: ``"paper"``
    (motor vectors, J = A B J_c⁻¹) or ``"pinocchio"`` (constraint Jacobian null space and
    the tool frame Jacobian).

    Raises:
        SingularConfiguration: J is unbounded (serial singularity, e.g. wrist_pitch = 0)
            or undefined (parallel singularity).
    """
    q = model.check_q(q)
    joints = model.closed_joints(q)
    if method == "paper":
        j, serial = paper_jacobian(model.geometry, joints)
        if serial[0]:
            raise SingularConfiguration(float(singularity(model.geometry, joints)
                                              .sigma_min_serial[0]), "serial")
        return j[0]
    if method == "pinocchio":
        return pinocchio_jacobian(model.model, model.data, model.closures, q, model.actuated_v,
                                  model.passive_v, model.model.getFrameId("tool"),
                                  characteristic_length(model.geometry, None))
    raise InvalidInput("method", f"{method!r} is not 'paper' or 'pinocchio'")


def singularity_at(model, q: np.ndarray) -> Singularity:
    """Singularity measures at ``q`` of ``model`` ((24,): scalar fields; (N, 24): arrays)."""
    res = singularity(model.geometry, model.closed_joints(q))
    if np.ndim(q) == 1:
        for name, value in vars(res).items():
            if isinstance(value, np.ndarray):
                setattr(res, name, value[0].item())
    return res
