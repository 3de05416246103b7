"""Excitation trajectories for dynamic identification: finite Fourier series (Swevers et al.).

Each actuated coordinate (l1, l2, l3, θ4, θ5, θ6; m and rad) runs

    a_i(t) = c_i + Σ_k [α_ik sin(k ω t) - β_ik (cos(k ω t) - 1)] / (k ω),    ω = 2π / T,

so that it starts at the centre c (the working placement, or the SRDF's q0) and repeats
with the period T (the duration); rates and accelerations follow in closed form. A plan
(:func:`plan`) draws coefficient sets at random, scales each to the largest amplitude within
the actuated ranges (a margin kept), the velocity limits of the URDF and the design's
acceleration limits, keeps those whose every sample has every joint in range and no
self-collision, and keeps the one whose base regressor (:mod:`pmwm_pin.analysis.regressor`)
has the smallest condition number (:func:`condition_number`, its columns scaled), then
refines it by random steps that lower it; the result is checked again at the rate it is
written at.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.validation import integer, real

MARGIN = 0.02  #: the share of each actuated range kept clear at both ends
WRITTEN_RATE = 500.0  #: the rate [Hz] a plan is checked at and written at
LIMIT_SHARE = 0.9  #: the share of the velocity and acceleration limits used


@dataclass(frozen=True)
class Excitation:
    """A Fourier excitation: centre (6,), coefficients α, β (6, K) [m/s, rad/s], period [s]."""

    centre: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    period: float

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, rates and accelerations (each (N, 6)) at times ``t`` [s]."""
        t = np.asarray(t, float)[:, None, None]
        k = np.arange(1, self.alpha.shape[1] + 1)[None, None, :]
        w = 2 * math.pi / self.period * k
        s, c = np.sin(w * t), np.cos(w * t)
        a = self.centre + ((self.alpha * s - self.beta * (c - 1.0)) / w).sum(axis=2)
        v = (self.alpha * c + self.beta * s).sum(axis=2)
        acc = (w * (-self.alpha * s + self.beta * c)).sum(axis=2)
        return a, v, acc

    def scaled(self, factor: float) -> Excitation:
        """The same shape with its amplitudes times ``factor``."""
        return Excitation(self.centre, self.alpha * factor, self.beta * factor, self.period)


