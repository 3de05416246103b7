"""The colour legend of the binding constraints: the groups the workspace figures and scenes colour.

Each constraint of :data:`pmwm_pin.analysis.workspace.CONSTRAINTS` belongs to one group
(:func:`binding_group`, :data:`GROUP_OF`); a joint group's label carries the design's own
range (:func:`binding_labels`).
"""

from __future__ import annotations

import math

import numpy as np

from pmwm_pin.analysis.workspace import CONSTRAINTS

#: the groups of binding constraints the workspace figures colour, in legend order: (group,
#: colour); a joint group's label gets its range from the design (:func:`binding_labels`)
BINDING_GROUPS: tuple[tuple[str, str], ...] = (
    ("leg length (l_min)", "#1f77b4"),
    ("leg length (l_max)", "#6baed6"),
    ("spherical joint", "#2ca02c"),
    ("universal joint", "#98df8a"),
    ("central U joint", "#ff7f0e"),
    ("central slide", "#ffbb78"),
    ("wrist joint", "#9467bd"),
    ("singularity", "#d62728"),
    ("self-collision", "#8c564b"),
)
_GROUP_RANGE = {"spherical joint": "spherical_range", "universal joint": "universal_range",
                "central U joint": "central_u_range"}


def _degrees(pair: tuple[float, float]) -> str:
    """A joint range as a reader reads it: ±25° when symmetric, else [-20°, 25°]."""
    lo, hi = (math.degrees(v) for v in pair)
    if math.isclose(-lo, hi, rel_tol=1e-9):
        return f"±{hi:.3g}°"
    return f"[{lo:.3g}°, {hi:.3g}°]"


def binding_labels(design) -> list[str]:
    """The legend's label of each group of :data:`BINDING_GROUPS`, joint ranges of ``design``."""
    return [f"{name} {_degrees(getattr(design, _GROUP_RANGE[name]))}" if name in _GROUP_RANGE
            else name for name, _ in BINDING_GROUPS]


def _joint_group(name: str, side: str) -> int:
    """The group of a joint-range constraint: leg slides by side, then joint families."""
    if name.startswith("leg"):
        if name.endswith("_slide"):
            return 0 if side == "lower" else 1
        return 2 if name[-2:] in ("sx", "sy", "sz") else 3
    return {"central_ux": 4, "central_uy": 4, "central_slide": 5}.get(name, 6)


def binding_group(constraint: str) -> int:
    """Index in :data:`BINDING_GROUPS` of a constraint name of :data:`CONSTRAINTS`."""
    if constraint.endswith("singularity"):
        return 7
    if constraint == "self-collision":
        return 8
    name, _, side = constraint.rpartition(" ")
    return _joint_group(name, side)


GROUP_OF = np.array([binding_group(c) for c in CONSTRAINTS])
