"""An MJCF model of a design for MuJoCo, compiled from the bundle's URDF by MuJoCo itself.

MuJoCo reads the URDF (bodies, joints, ranges, masses, inertias, collision primitives); this
module adds what URDF cannot say:

- bodies kept as the URDF has them (``fusestatic`` off), inertias from the URDF (not from
  the geometry), visual meshes dropped;
- the three loops as 6D ``weld`` equalities between sites at ``leg{i}_end`` and
  ``platform_p{i}``, stiff enough to hold the chain: ``solref`` = :data:`SOLREF`, ``solimp`` =
  :data:`SOLIMP` (docs/simulation.md gives what they hold);
- MuJoCo's world is the description's root ``ground`` (z up, the mount tilt in the fixed
  placement of ``base_link`` under it), so that MuJoCo's own gravity, -9.81 m/s² along z,
  is the PMWM's (+9.81 along z_W); positions in the base frame {0} are those relative to the
  body ``base_link`` (:func:`in_base`). MuJoCo's URDF reader drops the leaf link ``world``;
- the collision shapes Pinocchio has: the links the URDF marks with
  ``<collision_checking><capsule>`` (actuator tubes, rods, central axis) collide as capsules
  of the cylinder's radius and half-length, as in Pinocchio, the rest as cylinders;
- the drive trains: each actuated joint's ``armature`` is its rotor's reflected inertia
  (:func:`pmwm_pin.model.drives.reflected_inertias`); a motor on each (``<joint>_motor``,
  unit gear: ctrl is the leg force [N] or the wrist torque [N·m], force range the drive's
  effort limit, actuator group 0) and a position servo on each (``<joint>_servo``, group
  1: ctrl is the joint's target [m, rad], ``kp``/``kv`` the PD gains of
  :class:`pmwm_pin.analysis.control.Controller` for the default
  :class:`~pmwm_pin.analysis.control.Gains` at ``q0``, the same force range). The keyframe
  ``q0`` sets the motors to 0 and the servos' targets to its joint values plus gravity over
  kp (:func:`servo_targets`: a servo has no gravity compensation), so that
  ``mj_resetDataKeyframe`` and ``mj_step`` hold the robot at ``q0`` with no Python. pmwm's
  own simulation disables the servo group (:data:`SERVO_GROUP`) and drives the motors;
- the time step :data:`TIMESTEP` (the welds' time constant over eight) and MuJoCo's RK4
  integrator: under the 10 kN push switched on at once, its TCP follows the rigid Pinocchio
  engine to 1.4 µm where the default Euler integrator parts by 25 µm;
- contacts of the SRDF's disabled pairs excluded;
- a keyframe ``q0`` at the closed working placement (or the SRDF's reference ``q0`` for a
  design that does not meet the desired workspace); the TCP is the body ``tool``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pmwm_pin.design.parameters import Design
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES, JOINT_NAMES

SOLREF = (0.004, 1.0)  #: weld time constant [s] and damping ratio
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)  #: weld impedance: near-hard constraints
GRAVITY = (0.0, 0.0, -9.81)  #: MuJoCo's gravity in its world, the ``ground`` frame (z up) [m/s²]
TIMESTEP = 5e-4  #: MuJoCo's time step [s]
SERVO_GROUP = 1  #: the actuator group of the position servos (the motors are group 0)
LOOPS = tuple((f"leg{i}_end", f"platform_p{i}") for i in (1, 2, 3))


def capsule_links(urdf_xml: str) -> list[str]:
    """The links whose collision cylinders Pinocchio reads as capsules (URDF extension)."""
    root = ET.fromstring(urdf_xml.encode())
    return [e.attrib["name"] for e in root.iter("capsule")]


def in_base(model, data, body: str) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation of MuJoCo body ``body`` in the base frame {0}."""
    base = model.body("base_link").id
    rot0 = data.xmat[base].reshape(3, 3)
    i = model.body(body).id
    return rot0.T @ (data.xpos[i] - data.xpos[base]), rot0.T @ data.xmat[i].reshape(3, 3)


def _disabled_pairs(srdf_xml: str) -> list[tuple[str, str]]:
    root = ET.fromstring(srdf_xml.encode())
    return [(e.attrib["link1"], e.attrib["link2"]) for e in root.iter("disable_collisions")]


