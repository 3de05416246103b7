"""The "screw motion" of the paper's Fig. 4 and 5, with the working load.

Conventions (``shared/design/conventions.md``): the platform centre O3 traces a helix on the
lateral surface of the desired cylinder at its working placement, radius 0.3 m, from
z_c - 0.2 m to z_c + 0.2 m, 2 turns, 401 samples, starting at angle 0 on +x0. The tool is held
at the working orientation R06 = Ry(45°). The tool pushes on the work with 10 kN along its own
axis (+z6), no moment. Efforts follow eq. (12) (:meth:`pmwm_pin.Robot.actuator_efforts`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidInput, Unreachable, Violation
from .kinematics import JOINT_NAMES
from .statics import WORKING_FORCE, CentralAxisWrench, working_wrench
from .workspace import DESIRED_HEIGHT, DESIRED_RADIUS, platform_configurations, working_rotation

SPHERICAL = [JOINT_NAMES.index(f"leg{i}_{j}") for i in (1, 2, 3) for j in ("sx", "sy", "sz")]
UNIVERSAL = [JOINT_NAMES.index(f"leg{i}_{j}") for i in (1, 2, 3) for j in ("ux", "uy")]
CENTRAL = [JOINT_NAMES.index(n) for n in ("central_ux", "central_uy")]


def helix(depth: float, *, radius: float = DESIRED_RADIUS, height: float = DESIRED_HEIGHT,
          turns: float = 2.0, samples: int = 401) -> np.ndarray:
    """(samples, 3) points of the helix around z0 centred at depth ``depth`` [m]."""
    if samples < 2:
        raise InvalidInput("samples", f"need at least 2 samples, got {samples}")
    if not (radius > 0 and height >= 0 and turns > 0):
        raise InvalidInput("helix", f"radius {radius}, height {height} and turns {turns} "
                           "must be positive")
    s = np.linspace(0.0, 1.0, samples)
    angle = 2 * math.pi * turns * s
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle),
                            depth - height / 2 + height * s])


@dataclass
class ScrewMotion:
    """Configurations and loads along the screw motion (N samples).

    Attributes:
        points: (N, 3) platform centres O3 in {0} [m].
        q: (N, nq) closed configurations (tool at the working orientation).
        joints: (N, 24) joint values in ``JOINT_NAMES`` order.
        wrench: (6,) the tool wrench on the work [N, N·m] at O6 in base axes.
        efforts: (N, 6) leg forces [N] (positive pushing) and wrist torques [N·m].
        central: the wrench the central axis applies to the platform along the path.
    """

    points: np.ndarray
    q: np.ndarray
    joints: np.ndarray
    wrench: np.ndarray
    efforts: np.ndarray
    central: CentralAxisWrench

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
        j = self.joints
        return {"spherical": float(np.abs(j[:, SPHERICAL]).max()),
                "universal": float(np.abs(j[:, UNIVERSAL]).max()),
                "central": float(np.abs(j[:, CENTRAL]).max())}


def screw_motion(robot, depth: float, *, force: float = WORKING_FORCE,
                 radius: float = DESIRED_RADIUS, height: float = DESIRED_HEIGHT,
                 turns: float = 2.0, samples: int = 401) -> ScrewMotion:
    """The screw motion at centre depth ``depth`` [m] under a push ``force`` [N] along z6.

    Raises:
        Unreachable: a sample of the path is outside a joint range (the first one is named).
    """
    pts = helix(depth, radius=radius, height=height, turns=turns, samples=samples)
    rot = working_rotation()
    q = platform_configurations(robot, pts, tool_rotation=rot)
    joints = robot.joints_from_q(q)
    ok = (joints >= robot.lower) & (joints <= robot.upper)
    if not ok.all():
        k = int(np.argmax(~ok.all(axis=1)))
        bad = [Violation(JOINT_NAMES[j], float(joints[k, j]), float(robot.lower[j]),
                         float(robot.upper[j])) for j in np.flatnonzero(~ok[k])]
        raise Unreachable(bad, f"screw motion sample {k} at O3 = {np.round(pts[k], 4).tolist()}")
    w = working_wrench(rot, force)
    return ScrewMotion(pts, q, joints, w, robot.actuator_efforts(q, w),
                       robot.central_axis_wrench(q, w))
