"""The PMWM's 24 one-DOF joints: names, columns, coordinates and the passive families.

The actuated coordinates a = (l1, l2, l3, θ4, θ5, θ6) and the serial ones s = (θ1 … θ6), and
the passive joint families of the paper's Table II (see ``docs/conventions.md``).
"""

from __future__ import annotations

import numpy as np

#: The joints of the PMWM in the order used here (24 one-DOF joints).
JOINT_NAMES: tuple[str, ...] = tuple(
    [f"leg{i}_{j}" for i in (1, 2, 3) for j in ("sx", "sy", "sz", "slide", "ux", "uy")]
    + ["central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll"]
)
#: Actuated coordinates a = (l1, l2, l3, θ4, θ5, θ6), by joint name.
ACTUATED_NAMES: tuple[str, ...] = (
    "leg1_slide", "leg2_slide", "leg3_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Serial coordinates s = (θ1 … θ6) of the central axis and wrist, by joint name.
SERIAL_NAMES: tuple[str, ...] = (
    "central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Column of each name of :data:`JOINT_NAMES`.
COLUMN = {name: k for k, name in enumerate(JOINT_NAMES)}
ACTUATED_COLUMNS = np.array([COLUMN[n] for n in ACTUATED_NAMES])
SERIAL_COLUMNS = np.array([COLUMN[n] for n in SERIAL_NAMES])
#: The passive joint families of the paper's Table II, by joint name.
FAMILIES: dict[str, tuple[str, ...]] = {
    "spherical": tuple(f"leg{i}_{j}" for i in (1, 2, 3) for j in ("sx", "sy", "sz")),
    "universal": tuple(f"leg{i}_{j}" for i in (1, 2, 3) for j in ("ux", "uy")),
    "central": ("central_ux", "central_uy"),
}


def peak_abs_angles(joints: np.ndarray) -> dict[str, float]:
    """Largest |angle| [rad] of each passive joint family of :data:`FAMILIES`.

    ``joints``: (N, 24) in ``JOINT_NAMES`` order.
    """
    j = np.asarray(joints, float)
    return {family: float(np.abs(j[:, [COLUMN[n] for n in names]]).max())
            for family, names in FAMILIES.items()}
