"""Self-collision of the PMWM with coal, through Pinocchio's geometry model.

Collision geometry is the URDF's ``<collision>`` primitives (capsules for the actuator tubes,
rods and central axis, cylinders for plates and wrist bodies). All pairs are added, then the
SRDF's ``<disable_collisions>`` pairs (adjacent links and links that meet through a loop
closure) are removed. Distances are in metres.
"""

from __future__ import annotations

import math
import os
import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.design.description import MESH_DIR


def build_collision_model(model: pin.Model, urdf_xml: str, srdf_xml: str,
                          mesh_dir: str | None = None) -> pin.GeometryModel:
    """Collision geometry of ``urdf_xml`` with every pair but the SRDF's disabled ones."""
    geom = pin.buildGeomFromUrdfString(model, urdf_xml, pin.GeometryType.COLLISION,
                                       package_dirs=[str(MESH_DIR if mesh_dir is None
                                                         else mesh_dir)])
    geom.addAllCollisionPairs()
    pin.removeCollisionPairsFromXML(model, geom, srdf_xml)
    return geom


#: GJK's convergence tolerance for distances (relative). coal's default, 1e-6, leaves the
#: distance of two cylinders up to 3 µm off, and a warm start from the previous query's guess
#: makes it depend on that query; at 1e-10 every pair is within 3e-10 m of its limit.
DISTANCE_TOLERANCE = 1e-10


def independent(geom_data: pin.GeometryData) -> pin.GeometryData:
    """Make every query of ``geom_data`` independent of the previous one; returns it.

    By default each pair's request starts GJK from the guess cached by the previous query
    of that pair (``enable_cached_gjk_guess``); with contacts disabled, coal can then miss a
    penetrating pair, and a distance depends on the configuration queried before it. Every
    collision and distance request here starts from coal's default guess instead, and
    distances converge to :data:`DISTANCE_TOLERANCE`.
    """
    import warnings

    import coal

    with warnings.catch_warnings():  # the flag is deprecated, and still honoured by coal 3.0
        warnings.simplefilter("ignore", DeprecationWarning)
        for req in [*geom_data.collisionRequests, *geom_data.distanceRequests]:
            req.enable_cached_gjk_guess = False
            req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
    for req in geom_data.distanceRequests:
        req.gjk_tolerance = DISTANCE_TOLERANCE
    return geom_data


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


def in_collision_batch(robot, q: np.ndarray, *, threads: int | None = None,
                       progress: bool = False, chunk: int = 20_000) -> np.ndarray:
    """Self-collision of N configurations (N, nq), in parallel threads (coal broad phase).

    Uses Pinocchio's ``BroadPhaseManagerPool`` (dynamic AABB tree) with
    ``computeCollisionsInParallel``; ``threads`` defaults to ``$PMWM_THREADS`` or every core
    (a Dask worker of the design search sets 1). Returns (N,) bools.
    """
    q = np.asarray(q, dtype=float)
    out = np.zeros(len(q), dtype=bool)
    if not len(q):
        return out
    threads = threads or int(os.environ.get("PMWM_THREADS", 0)) or (os.cpu_count() or 1)
    pool = _pool(robot, threads)
    from tqdm import tqdm

    for s in tqdm(range(0, len(q), chunk), desc="self-collision", unit="chunk", leave=False,
                  disable=not progress):
        block = np.asfortranarray(q[s:s + chunk].T)
        out[s:s + chunk] = pin.computeCollisionsInParallel(threads, pool, block, True, False)
    return out


_POOLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  #: model -> (threads, pool)


def _pool(robot, threads: int):
    """The broad-phase pool of ``robot``'s collision model for ``threads`` (kept per model)."""
    kept = _POOLS.get(robot)
    if kept is None or kept[0] != threads:
        pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(
            robot.model, robot.collision_model, threads)
        for gdata in pool.getGeometryDatas():
            independent(gdata)
        kept = _POOLS[robot] = (threads, pool)
    return kept[1]


#: A pair whose lower bound comes within this of the nearest distance found is left to coal [m]
BOUND_GUARD = 1e-9


def _screened(model, data, geom, gdata, bodies, q: np.ndarray, below: float):
    """The pairs that may be nearest kept active, and the configurations by their bound.

    Every pair is measured at the first configuration; a pair whose lower bound stays above
    that distance (and above zero) everywhere is deactivated. Returns the order in which to
    measure the configurations and each one's bound (the smallest of its kept pairs').
    """
    k = pin.computeDistances(model, data, geom, gdata, q[0])
    upper = max(min(float(gdata.distanceResults[k].min_distance), below), 0.0) + BOUND_GUARD
    placed = bodies.placements(q)
    # a pair stays unless a bound clears it everywhere (a NaN bound clears nothing)
    keep = ~(bodies.sphere_bounds(placed).min(axis=1) >= upper)
    near = np.flatnonzero(keep)
    lower = bodies.lower_bounds(placed, near)
    keep[near] = ~(lower.min(axis=1) >= upper)
    keep[k] = True
    for index in np.flatnonzero(~keep):
        gdata.deactivateCollisionPair(int(index))
    # a configuration's bound: the smallest of its kept pairs' (-inf when the pair the
    # first configuration found has no bound: its sphere bound was NaN)
    bound = lower[keep[near]].min(axis=0) if k in near else np.full(len(q), -np.inf)
    bound[np.isnan(bound)] = -np.inf
    return np.argsort(bound, kind="stable"), bound


def min_distance(robot, q: np.ndarray, *,
                 below: float = math.inf) -> tuple[float, tuple[str, str] | None]:
    """Smallest distance between active pairs over configurations q (N, nq) [m], and its pair.

    coal's distance of every pair at every configuration, but for what cannot be the
    nearest (the same answer, for a fraction of coal's queries): every pair is measured at
    the first configuration; a pair whose lower bound (:mod:`pmwm_pin.model.proximity`) stays
    above that distance and above zero at every configuration is left out, and the others
    are measured configuration by configuration in the order of their smallest bound, until
    that bound passes the nearest distance found (ties go to the first configuration).

    ``below`` [m]: only a distance below it is wanted (the design search, whose margin is
    the smallest of several): bounds at or above it clear pairs and configurations too. The
    answer is the same wherever the nearest distance is below ``below``; elsewhere it is
    ``(inf, None)``: no pair comes nearer than ``below``.
    """
    from pmwm_pin.model.proximity import bodies_of

    q = np.asarray(q, float)
    model, data = robot.model, robot.model.createData()
    geom, gdata = robot.collision_model, independent(pin.GeometryData(robot.collision_model))
    bodies = bodies_of(robot)
    order, bound = range(len(q)), None
    if bodies is not None and len(q) > 1:
        order, bound = _screened(model, data, geom, gdata, bodies, q, below)
    best, at, pair = np.inf, -1, None
    for n in order:
        if bound is not None and bound[n] >= max(min(best, below), 0.0) + BOUND_GUARD:
            break  # every configuration left is farther apart than the nearest found
        k = pin.computeDistances(model, data, geom, gdata, q[n])  # the closest pair's index
        d = gdata.distanceResults[k].min_distance
        if d < best or (d == best and n < at):
            cp = geom.collisionPairs[k]
            best, at, pair = float(d), int(n), (link_of(model, geom, cp.first),
                                                link_of(model, geom, cp.second))
    return (best, pair) if best < below else (math.inf, None)
