"""Interop with example-robot-data: ``example_robot_data.load("pmwm_II")``.

:func:`register_with_example_robot_data` adds ``pmwm_I``, ``pmwm_II`` and ``pmwm_III`` to
example-robot-data's registry. Its ``load(name)`` then returns the same :class:`Robot` as
``pmwm_pin.load(case)``, and ``load_full(name)`` also gives ``q0`` and the paths of a URDF
and an SRDF written (atomically) to the user cache folder, named by a hash of their content
(a cached file of another version or design is never taken for this one).
"""

from __future__ import annotations

from pmwm_pin.design.parameters import CASES, Design
from pmwm_pin.support.files import cache_dir, cached_file


def _loader_class(case: str) -> type:
    def __init__(self, verbose: bool = False) -> None:
        from pmwm_pin.robot import load

        self.robot = load(Design.case(case))
        folder = cache_dir()
        self.df_path = str(cached_file(folder, f"pmwm_{case}", ".urdf", self.robot.urdf))
        self.srdf_path = str(cached_file(folder, f"pmwm_{case}", ".srdf", self.robot.srdf))
        self.verbose = verbose

    return type(f"Pmwm{case}Loader", (), {"__init__": __init__, "case": case,
                                            "__doc__": f"PMWM design case {case}."})


def register_with_example_robot_data() -> list[str]:
    """Add the PMWM design cases to example-robot-data's registry; returns the names added."""
    from example_robot_data import robots_loader

    names = []
    for case in CASES:
        name = f"pmwm_{case}"
        robots_loader.ROBOTS[name] = _loader_class(case)
        names.append(name)
    return names