def mujoco_module():
    """MuJoCo, imported without its OpenGL context unless ``MUJOCO_GL`` says otherwise.

    pmwm renders nothing with MuJoCo, and the context's GLFW loader starts a Python child to
    read GLFW's version: a Ctrl-C to the terminal's process group hit that child in its
    start-up, which printed Python's fatal error beside pmwm's one line (found by the signal
    tests). The environment is as it was afterwards; a process that imported MuJoCo this way
    has no rendering context (import mujoco first, or set ``MUJOCO_GL``, to render).
    """
    unset = "MUJOCO_GL" not in os.environ
    if unset:
        os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco
    finally:
        if unset:
            del os.environ["MUJOCO_GL"]
    return mujoco


def build_spec(design: Design, urdf_path: str | os.PathLike, srdf_xml: str):
    """The ``mujoco.MjSpec`` of the design (see the module doc)."""
    mujoco = mujoco_module()

    from pmwm_pin.analysis.workspace import working_placement
    from pmwm_pin.model.core import PmwmModel

    spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.balanceinertia = False
    robot = PmwmModel(design, urdf_xml=Path(urdf_path).read_text(), srdf_xml=srdf_xml,
                      mesh_dir=os.path.dirname(os.path.abspath(urdf_path)))
    working = working_placement(robot)  # the key q0: the working placement, if any
    if working is not None:
        robot.q0 = working
    spec.option.gravity = GRAVITY
    for name in capsule_links(robot.urdf):
        for geom in spec.body(name).geoms:
            geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    for a, b in LOOPS:
        spec.body(a).add_site(name=f"{a}_site")
        spec.body(b).add_site(name=f"{b}_site")
        spec.add_equality(name=f"{a[:4]}_loop", type=mujoco.mjtEq.mjEQ_WELD,
                          objtype=mujoco.mjtObj.mjOBJ_SITE, name1=f"{a}_site",
                          name2=f"{b}_site", solref=list(SOLREF), solimp=list(SOLIMP))
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    servo = _servo(robot)
    _add_drives(spec, robot, servo)
    for a, b in _disabled_pairs(srdf_xml):
        spec.add_exclude(bodyname1=a, bodyname2=b)
    model = spec.compile()
    spec.add_key(name="q0", qpos=qpos_from_q(model, robot, robot.q0).tolist(),
                 ctrl=[0.0] * 6 + servo_targets(robot, robot.q0, servo).tolist())
    return spec


def servo_targets(robot, q: np.ndarray, servo) -> np.ndarray:
    """(6,) the servos' targets that hold the closed configuration ``q`` against gravity.

    A position servo pushes ``kp (target - a)``: to hold at ``a`` it needs the target
    ``a + g_a(q) / kp``, g_a the efforts that hold ``q``, kp the gains of ``servo`` (the
    controller of :func:`_servo`).
    """
    from pmwm_pin.analysis.dynamics import actuated_gravity

    return robot.joints_from_q(q)[ACTUATED_COLUMNS] + actuated_gravity(robot, q) / servo.kp


def _servo(robot):
    """The PD controller whose gains the servos take: default gains, at ``q0``."""
    from pmwm_pin.analysis.control import Controller, Gains
    from pmwm_pin.analysis.references import Hold

    return Controller(robot, "pd", Gains(), Hold(robot, robot.q0))


def _add_drives(spec, robot, servo) -> None:
    """Armature, motors (group 0) and position servos (group 1) of the actuated joints.

    The servos take ``servo``'s gains; the rotors and the limits are the controller's own.
    """
    mujoco = mujoco_module()

    limits = servo.limits
    for k, joint in enumerate(ACTUATED_NAMES):
        spec.joint(joint).armature = float(servo.reflected[k])
    for k, joint in enumerate(ACTUATED_NAMES):
        spec.add_actuator(name=f"{joint}_motor", target=joint, group=0,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT, forcelimited=True,
                          forcerange=[-limits[k], limits[k]])
    lower, upper = robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS]
    for k, joint in enumerate(ACTUATED_NAMES):
        act = spec.add_actuator(name=f"{joint}_servo", target=joint, group=SERVO_GROUP,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT, forcelimited=True,
                                forcerange=[-limits[k], limits[k]], ctrllimited=True,
                                ctrlrange=[lower[k], upper[k]])
        act.set_to_position(kp=float(servo.kp[k]), kv=float(servo.kd[k]))


