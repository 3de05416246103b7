"""The machining task the PMWM is designed for and the settings of its analyses (SI units).

One place for the facts every analysis shares (:class:`Task`, each setting with its one
default, unit, bounds and text): the working tool orientation, the desired cylinder of the
paper's section 4, the working push of the tool on the work, the screw motion (a helix on
the cylinder's lateral surface) and the resolutions of the analyses.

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
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.validation import MAX_FEED, MAX_FORCE, boolean, integer, real


def _setting(default, unit: str, text: str, bounds: tuple[float, float] | None = None, *,
             closed: bool = False, commands: tuple[str, ...] = ("study", "optimize")):
    """A task setting, described once; its flags, help and validation derive from this.

    Its one default, unit ("1": a pure number, "" a switch), text, bounds (the lower one
    excluded unless ``closed``; an int's both included; None for a bool) and the commands
    that take it as a flag.
    """
    return field(default=default, metadata={"unit": unit, "help": text, "bounds": bounds,
                                            "closed": closed, "commands": commands})


_EVERY = ("study", "optimize", "nc")
_MOTION = ("study", "optimize", "simulate")  #: the settings of the screw motion


@dataclass(frozen=True)
class Task:
    """The machining task and the settings of its analyses; defaults are the paper's.

    Frozen and validated: study, search and machining analyses take one, and the study's
    ``summary.json`` records it (:meth:`as_json`). Attributes, SI units: see each field's
    text (``pmwm study --help`` lists them).
    """

    radius: float = _setting(0.3, "m", "radius of the desired cylinder", (0.0, 2.0),
                             commands=_MOTION)
    height: float = _setting(0.4, "m", "height of the desired cylinder", (0.0, 2.0),
                             commands=_MOTION)
    force: float = _setting(10_000.0, "N", "push of the tool on the work along its axis z6",
                            (0.0, MAX_FORCE), commands=_MOTION)
    turns: float = _setting(2.0, "1", "turns of the screw motion's helix", (0.0, 100.0),
                            commands=_MOTION)
    samples: int = _setting(401, "1", "samples of the screw motion", (2, 100_000))
    dynamics_samples: int = _setting(201, "1", "samples of the screw motion's dynamics (at "
                                     "most samples)", (2, 100_000))
    feed: float = _setting(0.1, "m/s", "speed of O3 along the helix for the dynamics",
                           (0.0, MAX_FEED), commands=_MOTION)
    resolution: float = _setting(0.001, "m", "resolution of the desired fit's depth band",
                                 (1e-4, 0.05), closed=True)
    scan_step: float = _setting(0.01, "m", "step of the desired fit's first scan of depths",
                                (1e-4, 0.5), closed=True)
    sigma_threshold: float = _setting(0.05, "1", "singularity threshold on the scaled "
                                      "smallest singular values", (0.0, 1.0),
                                      commands=_EVERY)
    collision: bool = _setting(True, "", "check self-collision with coal", commands=_EVERY)
    sweep_spacing: float = _setting(0.025, "m", "grid of the dense workspace sweep",
                                    (0.0, 0.5))
    figure_spacing: float = _setting(0.008, "m", "grid of the workspace figures",
                                     (0.002, 0.1), closed=True)
    stiffness_spacing: float = _setting(0.05, "m", "grid of the stiffness map", (0.0, 0.5))
    peak_spacing: float = _setting(0.01, "m", "grid of the desired cylinder for the passive "
                                   "joints' peak angles and the singularity report",
                                   (0.0, 0.5))
    rapid: float = _setting(0.5, "m/s", "rapid speed of the TCP", (0.0, MAX_FEED),
                            commands=("nc",))

    def __post_init__(self) -> None:
        for f in fields(self):
            value, bounds = getattr(self, f.name), f.metadata["bounds"]
            if bounds is None:
                boolean(f.name, value)
            elif f.type == "int":
                integer(f.name, value, *bounds)
            else:
                object.__setattr__(self, f.name, real(f.name, value, *bounds,
                                                      lo_open=not f.metadata["closed"]))

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> Task:
        """A task from ``{setting: value}`` (the defaults fill in; unknown names refused)."""
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise InvalidInput(f"task setting {key!r}",
                                   f"unknown; valid: {', '.join(sorted(known))}")
        return cls(**data)

    def as_json(self) -> dict[str, object]:
        """Every setting by name, as JSON holds it."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def changed(self) -> dict[str, object]:
        """The settings that differ from their defaults."""
        return {k: v for k, v in self.as_json().items() if v != getattr(DEFAULT_TASK, k)}


DEFAULT_TASK = Task()  #: the paper's task with the default analysis settings


def task_fields(command: str) -> list:
    """The dataclass fields of :class:`Task` that ``command`` takes as flags."""
    return [f for f in fields(Task) if command in f.metadata["commands"]]


def working_rotation() -> np.ndarray:
    """The working tool orientation, R06 = Ry(45°) in {0}."""
    c = math.cos(math.pi / 4)
    return np.array([[c, 0.0, c], [0.0, 1.0, 0.0], [-c, 0.0, c]])


def working_wrench(tool_rotation: np.ndarray | None = None,
                   force: float = DEFAULT_TASK.force) -> np.ndarray:
    """Wrench [F; N] (6,) of a push ``force`` [N] along the tool axis +z6, no moment.

    ``tool_rotation``: R06 (default the working orientation).
    """
    rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation)
    return np.concatenate([force * rot[:, 2], np.zeros(3)])


def helix_points(s: np.ndarray, depth: float, radius: float = DEFAULT_TASK.radius,
                 height: float = DEFAULT_TASK.height,
                 turns: float = DEFAULT_TASK.turns) -> np.ndarray:
    """(N, 3) points of the helix at fractions ``s`` in [0, 1] of its length [m]."""
    angle = 2 * math.pi * turns * np.asarray(s, float)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle),
                            depth - height / 2 + height * np.asarray(s, float)])


def helix(depth: float, *, radius: float = DEFAULT_TASK.radius, height: float = DEFAULT_TASK.height,
          turns: float = DEFAULT_TASK.turns, samples: int = DEFAULT_TASK.samples) -> np.ndarray:
    """(samples, 3) points of the helix around z0 centred at depth ``depth`` [m]."""
    if samples < 2:
        raise InvalidInput("samples", f"need at least 2 samples, got {samples}")
    if not (radius > 0 and height >= 0 and turns > 0):
        raise InvalidInput("helix", f"radius {radius}, height {height} and turns {turns} "
                           "must be positive")
    return helix_points(np.linspace(0.0, 1.0, samples), depth, radius, height, turns)


def helix_length(*, radius: float = DEFAULT_TASK.radius, height: float = DEFAULT_TASK.height,
                 turns: float = DEFAULT_TASK.turns) -> float:
    """Length [m] of the helix of the screw motion."""
    return math.hypot(2 * math.pi * radius * turns, height)


def helix_at(t: np.ndarray, depth: float, feed: float, *, radius: float = DEFAULT_TASK.radius,
             height: float = DEFAULT_TASK.height, turns: float = DEFAULT_TASK.turns) -> np.ndarray:
    """O3 [m] at times ``t`` [s] when it runs along the helix at constant speed ``feed`` [m/s]."""
    s = np.asarray(t, float) * feed / helix_length(radius=radius, height=height, turns=turns)
    return helix_points(s, depth, radius, height, turns)


def cylinder_grid(depth: float, radius: float = DEFAULT_TASK.radius,
                  height: float = DEFAULT_TASK.height,
                  spacing: float = DEFAULT_TASK.peak_spacing) -> np.ndarray:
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
