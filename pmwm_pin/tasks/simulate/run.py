"""``pmwm simulate``: the robot under control, in Pinocchio or MuJoCo.

A run (:func:`simulate`) takes a :class:`SimulationConfig`: the design, the reference
(``hold``: the working placement held still; ``screw``: the screw motion at the task's feed
with its push; or a CSV table of timed actuated positions, :mod:`pmwm_pin.analysis.references`),
the engine (:mod:`.engines`), the controller and its :class:`~pmwm_pin.analysis.control.Gains`
(:mod:`pmwm_pin.analysis.control`) and the duration [s]. Before it integrates anything, the
sampled closed loop is linearised about the reference (at its start, and for a moving
reference at four more times along it): gains whose largest eigenvalue has a real part
>= 0 are refused. The run then samples the state at the controller's rate, applies the
clipped efforts over each sample and records the actuated coordinates, the TCP (in {0}, m),
the reference and the efforts. A run that leaves the reference by more than
:data:`DIVERGED` or turns non-finite stops there and is reported unstable.
"""

from __future__ import annotations

import functools
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pmwm_pin.analysis import control
from pmwm_pin.analysis import references as refs
from pmwm_pin.design.parameters import Design
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.task import DEFAULT_TASK, Task
from pmwm_pin.tasks.simulate.engines import ENGINES, MujocoEngine, PinocchioEngine
from pmwm_pin.validation import real

DIVERGED = 0.01  #: a TCP this far from the reference [m] ends a run as unstable
MAX_DURATION = 3600.0  #: the longest run [s]
LINEARISED = 5  #: the times along a moving reference the loop is linearised at


@dataclass(frozen=True)
class SimulationConfig:
    """What a simulation runs (see the module doc); each setting is checked on creation."""

    design: Design = field(default_factory=lambda: Design.case("II"))
    reference: str = "hold"
    engine: str = "pinocchio"
    controller: str = "pd"
    duration: float = 1.0
    gains: control.Gains = field(default_factory=control.Gains)
    task: Task = DEFAULT_TASK

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise InvalidInput("engine", f"{self.engine!r} is not one of {', '.join(ENGINES)}")
        if self.controller not in control.CONTROLLERS:
            raise InvalidInput("controller", f"{self.controller!r} is not one of "
                               f"{', '.join(control.CONTROLLERS)}")
        object.__setattr__(self, "duration", real("duration", self.duration, 0.0,
                                                  MAX_DURATION, lo_open=True))
        if not isinstance(self.reference, (str, os.PathLike)) or not str(self.reference):
            raise InvalidInput("reference", "give hold, screw or the path of a table")


@dataclass
class SimulationResult:
    """A run's samples and verdicts.

    Attributes:
        t: (N,) sample times [s]; a, a_ref: (N, 6) actuated coordinates and their reference;
        tcp, tcp_ref: (N, 3) the TCP and its reference in {0} [m]; efforts: (N, 6) the
        clipped efforts applied from each sample on [N, N·m]; spectrum: the linearisation;
        controller, reference: what ran; diverged_at: the time [s] the run stopped
        unstable, or None.
    """

    config: SimulationConfig
    t: np.ndarray
    a: np.ndarray
    a_ref: np.ndarray
    tcp: np.ndarray
    tcp_ref: np.ndarray
    efforts: np.ndarray
    spectrum: control.Spectrum
    controller: control.Controller
    reference: object
    diverged_at: float | None = None

    @property
    def stable(self) -> bool:
        """The linearisation is stable and the run did not diverge."""
        return self.spectrum.stable and self.diverged_at is None

    @property
    def tcp_error(self) -> np.ndarray:
        """(N,) |TCP - its reference at the same time| [m]."""
        return np.linalg.norm(self.tcp - self.tcp_ref, axis=1)

    @functools.cached_property
    def contour_error(self) -> np.ndarray:
        """(N,) the TCP's distance to the reference path [m] (:func:`path_distance`).

        Computed once: the summary and the figure both read it.
        """
        return path_distance(self.tcp, self.tcp_ref)

    @property
    def drift(self) -> np.ndarray:
        """(N,) |TCP - TCP at the start| [m]: a hold's drift."""
        return np.linalg.norm(self.tcp - self.tcp[0], axis=1)


def reference_of(robot, config: SimulationConfig):
    """The reference ``config`` names, checked against the duration."""
    from pmwm_pin.analysis.workspace import working_depth, working_placement

    task = config.task
    if config.reference == "hold":
        placement = working_placement(robot)
        ref = refs.Hold(robot, robot.q0 if placement is None else placement)
    elif config.reference == "screw":
        depth = working_depth(robot)
        if depth is None:
            raise InvalidInput("reference", f"design {config.design.name} does not meet the "
                               "desired workspace: it has no screw motion")
        ref = refs.Screw(robot, depth, feed=task.feed, force=task.force, radius=task.radius,
                         height=task.height, turns=task.turns)
    else:
        ref = refs.read_table(robot, config.reference, force=task.force)
    if config.duration > ref.end + 1e-9:
        raise InvalidInput("duration", f"{config.duration:g} s is longer than the reference "
                           f"({ref.end:.6g} s)")
    return ref


