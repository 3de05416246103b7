"""Statics of the PMWM: eq. (12) [F; N] = Jᵀ τ, and the wrench the central axis carries.

Conventions: the wrench ``w = [F; N]`` is what the tool applies to the work, at O6 in base
axes {0} (N, N·m). ``τ`` holds the three leg forces (N, positive when the actuator pushes,
i.e. extends) and the three wrist torques (N·m). No gravity or inertia here (see the dynamics).

Three routes, each checkable against the others:

- eq. (12) through the paper's matrices: with ``J = K̂ J_c⁻¹`` (``K̂ = blockdiag(K, I3)``),
  ``τ = J⁻ᵀ w = K̂⁻ᵀ J_cᵀ w``. This needs only K invertible, so the efforts are defined at the
  wrist (serial) singularity; the inverse map ``w = Jᵀ τ`` needs J_c invertible.
- equilibrium of the platform and wrist (:func:`central_axis_wrench`): each S-P-U leg is a
  two-force member (force τ_i along its axis u_i at P_i); the U-P central axis applies a
  wrench with no component along its three joint motions; the work pushes back with -w.
- Pinocchio: the full tree with its loop-closure forces at rest, without gravity
  (:meth:`pmwm_pin.Robot.equilibrium`, i.e. :func:`pmwm_pin.analysis.dynamics.inverse_dynamics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmwm_pin.exceptions import SingularConfiguration
from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.jacobian import SINGULAR_TOL, characteristic_length, paper_matrices, scaled
from pmwm_pin.model.screws import Chains, sigma_min_3x3
from pmwm_pin.validation import finite_result, real_array


def _as_batch(wrench: np.ndarray, n: int, name: str) -> np.ndarray:
    """A wrench (6,) or (n, 6) as (n, 6), validated (real, finite)."""
    w = real_array(name, wrench, (6,) if np.ndim(wrench) == 1 else (n, 6))
    return np.broadcast_to(w, (n, 6))


def effort_matrix(g: Geometry, joints: np.ndarray, *, length: float | None = None,
                  tol: float = SINGULAR_TOL, chains: Chains | None = None) -> np.ndarray:
    """E (N, 6, 6) with τ = E w, eq. (12): ``[K⁻ᵀ (J_cᵀ)_{1:3}; (J_cᵀ)_{4:6}]``.

    ``chains``: the configurations' :func:`jacobian.chains`, when known.

    Raises:
        SingularConfiguration: K is singular (parallel singularity) at some configuration:
            the legs cannot balance every wrench there.
    """
    m = paper_matrices(g, joints, chains)
    _require_regular(scaled(m.J_c, m.K, characteristic_length(g, length), joints)[1],
                     "parallel", tol)
    jt = np.swapaxes(m.J_c, -1, -2)  # J_cᵀ: tool wrench -> generalized forces on θ1 … θ6
    legs = np.linalg.solve(np.swapaxes(m.K, -1, -2), jt[:, :3])
    return np.concatenate([legs, jt[:, 3:]], axis=1)


def efforts(g: Geometry, joints: np.ndarray, wrench: np.ndarray, *,
            length: float | None = None, tol: float = SINGULAR_TOL) -> np.ndarray:
    """Actuator efforts τ (N, 6) for tool wrenches ``wrench`` ((6,) or (N, 6)), eq. (12).

    Raises:
        SingularConfiguration: K is singular (parallel singularity) at some configuration:
            the legs cannot balance every wrench there.
    """
    e = effort_matrix(g, joints, length=length, tol=tol)
    return np.einsum("nij,nj->ni", e, _as_batch(wrench, len(e), "wrench"))


def tool_wrench(g: Geometry, joints: np.ndarray, tau: np.ndarray, *,
                length: float | None = None, tol: float = SINGULAR_TOL) -> np.ndarray:
    """The tool wrench w = Jᵀ τ (N, 6) that efforts ``tau`` ((6,) or (N, 6)) balance.

    Raises:
        SingularConfiguration: J_c is singular (serial singularity): there the wrench
            balanced by given efforts is not unique.
    """
    m = paper_matrices(g, joints)
    t = _as_batch(tau, len(m.K), "efforts")
    _require_regular(scaled(m.J_c, m.K, characteristic_length(g, length), joints)[0],
                     "serial", tol)
    gen = np.concatenate([np.einsum("nji,nj->ni", m.K, t[:, :3]), t[:, 3:]], axis=1)  # K̂ᵀ τ
    return np.linalg.solve(np.swapaxes(m.J_c, -1, -2), gen[..., None])[..., 0]


def _require_regular(matrices: np.ndarray, kind: str, tol: float) -> None:
    """Raise :class:`SingularConfiguration` for the first scaled matrix with σ_min < ``tol``.

    σ_min of 3×3 matrices in closed form (:func:`~pmwm_pin.model.jacobian.sigma_min_3x3`), of
    others by SVD.
    """
    if matrices.shape[1:] == (3, 3):
        smin = sigma_min_3x3([matrices[:, i, j] for i in range(3) for j in range(3)])
    else:
        smin = np.linalg.svd(matrices, compute_uv=False)[:, -1]
    bad = ~(smin >= tol)
    if bad.any():
        raise SingularConfiguration(float(smin[int(np.argmax(bad))]), kind)


@dataclass
class CentralAxisWrench:
    """The wrench the central axis (tube) applies to the platform, from its equilibrium.

    All arrays have a leading axis N. ``force`` and ``moment`` are at O3 in platform axes {3}
    (N, N·m); the axial force ``force[:, 2]`` is zero (the slide is passive).

    Attributes:
        force: (N, 3) force on the platform in {3}: shear (x3, y3) and axial (z3, zero).
        moment: (N, 3) moment about O3 in {3}: bending (x3, y3) and torsion (z3).
        leg_forces: (N, 3) leg forces (N, positive pushing) from the same equilibrium.
        coordinates: (N, 3) the wrench's coordinates (α, β, μ): ``[α x3 + β y3; μ n]`` at O0
            (N, N, N·m), n = e_x × y3.
        shear, bending, torsion: (N,) |force_xy|, |moment_xy| at O3, and moment_z [N, N·m].
    """

    force: np.ndarray
    moment: np.ndarray
    leg_forces: np.ndarray
    coordinates: np.ndarray

    @property
    def shear(self) -> np.ndarray:
        """Magnitude of the shear force [N]."""
        return np.hypot(self.force[:, 0], self.force[:, 1])

    @property
    def bending(self) -> np.ndarray:
        """Magnitude of the bending moment at O3 [N·m] (zero at O0, where the U joint is)."""
        return np.hypot(self.moment[:, 0], self.moment[:, 1])

    @property
    def torsion(self) -> np.ndarray:
        """Torsion about the central axis [N·m]."""
        return self.moment[:, 2]


def central_axis_matrix(g: Geometry, joints: np.ndarray, *,
                        chains: Chains | None = None) -> np.ndarray:
    """X (N, 6, 6): (τ_1, τ_2, τ_3, α, β, μ) = X w, the equilibrium of :func:`central_axis_wrench`.

    Unknowns: the leg forces τ_i and the central-axis wrench ``[α x3 + β y3; μ n]`` at O0,
    ``n = e_x × y3``: no force along z3 (passive slide) and no moment about the U-joint axes
    e_x and y3 (passive universal joint). Six equations: the wrenches on the platform sum to
    zero, the work pushing on the tool with -w. ``chains``: the configurations'
    :func:`jacobian.chains`, when known.
    """
    from pmwm_pin.model.screws import chains as chains_of

    return _central_axis(chains_of(g, joints) if chains is None else chains)


def _central_axis(c) -> np.ndarray:
    """:func:`central_axis_matrix` from the chains ``c`` of :func:`jacobian.chains`."""
    n = len(c.o3)
    x3, y3 = c.r03[:, :, 0], c.r03[:, :, 1]
    nvec = np.cross(np.broadcast_to([1.0, 0.0, 0.0], (n, 3)), y3)
    m = np.zeros((n, 6, 6))
    for i in range(3):
        m[:, :3, i] = c.leg_dirs[:, i]
        m[:, 3:, i] = np.cross(c.platform_points[:, i], c.leg_dirs[:, i])
    m[:, :3, 3], m[:, :3, 4], m[:, 3:, 5] = x3, y3, nvec
    shift = np.zeros((n, 6, 6))  # the tool wrench at O6 moved to O0: [f; m + o6 × f]
    shift[:, :3, :3] = shift[:, 3:, 3:] = np.eye(3)
    shift[:, 3:, :3] = np.cross(c.o6[:, :, None], np.eye(3)[None], axis=1)
    return np.linalg.solve(m, shift)


def central_axis_wrench(g: Geometry, joints: np.ndarray, wrench: np.ndarray) -> CentralAxisWrench:
    """Equilibrium of the platform and wrist under the tool wrench (:func:`central_axis_matrix`)."""
    from pmwm_pin.model.screws import chains

    c = chains(g, joints)
    w = _as_batch(wrench, len(c.o3), "wrench")
    x = np.einsum("nij,nj->ni", _central_axis(c), w)
    x3, y3 = c.r03[:, :, 0], c.r03[:, :, 1]
    nvec = np.cross(np.broadcast_to([1.0, 0.0, 0.0], (len(w), 3)), y3)
    f0 = x[:, 3:4] * x3 + x[:, 4:5] * y3
    m0 = x[:, 5:6] * nvec
    m3 = m0 - np.cross(c.o3, f0)
    to3 = np.swapaxes(c.r03, -1, -2)
    return CentralAxisWrench(np.einsum("nij,nj->ni", to3, f0), np.einsum("nij,nj->ni", to3, m3),
                             x[:, :3], x[:, 3:])


# ---------------------------------------------------------------------------- on a model
def actuator_efforts_at(model, q: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Efforts τ (leg forces N, wrist torques N·m) balancing the tool wrench at ``q``, eq. (12).

    ``wrench`` = [F; N] the tool applies to the work, at O6 in base axes. With ``q`` of
    shape (N, 24) the result is (N, 6) (``wrench`` (6,) or (N, 6)).

    Raises:
        SingularConfiguration: at a parallel singularity.
        NonFiniteResult: the efforts overflow.
    """
    tau = finite_result("actuator efforts", efforts(model.geometry, model.closed_joints(q),
                                                    wrench))
    return tau[0] if np.ndim(q) == 1 else tau


def tool_wrench_at(model, q: np.ndarray, efforts_: np.ndarray) -> np.ndarray:
    """The tool wrench [F; N] = Jᵀ τ (at O6, base axes) balanced by the efforts at ``q``.

    Raises:
        SingularConfiguration: at a serial singularity (the wrench is not unique).
    """
    w = finite_result("tool wrench", tool_wrench(model.geometry, model.closed_joints(q),
                                                 efforts_))
    return w[0] if np.ndim(q) == 1 else w


def central_axis_wrench_at(model, q: np.ndarray, wrench: np.ndarray) -> CentralAxisWrench:
    """The wrench the central axis applies to the platform under a tool wrench, at ``q``.

    At O3 in axes {3}: shear, bending and torsion, to size the central axis.
    """
    return central_axis_wrench(model.geometry, model.closed_joints(q), wrench)