def qpos_from_q(model, robot, q: np.ndarray) -> np.ndarray:
    """MuJoCo's qpos (its joint order) of a Pinocchio configuration ``q``, by joint name."""
    joints = robot.joints_from_q(q)
    qpos = np.zeros(model.nq)
    for k, name in enumerate(JOINT_NAMES):
        qpos[model.jnt_qposadr[model.joint(name).id]] = joints[k]
    return qpos


def qvel_from_v(model, robot, v: np.ndarray) -> np.ndarray:
    """MuJoCo's qvel of a Pinocchio velocity ``v``, by joint name."""
    qvel = np.zeros(model.nv)
    for k, name in enumerate(JOINT_NAMES):
        qvel[model.jnt_dofadr[model.joint(name).id]] = v[robot.v_index[k]]
    return qvel


def v_from_qvel(model, robot, qvel: np.ndarray) -> np.ndarray:
    """The Pinocchio velocity of MuJoCo's ``qvel``, by joint name."""
    v = np.zeros(robot.model.nv)
    for k, name in enumerate(JOINT_NAMES):
        v[robot.v_index[k]] = qvel[model.jnt_dofadr[model.joint(name).id]]
    return v


def q_from_qpos(model, robot, qpos: np.ndarray) -> np.ndarray:
    """The Pinocchio configuration of MuJoCo's ``qpos``, by joint name."""
    joints = np.array([qpos[model.jnt_qposadr[model.joint(n).id]] for n in JOINT_NAMES])
    return robot.q_from_joints(joints)


def mjcf_xml(design: Design, urdf_path: str | os.PathLike, srdf_xml: str) -> str:
    """The MJCF text of the design (for the bundle's ``pmwm.xml``), numbers to full precision.

    MuJoCo writes 6 significant digits, which opens the loops by micrometres; every number
    of the model is written again from the compiled model (``repr``: round-trip exact).
    """
    spec = build_spec(design, urdf_path, srdf_xml)
    return _full_precision(spec.to_xml(), spec.compile())


def _fmt(values) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(values))


def _full_precision(xml: str, model) -> str:
    root = ET.fromstring(xml)
    for body in root.iter("body"):
        i = model.body(body.get("name")).id
        _set(body, {"pos": model.body_pos[i], "quat": model.body_quat[i]})
        inertial = body.find("inertial")
        if inertial is not None:
            _set(inertial, {"pos": model.body_ipos[i], "quat": model.body_iquat[i],
                            "mass": model.body_mass[i], "diaginertia": model.body_inertia[i]})
    for joint in root.iter("joint"):
        k = model.joint(joint.get("name")).id
        _set(joint, {"pos": model.jnt_pos[k], "axis": model.jnt_axis[k],
                     "range": model.jnt_range[k],
                     "armature": model.dof_armature[model.jnt_dofadr[k]]}, present=True)
    for geom in root.iter("geom"):
        k = model.geom(geom.get("name")).id
        _set(geom, {"pos": model.geom_pos[k], "quat": model.geom_quat[k],
                    "size": model.geom_size[k]}, present=True)
    for act in root.iter("general"):
        k = model.actuator(act.get("name")).id
        _set(act, {"gainprm": model.actuator_gainprm[k], "biasprm": model.actuator_biasprm[k],
                   "forcerange": model.actuator_forcerange[k],
                   "ctrlrange": model.actuator_ctrlrange[k]}, present=True)
    for key in root.iter("key"):
        k = model.key(key.get("name")).id
        _set(key, {"qpos": model.key_qpos[k], "ctrl": model.key_ctrl[k]})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _set(element, values: dict, *, present: bool = False) -> None:
    """Each attribute of ``values`` at full precision.

    With ``present``, only the attributes MuJoCo wrote, with as many numbers as it wrote
    (the rest are its defaults).
    """
    for attr, value in values.items():
        n = len(element.get(attr, "").split()) if present else np.size(value)
        if n:
            element.set(attr, _fmt(np.ravel(value)[:n]))