def limits(robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The actuated ranges (lo, hi) with the margin, the velocity and acceleration limits used.

    In m, rad; m/s, rad/s; m/s², rad/s².
    """
    lo, hi = robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS]
    span = hi - lo
    vel = LIMIT_SHARE * np.abs(robot.model.velocityLimit[robot.v_index[ACTUATED_COLUMNS]])
    d = robot.design
    acc = LIMIT_SHARE * np.array([d.leg_accel_limit] * 3 + [d.wrist_accel_limit] * 3)
    return lo + MARGIN * span, hi - MARGIN * span, vel, acc


def fit_to_limits(robot, shape: Excitation, times: np.ndarray) -> Excitation:
    """``shape`` scaled to the largest amplitude its samples allow.

    Positions, rates and accelerations scale with it: the actuated ranges and the velocity
    and acceleration limits give the largest factor at once, the passive joints' ranges by
    bisection below it (12 halvings).
    """
    lo, hi, vel, acc = limits(robot)
    a, v, ac = shape.at(times)
    dev = a - shape.centre
    room = np.where(dev > 0, (hi - shape.centre) / np.maximum(dev, 1e-300),
                    (lo - shape.centre) / np.minimum(dev, -1e-300))
    top = min(room.min(), (vel / np.maximum(np.abs(v).max(axis=0), 1e-300)).min(),
              (acc / np.maximum(np.abs(ac).max(axis=0), 1e-300)).min())
    if _in_range(robot, shape.scaled(top), times):
        return shape.scaled(top)
    low = 0.0
    for _ in range(12):
        mid = 0.5 * (low + top)
        low, top = (mid, top) if _in_range(robot, shape.scaled(mid), times) else (low, mid)
    return shape.scaled(low)


def _joints(robot, exc: Excitation, times: np.ndarray) -> np.ndarray | None:
    """Every joint at ``times`` (N, 24), or None when a sample does not assemble."""
    from pmwm_pin.model import kinematics as kin

    fk = kin.forward_batch(robot.geometry, exc.at(times)[0])
    return fk.joints if fk.converged.all() else None


def _in_range(robot, exc: Excitation, times: np.ndarray) -> bool:
    return _ranged(robot, _joints(robot, exc, times))


def _ranged(robot, joints: np.ndarray | None) -> bool:
    """The samples assembled (``joints`` not None) with every joint in its range."""
    return joints is not None and not ((joints < robot.lower) | (joints > robot.upper)).any()


def feasible(robot, exc: Excitation, times: np.ndarray) -> bool:
    """Every sample assembles, has every joint in its range and no self-collision."""
    from pmwm_pin.model import collision

    joints = _joints(robot, exc, times)
    if not _ranged(robot, joints):
        return False
    q = np.array([robot.q_from_joints(row) for row in joints])
    return not collision.in_collision_batch(robot, q, threads=1).any()


@dataclass(frozen=True)
class Plan:
    """A planned excitation.

    The trajectory, its base regressor's condition numbers (columns scaled,
    :func:`condition_number`, and raw), how many candidates were tried and kept, and the base
    parameters (:class:`pmwm_pin.analysis.regressor.BaseParameters`) it was measured against.
    """

    excitation: Excitation
    condition_number: float
    condition_number_raw: float
    tried: int
    feasible: int
    base: object


def plan(robot, duration: float, *, harmonics: int = 5, candidates: int = 60,
         refinements: int = 60, samples: int = 200, seed: int = 0,
         progress: bool = False) -> Plan:
    """An excitation of ``duration`` [s] (one period) of the least condition number.

    The base regressor's, over ``samples`` instants (see the module doc).

    Raises:
        InvalidInput: a bad setting; no candidate feasible (naming the design).
    """
    from tqdm import tqdm

    from pmwm_pin.analysis import regressor as reg

    duration = real("duration", duration, 0.0, 3600.0, lo_open=True)
    harmonics = integer("harmonics", harmonics, 1, 20)
    candidates = integer("candidates", candidates, 1, 100_000)
    rng = np.random.default_rng(integer("seed", seed, 0, 2**32 - 1))
    times = np.linspace(0.0, duration, samples, endpoint=False)
    centre = robot.joints_from_q(_centre(robot))[ACTUATED_COLUMNS]
    base = reg.mechanism_base(robot)
    best, tried, ok = None, 0, 0
    bar = tqdm(total=candidates + refinements, desc="identify plan", unit="candidate",
               leave=False, disable=not progress)
    for step in range(candidates + refinements):
        if step < candidates or best is None:
            shape = Excitation(centre, *rng.normal(size=(2, 6, harmonics)), duration)
        else:  # a random step from the best
            spread = 0.3 * np.abs(best[1].alpha).max()
            shape = Excitation(centre, best[1].alpha + rng.normal(0, spread, (6, harmonics)),
                               best[1].beta + rng.normal(0, spread, (6, harmonics)), duration)
        exc = fit_to_limits(robot, shape, times)
        tried += 1
        bar.update()
        if not feasible(robot, exc, times):
            continue
        ok += 1
        cond = _condition(robot, exc, times, base)
        if best is None or cond < best[0]:
            best = (cond, exc)
    bar.close()
    if best is None:
        raise InvalidInput("plan", f"no excitation of {tried} tried keeps design "
                           f"{robot.design.name} in range and free of collision")
    return _final(robot, best[1], base, tried, ok)


def _final(robot, exc: Excitation, base, tried: int, ok: int) -> Plan:
    """The best shape checked again on the written grid (:data:`WRITTEN_RATE`).

    Scaled to stay within every limit between the planning samples too.
    """
    fine = np.arange(0.0, exc.period, 1.0 / WRITTEN_RATE)
    exc = fit_to_limits(robot, exc, fine)
    if not feasible(robot, exc, fine):
        raise InvalidInput("plan", "the best excitation collides between its planning "
                           "samples; plan with more samples")
    w = base.reduce(_regressor_of(robot, exc, fine[::5]))
    return Plan(exc, condition_number(w), float(np.linalg.cond(w)), tried, ok, base)


def _centre(robot) -> np.ndarray:
    from pmwm_pin.analysis.workspace import working_placement

    q = working_placement(robot)
    return robot.q0 if q is None else q


def motions_of(robot, exc: Excitation, times: np.ndarray) -> list:
    """The closed motions of ``exc`` at ``times`` (:func:`dynamics.complete_motion`)."""
    return motions_from(robot, *exc.at(times))


def motions_from(robot, a: np.ndarray, v: np.ndarray, acc: np.ndarray) -> list:
    """The closed motions of actuated positions, rates and accelerations (each (N, 6))."""
    from pmwm_pin.analysis import dynamics as dyn
    from pmwm_pin.model import kinematics as kin

    fk = kin.forward_batch(robot.geometry, a)
    if not fk.converged.all():
        row = int(np.argmin(fk.converged))
        raise InvalidInput("positions", f"sample {row + 1}: the legs "
                           f"{np.round(a[row, :3], 6).tolist()} do not assemble")
    return [dyn.complete_motion(robot, robot.q_from_joints(j), v[k], acc[k])
            for k, j in enumerate(fk.joints)]


def _regressor_of(robot, exc: Excitation, times: np.ndarray) -> np.ndarray:
    from pmwm_pin.analysis import regressor as reg

    return reg.stacked(robot, motions_of(robot, exc, times))


def _condition(robot, exc: Excitation, times: np.ndarray, base) -> float:
    return condition_number(base.reduce(_regressor_of(robot, exc, times)))


def condition_number(w: np.ndarray) -> float:
    """The condition number of a base regressor with its columns scaled to unit norm.

    The raw one depends on the units of the parameters (kg against kg·m²): scaling each
    column measures how far the excitation separates the parameters, whatever their units.
    """
    return float(np.linalg.cond(w / np.maximum(np.linalg.norm(w, axis=0), 1e-300)))
