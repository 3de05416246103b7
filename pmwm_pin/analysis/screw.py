"""The "screw motion" of the paper's Fig. 4 and 5, with the working load.

Conventions (``docs/conventions.md``): the platform centre O3 traces a helix on the
lateral surface of the desired cylinder at its working placement, radius 0.3 m, from
z_c - 0.2 m to z_c + 0.2 m, 2 turns, 401 samples, starting at angle 0 on +x0. The tool is held
at the working orientation R06 = Ry(45°). The tool pushes on the work with 10 kN along its own
axis (+z6), no moment. Efforts follow eq. (12) (:meth:`pmwm_pin.Robot.actuator_efforts`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from pmwm_pin.exceptions import Unreachable
from pmwm_pin.model.joints import peak_abs_angles
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.model.statics import (
    CentralAxisWrench,
    actuator_efforts_at,
    central_axis_wrench_at,
)
from pmwm_pin.task import (
    DEFAULT_TASK,
    helix,
    helix_at,
    helix_length,
    working_rotation,
    working_wrench,
)
from pmwm_pin.validation import MAX_FEED, MAX_FORCE, finite_result, real


@dataclass
class ScrewMotion:
    """Configurations and loads along the screw motion (N samples).

    Attributes:
        points: (N, 3) platform centres O3 in {0} [m].
        q: (N, nq) closed configurations (tool at the working orientation).
        joints: (N, 24) joint values in ``JOINT_NAMES`` order.
        wrench: (6,) the tool wrench on the work [N, N·m] at O6 in base axes.
        efforts: (N, 6) leg forces [N] (positive pushing) and wrist torques [N·m].
        robot: the robot it was computed for.

    ``central``, the wrench the central axis applies to the platform along the path, is
    computed when first asked for (the design search never asks).
    """

    points: np.ndarray
    q: np.ndarray
    joints: np.ndarray
    wrench: np.ndarray
    efforts: np.ndarray
    robot: object = field(repr=False)

    @functools.cached_property
    def central(self) -> CentralAxisWrench:
        """The wrench the central axis applies to the platform along the path."""
        return central_axis_wrench_at(self.robot, self.q, self.wrench)

    @property
    def peak_leg_force(self) -> float:
        """Largest |leg force| over the legs and the path [N]."""
        return float(np.abs(self.efforts[:, :3]).max())

    @property
    def rms_leg_force(self) -> float:
        """Root mean square of the leg forces over the legs and the path [N]."""
        return float(np.sqrt(np.mean(self.efforts[:, :3] ** 2)))

    @property
    def peak_wrist_torque(self) -> float:
        """Largest |wrist torque| over the three wrist joints and the path [N·m]."""
        return float(np.abs(self.efforts[:, 3:]).max())

    def peak_abs_angle(self) -> dict[str, float]:
        """Largest |angle| [rad] of the spherical, universal and central U joints."""
        return peak_abs_angles(self.joints)


def _require_reachable(robot, joints: np.ndarray, where) -> None:
    """Raise :class:`Unreachable` for the first row of ``joints`` outside a joint range.

    ``where(k)`` describes row k for the message.
    """
    ok = ((joints >= robot.lower) & (joints <= robot.upper)).all(axis=1)
    if not ok.all():
        k = int(np.argmax(~ok))
        raise Unreachable(robot.violations(joints[k]), where(k))


def screw_motion(robot, depth: float, *, force: float = DEFAULT_TASK.force,
                 radius: float = DEFAULT_TASK.radius, height: float = DEFAULT_TASK.height,
                 turns: float = DEFAULT_TASK.turns,
                 samples: int = DEFAULT_TASK.samples) -> ScrewMotion:
    """The screw motion at centre depth ``depth`` [m] under a push ``force`` [N] along z6.

    Raises:
        Unreachable: a sample of the path is outside a joint range (the first one is named).
    """
    force = real("force", force, -MAX_FORCE, MAX_FORCE)
    pts = helix(depth, radius=radius, height=height, turns=turns, samples=samples)
    rot = working_rotation()
    q = platform_configurations(robot, pts, tool_rotation=rot)
    joints = robot.joints_from_q(q)
    _require_reachable(robot, joints,
                       lambda k: f"screw motion sample {k} at O3 = {np.round(pts[k], 4).tolist()}")
    w = working_wrench(rot, force)
    return ScrewMotion(pts, q, joints, w, actuator_efforts_at(robot, q, w), robot)


# ---------------------------------------------------------------------------- dynamics
class HelixTrajectory:
    """The timed screw motion in actuated coordinates: positions, rates and accelerations.

    Rates and accelerations are 5-point central differences (time step ``step`` [s]) of the
    closed-form inverse kinematics along the helix run at ``feed`` [m/s] (error ~ step⁴).
    """

    def __init__(self, robot, depth: float, feed: float, *,
                 radius: float = DEFAULT_TASK.radius, height: float = DEFAULT_TASK.height,
                 turns: float = DEFAULT_TASK.turns, step: float = 1e-3):
        self.robot, self.depth, self.feed, self.step = robot, depth, feed, step
        self.shape = {"radius": radius, "height": height, "turns": turns}
        self.rotation = working_rotation()

    def configurations(self, t: np.ndarray) -> np.ndarray:
        """Closed configurations q (N, nq) at times ``t`` [s]."""
        return platform_configurations(self.robot, helix_at(t, self.depth, self.feed,
                                                            **self.shape),
                                       tool_rotation=self.rotation)

    def actuated(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Actuated positions, rates and accelerations (each (N, 6)) at times ``t`` [s]."""
        from pmwm_pin.model.backends import wrap
        from pmwm_pin.model.joints import ACTUATED_COLUMNS

        t = np.atleast_1d(np.asarray(t, float))

        def at(times):
            return self.robot.joints_from_q(self.configurations(times))[:, ACTUATED_COLUMNS]

        a0 = at(t)
        h = self.step
        d = {k: wrap(at(t + k * h) - a0) for k in (-2, -1, 1, 2)}
        rates = (d[-2] - 8 * d[-1] + 8 * d[1] - d[2]) / (12 * h)
        accel = (-d[-2] + 16 * d[-1] + 16 * d[1] - d[2]) / (12 * h * h)
        return a0, rates, accel