def _engine_factory(robot, config: SimulationConfig, folder: Path):
    if config.engine == "pinocchio":
        return PinocchioEngine
    from pmwm_pin.outputs.bundle import MJCF_NAME, export

    bundle = export(config.design, folder / "bundle")

    def make(robot, q, v):
        return MujocoEngine(robot, q, v, path=bundle / MJCF_NAME)
    return make


def check_stability(spectrum: control.Spectrum, gains: control.Gains) -> None:
    """Refuse gains that make the sampled loop unstable (see the module doc)."""
    if not spectrum.stable:
        raise InvalidInput("gains", f"bandwidth {gains.bandwidth:g} Hz, damping "
                           f"{gains.damping:g}, sample rate {gains.sample_rate:g} Hz make the "
                           "loop unstable: its largest eigenvalue has the real part "
                           f"{spectrum.max_real_part:+.4g} 1/s (at t = "
                           f"{spectrum.worst_at:g} s)")


def simulate(robot, config: SimulationConfig, *, progress: bool = False) -> SimulationResult:
    """Run ``config`` on ``robot`` (a model of ``config.design``); see the module doc.

    Raises:
        InvalidInput: a bad reference, a duration beyond it, gains that destabilise the loop.
    """
    if config.engine == "mujoco" and getattr(robot, "identified", None) is not None:
        raise InvalidInput("engine", "mujoco runs the exported MJCF of the drawing: an "
                           "identified robot runs in the pinocchio engine")
    ref = reference_of(robot, config)
    ctrl = control.Controller(robot, config.controller, config.gains, ref)
    rate = config.gains.sample_rate
    n = int(round(config.duration * rate))
    times = np.arange(n + 1) / rate
    at = (0.0,) if ref.kind == "hold" else tuple(np.linspace(0.0, times[-1], LINEARISED))
    spectrum = control.closed_loop_spectrum(robot, ctrl, PinocchioEngine, at=at)
    check_stability(spectrum, config.gains)
    ref.prepare(times)
    with tempfile.TemporaryDirectory(prefix="pmwm-simulate-") as tmp:
        make = _engine_factory(robot, config, Path(tmp))
        q, v = ref.start()
        return _run(robot, config, ctrl, ref, make(robot, q, v), times, spectrum, progress)


def _run(robot, config, ctrl, ref, engine, times, spectrum, progress) -> SimulationResult:
    from tqdm import tqdm

    n = len(times)
    a, tcp, efforts = np.full((n, 6), np.nan), np.full((n, 3), np.nan), np.zeros((n, 6))
    tcp_ref = ref.tcp(times)
    period, diverged = 1.0 / config.gains.sample_rate, None
    for k in tqdm(range(n), desc=f"simulate ({engine.name})", unit="sample", leave=False,
                  disable=not progress):
        q, v = engine.state()
        a[k], tcp[k] = robot.joints_from_q(q)[ACTUATED_COLUMNS], engine.tcp()
        if not (np.isfinite(v).all() and np.linalg.norm(tcp[k] - tcp_ref[k]) < DIVERGED):
            diverged = float(times[k])
            break
        efforts[k] = ctrl(float(times[k]), q, v)
        if k < n - 1:
            engine.advance(efforts[k], ref.wrench(float(times[k])), period)
    last = n if diverged is None else k + 1
    a_ref = ref.sampled(times[:last])[0]
    return SimulationResult(config, times[:last], a[:last], a_ref, tcp[:last],
                            tcp_ref[:last], efforts[:last], spectrum, ctrl, ref, diverged)


def path_distance(points: np.ndarray, path: np.ndarray, *, window: int = 400) -> np.ndarray:
    """(N,) the distance [m] of each point to the polyline ``path`` (M, 3).

    Point k is measured against the segments of ``path`` within ``window`` samples of its
    own index (a tracking lag of up to ``window`` samples); a single-point path is a point.
    """
    n = len(points)
    if len(path) < 2:
        return np.linalg.norm(points - path[:1], axis=1)
    start, seg = path[:-1], np.diff(path, axis=0)
    length2 = np.maximum((seg * seg).sum(axis=1), 1e-300)
    out = np.empty(n)
    for k in range(n):
        lo, hi = max(0, k - window), min(len(seg), k + window + 1)
        rel = points[k] - start[lo:hi]
        s = np.clip((rel * seg[lo:hi]).sum(axis=1) / length2[lo:hi], 0.0, 1.0)
        out[k] = np.sqrt(((rel - s[:, None] * seg[lo:hi]) ** 2).sum(axis=1).min())
    return out
