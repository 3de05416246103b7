"""pmwm_pin: design and analysis of the PMWM machining robot with Pinocchio.

Quick start::

    import pmwm_pin
    robot = pmwm_pin.load("II")          # design case II of the paper
    res = robot.inverse_kinematics(robot.tool_placement(robot.q0))

Units are SI (m, rad, N, N·m, kg, s); frames follow ``docs/conventions.md``.
"""

import importlib

from pmwm_pin.exceptions import (
    DescriptionError,
    InvalidDesign,
    InvalidInput,
    NoConvergence,
    PmwmError,
    SingularConfiguration,
    Unreachable,
)

#: The public names that come from modules importing Pinocchio, coal and numpy: imported on
#: first use, so that ``import pmwm_pin`` (and the ``pmwm`` command's start, where a Ctrl-C
#: must already be handled) costs nothing.
_LAZY = {"urdf": "design.description", "write_urdf": "design.description",
         "CASES": "design.parameters", "Design": "design.parameters", "export": "outputs.bundle",
         "load_bundle": "robot",
         "register_with_example_robot_data": "registry", "Robot": "robot", "load": "robot"}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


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
__version__ = "0.5.0"