@dataclass
class ScrewDynamics:
    """Efforts along the screw motion run at a feed rate, split into their causes.

    Attributes:
        t: (N,) times [s]; feed: speed of O3 along the helix [m/s].
        q: (N, nq) configurations; rates: (N, 6) actuated rates (l̇ [m/s], θ̇ [rad/s]).
        gravity, inertial, payload, process: (N, 6) parts of the efforts [N, N·m]:
            holding against gravity; inertia of the moving bodies (velocity terms
            included); what the payload adds (gravity and inertia); the process wrench.
        total: (N, 6) their sum, computed in one inverse-dynamics call.
        central: (N, 6) the central tube's wrench on the platform (at O3, {3}), total case.
    """

    t: np.ndarray
    feed: float
    q: np.ndarray
    rates: np.ndarray
    gravity: np.ndarray
    inertial: np.ndarray
    payload: np.ndarray
    process: np.ndarray
    total: np.ndarray
    central: np.ndarray

    def report(self, design_name: str, depth: float) -> dict:
        """The efforts along the motion as a JSON-ready dict (SI).

        Per part and in total, the peak and RMS of each actuator, and :meth:`requirements`.
        """
        def stats(v: np.ndarray) -> dict:
            return {"peak": np.abs(v).max(axis=0).tolist(),
                    "rms": np.sqrt((v ** 2).mean(axis=0)).tolist()}

        return {"design": design_name, "working_depth": depth, "feed": self.feed,
                "duration": float(self.t[-1]),
                "parts": {k: stats(v) for k, v in self.parts().items()},
                "total": stats(self.total), "requirements": self.requirements()}

    def requirements(self) -> dict:
        """What the actuators must deliver.

        Per leg: peak and RMS force [N], peak power [W] (largest |F l̇|), the signed power range
        [W] (``min_power`` < 0: the load drives the actuator back) and peak speed [m/s]; per
        wrist joint: peak torque [N·m] and speed [rad/s].
        """
        power = self.total[:, :3] * self.rates[:, :3]
        legs = {f"leg{i + 1}": {"peak_force": float(np.abs(self.total[:, i]).max()),
                                "rms_force": float(np.sqrt(np.mean(self.total[:, i] ** 2))),
                                "peak_power": float(np.abs(power[:, i]).max()),
                                "min_power": float(power[:, i].min()),
                                "max_power": float(power[:, i].max()),
                                "peak_speed": float(np.abs(self.rates[:, i]).max())}
                for i in range(3)}
        names = ("wrist_roll", "wrist_pitch", "tool_roll")
        wrist = {n: {"peak_torque": float(np.abs(self.total[:, 3 + k]).max()),
                     "peak_speed": float(np.abs(self.rates[:, 3 + k]).max())}
                 for k, n in enumerate(names)}
        return {"legs": legs, "wrist": wrist}

    def parts(self) -> dict[str, np.ndarray]:
        """The four parts by name."""
        return {"gravity": self.gravity, "inertial": self.inertial, "payload": self.payload,
                "process": self.process}


