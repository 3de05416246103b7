"""Geometric calibration of the closed chain: the TCP, its Jacobian, identifiability, the fit.

The parameters are the 27 deviations of :mod:`pmwm_pin.design.calibration` (zero: the
drawing). The measurements are TCP positions in {0} [m] at encoder readings
a = (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).

**Identification Jacobian** (closed form, through the loops). With s = (θ1, θ2, θ3) the
central axis, the TCP is ``p = (θ3 + d4 + d5) z3 + d6 z6`` and each leg closes
``h_i = |O3 + R03 p_i - b_i| - (a_i + o_i) = 0``. Then

    dp/dπ = ∂p/∂π + ∂p/∂s · ds/dπ,    ds/dπ = -K⁻¹ ∂h/∂π,

with K = ∂h/∂s (rows u_i · ∂P_i/∂θ_j: ``e_x × P_i``, ``(Rx(θ1) e_y) × P_i``, ``z3``),
∂h_i/∂b_i = -u_i, ∂h_i/∂p_i = u_iᵀ R03, ∂h_i/∂o_i = -1 (u_i the unit leg vector);
∂p/∂θ1 = e_x × p, ∂p/∂θ2 = (Rx(θ1) e_y) × p, ∂p/∂θ3 = ∂p/∂d4 = ∂p/∂d5 = z3,
∂p/∂d6 = z6, and the wrist zeros turn the tool about their axes: z3 × d6 z6, y4 × d6 z6, 0.

**Identifiability**: the Jacobian's columns are scaled by their RMS over the poses (metres
and radians compare); a parameter is identified when its column raises the rank of those kept
before it, taken in :data:`PREFERENCE` order; the others are held at the drawing and named,
each with what it does instead (its column as a combination of the identified ones).

**Observability index**: O1 of Borm and Menq, (σ1 ⋯ σr)^(1/r) / √n over the r identifiable
scaled columns and n poses: the geometric mean of the singular values, so that maximising it
at a fixed count is D-optimal design.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.calibration import MAX_ANGLE, MAX_LENGTH, NAMES, UNITS, Calibration
from pmwm_pin.design.parameters import Design
from pmwm_pin.exceptions import InvalidInput, NoConvergence
from pmwm_pin.model import kinematics as kin
from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.joints import ACTUATED_NAMES
from pmwm_pin.model.screws import chains
from pmwm_pin.model.template import joint_ranges

#: The order parameters are taken in when some cannot be told apart: the wrist lengths and
#: zeros first, then the offsets, the base and the platform centres; d5 last (only d4 + d5
#: acts on the TCP, so d4 carries the sum)
PREFERENCE: tuple[str, ...] = (("d4", "d6", "wrist_roll_zero", "wrist_pitch_zero",
                                "tool_roll_zero")
                               + tuple(n for n in NAMES if n.endswith("length_offset"))
                               + tuple(n for n in NAMES if "_base_" in n)
                               + tuple(n for n in NAMES if "_platform_" in n)
                               + ("d5",))
#: singular values of the scaled Jacobian below this times the largest count as zero
RANK_TOL = 1e-9
#: directions of the identified parameters whose singular value is below the largest over
#: this are reported as weak: their effect on the TCP is all but another combination's (a
#: platform centre along z3 and the leg's length offset differ by the cosine of the leg's
#: tilt alone); the prior (:data:`PRIOR`) decides them where the measurements do not
CONDITION_LIMIT = 1e3
#: the prior on the deviations, a build error's size [m, rad], and the measuring accuracy it
#: is weighed against [m]: the fit is the maximum a posteriori estimate
PRIOR, PRIOR_ANGLE, PRIOR_NOISE = 1e-3, 1e-2, 1e-5


@functools.lru_cache(maxsize=16)
def structural(design: Design) -> int:
    """How many parameters TCP positions identify on ``design`` at varied poses.

    The rank (in :func:`identifiability`'s sense) at 200 encoder readings drawn over the
    actuated ranges that assemble: what the geometry allows, whatever the poses measured.
    """
    ranges = joint_ranges(design)
    lo, hi = np.array([ranges[n] for n in ACTUATED_NAMES]).T
    a = np.random.default_rng(0).uniform(lo, hi, (400, 6))
    a = a[tcp(design, np.zeros(len(NAMES)), a).converged][:200]
    return len(identifiability(jacobian(design, np.zeros(len(NAMES)), a)).identified)


def check_pose_count(design: Design, count: int) -> None:
    """Refuse fewer poses than the :func:`structural` parameters need (saying how many).

    Three coordinates a pose, and a residual left: ⌈(r + 1) / 3⌉.
    """
    identifiable = structural(design)
    needed = -(-(identifiable + 1) // 3)
    if count < needed:
        raise InvalidInput("poses", f"{count} poses cannot identify the {identifiable} "
                                    f"parameters TCP positions can: at least {needed} needed "
                                    "(3 coordinates each, and a residual left)")


def geometry(design: Design, deviations) -> Geometry:
    """The closed form's geometry of ``design`` built with ``deviations`` (27)."""
    return Geometry.from_design(design, Calibration.from_vector(deviations))


def tcp(design: Design, deviations, a: np.ndarray) -> kin.ClosedFormForward:
    """Forward kinematics of encoder readings ``a`` (N, 6) on the machine as built."""
    return kin.forward_batch(geometry(design, deviations), np.asarray(a, dtype=float))


def jacobian(design: Design, deviations, a: np.ndarray) -> np.ndarray:
    """(N, 3, 27) ∂p/∂π of the TCP position at encoder readings ``a`` (see the module doc).

    Raises:
        InvalidInput: a reading does not assemble on the machine as built (its row named).
    """
    g = geometry(design, deviations)
    fk = kin.forward_batch(g, np.asarray(a, dtype=float))
    if not fk.converged.all():
        k = int(np.argmin(fk.converged))
        raise InvalidInput("a", f"the encoder readings of pose {k + 1} do not assemble "
                                f"(the legs cannot reach one platform)")
    c = chains(g, fk.joints)
    n = len(a)
    ex, y1, z3 = c.central_axes[:, 0], c.central_axes[:, 1], c.central_axes[:, 2]
    y4, z6 = c.central_axes[:, 4], c.central_axes[:, 5]
    p = c.o6
    lever = g.d6 * z6
    # ∂p/∂s (N, 3, 3): columns e_x × p, (Rx e_y) × p, z3
    dp_ds = np.stack([np.cross(ex, p), np.cross(y1, p), z3], axis=2)
    # K (N, 3 legs, 3): u_i · ∂P_i/∂θ_j
    pts, u = c.platform_points, c.leg_dirs
    dpts = np.stack([np.cross(ex[:, None], pts), np.cross(y1[:, None], pts),
                     np.broadcast_to(z3[:, None], pts.shape)], axis=3)  # (N, leg, xyz, θ)
    k = np.einsum("nlx,nlxj->nlj", u, dpts)
    dh = np.zeros((n, 3, len(NAMES)))  # ∂h/∂π
    direct = np.zeros((n, 3, len(NAMES)))  # ∂p/∂π at fixed s
    for i in range(3):
        dh[:, i, 3 * i:3 * i + 3] = -u[:, i]
        dh[:, i, 9 + 3 * i:12 + 3 * i] = np.einsum("nx,nxj->nj", u[:, i], c.r03)
        dh[:, i, 18 + i] = -1.0
    direct[:, :, 21] = direct[:, :, 22] = z3
    direct[:, :, 23] = z6
    direct[:, :, 24] = np.cross(z3, lever)
    direct[:, :, 25] = np.cross(y4, lever)
    ds = -np.linalg.solve(k, dh)
    return direct + dp_ds @ ds


@dataclass(frozen=True)
class Identifiability:
    """What a set of poses can identify.

    Attributes:
        identified: indices (into :data:`NAMES`) of the parameters identified.
        fixed: the others, held at the drawing, by name.
        combinations: per fixed parameter, what it does in terms of the identified ones
            (the combinations the measurements cannot tell apart), by name.
        weak: the directions (scaled parameters, by name) the measurements barely see
            (:data:`CONDITION_LIMIT`): the prior decides them.
        singular_values: of the scaled Jacobian of the identified parameters.
        condition_number: their ratio, largest over smallest.
        observability: O1 (see the module doc).
    """

    identified: tuple[int, ...]
    fixed: tuple[str, ...]
    combinations: tuple[str, ...]
    weak: tuple[str, ...]
    singular_values: np.ndarray
    condition_number: float
    observability: float

    @property
    def names(self) -> tuple[str, ...]:
        """The identified parameters' names."""
        return tuple(NAMES[k] for k in self.identified)


def pose_scale(j: np.ndarray) -> np.ndarray:
    """(27,) each column's RMS over the poses of ``j`` (N, 3, 27) (1 where it is zero)."""
    norms = np.sqrt((j ** 2).sum(axis=(0, 1)) / len(j))
    return np.where(norms > 0, norms, 1.0)


def scaled(j: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """(3N, 27) the Jacobian's columns over ``scale`` (default :func:`pose_scale` of ``j``).

    Scaled so, a column's norm is about √N whatever its unit, and O1 about 1.
    """
    return j.reshape(-1, j.shape[-1]) / (pose_scale(j) if scale is None else scale)


def observability(flat: np.ndarray, poses: int) -> float:
    """O1 = (σ1 ⋯ σr)^(1/r) / √n of scaled columns ``flat`` over ``poses`` poses."""
    sv = np.linalg.svd(flat, compute_uv=False)
    return float(np.exp(np.log(sv).mean()) / np.sqrt(poses)) if sv.min() > 0 else 0.0


def identifiability(j: np.ndarray, scale: np.ndarray | None = None) -> Identifiability:
    """Which parameters the poses of Jacobian ``j`` (N, 3, 27) identify (module doc).

    ``scale``: the columns' scales (default their RMS over these poses, :func:`pose_scale`).
    """
    flat = scaled(j, scale)
    top = np.linalg.svd(flat, compute_uv=False)[0]
    kept: list[int] = []
    for name in PREFERENCE:
        k = NAMES.index(name)
        sv = np.linalg.svd(flat[:, kept + [k]], compute_uv=False)
        if len(sv) == len(kept) + 1 and sv[-1] > RANK_TOL * top:
            kept.append(k)
    kept.sort()
    used = flat[:, kept]
    _, sv_kept, vt = np.linalg.svd(used, full_matrices=False)
    fixed = [k for k in range(len(NAMES)) if k not in kept]
    weak = [direction(vt[m], kept) for m in range(len(sv_kept))
            if sv_kept[m] * CONDITION_LIMIT < sv_kept[0]]
    return Identifiability(tuple(kept), tuple(NAMES[k] for k in fixed),
                           tuple(dependency(j.reshape(-1, len(NAMES)), kept, k) for k in fixed),
                           tuple(weak), sv_kept, float(sv_kept[0] / sv_kept[-1]),
                           observability(used, len(j)))


def direction(vector: np.ndarray, kept: list[int]) -> str:
    """A direction of the scaled identified parameters, by name (terms of at least 10 %)."""
    v = vector * np.sign(vector[np.argmax(np.abs(vector))]) / np.abs(vector).max()
    return " ".join(f"{'-' if c < 0 else '+'} {abs(c):.2g}·{NAMES[kept[m]]}"
                    for m, c in enumerate(v) if abs(c) >= 0.1).lstrip("+ ")


def dependency(flat: np.ndarray, kept: list[int], k: int) -> str:
    """What a parameter the poses cannot identify does, by name.

    Its column of the unscaled Jacobian ``flat`` (3N, 27) written as a combination of the
    ``kept`` columns: changing it by one unit moves the TCP as those parameters by their
    coefficients do (physical units; terms above 1e-6).
    """
    if not np.abs(flat[:, k]).max() > 0:
        return f"{NAMES[k]}: moves no measured TCP position"
    coef = np.linalg.lstsq(flat[:, kept], flat[:, k], rcond=None)[0]
    rest = np.linalg.norm(flat[:, kept] @ coef - flat[:, k]) / np.linalg.norm(flat[:, k])
    terms = [f"{'-' if c < 0 else '+'} {abs(c):.3g}·{NAMES[kept[m]]}"
             for m, c in enumerate(coef) if abs(c) > 1e-3]
    return (f"{NAMES[k]}: acts as {' '.join(terms).lstrip('+ ')}"
            + (f" (to {rest:.1%} of its effect)" if rest > 1e-6 else ""))


@dataclass(frozen=True)
class Fit:
    """A calibration.

    Attributes:
        calibration: the identified machine (fixed parameters at the drawing).
        std: (27,) standard deviations (0 for the fixed parameters) [m, rad].
        identifiability: of the measured poses.
        residuals: (N, 3) measured minus modelled TCP after the fit [m].
        noise: the residuals' standard deviation per coordinate [m].
        iterations: the solver's function evaluations.
    """

    calibration: Calibration
    std: np.ndarray
    identifiability: Identifiability
    residuals: np.ndarray
    noise: float
    iterations: int


def errors_of(design: Design, deviations, a: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """(N, 3) measured minus modelled TCP positions [m] (NaN where a reading does not assemble)."""
    return np.asarray(measured, dtype=float) - tcp(design, deviations, a).positions


def fit(design: Design, a: np.ndarray, measured: np.ndarray) -> Fit:
    """Identify the geometry from encoder readings ``a`` (N, 6) and TCP positions (N, 3).

    The maximum a posteriori estimate of the identifiable parameters: nonlinear least squares
    (scipy's ``least_squares``, trust region within the build-error bounds of
    :mod:`pmwm_pin.design.calibration`, the analytic Jacobian) of the position errors and of
    the deviations from the drawing weighed by :data:`PRIOR_NOISE` over :data:`PRIOR` (a
    millimetre or 10 mrad counts as 10 µm of error: it decides only the weak directions).
    Standard deviations from the residuals' variance and the posterior's curvature.

    Raises:
        InvalidInput: too few poses for the identifiable parameters (how many are needed);
            a reading does not assemble.
        NoConvergence: the solver failed.
    """
    from scipy.optimize import least_squares

    a, measured = np.asarray(a, dtype=float), np.asarray(measured, dtype=float)
    ident = identifiability(jacobian(design, np.zeros(len(NAMES)), a))
    cols = list(ident.identified)
    check_pose_count(design, len(a))
    if len(cols) < structural(design):
        raise InvalidInput("poses", f"the {len(a)} poses identify {len(cols)} of the "
                                    f"{structural(design)} parameters TCP positions can: "
                                    "measure at more varied poses (pmwm calibrate plan)")
    angle = np.array([UNITS[k] == "rad" for k in cols])
    bound = np.where(angle, MAX_ANGLE, MAX_LENGTH)
    weight = PRIOR_NOISE / np.where(angle, PRIOR_ANGLE, PRIOR)

    def full(x):
        v = np.zeros(len(NAMES))
        v[cols] = x
        return v

    def residual(x):
        r = -errors_of(design, full(x), a, measured).ravel()
        # a reading that no longer assembles is far off
        return np.concatenate([np.where(np.isfinite(r), r, 1.0), weight * x])

    def jac(x):
        return np.vstack([jacobian(design, full(x), a).reshape(-1, len(NAMES))[:, cols],
                          np.diag(weight)])

    sol = least_squares(residual, np.zeros(len(cols)), jac=jac, bounds=(-bound, bound),
                        x_scale="jac", xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=100)
    res = errors_of(design, full(sol.x), a, measured)
    if sol.status <= 0 or not np.isfinite(res).all():
        raise NoConvergence(int(sol.nfev), float(np.linalg.norm(sol.fun)), "the calibration")
    sigma2 = float((res ** 2).sum() / (res.size - len(cols)))
    jk = jac(sol.x)
    std = np.zeros(len(NAMES))
    std[cols] = np.sqrt(np.diag(sigma2 * np.linalg.inv(jk.T @ jk)))
    return Fit(Calibration.from_vector(full(sol.x)), std, ident, res, float(np.sqrt(sigma2)),
               int(sol.nfev))


def rms(errors: np.ndarray) -> float:
    """RMS of the position errors' norms [m]."""
    return float(np.sqrt((np.asarray(errors) ** 2).sum(axis=1).mean()))
