"""meshcat scenes of the PMWM: the robot, its loops, the desired cylinder, workspace and path.

:class:`Viewer` owns a meshcat server process (started by ``meshcat.Visualizer()``, no
browser needed) and shuts it down in :meth:`Viewer.close` (also on ``with`` exit). Objects are
placed in the base frame {0}; the scene root shows {0} as mounted in the world: the base is
tilted by ``mount_tilt`` and z_W, which points into the work, is drawn downward.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmwm_pin.model import collision
from pmwm_pin.task import DEFAULT_TASK

ROOT = "pmwm"


def _hex_to_rgb(colour: str) -> tuple[float, float, float]:
    return tuple(int(colour[i:i + 2], 16) / 255 for i in (1, 3, 5))


class Viewer:
    """A meshcat scene of a :class:`pmwm_pin.Robot`.

    Args:
        robot: the loaded robot.
        zmq_url: connect to a running meshcat server instead of starting one.

    Attributes:
        url: the address to open in a browser.
        meshcat: the ``meshcat.Visualizer``.
    """

    def __init__(self, robot, *, zmq_url: str | None = None):
        import meshcat
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = robot
        self.meshcat = meshcat.Visualizer(zmq_url=zmq_url) if zmq_url else meshcat.Visualizer()
        self._owns_server = zmq_url is None
        self._viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
        self._viz.initViewer(viewer=self.meshcat)
        self._viz.loadViewerModel(rootNodeName=f"{ROOT}/robot")
        # {0} in the world, drawn with z_W pointing down: T = Rx(π) · R_W0, lifted so that
        # the tool centre point at q0 touches the floor grid (the work)
        r_w0 = pin.utils.rotate("y", -robot.design.mount_tilt)
        height = float((r_w0 @ robot.tool_placement(robot.q0).translation)[2])
        view = pin.SE3(pin.utils.rotate("x", math.pi) @ r_w0, np.array([0.0, 0.0, height]))
        self.meshcat[ROOT].set_transform(view.homogeneous)
        self.meshcat["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.meshcat["/Background"].set_property("bottom_color", [0.85, 0.86, 0.88])
        self.look_at(np.array([0.0, 0.0, 0.55 * height]),
                     np.array([1.15 * height, 0.95 * height, 0.35 * height]))
        self.q = robot.q0.copy()
        self.display(self.q)

    @property
    def url(self) -> str:
        """The web address of the scene."""
        return self.meshcat.url()

    def look_at(self, target: np.ndarray, offset: np.ndarray) -> None:
        """Orbit the camera around ``target`` from ``target + offset`` (scene axes, z up) [m]."""
        self.meshcat["/Cameras/default"].set_transform(
            pin.SE3(np.eye(3), np.asarray(target, float)).homogeneous)
        x, y, z = (float(v) for v in offset)
        # the camera's parent is rotated to three.js' y-up axes: (x, y, z) -> (x, z, -y)
        self.meshcat["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    # ------------------------------------------------------------------ robot
    def display(self, q: np.ndarray) -> None:
        """Show the robot at configuration ``q`` (closed loops expected, not enforced)."""
        self.q = np.asarray(q, dtype=float).copy()
        self._viz.display(self.q)

    def _visual_nodes(self) -> list[tuple[str, int]]:
        vm = self.robot.visual_model
        return [(self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL), g.parentFrame)
                for g in vm.geometryObjects]

    def highlight_collisions(self, q: np.ndarray | None = None,
                             colour: Sequence[float] = (1.0, 0.0, 1.0, 1.0)) -> list:
        """Colour the bodies that collide at ``q`` (default: the shown one); returns the pairs."""
        q = self.q if q is None else np.asarray(q, float)
        r = self.robot
        contacts = collision.contacts(r.model, r.data, r.collision_model, r.collision_data,
                                      r.check_q(q))
        links = {c.link1 for c in contacts} | {c.link2 for c in contacts}
        for node, frame in self._visual_nodes():
            if self.robot.model.frames[frame].name in links:
                self.meshcat[node].set_property("color", list(colour))
        return contacts

    # ------------------------------------------------------------------ extras
    def show_closure_frames(self, scale: float = 0.08) -> None:
        """Triads at both frames of every loop closure (leg end and platform side)."""
        import meshcat.geometry as g

        model, data = self.robot.model, self.robot.data
        pin.framesForwardKinematics(model, data, self.q)
        for loop in self.robot.closures.loops:
            for side, name in (("leg", loop.frame1), ("platform", loop.frame2)):
                node = self.meshcat[f"{ROOT}/closures/{loop.name}/{side}"]
                node.set_object(g.triad(scale if side == "leg" else 1.5 * scale))
                node.set_transform(data.oMf[model.getFrameId(name)].homogeneous)

    def show_cylinder(self, depth: float, *, radius: float = DEFAULT_TASK.radius,
                      height: float = DEFAULT_TASK.height,
                      colour: Sequence[float] = (0.1, 0.1, 0.1), opacity: float = 0.25) -> None:
        """The desired cylinder (axis z0) centred at depth ``depth`` [m]."""
        import meshcat.geometry as g

        node = self.meshcat[f"{ROOT}/desired_cylinder"]
        material = g.MeshLambertMaterial(color=_rgb_int(colour), opacity=opacity,
                                         transparent=True)
        node.set_object(g.Cylinder(height, radius), material)
        # meshcat cylinders are along y: turn y onto z0
        node.set_transform(pin.SE3(pin.utils.rotate("x", math.pi / 2),
                                   np.array([0.0, 0.0, depth])).homogeneous)

    def show_points(self, name: str, points: np.ndarray, colours: np.ndarray,
                    size: float = 0.012) -> None:
        """A point cloud in {0}: ``points`` (N, 3) [m], ``colours`` (N, 3) in [0, 1]."""
        import meshcat.geometry as g

        self.meshcat[f"{ROOT}/{name}"].set_object(g.PointCloud(
            np.asarray(points, float).T, np.asarray(colours, float).T, size=size))

    def show_workspace(self, sweep, *, colour_by: str = "binding",
                       size: float = 0.015) -> None:
        """The feasible points of a :func:`pmwm_pin.analysis.workspace.sweep`.

        ``colour_by``: ``"binding"`` (constraint family colours of the figures) or
        ``"singularity"`` (the smaller scaled σ_min, dark red small to yellow large).
        """
        from pmwm_pin.exceptions import InvalidInput
        from pmwm_pin.outputs.legend import BINDING_GROUPS, GROUP_OF

        feasible = sweep.feasible
        pts = sweep.points[feasible]
        ev = sweep.evaluation
        if colour_by == "binding":
            palette = np.array([_hex_to_rgb(c) for _, c in BINDING_GROUPS])
            colours = palette[GROUP_OF[ev.binding[feasible]]]
        elif colour_by == "singularity":
            s = np.minimum(ev.sigma_parallel, ev.sigma_wrist)[feasible]
            t = np.clip(s / max(float(s.max(initial=0.0)), 1e-12), 0, 1)[:, None]
            colours = (1 - t) * np.array([0.5, 0.0, 0.0]) + t * np.array([1.0, 0.9, 0.1])
        else:
            raise InvalidInput("colour_by", f"{colour_by!r} is not 'binding' or 'singularity'")
        self.show_points("workspace", pts, colours, size=size)

    def show_path(self, points: np.ndarray, colour: Sequence[float] = (0.8, 0.0, 0.0)) -> None:
        """A polyline through ``points`` (N, 3) in {0} (e.g. the tool path)."""
        import meshcat.geometry as g

        self.meshcat[f"{ROOT}/path"].set_object(g.Line(
            g.PointsGeometry(np.asarray(points, float).T),
            g.LineBasicMaterial(color=_rgb_int(colour), linewidth=2)))

    # ------------------------------------------------------------------ motion
    def animate(self, qs: np.ndarray, *, fps: float = 30.0, repetitions: int = 1,
                play: bool = True) -> None:
        """Load an animation of the configurations ``qs`` (N, nq) into the scene.

        It is kept by :meth:`static_html`. Every frame sets the placement of every visual body.
        """
        import meshcat.animation as ma

        model, data = self.robot.model, self.robot.data
        vm, vd = self.robot.visual_model, self.robot.visual_data
        nodes = self._visual_nodes()
        anim = ma.Animation(default_framerate=fps)
        for k, q in enumerate(np.asarray(qs, float)):
            pin.forwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, vm, vd)
            with anim.at_frame(self.meshcat, k) as frame:
                for i, (node, _) in enumerate(nodes):
                    frame[node].set_transform(vd.oMg[i].homogeneous)
        self.meshcat.set_animation(anim, play=play, repetitions=repetitions)

    def play(self, qs: np.ndarray, *, fps: float = 30.0, loop: bool = True) -> None:
        """Show ``qs`` frame by frame at ``fps`` until the end (or, with ``loop``, forever).

        Stops cleanly on KeyboardInterrupt (Ctrl-C).
        """
        import time

        period = 1.0 / fps
        try:
            while True:
                for q in qs:
                    self.display(q)
                    time.sleep(period)
                if not loop:
                    break
        except KeyboardInterrupt:
            pass

    def static_html(self) -> str:
        """A self-contained HTML page of the scene (animations included)."""
        return self.meshcat.static_html()

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` atomically."""
        from pmwm_pin.support.files import write_atomic

        return write_atomic(path, self.static_html())

    # ------------------------------------------------------------------ lifetime
    @property
    def server_process(self):
        """The meshcat server process this viewer started (None if it connected to one)."""
        return self.meshcat.window.server_proc if self._owns_server else None

    def close(self) -> None:
        """Stop the meshcat server this viewer started and wait for it to exit."""
        proc = self.server_process
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except Exception:
                proc.kill()
                proc.wait(timeout=5)

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _rgb_int(colour: Sequence[float]) -> int:
    r, g, b = (int(round(255 * c)) for c in colour[:3])
    return (r << 16) | (g << 8) | b


