"""Control of the six actuated coordinates, with the drive trains in the loop.

Units SI: positions m and rad, efforts N and N·m, gains per joint, rates Hz.

Two controllers, sampled at ``sample_rate`` with the effort held between samples (zero-order
hold), both on a = (l1, l2, l3, θ4, θ5, θ6) measured at the joints:

- ``pd``: proportional-derivative with gravity compensation at the measured configuration,
  ``τ = g_a(q) + Kp (a_d - a) + Kd (ȧ_d - ȧ)``. ``Kp = m ω²``, ``Kd = 2 ζ m ω`` per joint with
  ``m`` the joint's inertia at the start (the closed chain's ``diag(M_a)`` plus the reflected
  rotor inertia), ``ω = 2π bandwidth``.
- ``computed-torque``: ``τ = M_a(q) u + h_a(q, q̇) + J_r u`` with ``u = ä_d + 2ζω ė + ω² e``:
  the closed chain's inverse dynamics (:func:`pmwm_pin.analysis.dynamics.inverse_dynamics`) plus
  the rotors' ``J_r u`` (:func:`pmwm_pin.model.drives.reflected_inertias`).

Neither knows the process wrench: it is a disturbance. Each effort is clipped to what its
drive gives (:func:`pmwm_pin.model.drives.effort_limits`), and the clipping is counted.

Stability (:func:`closed_loop_spectrum`): the sampled closed loop is linearised about the
reference by central differences of the map from the state (a, ȧ) at one sample to the next,
integrated by the Pinocchio engine (rigid loops); its eigenvalues μ give the real parts
``ln|μ| · sample_rate`` [1/s] of the continuous equivalents. The loop is stable when all are
negative; gains whose largest is not are refused before any simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model import drives
from pmwm_pin.model.backends import wrap
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES
from pmwm_pin.validation import real

CONTROLLERS = ("pd", "computed-torque")  #: the controllers, by the names the CLI takes


@dataclass(frozen=True)
class Gains:
    """The closed loop's bandwidth [Hz], damping ratio [1] and the sample rate [Hz]."""

    bandwidth: float = 40.0
    damping: float = 1.0
    sample_rate: float = 1000.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "bandwidth", real("bandwidth", self.bandwidth, 0.0, 1e4,
                                                   lo_open=True))
        object.__setattr__(self, "damping", real("damping", self.damping, 0.0, 100.0))
        object.__setattr__(self, "sample_rate", real("sample_rate", self.sample_rate, 0.0,
                                                     1e5, lo_open=True))

    @property
    def omega(self) -> float:
        """ω = 2π bandwidth [rad/s]."""
        return 2 * math.pi * self.bandwidth


def joint_inertias(robot, q: np.ndarray) -> np.ndarray:
    """(6,) each actuated joint's own inertia at ``q``: diag(M_a) plus the rotor's [kg, kg·m²]."""
    return np.diag(dyn.actuated_inertia(robot, q)[0]) + drives.reflected_inertias(robot.design)


