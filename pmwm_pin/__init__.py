"""pmwm_pin: design and analysis of the PMWM machining robot with Pinocchio.

Quick start::

    import pmwm_pin
    robot = pmwm_pin.load("II")          # design case II of the paper
    res = robot.inverse_kinematics(robot.tool_placement(robot.q0))

Units are SI (m, rad, N, N·m, kg, s); frames follow ``docs/conventions.md``.
"""

from .description import urdf, write_urdf
from .design import CASES, Design
from .exceptions import (
    DescriptionError,
    InvalidDesign,
    InvalidInput,
    NoConvergence,
    PmwmError,
    SingularConfiguration,
    Unreachable,
)
from .export import export, load_bundle
from .registry import register_with_example_robot_data
from .robot import Robot, load

__all__ = [
    "CASES",
    "Design",
    "DescriptionError",
    "InvalidDesign",
    "InvalidInput",
    "NoConvergence",
    "PmwmError",
    "Robot",
    "SingularConfiguration",
    "Unreachable",
    "export",
    "load",
    "load_bundle",
    "register_with_example_robot_data",
    "urdf",
    "write_urdf",
]
__version__ = "0.1.0"
