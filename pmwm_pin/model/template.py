"""A loaded model re-dimensioned for another design, without rendering the xacro.

Every PMWM design has the same kinematic tree; a design changes only numbers: joint origins,
joint ranges, inertials and the sizes and places of the collision primitives. Rendering the
xacro and parsing the URDF costs about 60 ms a design, which a design search of thousands
of candidates cannot afford. :func:`redimension` copies the Pinocchio model and collision
model of a loaded *template* and writes the new design's numbers into them.

The numbers are those of ``description/pmwm.urdf.xacro``, written here a second time in
Python (its derived dimensions, its ``cylinder_inertial`` / ``sphere_inertial`` /
``capsule_collision`` macros and its origins), with the same floating-point operations in
the same order. ``tests/test_template.py`` checks, on random designs, that a re-dimensioned
model equals the model built from the rendered xacro in every joint placement, frame
placement, inertia, joint range and collision primitive (to 1e-12), so a change made to the
xacro and not here fails the tests.

Frames and units: as the description's, m, kg, kg m², rad.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from pmwm_pin.design.bodies import collision_shapes, dimensions
from pmwm_pin.design.parameters import LEG_ANGLES, Design

#: Leg mount angles φ_i of the xacro (``phi="0"``, ``"${2 * pi / 3}"``, ``"${4 * pi / 3}"``).


def _cylinder_inertia(m: float, r: float, z0: float, z1: float) -> pin.Inertia:
    """The xacro's ``cylinder_inertial``: a solid cylinder along z from z0 to z1."""
    h = z1 - z0
    side = m * (3 * r * r + h * h) / 12
    return pin.Inertia(m, np.array([0.0, 0.0, 0.5 * (z0 + z1)]),
                       np.diag([side, side, m * r * r / 2]))


def _sphere_inertia(m: float, r: float) -> pin.Inertia:
    """The xacro's ``sphere_inertial``: a solid sphere at the link origin."""
    i = 0.4 * m * r * r
    return pin.Inertia(m, np.zeros(3), np.diag([i, i, i]))


def link_inertias(d: Design) -> dict[str, pin.Inertia]:
    """The inertial of every link that has one, in the link's frame."""
    k = dimensions(d)
    out = {"central_cross": _sphere_inertia(d.m_joint, k["r_joint"]),
           "central_tube": _cylinder_inertia(d.m_central_tube, k["r_ctube"], 0, k["L_ctube"]),
           "platform": _cylinder_inertia(d.m_platform, d.r_P, -k["t_plat"] / 2,
                                         k["t_plat"] / 2),
           "central_rod": _cylinder_inertia(d.m_central_rod, k["r_crod"], -k["L_crod"], 0),
           "wrist_roll_link": _cylinder_inertia(d.m_wrist_roll, k["r_wrist"], k["z_wrist0"],
                                                k["z_wrist0"] + k["L_wrist"]),
           "wrist_pitch_link": _cylinder_inertia(d.m_wrist_pitch, 0.8 * k["r_wrist"],
                                                 -0.4 * k["r_wrist"], 0.4 * k["r_wrist"]),
           "spindle": _cylinder_inertia(d.m_spindle, k["r_spindle"], 0, 0.55 * d.d6)}
    for i in (1, 2, 3):
        for body in ("sphere_x", "sphere_y", "cross", "end"):
            out[f"leg{i}_{body}"] = _sphere_inertia(d.m_joint, k["r_joint"])
        out[f"leg{i}_housing"] = _cylinder_inertia(d.m_housing, k["r_housing"],
                                                   k["s_housing0"], k["L_housing"])
        out[f"leg{i}_rod"] = _cylinder_inertia(d.m_rod, k["r_rod"], -k["L_rod"], 0)
    return out


def joint_ranges(d: Design) -> dict[str, tuple[float, float]]:
    """The range of every joint [m or rad], by joint name."""
    out = {"central_ux": d.central_u_range, "central_uy": d.central_u_range,
           "central_slide": d.central_slide_range, "wrist_roll": d.wrist_roll_range,
           "wrist_pitch": d.wrist_pitch_range, "tool_roll": d.tool_roll_range}
    for i in (1, 2, 3):
        out.update({f"leg{i}_sx": d.spherical_range, f"leg{i}_sy": d.spherical_range,
                    f"leg{i}_sz": d.spherical_range, f"leg{i}_slide": (d.l_min, d.l_max),
                    f"leg{i}_ux": d.universal_range, f"leg{i}_uy": d.universal_range})
    return out


