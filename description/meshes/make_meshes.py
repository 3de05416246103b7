"""Rebuild the PMWM visual meshes: ``python description/meshes/make_meshes.py``.

Every mesh is drawn in *unit* coordinates and scaled in ``pmwm.urdf.xacro`` to the design's
dimensions (``<mesh scale="radius radius length"/>``), so that one set of files serves every
design case and case I looks smaller than case III.

Unit conventions (before scaling), per mesh:

- bodies of revolution along z: radius 1 in x and y, length 1 along z;
  ``actuator_housing``, ``central_tube`` span z in [0, 1] (they start at the joint centre and
  point away from it); ``actuator_rod``, ``central_rod`` span z in [-1, 0] (their frame is at
  the far joint and they point back toward the base);
- plates (``base_plate``, ``platform``): circumradius 1, thickness 1; the base plate spans
  z in [-1, 0] (it lies above the base plane, z0 points down to the work) and the platform
  z in [-0.5, 0.5];
- wrist bodies and spindle: radius 1, length 1 along z, z in [0, 1] from their joint.

The files are binary STL written by trimesh; the output is deterministic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from trimesh.creation import box, cone, cylinder

HERE = Path(__file__).resolve().parent


def _cyl(radius: float, z0: float, z1: float, sections: int = 48) -> trimesh.Trimesh:
    """Cylinder of ``radius`` along z from ``z0`` to ``z1``."""
    mesh = cylinder(radius=radius, height=z1 - z0, sections=sections)
    mesh.apply_translation([0.0, 0.0, 0.5 * (z0 + z1)])
    return mesh


def _at(mesh: trimesh.Trimesh, xyz) -> trimesh.Trimesh:
    mesh.apply_translation(xyz)
    return mesh


def base_plate() -> trimesh.Trimesh:
    """Hexagonal plate above the base plane with three bosses at the leg mounts."""
    parts = [_cyl(1.0, -1.0, 0.0, sections=6)]
    for phi in np.radians([0.0, 120.0, 240.0]):
        c = 0.87 * np.array([np.cos(phi), np.sin(phi), 0.0])
        parts.append(_at(_cyl(0.12, -0.2, 0.0), c))
    parts.append(_cyl(0.1, -0.2, 0.0))
    return trimesh.util.concatenate(parts)


def actuator_housing() -> trimesh.Trimesh:
    """Actuator tube with a motor block at the spherical-joint end and a gland at the far end."""
    return trimesh.util.concatenate(
        [
            _cyl(1.0, 0.0, 1.0),
            _at(box(extents=[2.6, 2.6, 0.12]), [0.0, 0.0, 0.1]),
            _cyl(1.25, 0.94, 1.0),
        ]
    )


def actuator_rod() -> trimesh.Trimesh:
    """Piston rod with a wider clevis at the universal-joint end."""
    return trimesh.util.concatenate([_cyl(1.0, -1.0, 0.0), _cyl(1.5, -0.05, 0.0)])


def central_tube() -> trimesh.Trimesh:
    """Central guide tube with a gimbal ring at the base's universal joint."""
    ring = trimesh.creation.annulus(r_min=1.1, r_max=1.6, height=0.05)
    return trimesh.util.concatenate([_cyl(1.0, 0.0, 1.0), _at(ring, [0, 0, 0.03])])


def central_rod() -> trimesh.Trimesh:
    """Central rod, fixed to the platform, sliding in the tube."""
    return trimesh.util.concatenate([_cyl(1.0, -1.0, 0.0), _cyl(1.4, -0.03, 0.0)])


def platform() -> trimesh.Trimesh:
    """Triangular platform with rounded corners at the three universal joints."""
    corners = [np.array([np.cos(p), np.sin(p), 0.0]) for p in np.radians([0, 120, 240])]
    hull_pts = []
    for c in corners:
        for a in np.linspace(0.0, 2 * np.pi, 24, endpoint=False):
            hull_pts.append(c + 0.22 * np.array([np.cos(a), np.sin(a), 0.0]))
    pts = np.array(hull_pts)
    top = pts + [0, 0, 0.5]
    bottom = pts + [0, 0, -0.5]
    return trimesh.Trimesh(np.vstack([top, bottom])).convex_hull


def wrist_roll() -> trimesh.Trimesh:
    """Roll housing under the platform with the pitch fork."""
    return trimesh.util.concatenate(
        [
            _cyl(1.0, 0.0, 0.6),
            _at(box(extents=[0.5, 0.3, 0.5]), [0.0, 0.75, 0.8]),
            _at(box(extents=[0.5, 0.3, 0.5]), [0.0, -0.75, 0.8]),
        ]
    )


def wrist_pitch() -> trimesh.Trimesh:
    """Pitch body between the fork arms: a cross-shaft and the tool-roll motor."""
    shaft = cylinder(radius=0.35, height=1.8, sections=32)
    shaft.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return trimesh.util.concatenate([shaft, _cyl(0.8, -0.4, 0.4)])


def spindle() -> trimesh.Trimesh:
    """Spindle motor, collet and a cutting tool ending at z = 1 (the TCP)."""
    tip = cone(radius=0.25, height=0.12, sections=32)
    tip.apply_transform(trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0]))
    tip.apply_translation([0, 0, 1.0])
    return trimesh.util.concatenate(
        [_cyl(1.0, 0.0, 0.55), _cyl(0.5, 0.55, 0.7), _cyl(0.25, 0.7, 0.88), tip]
    )


MESHES = {
    "base_plate": base_plate,
    "actuator_housing": actuator_housing,
    "actuator_rod": actuator_rod,
    "central_tube": central_tube,
    "central_rod": central_rod,
    "platform": platform,
    "wrist_roll": wrist_roll,
    "wrist_pitch": wrist_pitch,
    "spindle": spindle,
}


def main() -> None:
    """Write every mesh of :data:`MESHES` next to this script."""
    for name, make in MESHES.items():
        mesh = make()
        (HERE / f"{name}.stl").write_bytes(mesh.export(file_type="stl"))
        print(f"{name}.stl: {len(mesh.faces)} faces, extents {np.round(mesh.extents, 3)}")


if __name__ == "__main__":
    main()
