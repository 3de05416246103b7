"""An MJCF model of a design for MuJoCo, compiled from the bundle's URDF by MuJoCo itself.

MuJoCo reads the URDF (bodies, joints, ranges, masses, inertias, collision primitives); this
module adds what URDF cannot say:

- bodies kept as the URDF has them (``fusestatic`` off), inertias from the URDF (not from
  the geometry), visual meshes dropped;
- the three loops as 6D ``weld`` equalities between sites at ``leg{i}_end`` and
  ``platform_p{i}``, stiff enough to hold the chain: ``solref`` = :data:`SOLREF`, ``solimp`` =
  :data:`SOLIMP` (a 1 s hold under gravity compensation drifts by about 0.1 µm);
- MuJoCo's world is the description's root ``ground`` (z up, the mount tilt in the fixed
  placement of ``base_link`` under it), so that MuJoCo's own gravity, -9.81 m/s² along z,
  is the PMWM's (+9.81 along z_W); positions in the base frame {0} are those relative to the
  body ``base_link`` (:func:`in_base`). MuJoCo's URDF reader drops the leaf link ``world``;
- the collision shapes Pinocchio has: the links the URDF marks with
  ``<collision_checking><capsule>`` (actuator tubes, rods, central axis) collide as capsules
  of the cylinder's radius and half-length, as in Pinocchio, the rest as cylinders;
- a motor on each actuated joint (``<joint>_motor``, unit gear: ctrl is the leg force [N] or
  the wrist torque [N·m]);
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
from pmwm_pin.model.joints import ACTUATED_NAMES, JOINT_NAMES

SOLREF = (0.004, 1.0)  #: weld time constant [s] and damping ratio
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)  #: weld impedance: near-hard constraints
GRAVITY = (0.0, 0.0, -9.81)  #: MuJoCo's gravity in its world, the ``ground`` frame (z up) [m/s²]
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


def build_spec(design: Design, urdf_path: str | os.PathLike, srdf_xml: str):
    """The ``mujoco.MjSpec`` of the design (see the module doc)."""
    import mujoco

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
    for joint in ACTUATED_NAMES:
        spec.add_actuator(name=f"{joint}_motor", target=joint,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT)
    for a, b in _disabled_pairs(srdf_xml):
        spec.add_exclude(bodyname1=a, bodyname2=b)
    model = spec.compile()
    spec.add_key(name="q0", qpos=qpos_from_q(model, robot, robot.q0).tolist())
    return spec


def qpos_from_q(model, robot, q: np.ndarray) -> np.ndarray:
    """MuJoCo's qpos (its joint order) of a Pinocchio configuration ``q``, by joint name."""
    joints = robot.joints_from_q(q)
    qpos = np.zeros(model.nq)
    for k, name in enumerate(JOINT_NAMES):
        qpos[model.jnt_qposadr[model.joint(name).id]] = joints[k]
    return qpos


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
        body.set("pos", _fmt(model.body_pos[i]))
        body.set("quat", _fmt(model.body_quat[i]))
        inertial = body.find("inertial")
        if inertial is not None:
            inertial.set("pos", _fmt(model.body_ipos[i]))
            inertial.set("quat", _fmt(model.body_iquat[i]))
            inertial.set("mass", _fmt(model.body_mass[i]))
            inertial.set("diaginertia", _fmt(model.body_inertia[i]))
    for joint in root.iter("joint"):
        k = model.joint(joint.get("name")).id
        joint.set("pos", _fmt(model.jnt_pos[k]))
        joint.set("axis", _fmt(model.jnt_axis[k]))
        if joint.get("range") is not None:
            joint.set("range", _fmt(model.jnt_range[k]))
    for geom in root.iter("geom"):
        k = model.geom(geom.get("name")).id
        geom.set("pos", _fmt(model.geom_pos[k]))
        geom.set("quat", _fmt(model.geom_quat[k]))
        n = len(geom.get("size", "").split())
        if n:
            geom.set("size", _fmt(model.geom_size[k][:n]))
    for key in root.iter("key"):
        key.set("qpos", _fmt(model.key_qpos[model.key(key.get("name")).id]))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
