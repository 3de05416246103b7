"""What the commands print: tables, JSON, singularity warnings; the pose flags."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

import numpy as np


def print_table(title: str, rows: Sequence[tuple[str, float, str]]) -> None:
    """Print ``title`` and the rows (name, value, unit), the names aligned."""
    print(title)
    width = max(len(r[0]) for r in rows)
    for name, value, unit in rows:
        print(f"  {name:<{width}}  {value:>12.6f} {unit}")


def joint_rows(names: Sequence[str], values: Sequence[float]) -> list[tuple[str, float, str]]:
    """Table rows of joint values: slides in m, the others in rad with degrees beside."""
    rows = []
    for n, v in zip(names, values, strict=True):
        if n.endswith("_slide"):
            rows.append((n, float(v) + 0.0, "m"))
        else:
            rows.append((n, float(v) + 0.0, f"rad  ({math.degrees(v) + 0.0:9.4f}°)"))
    return rows


def rotation_of(args: argparse.Namespace) -> np.ndarray:
    """R06 from ``--rotation`` or ``--rpy``; by default the working orientation Ry(45°)."""
    import pinocchio as pin

    from pmwm_pin.task import working_rotation

    if args.rotation is not None:
        r = np.array(args.rotation, dtype=float).reshape(3, 3)
    elif args.rpy is not None:
        r = pin.rpy.rpyToMatrix(*args.rpy)
    else:  # the working orientation of the conventions: R06 = Ry(45°)
        r = working_rotation()
    return r


def singularity_note(robot, q) -> dict:
    """:meth:`Singularity.near` at ``q`` against the task's threshold.

    A warning on stderr for each singularity it is below.
    """
    from pmwm_pin.task import DEFAULT_TASK

    note = robot.singularity(q).near(DEFAULT_TASK.sigma_threshold)
    for kind, what in (("serial", "wrist_pitch near 0: θ4 and θ6 act about one axis"),
                       ("parallel", "the legs do not hold the platform")):
        if note[kind]:
            print(f"pmwm: warning: {kind} singularity ({what}); scaled σ_min "
                  f"{note[f'sigma_min_{kind}']:.3g} < {note['threshold']}", file=sys.stderr)
    return note


def print_json(data: dict) -> None:
    """Print ``data`` as JSON; a non-finite number is an error, never ``NaN`` in the output."""
    from pmwm_pin.exceptions import NonFiniteResult

    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise NonFiniteResult("a result") from None
    print(text)
