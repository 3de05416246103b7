"""Interop with example-robot-data: ``example_robot_data.load("pmwm_II")``.

:func:`register_with_example_robot_data` adds ``pmwm_I``, ``pmwm_II`` and ``pmwm_III`` to
example-robot-data's registry. Its ``load(name)`` then returns the same :class:`Robot` as
``pmwm_pin.load(case)``, and ``load_full(name)`` also gives ``q0`` and the paths of a URDF
and an SRDF written (atomically) to the user cache folder.
"""

from __future__ import annotations

import os
from pathlib import Path

from .design import CASES, Design
from .files import write_atomic


def cache_dir() -> Path:
    """Folder for rendered descriptions: ``$XDG_CACHE_HOME/pmwm_pin`` (``~/.cache/pmwm_pin``)."""
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    path = root / "pmwm_pin"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _loader_class(case: str) -> type:
    def __init__(self, verbose: bool = False) -> None:
        from .robot import load

        design = Design.case(case)
        self.robot = load(design)
        folder = cache_dir()
        self.df_path = str(write_atomic(folder / f"pmwm_{case}.urdf",
                                                    self.robot.urdf))
        self.srdf_path = str(write_atomic(folder / f"pmwm_{case}.srdf",
                                                      self.robot.srdf))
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