class Controller:
    """A controller ``kind`` of :data:`CONTROLLERS` tracking ``reference``.

    Attributes:
        kp, kd: (6,) the gains in use: [N/m, N·s/m; N·m/rad, N·m·s/rad] for ``pd``, [1/s²,
            1/s] for ``computed-torque``.
        limits: (6,) the drives' effort limits; ``saturated`` (6,) how many samples clipped each.
    """

    def __init__(self, robot, kind: str, gains: Gains, reference):
        if kind not in CONTROLLERS:
            raise InvalidInput("controller", f"{kind!r} is not one of {', '.join(CONTROLLERS)}")
        self.robot, self.kind, self.gains, self.reference = robot, kind, gains, reference
        w, z = gains.omega, gains.damping
        scale = joint_inertias(robot, reference.start()[0]) if kind == "pd" else np.ones(6)
        self.kp, self.kd = scale * w * w, scale * 2 * z * w
        self.reflected = drives.reflected_inertias(robot.design)
        self.limits = drives.effort_limits(robot.design)
        self.saturated = np.zeros(6, dtype=int)

    def commanded(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(6,) the efforts the law asks for at time ``t`` [s] and state (q, q̇), unclipped."""
        a_d, v_d, acc_d = self.reference.actuated(t)
        a = self.robot.joints_from_q(q)[ACTUATED_COLUMNS]
        v_a = v[self.robot.actuated_v]
        error, rate_error = wrap(a_d - a), v_d - v_a
        if self.kind == "pd":
            return dyn.actuated_gravity(self.robot, q) + self.kp * error + self.kd * rate_error
        u = acc_d + self.kd * rate_error + self.kp * error
        motion = dyn.complete_motion(self.robot, q, v_a, u)
        return dyn.inverse_dynamics(self.robot, motion).efforts + self.reflected * u

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(6,) the efforts sent to the drives: :meth:`commanded`, clipped to ``limits``."""
        tau = self.commanded(t, q, v)
        clipped = np.clip(tau, -self.limits, self.limits)
        self.saturated += clipped != tau
        return clipped


@dataclass(frozen=True)
class Spectrum:
    """The sampled closed loop's linearisation about the reference.

    Attributes:
        eigenvalues: (12,) complex eigenvalues μ of the one-sample map.
        real_parts: (12,) their continuous equivalents ``ln|μ| · sample_rate`` [1/s].
        at: the reference times [s] the worst was found among; ``worst_at`` that time.
    """

    eigenvalues: np.ndarray
    real_parts: np.ndarray
    at: tuple[float, ...]
    worst_at: float

    @property
    def max_real_part(self) -> float:
        """The largest real part [1/s]: negative for a stable loop."""
        return float(self.real_parts.max())

    @property
    def stable(self) -> bool:
        """Every eigenvalue inside the unit circle."""
        return bool(np.abs(self.eigenvalues).max() < 1.0)


def closed_loop_spectrum(robot, controller: Controller, engine_type, *,
                         at: tuple[float, ...] = (0.0,), step: float = 1e-7) -> Spectrum:
    """The linearisation of the sampled loop at the reference times ``at`` (see the module doc).

    ``engine_type(robot, q, v)`` builds the engine integrating one sample (the Pinocchio
    engine: rigid loops). Perturbations ``step`` [m, rad] and ``step`` times the bandwidth's
    ω [m/s, rad/s]; the worst time's eigenvalues are returned.
    """
    period = 1.0 / controller.gains.sample_rate
    worst = None
    for t0 in at:
        phi = _one_sample_map(robot, controller, engine_type, t0, period, step)
        mu = np.linalg.eigvals(phi)
        parts = np.log(np.maximum(np.abs(mu), 1e-300)) / period
        if worst is None or parts.max() > worst[1].max():
            worst = (mu, parts, t0)
    return Spectrum(worst[0], worst[1], tuple(at), worst[2])


def _one_sample_map(robot, controller, engine_type, t0, period, step) -> np.ndarray:
    """(12, 12) ∂x(t0 + T)/∂x(t0) of the sampled loop, x = (a, ȧ), by central differences."""
    a0, v0, _ = controller.reference.actuated(t0)
    scales = np.r_[np.full(6, step), np.full(6, step * max(controller.gains.omega, 1.0))]
    x0 = np.r_[a0, v0]
    phi = np.empty((12, 12))
    for k in range(12):
        ends = []
        for sign in (1.0, -1.0):
            x = x0.copy()
            x[k] += sign * scales[k]
            q, v = state_of(robot, x[:6], x[6:])
            engine = engine_type(robot, q, v)
            engine.advance(controller.commanded(t0, q, v), controller.reference.wrench(t0),
                           period)
            q1, v1 = engine.state()
            ends.append(np.r_[robot.joints_from_q(q1)[ACTUATED_COLUMNS],
                              v1[robot.actuated_v]])
        phi[:, k] = (ends[0] - ends[1]) / (2 * scales[k])
    return phi


def state_of(robot, a: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed configuration and velocity (q, q̇) of actuated positions and rates."""
    from pmwm_pin.model import kinematics as kin

    joints, _, _, residual, _ = kin.forward_one(robot.geometry, list(map(float, a)))
    if not residual < 1e-10:
        raise InvalidInput("reference", f"actuated positions {np.round(a, 6).tolist()} do not "
                           "assemble")
    q = robot.q_from_joints(np.array(joints))
    return q, dyn.complete_motion(robot, q, np.asarray(rates, float), np.zeros(6)).v


def effort_table(values: np.ndarray) -> dict[str, float]:
    """(6,) per-joint values as a table by actuated joint name."""
    return {n: float(x) for n, x in zip(ACTUATED_NAMES, values, strict=True)}