def screw_dynamics(robot, depth: float, *, feed: float = DEFAULT_TASK.feed,
                   force: float = DEFAULT_TASK.force, payload=None,
                   samples: int = DEFAULT_TASK.dynamics_samples,
                   radius: float = DEFAULT_TASK.radius,
                   height: float = DEFAULT_TASK.height, turns: float = DEFAULT_TASK.turns,
                   step: float = 1e-3, progress: bool = False) -> ScrewDynamics:
    """Inverse dynamics of the screw motion at ``feed`` [m/s] (see :class:`ScrewDynamics`).

    Actuated rates and accelerations come from 5-point differences (time step ``step`` [s])
    of the closed-form inverse kinematics along the timed helix; the passive ones from the
    constraints (:func:`pmwm_pin.analysis.dynamics.complete_motion`). ``progress``: a tqdm bar over
    the samples (about 1.5 ms each) on stderr.
    """
    from tqdm import tqdm

    from pmwm_pin.analysis import dynamics as dyn

    feed = real("feed", feed, 0.0, MAX_FEED, lo_open=True)
    force = real("force", force, -MAX_FORCE, MAX_FORCE)
    duration = helix_length(radius=radius, height=height, turns=turns) / feed
    t = np.linspace(0.0, duration, samples)
    rot = working_rotation()
    traj = HelixTrajectory(robot, depth, feed, radius=radius, height=height, turns=turns,
                           step=step)
    _, rates, accel = traj.actuated(t)
    q = platform_configurations(robot, helix_at(t, depth, feed, radius=radius, height=height,
                                                turns=turns), tool_rotation=rot)
    joints = robot.joints_from_q(q)
    _require_reachable(robot, joints, lambda k: f"screw motion at t = {t[k]:.3f} s")
    w = working_wrench(rot, force)
    parts = {name: np.empty((samples, 6)) for name in
             ("gravity", "inertial", "payload", "process", "total")}
    central = np.empty((samples, 6))
    for k in tqdm(range(samples), desc="screw dynamics", unit="sample", leave=False,
                  disable=not progress):
        moving = dyn.complete_motion(robot, q[k], rates[k], accel[k])
        still = dyn.Motion(moving.q, np.zeros_like(moving.v), np.zeros_like(moving.a))
        parts["gravity"][k] = dyn.inverse_dynamics(robot, still).efforts
        parts["inertial"][k] = dyn.inverse_dynamics(robot, moving, gravity=False).efforts
        parts["process"][k] = dyn.inverse_dynamics(robot, still, wrench=w,
                                                   gravity=False).efforts
        full = dyn.inverse_dynamics(robot, moving, wrench=w, payload=payload)
        parts["total"][k] = full.efforts
        central[k] = full.central_wrench
        parts["payload"][k] = (dyn.inverse_dynamics(robot, moving, payload=payload).efforts
                               - parts["gravity"][k] - parts["inertial"][k]) \
            if payload is not None else 0.0
    finite_result("screw-motion efforts", parts["total"])
    return ScrewDynamics(t, feed, q, rates, parts["gravity"], parts["inertial"],
                         parts["payload"], parts["process"], parts["total"], central)
