"""Self-collision of the PMWM with coal, through Pinocchio's geometry model.

Collision geometry is the URDF's ``<collision>`` primitives (capsules for the actuator tubes,
rods and central axis, cylinders for plates and wrist bodies). All pairs are added, then the
SRDF's ``<disable_collisions>`` pairs (adjacent links and links that meet through a loop
closure) are removed. Distances are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .description import MESH_DIR


def build_collision_model(model: pin.Model, urdf_xml: str, srdf_xml: str) -> pin.GeometryModel:
    """Collision geometry of ``urdf_xml`` with every pair but the SRDF's disabled ones."""
    geom = pin.buildGeomFromUrdfString(model, urdf_xml, pin.GeometryType.COLLISION,
                                       package_dirs=[str(MESH_DIR)])
    geom.addAllCollisionPairs()
    pin.removeCollisionPairsFromXML(model, geom, srdf_xml)
    return geom


def link_of(model: pin.Model, geom: pin.GeometryModel, index: int) -> str:
    """Name of the link (frame) that carries geometry object ``index``."""
    return model.frames[geom.geometryObjects[index].parentFrame].name


@dataclass(frozen=True)
class Contact:
    """A colliding pair at a configuration.

    Attributes:
        link1, link2: names of the links whose geometries intersect.
        distance: signed distance between the two geometries [m] (negative: penetration).
    """

    link1: str
    link2: str
    distance: float


def in_collision(model: pin.Model, data: pin.Data, geom: pin.GeometryModel,
                 geom_data: pin.GeometryData, q: np.ndarray) -> bool:
    """True when any active pair intersects at ``q``."""
    return bool(pin.computeCollisions(model, data, geom, geom_data, q, True))


def contacts(model: pin.Model, data: pin.Data, geom: pin.GeometryModel,
             geom_data: pin.GeometryData, q: np.ndarray) -> list[Contact]:
    """Every intersecting active pair at ``q``, with its signed distance."""
    pin.computeCollisions(model, data, geom, geom_data, q, False)
    pin.computeDistances(model, data, geom, geom_data, q)
    out = []
    for k, pair in enumerate(geom.collisionPairs):
        if geom_data.collisionResults[k].isCollision():
            out.append(Contact(link_of(model, geom, pair.first), link_of(model, geom, pair.second),
                               float(geom_data.distanceResults[k].min_distance)))
    return out
