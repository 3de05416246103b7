"""Dynamic identification from logged positions and efforts (SI units).

The data: samples at a constant rate of the actuated positions a (m, rad) and the efforts at
the six actuated joints (N, N·m). :func:`prepare` low-passes the positions (zero phase:
4th-order Butterworth forward and backward, cutoff :data:`CUTOFF`), differentiates them,
computes the regressor at every sample and filters its columns like the efforts (parallel
filtering), then drops the ends and thins the samples to twice the cutoff.

:func:`identify` then fits the parameters of :mod:`pmwm_pin.analysis.regressor`:

1. weighted least squares of the base parameters (each actuator's rows divided by the
   standard deviation of its residual in an ordinary fit), with their standard deviations
   from the covariance ``s² (W_Bᵀ W_B)⁻¹``;
2. a physically consistent estimate of every parameter: each body's ten parameters through
   the log-Cholesky factor of its pseudo-inertia (Rucker and Wensing 2022: any value gives
   a positive mass and an inertia that a body can have), the payload likewise, friction and
   rotors through their logarithms (positive), by scipy's ``least_squares``
   (Levenberg-Marquardt) from the drawing's values, with a small pull toward the drawing
   for what the data cannot see. The tool's own body is held
   at the drawing: whatever the data says the tool carries beyond it is the payload.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis import regressor as reg
from pmwm_pin.exceptions import InvalidInput

CUTOFF = 20.0  #: the low-pass cutoff [Hz]
MIN_RATE_RATIO = 10.0  #: the sample rate must be this many times the cutoff
REGULARISATION = 1e-6  #: the pull toward the drawing, relative to the data's weight
#: the weight of the drawing's log-Cholesky coordinates in the physical fit: a factor e on a
#: body's mass or inertia costs what one sample one standard deviation off does, so a body
#: the data barely sees keeps the drawing's shape instead of wandering off
PRIOR = 1.0


@dataclass
class Data:
    """Logged samples made ready for a fit.

    ``w`` (6 M, P) the regressor and ``y`` (6 M,) the efforts, both filtered alike and kept
    at twice the cutoff; ``t`` (M,) their times [s].
    """

    t: np.ndarray
    w: np.ndarray
    y: np.ndarray

    @property
    def efforts(self) -> np.ndarray:
        """(M, 6) the filtered efforts [N, N·m]."""
        return self.y.reshape(-1, 6)


def prepare(robot, t: np.ndarray, a: np.ndarray, efforts: np.ndarray, *,
            cutoff: float = CUTOFF, source: str = "data") -> Data:
    """The regressor and efforts of logged samples, filtered in parallel.

    The positions are low-passed (zero phase) and differentiated twice (central
    differences); the regressor is computed at each sample from them, and then each of its
    columns is low-passed like the efforts (parallel filtering: a Coulomb term's jump is
    smeared in both alike). The ends (a fifth of a second, or a tenth of the samples) are
    dropped and one sample in rate / (2 cutoff) is kept: the filtered noise is correlated
    over about that time, and the least squares' standard deviations take the samples as
    independent.

    Raises:
        InvalidInput: times not evenly spaced, a sample rate below :data:`MIN_RATE_RATIO`
            times the cutoff, too few samples, positions that do not assemble (naming them).
    """
    from scipy.signal import butter, sosfiltfilt

    from pmwm_pin.analysis.excitation import motions_from

    rate = _rate(t, source)
    if rate < MIN_RATE_RATIO * cutoff:
        raise InvalidInput(source, f"a sample rate of {rate:.6g} Hz is too low for the "
                           f"{cutoff:g} Hz filter (at least {MIN_RATE_RATIO * cutoff:g} Hz)")
    trim = min(int(round(0.2 * rate)), len(t) // 10)
    if len(t) - 2 * trim < 50:
        raise InvalidInput(source, f"{len(t)} samples; at least {50 + 2 * trim} are needed")
    sos = butter(4, cutoff, fs=rate, output="sos")
    smooth = sosfiltfilt(sos, a, axis=0)
    v = np.gradient(smooth, 1.0 / rate, axis=0)
    acc = np.gradient(v, 1.0 / rate, axis=0)
    w = reg.stacked(robot, motions_from(robot, smooth, v, acc)).reshape(len(t), 6, -1)
    w = sosfiltfilt(sos, w, axis=0)
    y = sosfiltfilt(sos, efforts, axis=0)
    keep = slice(trim, len(t) - trim, max(1, int(rate / (2 * cutoff))))
    return Data(t[keep], w[keep].reshape(-1, w.shape[2]), y[keep].reshape(-1))


def _rate(t: np.ndarray, source: str) -> float:
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0 or not (np.abs(steps - dt) <= 1e-6 * dt).all():
        k = int(np.argmax(~(np.abs(steps - dt) <= 1e-6 * dt))) if dt > 0 else 0
        raise InvalidInput(source, f"line {k + 3}: the samples are not evenly spaced in time "
                           f"({steps[k]:.6g} s after steps of {dt:.6g} s)")
    return 1.0 / dt


# ---------------------------------------------------------------------------- log-Cholesky
def pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """The 4×4 pseudo-inertia [[Σ, h], [hᵀ, m]] of ten parameters (Σ = ½ tr(I) 1 - I)."""
    m, h, inertia = pi[0], pi[1:4], reg.inertia_matrix(pi[4:])
    out = np.empty((4, 4))
    out[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    out[:3, 3] = out[3, :3] = h
    out[3, 3] = m
    return out


def from_log_cholesky(theta: np.ndarray) -> np.ndarray:
    """Ten parameters of a body from its log-Cholesky coordinates.

    θ = (α, d1-3, s12, s23, s13, t1-3): J = U Uᵀ with U = e^α [[e^d1, s12, s13, t1],
    [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]].
    """
    al, d1, d2, d3, s12, s23, s13, t1, t2, t3 = np.clip(theta, -300.0, 300.0)
    u = np.exp(al) * np.array([[np.exp(d1), s12, s13, t1], [0.0, np.exp(d2), s23, t2],
                               [0.0, 0.0, np.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
    j = u @ u.T
    sigma = j[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.r_[j[3, 3], j[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1],
                 inertia[0, 2], inertia[1, 2], inertia[2, 2]]


def to_log_cholesky(pi: np.ndarray) -> np.ndarray:
    """The log-Cholesky coordinates of a physical body's ten parameters.

    The inverse of :func:`from_log_cholesky`.
    """
    flip = np.eye(4)[::-1]
    lower = np.linalg.cholesky(flip @ pseudo_inertia(pi) @ flip)
    u = flip @ lower @ flip  # upper triangular, J = U Uᵀ
    scale = u[3, 3]
    v = u / scale
    return np.r_[math.log(scale), math.log(v[0, 0]), math.log(v[1, 1]), math.log(v[2, 2]),
                 v[0, 1], v[1, 2], v[0, 2], v[0, 3], v[1, 3], v[2, 3]]


@dataclass
class Identified:
    """An identification's result.

    Attributes:
        base: the base parameters (:class:`pmwm_pin.analysis.regressor.BaseParameters`).
        base_values, base_std: their weighted least-squares values and standard deviations.
        parameters: every parameter, physically consistent (:func:`regressor.parameter_names`).
        nominal: the drawing's parameters.
        sigma: (6,) each actuator's residual standard deviation [N, N·m].
        condition_number: of the weighted base regressor, columns scaled.
    """

    base: reg.BaseParameters
    base_values: np.ndarray
    base_std: np.ndarray
    parameters: np.ndarray
    nominal: np.ndarray
    sigma: np.ndarray
    condition_number: float

    def predict(self, data: Data, *, nominal: bool = False) -> np.ndarray:
        """(M, 6) the efforts of ``data`` by the identified (or the drawing's) model."""
        return (data.w @ (self.nominal if nominal else self.parameters)).reshape(-1, 6)

    def relative_rms(self, data: Data, *, nominal: bool = False) -> float:
        """The relative RMS of the effort error.

        Over the samples and the six actuators, each error divided by that actuator's
        standard deviation of the measured effort.
        """
        spread = np.maximum(data.efforts.std(axis=0), 1e-12)  # a drive held still: none
        error = (self.predict(data, nominal=nominal) - data.efforts) / spread
        return float(np.sqrt((error ** 2).mean()))


def identify(robot, data: Data) -> Identified:
    """Identify the parameters from prepared ``data`` (:func:`prepare`).

    Raises:
        InvalidInput: fewer samples than twice the base parameters need (saying how many);
            data that leave some of the mechanism's base parameters unexcited (naming some).
    """
    from pmwm_pin.analysis.excitation import condition_number

    w, y = data.w, data.y
    base = reg.base_parameters(robot, w)
    samples = len(y) // 6
    if samples * 6 < 2 * base.count:
        raise InvalidInput("data", f"{samples} samples (after filtering) for {base.count} base "
                           f"parameters: at least {math.ceil(2 * base.count / 6)} are needed")
    _check_excited(robot, w, base)
    wb = base.reduce(w)
    beta = np.linalg.lstsq(wb, y, rcond=None)[0]
    sigma = np.maximum((y - wb @ beta).reshape(-1, 6).std(axis=0), 1e-12)
    weight = np.tile(1.0 / sigma, samples)
    beta, std = _weighted(wb * weight[:, None], y * weight)
    nominal = reg.nominal_parameters(robot)
    pi = _consistent(robot, w * weight[:, None], y * weight, nominal)
    return Identified(base, beta, std, pi, nominal, sigma,
                      condition_number(wb * weight[:, None]))


def _check_excited(robot, w: np.ndarray, base: reg.BaseParameters) -> None:
    """Refuse data that leave some of the mechanism's base parameters unexcited, naming them."""
    import scipy.linalg

    full = reg.mechanism_base(robot)
    if base.count >= full.count:
        return
    cols = w[:, full.independent]
    _, r, piv = scipy.linalg.qr(cols, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int((diag > 1e-8 * max(diag[0], 1e-300)).sum())
    missing = [full.names[k] for k in piv[rank:]]
    raise InvalidInput("data", f"the log leaves {len(missing)} of the {full.count} base "
                       f"parameters unexcited (for instance {'; '.join(missing[:3])}): log "
                       "an excitation trajectory (pmwm identify plan)")


def _weighted(wb: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    beta, *_ = np.linalg.lstsq(wb, y, rcond=None)
    dof = max(len(y) - wb.shape[1], 1)
    s2 = float(((y - wb @ beta) ** 2).sum() / dof)
    cov = s2 * np.linalg.pinv(wb.T @ wb)
    return beta, np.sqrt(np.maximum(np.diag(cov), 0.0))


def physical(pi10: np.ndarray) -> bool:
    """A body's ten parameters are a body's: its pseudo-inertia is positive definite."""
    j = pseudo_inertia(pi10)
    return bool(np.linalg.eigvalsh(j).min() > 1e-12 * max(np.abs(j).max(), 1e-300))


def _consistent(robot, w: np.ndarray, y: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """Every parameter, fitted with the pull toward the drawing (see the module doc).

    The data are compressed first (``W = Q R``: ``|W π - y|² = |R π - Qᵀ y|²`` plus a
    constant), the pull is a ridge of :data:`REGULARISATION` on each column's own scale
    (``√λ |w_j| (π_j - π_nom,j)``). A bounded linear least squares (friction and rotors
    non-negative) first; where a body or the payload comes out unphysical, the fit in
    log-Cholesky coordinates from the drawing (:func:`_log_cholesky_fit`) instead.
    """
    from scipy.optimize import lsq_linear

    bodies = len(reg.body_names(robot.model))
    tool = robot.model.frames[robot.model.getFrameId("tool")].parentJoint - 1
    held = np.zeros(len(nominal), bool)
    held[10 * tool:10 * tool + 10] = True
    q, r = np.linalg.qr(w[:, ~held])
    z = q.T @ (y - w[:, held] @ nominal[held])
    pull = math.sqrt(REGULARISATION) * np.maximum(np.linalg.norm(w, axis=0)[~held], 1e-300)
    lower = np.full(len(nominal), -np.inf)
    lower[10 * (bodies + 1):] = 0.0  # friction and rotors
    sol = lsq_linear(np.vstack([r, np.diag(pull)]), np.r_[z, pull * nominal[~held]],
                     bounds=(lower[~held], np.inf))
    pi = nominal.copy()
    pi[~held] = sol.x
    if all(physical(pi[10 * k:10 * k + 10]) for k in range(bodies + 1)):
        return pi
    return _log_cholesky_fit(nominal, held, r, z, pull, bodies, tool)


def _log_cholesky_fit(nominal, held, r, z, pull, bodies, tool) -> np.ndarray:
    """The compressed fit in log-Cholesky coordinates: physical by construction."""
    from scipy.optimize import least_squares

    free = [b for b in range(bodies) if b != tool] + [bodies]  # + the payload
    start = nominal.copy()
    start[10 * bodies:10 * bodies + 10] = [1e-3, 0, 0, 0, 1e-7, 0, 1e-7, 0, 0, 1e-7]
    tail = 10 * (bodies + 1)
    floor = 1e-6 * max(float(np.abs(nominal[tail:]).max()), 1.0)  # friction of a drawing: 0
    x0 = np.r_[np.concatenate([to_log_cholesky(start[10 * b:10 * b + 10]) for b in free]),
               np.log(np.maximum(nominal[tail:], floor))]

    def parameters(x):
        pi = start.copy()
        for k, b in enumerate(free):
            pi[10 * b:10 * b + 10] = from_log_cholesky(x[10 * k:10 * k + 10])
        pi[tail:] = np.exp(np.clip(x[10 * len(free):], -700.0, 700.0))
        return pi[~held]

    def derivative(x):  # dπ/dx: a 10×10 block a body (central differences), identity after
        d = np.zeros((len(nominal), len(x)))
        for k, b in enumerate(free):
            theta = x[10 * k:10 * k + 10]
            for c in range(10):
                e = np.zeros(10)
                e[c] = 1e-6
                d[10 * b:10 * b + 10, 10 * k + c] = (from_log_cholesky(theta + e)
                                                     - from_log_cholesky(theta - e)) / 2e-6
        d[tail:, 10 * len(free):] = np.diag(np.exp(np.clip(x[10 * len(free):], -700.0, 700.0)))
        return d[~held]

    shape = 10 * len(free)  # the prior is on the bodies' coordinates, not on friction's

    def residual(x):  # the data, the pull, and a prior in the log-Cholesky coordinates
        pi = parameters(x)
        return np.r_[r @ pi - z, pull * (pi - nominal[~held]), PRIOR * (x[:shape] - x0[:shape])]

    def jacobian(x):
        d = derivative(x)
        return np.vstack([r @ d, pull[:, None] * d, PRIOR * np.eye(len(x))[:shape]])

    fit = least_squares(residual, x0, jac=jacobian, method="lm", x_scale="jac", max_nfev=400)
    out = nominal.copy()
    out[~held] = parameters(fit.x)
    return out


# ---------------------------------------------------------------------------- the model used
def read_identified(robot, path) -> np.ndarray:
    """The parameters (:func:`regressor.parameter_names` order) of an ``identified.json``.

    Raises:
        InvalidInput: naming the file: not a table of every parameter as a finite number, a
            design other than ``robot``'s, a body that is not physical.
    """
    import json

    from pmwm_pin.support.tables import read_text

    source = str(path)
    try:
        table = json.loads(read_text(path, "identified parameters"))
        values = table["parameters"]
        names = reg.parameter_names(robot)
        pi = np.array([float(values[n]) for n in names])
    except (ValueError, KeyError, TypeError) as exc:
        raise InvalidInput(source, f"is not an identified.json of pmwm identify fit "
                           f"({type(exc).__name__}: {exc})") from None
    if table.get("design") != robot.design.name or not np.isfinite(pi).all():
        raise InvalidInput(source, f"holds design {table.get('design')!r}, not "
                           f"{robot.design.name!r}, or numbers that are not finite")
    bodies = len(reg.body_names(robot.model))
    for k, name in enumerate([*reg.body_names(robot.model), "payload"]):
        block = pi[10 * k:10 * k + 10]
        if (k < bodies or block.any()) and not physical(block):
            raise InvalidInput(source, f"body {name} is not physical (its pseudo-inertia is "
                               "not positive definite)")
    if (pi[10 * (bodies + 1):] < 0).any():
        raise InvalidInput(source, "a friction or rotor value is negative")
    return pi


def apply_identified(model, pi: np.ndarray) -> None:
    """Give the Pinocchio ``model`` the identified bodies, the payload on the tool's body."""
    import pinocchio as pin

    bodies = len(reg.body_names(model))
    for j in range(1, model.njoints):
        model.inertias[j] = pin.Inertia.FromDynamicParameters(pi[10 * (j - 1):10 * j])
    payload = pi[10 * bodies:10 * bodies + 10]
    if payload.any():
        tool = model.frames[model.getFrameId("tool")]
        model.inertias[tool.parentJoint] = model.inertias[tool.parentJoint] + \
            tool.placement.act(pin.Inertia.FromDynamicParameters(payload))


def identified_efforts(robot, a: np.ndarray, v: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """(N, 6) the identified model's efforts [N, N·m].

    At actuated positions, rates and accelerations (each (N, 6)), by the identified
    parameters: bodies, payload, friction and rotors.
    """
    from pmwm_pin.analysis.excitation import motions_from

    pi = getattr(robot, "identified", None)
    if pi is None:
        raise InvalidInput("identified", "this robot was loaded without identified "
                           "parameters (load(..., identified=FILE))")
    motions = motions_from(robot, *(np.atleast_2d(np.asarray(x, float)) for x in (a, v, acc)))
    return (reg.stacked(robot, motions) @ pi).reshape(-1, 6)
