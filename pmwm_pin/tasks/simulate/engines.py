"""The engines a closed loop runs in: Pinocchio (rigid loops) and MuJoCo (the bundle's MJCF).

Both take the state in Pinocchio's layout (q, q̇ of the whole tree, base frame {0}, SI) and
advance it by a sample under constant actuator efforts (6,) and a process wrench (6,) the
tool applies to the work ([F; N] at the TCP in base axes; the tool feels its opposite).

- :class:`PinocchioEngine`: ``pin.constraintDynamics`` with the rotors' reflected inertias as
  the actuated joints' armature, classical RK4 in substeps of at most :data:`SUBSTEP`, the
  loops projected shut after each sample (:func:`pmwm_pin.analysis.dynamics.project`).
- :class:`MujocoEngine`: the exported MJCF (welds, armature, its RK4 integrator at its time
  step), its servos disabled, the efforts on its motors, the wrench on the body ``tool`` as
  ``xfrc_applied`` (at the body's centre of mass, the moment moved from the TCP each step).
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
import pinocchio as pin

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.exceptions import NoConvergence
from pmwm_pin.model import closure, drives
from pmwm_pin.model.joints import ACTUATED_NAMES

SUBSTEP = 2.5e-4  #: the Pinocchio engine's largest RK4 step [s]
ENGINES = ("pinocchio", "mujoco")  #: the engines, by the names the CLI takes


class PinocchioEngine:
    """The closed chain in Pinocchio, from the closed state (q, q̇)."""

    name = "pinocchio"

    def __init__(self, robot, q: np.ndarray, v: np.ndarray):
        self.robot = robot
        self.model = dyn.with_armature(robot, drives.reflected_inertias(robot.design))
        self.data = self.model.createData()
        self.datas = closure.new_datas(robot.closures)
        pin.initConstraintDynamics(self.model, self.data, robot.closures.rigid_models,
                                   self.datas)
        self.prox = pin.ProximalSettings(1e-12, 1e-12, 50)
        self.tool = self.model.getFrameId("tool")
        self.q, self.v = np.array(q, float), np.array(v, float)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) now."""
        return self.q.copy(), self.v.copy()

    def tcp(self) -> np.ndarray:
        """The TCP position in {0} [m]."""
        return self.robot.tool_placement(self.q).translation.copy()

    def _accel(self, q, v, efforts, wrench) -> np.ndarray:
        tau = dyn.full_effort(self.robot, efforts)
        if wrench.any():
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool,
                                           pin.LOCAL_WORLD_ALIGNED)
            tau = tau - jac.T @ wrench  # the work pushes back on the tool
        return pin.constraintDynamics(self.model, self.data, q, v, tau,
                                      self.robot.closures.rigid_models, self.datas,
                                      self.prox).copy()

    def advance(self, efforts: np.ndarray, wrench: np.ndarray, duration: float) -> None:
        """Integrate ``duration`` [s] under constant ``efforts`` and ``wrench``."""
        n = max(1, math.ceil(duration / SUBSTEP - 1e-9))
        q, v = self.q, self.v

        def accel(offset, qq, vv):
            return self._accel(qq, vv, efforts, wrench)

        for _ in range(n):
            q, v = dyn.rk4_step(self.model, q, v, duration / n, accel)
        self.q, self.v = q, np.full_like(v, np.nan)  # a state the run reports diverged ...
        if np.isfinite(q).all() and np.isfinite(v).all():
            with contextlib.suppress(NoConvergence):  # ... unless the loops shut again
                self.q, self.v, _ = dyn.project(self.robot, q, v)


class MujocoEngine:
    """The exported MJCF at ``path`` in MuJoCo, from the closed state (q, q̇)."""

    name = "mujoco"

    def __init__(self, robot, q: np.ndarray, v: np.ndarray, *, path):
        from pmwm_pin.outputs import mjcf

        mujoco = mjcf.mujoco_module()
        self.mujoco, self.mjcf, self.robot = mujoco, mjcf, robot
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.model.opt.disableactuator = 1 << mjcf.SERVO_GROUP
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = mjcf.qpos_from_q(self.model, robot, q)
        self.data.qvel[:] = mjcf.qvel_from_v(self.model, robot, v)
        mujoco.mj_forward(self.model, self.data)
        self.tool = self.model.body("tool").id
        self.base = self.model.body("base_link").id
        self.motors = [self.model.actuator(f"{n}_motor").id for n in ACTUATED_NAMES]

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) now, in Pinocchio's layout."""
        return (self.mjcf.q_from_qpos(self.model, self.robot, self.data.qpos),
                self.mjcf.v_from_qvel(self.model, self.robot, self.data.qvel))

    def tcp(self) -> np.ndarray:
        """The TCP position in {0} [m].

        The kinematics are made anew: after ``mj_step`` they are of the configuration
        before the step.
        """
        self.mujoco.mj_kinematics(self.model, self.data)
        return self.mjcf.in_base(self.model, self.data, "tool")[0]

    def advance(self, efforts: np.ndarray, wrench: np.ndarray, duration: float) -> None:
        """Step ``duration`` [s] (whole time steps) under constant ``efforts`` and ``wrench``."""
        m, d = self.model, self.data
        d.ctrl[:] = 0.0
        d.ctrl[self.motors] = efforts
        rot0 = d.xmat[self.base].reshape(3, 3)
        force, moment = -(rot0 @ wrench[:3]), -(rot0 @ wrench[3:])
        for _ in range(max(1, round(duration / m.opt.timestep))):
            self.mujoco.mj_kinematics(m, d)
            lever = d.xpos[self.tool] - d.xipos[self.tool]  # TCP from the tool's centre of mass
            d.xfrc_applied[self.tool] = np.r_[force, moment + np.cross(lever, force)]
            self.mujoco.mj_step(m, d)