def screw_motion_scene(robot, *, depth: float | None = None, samples: int = 121,
                       cylinder: bool = True, frames: bool = False, workspace=None,
                       colour_by: str = "binding",
                       collisions: bool = False) -> tuple[Viewer, np.ndarray]:
    """A viewer with the screw motion at the working depth loaded as an animation.

    Returns the viewer and the closed configurations of the motion. ``depth`` defaults to the
    working depth of the desired fit (mid-stroke when the design does not meet it).
    ``workspace``: a sweep to show as points coloured by ``colour_by``; ``collisions``:
    highlight the bodies that collide at the first frame.
    """
    from pmwm_pin.analysis.screw import screw_motion
    from pmwm_pin.analysis.workspace import working_depth

    if depth is None:
        depth = working_depth(robot)
        depth = robot.design.mid_depth if depth is None else depth
    motion = screw_motion(robot, depth, samples=samples)
    viewer = Viewer(robot)
    viewer.display(motion.q[0])
    if cylinder:
        viewer.show_cylinder(depth)
    if frames:
        viewer.show_closure_frames()
    if workspace is not None:
        viewer.show_workspace(workspace, colour_by=colour_by)
    if collisions:
        viewer.highlight_collisions()
    from pmwm_pin.task import working_rotation

    d = robot.design
    z3 = motion.points / np.linalg.norm(motion.points, axis=1, keepdims=True)
    tcp = motion.points + (d.d4 + d.d5) * z3 + d.d6 * working_rotation()[:, 2]
    viewer.show_path(tcp)
    viewer.animate(motion.q, fps=30.0, repetitions=1000)
    return viewer, motion.q