def _translations(d: Design) -> dict[str, tuple[float, float, float]]:
    """Origins that depend on the design: joint or fixed-joint name -> translation [m]."""
    out = {"wrist_roll": (0.0, 0.0, d.d4), "wrist_pitch": (0.0, 0.0, d.d5),
           "tool_mount": (0.0, 0.0, d.d6)}
    for i, phi in zip((1, 2, 3), LEG_ANGLES, strict=True):
        out[f"leg{i}_sx"] = (d.r_B * math.cos(phi), d.r_B * math.sin(phi), 0.0)
        out[f"platform_p{i}_mount"] = (d.r_P * math.cos(phi), d.r_P * math.sin(phi), 0.0)
    return out


def redimension(model: pin.Model, geom: pin.GeometryModel, design: Design) -> None:
    """Write ``design``'s numbers into ``model`` and ``geom`` (copies of a PMWM template).

    Joint and frame origins, joint ranges, body inertias (a fixed child's inertial added to
    its parent joint's body, as the URDF parser does), the world frame's tilt and every
    collision primitive. The rotations of the leg and platform mounts do not depend on the
    design and are kept.
    """
    moved = _translations(design)
    for name, t in moved.items():
        if model.existJointName(name):
            j = model.getJointId(name)
            model.jointPlacements[j] = pin.SE3(model.jointPlacements[j].rotation, np.array(t))
    child = {"tool_mount": "tool"} | {f"platform_p{i}_mount": f"platform_p{i}"
                                       for i in (1, 2, 3)}
    for fixed, link in child.items():
        for name in (fixed, link):
            f = model.frames[model.getFrameId(name)]
            f.placement = pin.SE3(f.placement.rotation, np.array(moved[fixed]))
    tilt = pin.SE3(pin.rpy.rpyToMatrix(0.0, design.mount_tilt, 0.0), np.zeros(3))
    for name in ("world_mount", "world"):
        model.frames[model.getFrameId(name)].placement = tilt
    for name, (lo, hi) in joint_ranges(design).items():
        idx = model.idx_qs[model.getJointId(name)]
        model.lowerPositionLimit[idx], model.upperPositionLimit[idx] = lo, hi
    _set_inertias(model, link_inertias(design))
    _set_collision(model, geom, collision_shapes(design))


def _set_inertias(model: pin.Model, inertias: dict[str, pin.Inertia]) -> None:
    bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
    for j in range(model.njoints):
        model.inertias[j] = pin.Inertia.Zero()
    for f in bodies:  # in the parser's order: a joint's own link, then its fixed children
        if f.name in inertias:
            model.inertias[f.parentJoint] = (model.inertias[f.parentJoint]
                                             + f.placement.act(inertias[f.name]))
    _set_fixed_inertias(model, bodies, inertias)


def _set_fixed_inertias(model: pin.Model, bodies: list, inertias: dict[str, pin.Inertia]):
    """A fixed joint's frame keeps its child link's inertial, as the parser gives it."""
    child: dict[int, str] = {}
    for b in bodies:  # a frame's first child link
        child.setdefault(b.parentFrame, b.name)
    for k, f in enumerate(model.frames):
        if f.type == pin.FrameType.FIXED_JOINT and k:
            f.inertia = inertias.get(child[k], pin.Inertia.Zero())


def _set_collision(model: pin.Model, geom: pin.GeometryModel,
                   shapes: dict[str, tuple[str, float, float, float]]) -> None:
    for obj in geom.geometryObjects:
        kind, radius, length, z = shapes[obj.name]
        obj.geometry = coal.Capsule(radius, length) if kind == "capsule" \
            else coal.Cylinder(radius, length)
        frame = model.frames[obj.parentFrame].placement
        obj.placement = frame * pin.SE3(np.eye(3), np.array([0.0, 0.0, z]))
