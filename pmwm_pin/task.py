"""The machining task the PMWM is designed for, in the base frame {0} (SI units).

One place for the facts every analysis shares: the working tool orientation, the desired
cylinder of the paper's section 4, the working push of the tool on the work, and the screw
motion (a helix on the cylinder's lateral surface) the study runs.

- Working orientation: R06 = Ry(45°), the tool axis z6 tilted 45° about y0.
- Desired workspace: a cylinder of diameter 0.6 m and height 0.4 m on the axis z0, for the
  platform centre O3, at a centre depth chosen by the desired fit.
- Working load: the tool pushes on the work with 10 kN along its axis +z6, no moment: the
  wrench [F; N] at O6 in base axes.
- Screw motion: ``turns`` turns of a helix of the cylinder's radius, from its top face
  (depth - height/2) to its bottom face, sampled uniformly in arc length.
"""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInput

DESIRED_RADIUS = 0.3  #: desired cylinder of the paper: diameter 0.6 m …
DESIRED_HEIGHT = 0.4  #: … and height 0.4 m, axis on z0 [m]
WORKING_FORCE = 10_000.0  #: the tool's push on the work along z6 [N]
TURNS = 2.0  #: turns of the screw motion's helix


def working_rotation() -> np.ndarray:
    """The working tool orientation, R06 = Ry(45°) in {0}."""
    c = math.cos(math.pi / 4)
    return np.array([[c, 0.0, c], [0.0, 1.0, 0.0], [-c, 0.0, c]])


def working_wrench(tool_rotation: np.ndarray | None = None,
                   force: float = WORKING_FORCE) -> np.ndarray:
    """Wrench [F; N] (6,) of a push ``force`` [N] along the tool axis +z6, no moment.

    ``tool_rotation``: R06 (default the working orientation).
    """
    rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation)
    return np.concatenate([force * rot[:, 2], np.zeros(3)])


def helix_points(s: np.ndarray, depth: float, radius: float = DESIRED_RADIUS,
                 height: float = DESIRED_HEIGHT, turns: float = TURNS) -> np.ndarray:
    """(N, 3) points of the helix at fractions ``s`` in [0, 1] of its length [m]."""
    angle = 2 * math.pi * turns * np.asarray(s, float)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle),
                            depth - height / 2 + height * np.asarray(s, float)])


def helix(depth: float, *, radius: float = DESIRED_RADIUS, height: float = DESIRED_HEIGHT,
          turns: float = TURNS, samples: int = 401) -> np.ndarray:
    """(samples, 3) points of the helix around z0 centred at depth ``depth`` [m]."""
    if samples < 2:
        raise InvalidInput("samples", f"need at least 2 samples, got {samples}")
    if not (radius > 0 and height >= 0 and turns > 0):
        raise InvalidInput("helix", f"radius {radius}, height {height} and turns {turns} "
                           "must be positive")
    return helix_points(np.linspace(0.0, 1.0, samples), depth, radius, height, turns)


def helix_length(*, radius: float = DESIRED_RADIUS, height: float = DESIRED_HEIGHT,
                 turns: float = TURNS) -> float:
    """Length [m] of the helix of the screw motion."""
    return math.hypot(2 * math.pi * radius * turns, height)


def helix_at(t: np.ndarray, depth: float, feed: float, *, radius: float = DESIRED_RADIUS,
             height: float = DESIRED_HEIGHT, turns: float = TURNS) -> np.ndarray:
    """O3 [m] at times ``t`` [s] when it runs along the helix at constant speed ``feed`` [m/s]."""
    s = np.asarray(t, float) * feed / helix_length(radius=radius, height=height, turns=turns)
    return helix_points(s, depth, radius, height, turns)


def cylinder_grid(depth: float, radius: float = DESIRED_RADIUS, height: float = DESIRED_HEIGHT,
                  spacing: float = 0.01) -> np.ndarray:
    """(N, 3) fixed samples of the cylinder on z0 centred at ``depth`` [m].

    Cell centres of an xy-grid of about ``spacing`` inside the disc plus points every
    ``spacing`` on the rim, on levels every ``spacing`` from the top face to the bottom one.
    """
    n_xy = max(1, math.ceil(2 * radius / spacing))
    c = (np.arange(n_xy) + 0.5) * (2 * radius / n_xy) - radius
    x, y = np.meshgrid(c, c)
    inside = x * x + y * y <= radius * radius
    ring = np.linspace(0, 2 * math.pi, max(8, math.ceil(2 * math.pi * radius / spacing)),
                       endpoint=False)
    xy = np.vstack([np.column_stack([x[inside], y[inside]]),
                    radius * np.column_stack([np.cos(ring), np.sin(ring)])])
    z = np.linspace(depth - height / 2, depth + height / 2,
                    max(2, math.ceil(height / spacing) + 1))
    return np.column_stack([np.tile(xy, (len(z), 1)), np.repeat(z, len(xy))])
