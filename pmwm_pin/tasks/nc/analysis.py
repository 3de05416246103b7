"""A tool path on a design: placement, every point solved and checked, timing, the results.

Placement (docs/conventions.md, workpiece frame {P}): x_P = x_W, y_P = -y_W, z_P = -z_W, so
R_0P = Ry(mount_tilt) · diag(1, -1, -1) in {0}. Program zero sits at the TCP of the working
placement, moved by ``origin`` [m, along {P}]; ``rotate`` [rad] turns the part about z_P. The
tool axis z6 is -z_P for a 3-axis program (the working orientation); a CAM axis tilts the
working orientation by the smallest rotation onto it, so the tool roll keeps its working
value; the wrist branch nearest to the working solution is taken.

Every point is solved by the batched closed-form inverse kinematics and checked against
every joint range, both singularity thresholds (σ_min of ∂l/∂O3, and of the wrist) and
self-collision (coal). A failure names the program line, its N word, the constraint that
binds and by how much.

Timing: the programmed time runs the feeds at F and the rapids at the task's ``rapid``; the
achievable one is :mod:`.timing`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pmwm_pin.model.joints import (
    ACTUATED_COLUMNS,
    ACTUATED_NAMES,
    COLUMN,
    JOINT_NAMES,
    SERIAL_COLUMNS,
)
from pmwm_pin.model.position import inverse_kinematics
from pmwm_pin.model.statics import actuator_efforts_at
from pmwm_pin.task import DEFAULT_TASK, Task, working_rotation
from pmwm_pin.tasks.nc.law import TimeLaw, point_rates
from pmwm_pin.tasks.nc.timing import time_path
from pmwm_pin.tasks.nc.toolpath import ToolPath, feed_wrenches


def workpiece_rotation(design, rotate: float = 0.0) -> np.ndarray:
    """R_0P (3, 3) of the workpiece frame {P} in {0}, the part turned by ``rotate`` about z_P."""
    c, s = math.cos(design.mount_tilt), math.sin(design.mount_tilt)
    ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    cz, sz = math.cos(rotate), math.sin(rotate)
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return ry @ np.diag([1.0, -1.0, -1.0]) @ rz


#: 1 + cos of the angle under which two axes count as opposite in :func:`_onto`
ANTIPARALLEL = 1e-9


def _onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Smallest rotations (N, 3, 3) taking unit vectors a (3,) onto b (N, 3) (Rodrigues).

    Where b is opposite a (within :data:`ANTIPARALLEL`) no rotation is the smallest: a half
    turn about a fixed axis perpendicular to a, then the small rotation from -a onto b.
    """
    v = np.cross(a, b)
    c = b @ a
    vx = np.zeros((len(b), 3, 3))
    vx[:, 0, 1], vx[:, 0, 2], vx[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    vx[:, 1, 0], vx[:, 2, 0], vx[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(c > -1 + ANTIPARALLEL, 1.0 / (1.0 + c), 0.0)
    out = np.eye(3)[None] + vx + vx @ vx * k[:, None, None]
    opposite = c <= -1 + ANTIPARALLEL  # no unique smallest rotation: a half turn
    if opposite.any():
        e = np.eye(3)[int(np.argmin(np.abs(a)))]  # the base axis least along a
        u = np.cross(a, e)
        u /= np.linalg.norm(u)
        turn = 2 * np.outer(u, u) - np.eye(3)  # half turn about u, perpendicular to a
        out[opposite] = _onto(-a, b[opposite]) @ turn
    return out


@dataclass
class NcResult:
    """The analysis of a tool path on a design (SI units, base frame {0})."""

    path: ToolPath
    positions: np.ndarray  # (N, 3) TCP in {0}
    rotations: np.ndarray  # (N, 3, 3) R06
    joints: np.ndarray  # (N, 24)
    q: np.ndarray  # (N, nq)
    clearance: np.ndarray  # (N,) smallest margin (m or rad, or σ below threshold)
    failures: list[dict] = field(default_factory=list)
    collisions: int = 0
    min_sigma: float = math.nan
    programmed_time: float = math.nan
    cycle_time: float | None = None
    times: np.ndarray | None = None  # (N,) when the TCP reaches each point [s]
    law: TimeLaw | None = None  # the time law (None: not timed, or a path of one point)
    feed_limited: float = 0.0  # share of the path where F, not the actuators, sets the speed
    actuator_limited_lines: list[int] = field(default_factory=list)  # lines slower than F
    slow_runs: list[dict] = field(default_factory=list)  # runs of them: share of F, cause
    loads: dict = field(default_factory=dict)  # peaks of efforts and deflection, with lines
    deflection: np.ndarray | None = None  # (N,) |TCP deflection| under the process wrench [m]
    effort_points: np.ndarray | None = None  # (M,) indices of the points the efforts are at
    efforts: np.ndarray | None = None  # (M, 6) leg forces [N] and wrist torques [N·m] there
    task: Task = DEFAULT_TASK  # the settings it was analysed with (rapid, threshold, collision)

    @property
    def reachable(self) -> bool:
        """Whether the robot can run the whole path."""
        return not self.failures

    def summary(self) -> dict:
        """``summary.json``'s content."""
        return {"program": self.path.source, "moves": self.path.moves,
                "points": len(self.positions), "reachable": self.reachable,
                "failures": self.failures, "cycle_time_s": self.cycle_time,
                "programmed_time_s": self.programmed_time, "min_sigma": self.min_sigma,
                "collisions": self.collisions, "feed_limited_share": self.feed_limited,
                "actuator_limited_lines": self.actuator_limited_lines,
                "slower_than_programmed": self.slow_runs,
                "peak_leg_force_N": self.loads.get("peak_leg_force_N"),
                "max_deflection_m": self.loads.get("max_deflection_m"),
                "loads": self.loads, "task": self.task.as_json()}


def _place(robot, path: ToolPath, origin: np.ndarray, rotate: float):
    """TCP positions and rotations in {0}, and the actuated coordinates at program zero.

    The part is turned by ``rotate`` about z_P, then moved by ``origin`` along {P}'s own
    (unturned) axes.
    """
    r0p = workpiece_rotation(robot.design, rotate)
    home = program_zero(robot)
    positions = (home.translation + origin @ workpiece_rotation(robot.design).T
                 + path.points @ r0p.T)
    base = working_rotation()
    rotations = _onto(base[:, 2], path.axes @ r0p.T) @ base
    return positions, rotations, inverse_kinematics(robot, home).a


def program_zero(robot):
    """The TCP of the working placement on the drawing (an SE3 in {0}): the program's zero.

    A calibrated robot's own working placement puts its tool elsewhere by its wrist lengths'
    deviations; the part stays where it is clamped, so its zero is the drawing's TCP there.
    """
    import pinocchio as pin

    from pmwm_pin.model.backends import FloatMath
    from pmwm_pin.model.equations import Geometry, tcp

    home = robot.tool_placement(robot.q0)
    if robot.calibration is None:
        return home
    s = robot.joints_from_q(robot.q0)[SERIAL_COLUMNS] + np.r_[0.0, 0.0, 0.0,
                                                               robot.geometry.zeros]
    position, _ = tcp(FloatMath, Geometry.from_design(robot.design), *s.tolist())
    return pin.SE3(home.rotation, np.array(position))


def _failures(robot, path: ToolPath, joints, violated, par, wrist, hit, threshold) -> list[dict]:
    """The first failing constraint of each failing line, with the worst excess on it."""
    best: dict[int, tuple[float, dict]] = {}  # line -> (excess, entry), in order of lines met
    failing = violated.any(axis=1) | (par < threshold) | (wrist < threshold) | hit
    for k in np.flatnonzero(failing):
        name, excess, unit = _failure_at(robot, joints[k], violated[k], par[k], wrist[k],
                                         hit[k], threshold)
        line = int(path.line[k])
        if line in best and best[line][0] >= excess:
            continue
        best[line] = (excess, {"line": line, "n": str(path.n[k]) or None, "joint": name,
                               "excess": excess if math.isfinite(excess) else None,
                               "unit": unit})
    return [entry for _, entry in best.values()]


def _failure_at(robot, joints, violated, par, wrist, hit, threshold) -> tuple[str, float, str]:
    """What fails at one point: a joint range (the worst), self-collision, or a singularity."""
    if violated.any():
        lo, hi = robot.lower, robot.upper
        j = int(np.argmax(violated * np.maximum(joints - hi, lo - joints)
                          + np.where(np.isnan(joints), np.inf, 0.0)))
        v = joints[j]
        side = "upper" if v > hi[j] else "lower"
        excess = float(v - hi[j] if side == "upper" else lo[j] - v)
        return f"{JOINT_NAMES[j]} {side}", excess, \
            "m" if JOINT_NAMES[j].endswith("_slide") else "rad"
    if hit:
        return "self-collision", 0.0, ""
    which = "parallel" if par < threshold else "wrist"
    return f"{which} singularity", float(threshold - min(par, wrist)), "σ"


#: The steps of :func:`analyse`, for a progress bar (a path that cannot run skips the last two)
STEPS = ("solve and check", "time", "loads")


def _advance(bar, step: str | None) -> None:
    """Count a step of ``bar`` (a tqdm bar, or None) done, and name the next one."""
    if bar is not None:
        bar.update()
        if step:
            bar.set_postfix_str(step)


def analyse(robot, path: ToolPath, *, origin=(0.0, 0.0, 0.0), rotate: float = 0.0,
            task: Task = DEFAULT_TASK, wrench=None, bar=None) -> NcResult:
    """Place ``path`` on ``robot``, solve and check every point, time the path, load it.

    ``task``: its ``rapid`` speed, ``collision`` switch and ``sigma_threshold``. ``wrench``:
    the process wrench [F; M] the tool applies to the work on feed moves, in the tool frame
    (default the task's push along the tool axis). ``bar``: a tqdm bar advanced once per
    step of :data:`STEPS` (the steps a path skips count as done, its total stays).
    """
    if bar is not None:
        bar.set_postfix_str(STEPS[0])
    res = _checked(robot, path, np.asarray(origin, float), rotate, task)
    _advance(bar, STEPS[1] if res.reachable else None)
    done = 1
    if res.reachable:
        w = np.array([0.0, 0.0, task.force, 0.0, 0.0, 0.0] if wrench is None else wrench,
                     float)
        timed = time_path(robot, res, task.rapid, w)
        _advance(bar, STEPS[2] if timed else None)
        done += 1
        if timed:
            _loads(robot, res, w)
            _advance(bar, None)
            done += 1
        else:
            res.failures = _effort_failures(robot, res, w)
    if bar is not None and done < len(STEPS):  # skipped steps count as done: the total stays
        bar.set_postfix_str(f"{', '.join(STEPS[done:])} skipped")
        bar.update(len(STEPS) - done)
    return res


def _checked(robot, path: ToolPath, origin: np.ndarray, rotate: float, task: Task) -> NcResult:
    """The path placed, every point solved and checked (ranges, singularity, collision)."""
    from pmwm_pin.analysis.workspace import Problem, point_measures
    from pmwm_pin.analysis.workspace.measures import PARALLEL
    from pmwm_pin.model.collision import in_collision_batch
    from pmwm_pin.model.position import inverse_kinematics_batch

    positions, rotations, start = _place(robot, path, origin, rotate)
    ik = inverse_kinematics_batch(robot, positions, rotations,
                                  previous=np.tile(start, (len(positions), 1)))
    joints = ik.joints
    t1, t2, t3 = (joints[:, COLUMN[n]] for n in ("central_ux", "central_uy", "central_slide"))
    o3 = t3[:, None] * np.column_stack([np.sin(t2), -np.sin(t1) * np.cos(t2),
                                        np.cos(t1) * np.cos(t2)])
    prob = Problem.from_robot(robot, sigma_threshold=task.sigma_threshold)
    with np.errstate(all="ignore"):
        par = np.nan_to_num(point_measures(prob, o3.T.copy())[PARALLEL], nan=0.0)
        wrist = np.sqrt(np.maximum(1.0 - np.abs(np.cos(joints[:, COLUMN["wrist_pitch"]])), 0))
    q = robot.q_from_joints(np.nan_to_num(joints))
    hit = np.zeros(len(q), bool)
    if task.collision and ik.reachable.any():
        hit[ik.reachable] = in_collision_batch(robot, q[ik.reachable])
    failures = _failures(robot, path, joints, ik.violated, par, wrist, hit,
                         task.sigma_threshold)
    margin = np.minimum(joints - robot.lower, robot.upper - joints).min(axis=1)
    return NcResult(path, positions, rotations, joints, q, np.nan_to_num(margin, nan=-np.inf),
                    failures, int(hit.sum()), float(np.min(np.minimum(par, wrist))),
                    path.programmed_time(task.rapid), task=task)


def process_wrenches(res: NcResult, wrench_tool: np.ndarray) -> np.ndarray:
    """(N, 6) the process wrench [F; M] at every point, in base axes.

    ``wrench_tool`` (tool frame) turned by R06 on feed moves; zero on rapids.
    """
    return feed_wrenches(res.rotations, res.path.rapid, wrench_tool)


def _effort_failures(robot, res: NcResult, wrench_tool: np.ndarray) -> list[dict]:
    """Why no timing exists: the lines whose push exceeds an actuator's effort limit.

    The push alone, at rest; the largest excess on each line, or one entry naming the timing.
    """
    path = res.path
    tau = actuator_efforts_at(robot, res.q, process_wrenches(res, wrench_tool))
    limit = np.abs(robot.model.effortLimit[robot.v_index[ACTUATED_COLUMNS]])
    excess = np.abs(tau) - limit
    out: dict[int, dict] = {}
    for k in np.flatnonzero((excess > 0).any(axis=1)):
        j = int(np.argmax(excess[k]))
        line = int(path.line[k])
        if line not in out or out[line]["excess"] < excess[k, j]:
            out[line] = {"line": line, "n": str(path.n[k]) or None,
                         "joint": f"{ACTUATED_NAMES[j]} effort", "excess": float(excess[k, j]),
                         "unit": "N" if j < 3 else "N·m"}
    return list(out.values()) or [{"line": int(path.line[0]), "n": None,
                                   "joint": "time parameterisation (no feasible timing)",
                                   "excess": None, "unit": ""}]


#: points of the elastic model at once in :func:`_loads` (its matrices take ~4 kB a point)
LOAD_CHUNK = 20_000


def _loads(robot, res: NcResult, wrench_tool: np.ndarray, samples: int = 400) -> None:
    """Efforts (process, gravity, inertia) and the TCP deflection along the timed path.

    The deflection and the contour error (its part across the path) come from the elastic
    model at every point; the efforts from the closed chain's inverse dynamics at up to
    ``samples`` points evenly spread over the path, with the rates and accelerations of the
    timed path.
    """
    from pmwm_pin.analysis.dynamics import complete_motion, inverse_dynamics
    from pmwm_pin.analysis.stiffness import Materials, compliance
    from pmwm_pin.model.drives import peak_motor_torques

    path = res.path
    w = process_wrenches(res, wrench_tool)
    materials = Materials.for_design(robot.design)
    defl = np.empty((len(res.joints), 3))
    for s in range(0, len(defl), LOAD_CHUNK):  # the elastic model's matrices chunk by chunk
        part = slice(s, s + LOAD_CHUNK)
        comp = compliance(robot.geometry, res.joints[part], materials)
        defl[part] = np.einsum("nij,nj->ni", comp.C, w[part])[:, :3]
    tangent = (np.gradient(res.positions, axis=0) if len(res.positions) > 1
               else np.zeros_like(res.positions))
    norm = np.linalg.norm(tangent, axis=1)
    tangent = np.divide(tangent, norm[:, None], out=np.zeros_like(tangent),
                        where=norm[:, None] > 0)
    across = defl - np.sum(defl * tangent, axis=1)[:, None] * tangent
    res.deflection = np.linalg.norm(defl, axis=1)
    contour = np.linalg.norm(across, axis=1)
    kept, rates, accel = point_rates(res.law, len(res.positions))
    picks = np.unique(np.linspace(0, len(kept) - 1, min(samples, len(kept))).astype(int))
    efforts = np.array([inverse_dynamics(robot, complete_motion(robot, res.q[kept[i]],
                                                                rates[i], accel[i]),
                                         wrench=w[kept[i]]).efforts for i in picks])
    at = kept[picks]
    res.effort_points, res.efforts = at, efforts
    legs = np.abs(efforts[:, :3]).max(axis=1)
    motors = peak_motor_torques(robot.design, efforts)  # dynamic: inertia and gravity in
    kd, kc, kf = int(np.argmax(res.deflection)), int(np.argmax(contour)), int(np.argmax(legs))
    res.loads = {"peak_leg_force_N": float(legs[kf]), "peak_leg_force_line": int(path.line[at[kf]]),
                 "peak_leg_motor_torque_Nm": float(motors[:3].max()),
                 "peak_wrist_motor_torque_Nm": float(motors[3:].max()),
                 "max_deflection_m": float(res.deflection[kd]),
                 "max_deflection_line": int(path.line[kd]),
                 "max_contour_error_m": float(contour[kc]),
                 "max_contour_error_line": int(path.line[kc]), "effort_samples": len(picks)}
