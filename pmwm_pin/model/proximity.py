"""Lower bounds on the distances between the collision bodies, many configurations at once.

Each body of the collision model is a capsule or a cylinder (:mod:`pmwm_pin.model.collision`),
its axis along its local z, with half-length h and radius r. Both lie inside the capsule of
their axis segment (every point within r of it) and inside their bounding sphere (radius
h + r for a capsule, √(h² + r²) for a cylinder); a cylinder also lies inside its slab
(within h of its mid-plane). So for a pair (A, B) the distance d satisfies

- the *sphere bound* d ≥ |c_A - c_B| - R_A - R_B (c the centres, R the sphere radii);
- the *capsule bound* d ≥ dist(s_A, s_B) - r_A - r_B (s the axis segments; exact for two
  capsules apart);
- the *slab bound* of a cylinder A: d ≥ min over s_B of |n_A · (x - c_A)| - h_A - r_B
  (0 where s_B crosses A's mid-plane), which keeps a flat plate's bound tight.

Where two bodies overlap, the bounds hold only as far as zero (a penetration depth is not
bounded: two crossing capsules are farther in than their radii), so a bound at or below
zero never clears anything. They let :func:`pmwm_pin.model.collision.min_distance` leave to coal
only the pairs and configurations that can be the nearest. The bodies are placed by a
forward kinematics of the tree in numpy (revolute and prismatic joints about the coordinate
axes, as the description has), equal to Pinocchio's to rounding. Frames and units: the
base frame {0} (Pinocchio's universe), m.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmwm_pin.exceptions import PmwmError

_AXES = {"X": 0, "Y": 1, "Z": 2}


def _carriers(model: pin.Model, objs: list) -> set[int]:
    """The joints that carry a body or an ancestor of one."""
    needed: set[int] = set()
    for obj in objs:
        j = obj.parentJoint
        while j > 0 and j not in needed:
            needed.add(j)
            j = model.parents[j]
    return needed


def _joint(model: pin.Model, i: int) -> tuple:
    """Joint ``i`` as :class:`Bodies` holds it; a kind not bounded here is refused."""
    name = model.joints[i].shortname()
    kind, axis = name[-2:-1], name[-1:]
    if not name.startswith("JointModel") or kind not in ("R", "P") \
            or axis not in _AXES or model.joints[i].nq != 1:
        raise PmwmError(f"joint {model.names[i]}: a {name} is not bounded here")
    m = model.jointPlacements[i]
    return (i, model.parents[i], m.rotation.copy(), m.translation.copy(), kind, _AXES[axis],
            model.joints[i].idx_q)


def _primitives(objs: list) -> tuple[np.ndarray, ...]:
    """Parent joint, local axis and centre, half-length, radius and flatness of each body."""
    rows = [(o.parentJoint, o.placement.rotation[:, 2], o.placement.translation,
             o.geometry.halfLength, o.geometry.radius, type(o.geometry).__name__ == "Cylinder")
            for o in objs]
    return tuple(np.array(column) for column in zip(*rows, strict=True))


def _moved(rp: list, pp: list, r_local: np.ndarray, t_local: np.ndarray, kind: str,
           axis: int, v: np.ndarray) -> tuple[list, list]:
    """A joint's frame in {0} (rows of its rotation, its origin), from its parent's and ``v``."""
    p = [_combine(pp[i], rp[i], t_local) for i in range(3)]
    r = [list(row) for row in rp] if np.array_equal(r_local, np.eye(3)) else \
        [[_combine(None, rp[i], r_local[:, j]) for j in range(3)] for i in range(3)]
    if kind == "P":
        return r, [p[i] + r[i][axis] * v for i in range(3)]
    return _turned(r, axis, v), p


def _turned(r: list, axis: int, v: np.ndarray) -> list:
    """Rows ``r`` of a rotation turned by R(v) about ``axis``: its two other columns turn."""
    a, b = [k for k in range(3) if k != axis][:: -1 if axis == 1 else 1]
    c, s = np.cos(v), np.sin(v)
    for row in r:
        row[a], row[b] = c * row[a] + s * row[b], c * row[b] - s * row[a]
    return r


@dataclass(frozen=True)
class Bodies:
    """The collision bodies of a model as primitives, and the joints that place them.

    Attributes:
        joints: the joints that carry a body or an ancestor of one, in tree order: (index,
            parent, rotation (3, 3) and translation (3,) of its placement in the parent,
            kind "R" or "P", axis 0-2, index in q).
        parent: (G,) joint of each body; axis (G, 3), centre (G, 3): its local z and origin
            in that joint's frame.
        half, radius: (G,) half-length and radius [m]; flat: (G,) it is a cylinder.
        first, second: (P,) the bodies of each collision pair of the model.
    """

    joints: tuple
    parent: np.ndarray
    axis: np.ndarray
    centre: np.ndarray
    half: np.ndarray
    radius: np.ndarray
    flat: np.ndarray
    first: np.ndarray
    second: np.ndarray

    @classmethod
    def of(cls, model: pin.Model, geom: pin.GeometryModel) -> Bodies:
        """The bodies of ``geom`` on ``model``.

        Raises :class:`PmwmError` when a body or a joint is of a kind not bounded here.
        """
        objs = list(geom.geometryObjects)
        for obj in objs:
            shape = type(obj.geometry).__name__
            if shape not in ("Capsule", "Cylinder"):
                raise PmwmError(f"collision body {obj.name}: a {shape} is not bounded here")
        joints = tuple(_joint(model, i) for i in sorted(_carriers(model, objs)))
        pairs = np.array([(p.first, p.second) for p in geom.collisionPairs], int).reshape(-1, 2)
        return cls(joints, *_primitives(objs), pairs[:, 0].copy(), pairs[:, 1].copy())

    def placements(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axes (3, G, N) and centres (3, G, N) of the bodies in {0} at q (N, nq)."""
        n = len(q)
        one, zero = np.ones(n), np.zeros(n)
        rot = {0: [[one if i == j else zero for j in range(3)] for i in range(3)]}
        pos = {0: [zero, zero, zero]}
        for index, parent, r_local, t_local, kind, axis, iq in self.joints:
            rot[index], pos[index] = _moved(rot[parent], pos[parent], r_local, t_local, kind,
                                            axis, q[:, iq])
        axes = np.empty((3, len(self.parent), n))
        centres = np.empty_like(axes)
        for g, j in enumerate(self.parent):
            for i in range(3):
                axes[i, g] = _combine(None, rot[j][i], self.axis[g])
                centres[i, g] = _combine(pos[j][i], rot[j][i], self.centre[g])
        return axes, centres

    def lower_bounds(self, placed: tuple[np.ndarray, np.ndarray],
                     pairs: np.ndarray | None = None) -> np.ndarray:
        """Lower bounds (P, N) [m] of the distances of ``pairs`` at ``placed``.

        ``placed``: the :meth:`placements`; ``pairs``: indices, default every pair. The
        larger of the capsule and slab bounds.
        """
        axes, centres = placed
        pairs = np.arange(len(self.first)) if pairs is None else np.asarray(pairs, int)
        out = np.empty((len(pairs), axes.shape[2]))
        for row, k in enumerate(pairs):  # a pair at a time: contiguous rows, no big copies
            i, j = self.first[k], self.second[k]
            ends = [(centres[:, g] - self.half[g] * axes[:, g],
                     centres[:, g] + self.half[g] * axes[:, g]) for g in (i, j)]
            bound = _segment_distance(*ends[0], *ends[1]) - (self.radius[i] + self.radius[j])
            for a, b, (b0, b1) in ((i, j, ends[1]), (j, i, ends[0])):
                if self.flat[a]:  # the slab of the flat body a against body b
                    n, c = axes[:, a], centres[:, a]
                    s0, s1 = _dot(n, b0 - c), _dot(n, b1 - c)
                    gap = np.where(s0 * s1 > 0, np.minimum(np.abs(s0), np.abs(s1)), 0.0)
                    bound = np.maximum(bound, gap - (self.half[a] + self.radius[b]))
            out[row] = bound
        return out

    def sphere_bounds(self, placed: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """The sphere bounds (P, N) [m] of every pair at the :meth:`placements` ``placed``.

        Cheaper than :meth:`lower_bounds`, and looser.
        """
        _, centres = placed
        sphere = np.where(self.flat, np.hypot(self.half, self.radius), self.half + self.radius)
        out = np.empty((len(self.first), centres.shape[2]))
        for row, (i, j) in enumerate(zip(self.first, self.second, strict=True)):
            gap = centres[:, i] - centres[:, j]
            out[row] = np.sqrt(_dot(gap, gap)) - (sphere[i] + sphere[j])
        return out


def _combine(start, row, weights):
    """The sum start + Σ_k row[k] weights[k] over the non-zero weights (arrays)."""
    out = start
    for k in range(3):
        if weights[k]:
            term = row[k] * weights[k]
            out = term if out is None else out + term
    return out if out is not None else np.zeros_like(row[0])


def _dot(u, v):
    """Dot product of arrays whose first axis holds the components."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Distances [m] between segments [p0, p1] and [q0, q1] (arrays (3, ...)).

    The closest points by the clamped parameters of the two lines (Ericson, *Real-Time
    Collision Detection*, 5.1.9), segments of zero length included.
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f, b, c = _dot(d1, d1), _dot(d2, d2), _dot(d2, r), _dot(d1, d2), _dot(d1, r)
    tiny = 1e-30
    with np.errstate(all="ignore"):
        denom = a * e - b * b
        s = np.where(denom > 0, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        # t outside [0, 1]: clamp it and take the nearest point of the first segment
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), s)
        s = np.where(t > 1, np.clip((b - c) / a, 0.0, 1.0), s)
        t = np.clip(t, 0.0, 1.0)
        # a segment of zero length: its one point against the other segment
        s = np.where(e > tiny, s, np.clip(-c / a, 0.0, 1.0))
        t = np.where(e > tiny, t, 0.0)
        s = np.where(a > tiny, s, 0.0)
        t = np.where(a > tiny, t, np.where(e > tiny, np.clip(f / e, 0.0, 1.0), 0.0))
    gap = p0 + d1 * s - q0 - d2 * t
    return np.sqrt(_dot(gap, gap))


_BODIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  #: robot -> (key, Bodies)


def _key(model: pin.Model, geom: pin.GeometryModel) -> tuple:
    """What :class:`Bodies` is made of: the joints' placements, the bodies, the pairs."""
    joints = tuple((model.parents[i], model.joints[i].shortname(),
                    *model.jointPlacements[i].homogeneous.ravel()) for i in range(model.njoints))
    objs = tuple((o.parentJoint, type(o.geometry).__name__,
                  getattr(o.geometry, "radius", None), getattr(o.geometry, "halfLength", None),
                  *o.placement.homogeneous.ravel()) for o in geom.geometryObjects)
    return joints, objs, tuple((p.first, p.second) for p in geom.collisionPairs)


def bodies_of(robot) -> Bodies | None:
    """The :class:`Bodies` of ``robot``'s collision model, or None when not bounded here.

    Kept per robot, and made again when its model or its collision bodies change. None
    when a body or a joint is of a kind not bounded here.
    """
    key = _key(robot.model, robot.collision_model)
    kept = _BODIES.get(robot)
    if kept is None or kept[0] != key:
        try:
            bodies = Bodies.of(robot.model, robot.collision_model)
        except PmwmError:
            bodies = None
        kept = _BODIES[robot] = (key, bodies)
    return kept[1]
