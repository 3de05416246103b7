"""Closed-form inverse and Newton forward kinematics of the PMWM, one pose or millions.

The paper's section 3.1 (eq. 1-2) in the conventions of ``docs/conventions.md``.
Everything is expressed in the base frame {0}; lengths in m, angles in rad.

Inverse kinematics (closed form):

1. wrist centre ``O5 = O6 - d6 z6``; the central axis passes through it, so
   ``R03 = Rx(θ1) Ry(θ2)`` with ``z3 = O5 / |O5|`` and ``θ3 = |O5| - d4 - d5``;
2. wrist angles: ``R03ᵀ R06 = Rz(θ4) Ry(θ5) Rz(θ6)`` (ZYZ Euler angles);
3. legs, eq. (2): ``l_i = |O3 + R03 p_i - b_i|``;
4. passive leg angles from the closure ``Rz(φ_i) Rx(sx) Ry(sy) Rz(sz) Rx(ux) Ry(uy) = R03 Rz(φ_i)``:
   the leg direction ``u`` in the mount frame fixes ``sy = asin(u_x)``, ``sx = atan2(-u_y, u_z)``;
   the remaining rotation ``M = Rz(sz) Rx(ux) Ry(uy)`` is decomposed as ZXY Euler angles,
   ``ux = asin(M21)``, ``sz = atan2(-M01, M11)``, ``uy = atan2(-M20, M22)``.

Forward kinematics: Newton's method on eq. (2) in (θ1, θ2, θ3) with the analytic 3×3 Jacobian
(solved by Cramer's rule), then the same closed forms for the wrist and the passive angles.

Wrist branch (deterministic): the roll-pitch-roll wrist has two solutions
``(θ4, θ5, θ6)`` and ``(θ4 ± π, -θ5, θ6 ± π)``. Without a previous solution the branch with
``θ5 ≥ 0`` is taken. With a previous solution (the six actuated coordinates of a nearby pose),
the branch nearest to it in wrapped angle distance is taken. At ``θ5 = 0`` (the wrist
singularity) only ``θ4 + θ6`` is defined: ``θ4`` is kept at its previous value (0 without one)
and ``θ6`` takes the rest; likewise ``θ4 - θ6`` at ``θ5 = π``. The two rolls lie in
(-π, π]: within :data:`SEAM` of -π they are returned as π, so that the last bit of a sine,
which differs between :mod:`math` and numpy, cannot put one pose's θ6 at π and the same
pose's in a batch at -π.

Implementation: the formulas are written once, on components (scalars or arrays), against a
small math namespace. One pose runs them on Python floats with :mod:`math` (a few µs); a batch
runs them on numpy arrays in cache-sized chunks (no Python loop over poses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.parameters import Design
from pmwm_pin.model.poses import raise_bad_rotation, rotation_error

#: The joints of the PMWM in the order used here (24 one-DOF joints).
JOINT_NAMES: tuple[str, ...] = tuple(
    [f"leg{i}_{j}" for i in (1, 2, 3) for j in ("sx", "sy", "sz", "slide", "ux", "uy")]
    + ["central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll"]
)
#: Actuated coordinates a = (l1, l2, l3, θ4, θ5, θ6), by joint name.
ACTUATED_NAMES: tuple[str, ...] = (
    "leg1_slide", "leg2_slide", "leg3_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Serial coordinates s = (θ1 … θ6) of the central axis and wrist, by joint name.
SERIAL_NAMES: tuple[str, ...] = (
    "central_ux", "central_uy", "central_slide", "wrist_roll", "wrist_pitch", "tool_roll",
)
#: Column of each name of :data:`JOINT_NAMES`.
COLUMN = {name: k for k, name in enumerate(JOINT_NAMES)}
ACTUATED_COLUMNS = np.array([COLUMN[n] for n in ACTUATED_NAMES])
SERIAL_COLUMNS = np.array([COLUMN[n] for n in SERIAL_NAMES])

#: |sin θ5| below which the wrist is singular: θ4 is kept by the branch rule, and the pose is
#: reproduced to this (far inside the 1e-9 promised for every returned pose)
SINGULAR_SIN = 1e-10
#: A roll angle within this of -π is returned as π [rad] (it turns the tool by < 1e-12 rad)
SEAM = 1e-12
#: The passive joint families of the paper's Table II, by joint name.
FAMILIES: dict[str, tuple[str, ...]] = {
    "spherical": tuple(f"leg{i}_{j}" for i in (1, 2, 3) for j in ("sx", "sy", "sz")),
    "universal": tuple(f"leg{i}_{j}" for i in (1, 2, 3) for j in ("ux", "uy")),
    "central": ("central_ux", "central_uy"),
}
CHUNK = 4096  #: poses per numpy chunk (keeps the temporaries in cache)


# ---------------------------------------------------------------------------- math backends
class FloatMath:
    """Math on Python floats (one pose)."""

    sqrt = staticmethod(math.sqrt)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    arctan2 = staticmethod(math.atan2)
    hypot = staticmethod(math.hypot)
    maximum = staticmethod(max)

    @staticmethod
    def arcsin(x: float) -> float:
        """asin, clipped to [-1, 1] against rounding."""
        return math.asin(1.0 if x > 1.0 else -1.0 if x < -1.0 else x)

    @staticmethod
    def where(cond: bool, a: float, b: float) -> float:
        """``a`` if ``cond`` else ``b``."""
        return a if cond else b

    @staticmethod
    def all(x: bool) -> bool:
        """Truth of one condition (``any`` is the same)."""
        return bool(x)

    any = all


class ArrayMath:
    """Math on numpy arrays (a chunk of poses)."""

    sqrt = staticmethod(np.sqrt)
    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    arctan2 = staticmethod(np.arctan2)
    maximum = staticmethod(np.maximum)
    where = staticmethod(np.where)
    all = staticmethod(np.all)
    any = staticmethod(np.any)

    @staticmethod
    def hypot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """√(x² + y²) elementwise."""
        return np.sqrt(x * x + y * y)  # np.hypot is ~10x slower

    # Unclipped: a rounding excess beyond ±1 (a joint at ±90°, far outside every range) gives
    # NaN, which the range checks count as a violation.
    arcsin = staticmethod(np.arcsin)


def wrap(angle):
    """Angles wrapped to (-π, π] (floats or arrays)."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


# ---------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Geometry:
    """Constant geometry of a design, in the frames of the conventions (m, rad).

    Attributes:
        r_B: base joint circle radius; B_i = r_B (cos φ_i, sin φ_i, 0) in {0}.
        r_P: platform joint circle radius; P_i = r_P (cos φ_i, sin φ_i, 0) in {3}.
        cos_phi, sin_phi: cos and sin of φ_i = 0°, 120°, 240°.
        d4, d5, d6: wrist offsets.
    """

    r_B: float
    r_P: float
    cos_phi: tuple[float, float, float]
    sin_phi: tuple[float, float, float]
    d4: float
    d5: float
    d6: float

    @classmethod
    def from_design(cls, design: Design) -> Geometry:
        """Geometry of ``design``."""
        phi = [math.radians(x) for x in (0.0, 120.0, 240.0)]
        return cls(design.r_B, design.r_P, tuple(math.cos(p) for p in phi),
                   tuple(math.sin(p) for p in phi), design.d4, design.d5, design.d6)

    @property
    def base_points(self) -> np.ndarray:
        """(3, 3) rows B_i in {0} [m]."""
        return self.r_B * np.column_stack([self.cos_phi, self.sin_phi, np.zeros(3)])

    @property
    def platform_points(self) -> np.ndarray:
        """(3, 3) rows P_i in {3} [m]."""
        return self.r_P * np.column_stack([self.cos_phi, self.sin_phi, np.zeros(3)])


# ---------------------------------------------------------------------------- formulas
def _platform_axes(xp, t1, t2):
    """Columns of R03 = Rx(θ1) Ry(θ2): x3, y3, z3 as component triples."""
    return _axes(xp.cos(t1), xp.sin(t1), xp.cos(t2), xp.sin(t2))


def _axes(c1, s1, c2, s2):
    """Columns of R03 from the cosines and sines of θ1 and θ2."""
    return (c2, s1 * s2, -c1 * s2), (0.0 * c1, c1, s1), (s2, -s1 * c2, c1 * c2)


#: arrays of at most this many poses compute the three legs in one numpy call (fewer calls
#: pay for the (3, n) temporaries up to about here; beyond, they leave the cache)
STACKED = 1024


def _mounts(g: Geometry, like) -> list:
    """The legs' (cos φ_i, sin φ_i) for the formulas below, given an input ``like``.

    The three float pairs; or, for an array of at most :data:`STACKED` poses, one pair of
    (3, 1) columns, so that each formula computes the three legs in one numpy call as (3, n)
    arrays (the same operations on each element, so the same values, in a third of the
    calls).
    """
    if isinstance(like, np.ndarray) and like.ndim == 1 and like.size <= STACKED:
        return [(np.array(g.cos_phi)[:, None], np.array(g.sin_phi)[:, None])]
    return list(zip(g.cos_phi, g.sin_phi, strict=True))


def _per_leg(rows: list) -> list:
    """The values of :func:`_mounts`' legs, leg by leg (a (3, n) value holds three legs)."""
    if len(rows) == 1:
        return [v[i] for i in range(3) for v in rows[0]]
    return [v for leg in rows for v in leg]


def _legs(xp, g: Geometry, x3, y3, z3, t3, rates: bool = False) -> list:
    """The 18 leg joint values (sx, sy, sz, slide, ux, uy per leg) of a platform placement.

    ``x3, y3, z3`` are the columns of R03 and ``t3 = |O0 O3|``, so ``O3 = t3 z3``.
    ``rates``: also the 9 entries (row-major) of K = ∂(l1, l2, l3)/∂(θ1, θ2, θ3) from the
    same leg vectors (:func:`_leg_gradients`' formulas, the same values bit for bit):
    returns (joints, K).
    """
    rp, rb = g.r_P, g.r_B
    x0, x1, x2 = x3
    y0, y1, y2 = y3
    z0, z1, z2 = z3
    o0, o1, o2 = t3 * z0, t3 * z1, t3 * z2
    out, k = [], []
    for cf, sf in _mounts(g, t3):
        # g0, g1: first two columns of R03 Rz(φ) (the platform frame at P_i); z3 is the third
        g00, g01, g02 = cf * x0 + sf * y0, cf * x1 + sf * y1, cf * x2 + sf * y2
        g10, g11, g12 = cf * y0 - sf * x0, cf * y1 - sf * x1, cf * y2 - sf * x2
        # leg vector B_i -> P_i in {0}, eq. (2)
        wx, wy, vz = o0 + rp * g00, o1 + rp * g01, o2 + rp * g02  # P_i
        vx, vy = wx - rb * cf, wy - rb * sf
        length = xp.sqrt(vx * vx + vy * vy + vz * vz)
        inv = 1.0 / length
        # unit leg direction u in the mount frame Rz(φ_i)
        ux_, uy_, uz_ = (cf * vx + sf * vy) * inv, (cf * vy - sf * vx) * inv, vz * inv
        sy = xp.arcsin(ux_)
        sx = xp.arctan2(-uy_, uz_)
        cy = xp.sqrt(uy_ * uy_ + uz_ * uz_)
        cx, sxs = uz_ / cy, -uy_ / cy
        # M = Aᵀ Rz(φ)ᵀ R03 Rz(φ) with A = Rx(sx) Ry(sy); A's third column is u itself
        r10, r11 = cf * g10 + sf * g11, cf * g11 - sf * g10  # Rz(φ)ᵀ g1 (third entry g12)
        m01 = cy * r10 + (sxs * r11 - cx * g12) * ux_
        m11 = cx * r11 + sxs * g12
        m20 = (vx * g00 + vy * g01 + vz * g02) * inv
        m21 = (vx * g10 + vy * g11 + vz * g12) * inv
        m22 = (vx * z0 + vy * z1 + vz * z2) * inv
        out.append([sx, sy, xp.arctan2(-m01, m11), length, xp.arcsin(m21),
                    xp.arctan2(-m20, m22)])
        if rates:  # c·(e_x × P), c·((Rx e_y) × P), c·z3 over l, c = v
            k.append([(vz * wy - vy * vz) * inv,
                      (vx * (y1 * vz - y2 * wy) + vy * y2 * wx - vz * y1 * wx) * inv, m22])
    return (_per_leg(out), _per_leg(k)) if rates else _per_leg(out)


def _wrist(xp, r00, r01, r10, r11, r02, r12, r22, previous):
    """ZYZ angles of R36 (given by its needed entries), branch as in the module doc.

    θ4 = atan2(r12, r02); then M = Rz(θ4)ᵀ R36 = Ry(θ5) Rz(θ6) gives θ6 from its second row
    and θ5 from its third column. Whatever θ4 is, θ6 and θ5 are taken from the same matrix,
    so Rz(θ4) Ry(θ5) Rz(θ6) reproduces R36 to rounding however small θ5 is (computing θ6
    independently, as atan2(r21, -r20), errs by ~1e-16 / θ5). Where |sin θ5| <
    :data:`SINGULAR_SIN`, θ4 is kept (branch rule) and the same formulas give θ5 and θ6:
    the rotation is then reproduced to |sin θ5| < SINGULAR_SIN.
    """
    sb = xp.hypot(r02, r12)
    t4 = xp.arctan2(r12, r02)
    keep4 = 0.0 * t4 if previous is None else 0.0 * t4 + previous[0]
    singular = sb < SINGULAR_SIN
    if xp.any(singular):
        t4 = xp.where(singular, keep4, t4)
    c4, s4 = xp.cos(t4), xp.sin(t4)
    t6 = xp.arctan2(c4 * r10 - s4 * r00, c4 * r11 - s4 * r01)
    t5 = xp.arctan2(c4 * r02 + s4 * r12, r22)
    if previous is not None:  # the other branch, (θ4 + π, -θ5, θ6 + π), where nearer
        p4, p5, p6 = previous
        alt4, alt6 = wrap(t4 + math.pi), wrap(t6 + math.pi)
        d_main = wrap(t4 - p4) ** 2 + (t5 - p5) ** 2 + wrap(t6 - p6) ** 2
        d_alt = wrap(alt4 - p4) ** 2 + (t5 + p5) ** 2 + wrap(alt6 - p6) ** 2
        flip = xp.where(singular, False, d_alt < d_main)
        t4, t5, t6 = xp.where(flip, alt4, t4), xp.where(flip, -t5, t5), xp.where(flip, alt6, t6)
    return (xp.where(t4 < SEAM - math.pi, math.pi, t4), t5,
            xp.where(t6 < SEAM - math.pi, math.pi, t6), singular)


def axis_frame(xp, ax, ay, az):
    """θ1, θ2 and the columns of R03 for a central axis along (ax, ay, az) (any length)."""
    # axis = |axis| (sin θ2, -sin θ1 cos θ2, cos θ1 cos θ2): the axes need no trigonometry
    ryz = xp.sqrt(ay * ay + az * az)
    dist = xp.sqrt(ax * ax + ryz * ryz)
    return (xp.arctan2(-ay, az), xp.arcsin(ax / dist),
            _axes(az / ryz, -ay / ryz, ryz / dist, ax / dist))


def _along_axis(xp, g: Geometry, ax, ay, az, reach, r, previous,
                rates: bool = False) -> tuple[list, object, list | None]:
    """All 24 joint values when the central axis points along (ax, ay, az) (any length).

    ``reach`` is |O0 O3| = θ3; ``r`` the 9 entries of R06 (row-major). Also returns whether
    the wrist is singular (θ4 kept by the branch rule), and the entries of K when ``rates``
    (else None; see :func:`_legs`).
    """
    t1, t2, (x3, y3, z3) = axis_frame(xp, ax, ay, az)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    # R36 = R03ᵀ R06: entry (i, j) is (column i of R03) · (column j of R06)
    c0, c1, c2 = (r00, r10, r20), (r01, r11, r21), (r02, r12, r22)

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    *wrist, singular = _wrist(xp, dot(x3, c0), dot(x3, c1), dot(y3, c0), dot(y3, c1),
                              dot(x3, c2), dot(y3, c2), dot(z3, c2), previous)
    legs, k = _legs(xp, g, x3, y3, z3, reach, True) if rates else \
        (_legs(xp, g, x3, y3, z3, reach), None)
    return legs + [t1, t2, reach, *wrist], singular, k


def _inverse(xp, g: Geometry, p, r, previous) -> tuple[list, object]:
    """All 24 joint values of one TCP pose (or a chunk), and the wrist-singular flag.

    ``p`` (x, y, z), ``r`` the 9 entries of R06.
    """
    o5x, o5y, o5z = p[0] - g.d6 * r[2], p[1] - g.d6 * r[5], p[2] - g.d6 * r[8]
    # θ3 < 0 when the wrist centre is too close to O0: the central_slide range flags it
    reach = xp.sqrt(o5x * o5x + o5y * o5y + o5z * o5z) - (g.d4 + g.d5)
    return _along_axis(xp, g, o5x, o5y, o5z, reach, r, previous)[:2]


def platform_joints(xp, g: Geometry, o3, r, *, rates: bool = False):
    """All 24 joint values with the platform centre at ``o3`` and the tool at R06 = ``r``.

    ``rates``: also the 9 entries (row-major) of K = ∂(l1, l2, l3)/∂(θ1, θ2, θ3) there,
    units m/rad and 1, computed from the same leg vectors: returns (joints, K).
    """
    reach = xp.sqrt(o3[0] * o3[0] + o3[1] * o3[1] + o3[2] * o3[2])
    joints, _, k = _along_axis(xp, g, o3[0], o3[1], o3[2], reach, r, None, rates)
    return (joints, k) if rates else joints


def _leg_gradients(xp, g: Geometry, x3, y3, z3, t3) -> list:
    """Per leg: ``(c·∂P/∂θ1, c·∂P/∂θ2, c·∂P/∂θ3, |c|²)`` with c = B_i -> P_i.

    ``∂P_i/∂θ`` are the velocities of the platform point P_i per unit rate of θ1, θ2, θ3:
    ``e_x × P_i``, ``(Rx(θ1) e_y) × P_i`` and ``z3``. Hence ``∂l_i/∂θ_j = c·∂P_i/∂θ_j / l_i``.
    """
    rp, rb = g.r_P, g.r_B
    c1, s1 = y3[1], y3[2]
    out = []
    for cf, sf in _mounts(g, t3):
        wx = t3 * z3[0] + rp * (cf * x3[0] + sf * y3[0])  # P_i in {0}
        wy = t3 * z3[1] + rp * (cf * x3[1] + sf * y3[1])
        wz = t3 * z3[2] + rp * (cf * x3[2] + sf * y3[2])
        cx, cy, cz = wx - rb * cf, wy - rb * sf, wz
        out.append([cz * wy - cy * wz,                                      # e_x × P
                    cx * (c1 * wz - s1 * wy) + cy * s1 * wx - cz * c1 * wx,  # (Rx e_y) × P
                    cx * z3[0] + cy * z3[1] + cz * z3[2],                    # z3
                    cx * cx + cy * cy + cz * cz])
    flat = _per_leg(out)
    return [tuple(flat[4 * i:4 * i + 4]) for i in range(3)]


def _central_axis(xp, g: Geometry, lengths, theta, tol: float, max_iter: int):
    """Newton's method on eq. (2); returns (θ1, θ2, θ3, residual, iterations).

    Residual ``f_i = |c_i|² - l_i²`` with ``c_i = O3 + R03 p_i - b_i``; its gradient is twice
    :func:`_leg_gradients`; the 3×3 system is solved by Cramer's rule. ``residual`` is
    max_i | |c_i| - l_i | [m] at the returned iterate.
    """
    t1, t2, t3 = theta
    it = 0
    while True:
        x3, y3, z3 = _platform_axes(xp, t1, t2)
        rows, f = [], []
        residual = 0.0 * t1
        for (da, db, dc, sq), length in zip(_leg_gradients(xp, g, x3, y3, z3, t3), lengths,
                                            strict=True):
            residual = xp.maximum(residual, abs(xp.sqrt(sq) - length))
            rows.append((2.0 * da, 2.0 * db, 2.0 * dc))
            f.append(sq - length * length)
        if it == max_iter or xp.all(residual < tol):
            return t1, t2, t3, residual, it
        (a, b, c), (d, e, ff), (gg, h, i) = rows
        co0, co1, co2 = e * i - ff * h, ff * gg - d * i, d * h - e * gg
        det = a * co0 + b * co1 + c * co2
        inv = 1.0 / det
        f0, f1, f2 = f
        t1 = t1 - (f0 * co0 + f1 * (c * h - b * i) + f2 * (b * ff - c * e)) * inv
        t2 = t2 - (f0 * co1 + f1 * (a * i - c * gg) + f2 * (c * d - a * ff)) * inv
        t3 = t3 - (f0 * co2 + f1 * (b * gg - a * h) + f2 * (a * e - b * d)) * inv
        it += 1


def _tcp(xp, g: Geometry, t1, t2, t3, t4, t5, t6):
    """TCP position (3 components) and R06 (9 entries, row-major) of serial coordinates."""
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = _platform_axes(xp, t1, t2)
    c4, s4, c5, s5, c6, s6 = xp.cos(t4), xp.sin(t4), xp.cos(t5), xp.sin(t5), xp.cos(t6), xp.sin(t6)
    # columns k0, k1, k2 of R36 = Rz(θ4) Ry(θ5) Rz(θ6)
    c5c6, c5s6 = c5 * c6, c5 * s6
    k00, k01, k02 = c4 * c5c6 - s4 * s6, s4 * c5c6 + c4 * s6, -s5 * c6
    k10, k11, k12 = -c4 * c5s6 - s4 * c6, -s4 * c5s6 + c4 * c6, s5 * s6
    k20, k21, k22 = c4 * s5, s4 * s5, c5
    # R06 = R03 R36, entry (r, c) = row r of R03 times column c of R36
    r00, r01, r02 = x0 * k00 + y0 * k01 + z0 * k02, x0 * k10 + y0 * k11 + z0 * k12, \
        x0 * k20 + y0 * k21 + z0 * k22
    r10, r11, r12 = x1 * k00 + y1 * k01 + z1 * k02, x1 * k10 + y1 * k11 + z1 * k12, \
        x1 * k20 + y1 * k21 + z1 * k22
    r20, r21, r22 = x2 * k00 + y2 * k01 + z2 * k02, x2 * k10 + y2 * k11 + z2 * k12, \
        x2 * k20 + y2 * k21 + z2 * k22
    reach, d6 = t3 + g.d4 + g.d5, g.d6
    pos = (reach * z0 + d6 * r02, reach * z1 + d6 * r12, reach * z2 + d6 * r22)
    return pos, (r00, r01, r02, r10, r11, r12, r20, r21, r22)


# ---------------------------------------------------------------------------- one pose
def inverse_one(g: Geometry, position, rotation, previous=None) -> tuple[list[float], bool]:
    """The 24 joint values (``JOINT_NAMES`` order) of one TCP pose in {0} (no limit checks).

    Also returns whether the wrist is singular (|sin θ5| < :data:`SINGULAR_SIN`: θ4 kept).

    Args:
        g: design geometry.
        position: TCP position O6 in {0} [m], 3 numbers.
        rotation: R06, a 3×3 array.
        previous: optional actuated coordinates (6) of a nearby solution (wrist branch),
            finite, wrist angles wrapped to (-π, π] (see :mod:`pmwm_pin.validation`).

    Raises:
        ZeroDivisionError: the wrist centre is at O0 or a leg has zero length.
    """
    p = np.asarray(position, dtype=float).ravel().tolist()
    r = np.asarray(rotation, dtype=float).ravel().tolist()
    prev = None if previous is None else tuple(float(x) for x in previous[3:6])
    joints, singular = _inverse(FloatMath, g, p, r, prev)
    return joints, bool(singular)


def central_axis_guess(xp, g: Geometry, lengths) -> tuple:
    """Newton's starting point: platform parallel to the base at the mean leg length."""
    mean = (lengths[0] + lengths[1] + lengths[2]) / 3.0
    t3 = xp.sqrt(xp.maximum(mean * mean - (g.r_B - g.r_P) ** 2, 1e-6))
    return 0.0 * t3, 0.0 * t3, t3


def forward_one(g: Geometry, a, guess=None, *, tol: float = 1e-12, max_iter: int = 30):
    """Forward kinematics of one actuated vector ``a`` (6): Newton, then the closed forms.

    Args:
        g: design geometry.
        a: (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        guess: (θ1, θ2, θ3) to start Newton from; default :func:`central_axis_guess`.
        tol: tolerance on the leg-length residual [m].
        max_iter: Newton iteration cap.

    Returns:
        ``(joints, position, rotation, residual, iterations)``: the 24 joint values, the TCP
        position (3) and R06 (9 entries, row-major), the final residual [m] and iterations.
        The caller checks ``residual < tol`` and ``θ3 > 0``.

    Raises:
        ZeroDivisionError: Newton met a singular Jacobian.
    """
    a = [float(x) for x in a]
    start = (central_axis_guess(FloatMath, g, a[:3]) if guess is None
             else tuple(float(x) for x in guess))
    t1, t2, t3, residual, it = _central_axis(FloatMath, g, a[:3], start, tol, max_iter)
    x3, y3, z3 = _platform_axes(FloatMath, t1, t2)
    joints = _legs(FloatMath, g, x3, y3, z3, t3) + [t1, t2, t3, *a[3:6]]
    pos, rot = _tcp(FloatMath, g, t1, t2, t3, *a[3:6])
    return joints, pos, rot, residual, it


# ---------------------------------------------------------------------------- batches
@dataclass
class InverseBatch:
    """Inverse kinematics of N poses.

    Attributes:
        joints: (N, 24) joint values in ``JOINT_NAMES`` order.
        violated: (N, 24) joint out of its range (NaN counts as out), or None without ranges.
        reachable: (N,) no joint out of range, or None without ranges.
        first: (N,) index in ``JOINT_NAMES`` of the first violated joint (-1: reachable).
        singular: (N,) the wrist is singular (|sin θ5| < SINGULAR_SIN; θ4 kept).
    """

    joints: np.ndarray
    singular: np.ndarray
    violated: np.ndarray | None
    reachable: np.ndarray | None
    first: np.ndarray | None


def inverse_batch(g: Geometry, positions: np.ndarray, rotations: np.ndarray,
                  previous: np.ndarray | None = None, *, lower: np.ndarray | None = None,
                  upper: np.ndarray | None = None) -> InverseBatch:
    """Inverse kinematics of N TCP poses, with range checks when ranges are given.

    Args:
        g: design geometry.
        positions: (N, 3) finite TCP positions in {0} [m].
        rotations: (N, 3, 3) finite tool rotations R06, each checked to be in SO(3).
        previous: optional (N, 6) actuated coordinates of nearby solutions.
        lower: optional (24,) lower joint bounds in ``JOINT_NAMES`` order.
        upper: optional (24,) upper joint bounds, given with ``lower``.

    Raises:
        InvalidInput: a rotation is not in SO(3) (the first such pose is named).
    """
    n = len(positions)
    joints = np.empty((n, len(JOINT_NAMES)))
    singular = np.empty(n, dtype=bool)
    checked = lower is not None
    violated = np.empty((n, len(JOINT_NAMES)), dtype=bool) if checked else None
    reachable = np.empty(n, dtype=bool) if checked else None
    first = np.empty(n, dtype=np.int64) if checked else None
    flat = rotations.reshape(n, 9)
    if checked:
        lo, hi = np.asarray(lower)[:, None], np.asarray(upper)[:, None]
    with np.errstate(all="ignore"):
        for s in range(0, n, CHUNK):
            e = min(s + CHUNK, n)
            r = flat[s:e].T.copy()
            raise_bad_rotation(rotation_error(r), s)
            prev = None if previous is None else previous[s:e, 3:6].T.copy()
            out, singular[s:e] = _inverse(ArrayMath, g, positions[s:e].T.copy(), r, prev)
            out = np.stack(out)
            joints[s:e] = out.T
            if checked:
                bad = ~((out >= lo) & (out <= hi))
                violated[s:e] = bad.T
                ok = ~bad.any(axis=0)
                reachable[s:e] = ok
                first[s:e] = np.where(ok, -1, np.argmax(bad, axis=0))
    return InverseBatch(joints, singular, violated, reachable, first)


@dataclass
class ForwardBatch:
    """Forward kinematics of N actuated vectors.

    Attributes:
        joints: (N, 24) joint values (``JOINT_NAMES`` order; NaN where not converged).
        positions: (N, 3) TCP positions in {0} [m] (NaN where not converged).
        rotations: (N, 3, 3) tool rotations R06 (NaN where not converged).
        converged: (N,) Newton reached ``tol`` at an assembly with θ3 > 0.
        residual: (N,) leg-length residual at the last iterate [m].
        iterations: most Newton iterations any chunk needed.
    """

    joints: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: int


def forward_batch(g: Geometry, actuated: np.ndarray, guess: np.ndarray | None = None, *,
                  tol: float = 1e-12, max_iter: int = 30) -> ForwardBatch:
    """Forward kinematics of N actuated vectors (N, 6), vectorised (see :func:`forward_one`)."""
    n = len(actuated)
    joints = np.empty((n, len(JOINT_NAMES)))
    positions = np.empty((n, 3))
    rotations = np.empty((n, 9))
    residual = np.empty(n)
    iterations = 0
    with np.errstate(all="ignore"):
        for s in range(0, n, CHUNK):
            e = min(s + CHUNK, n)
            a = actuated[s:e].T.copy()
            start = (central_axis_guess(ArrayMath, g, a[:3]) if guess is None
                     else guess[s:e].T.copy())
            t1, t2, t3, res, it = _central_axis(ArrayMath, g, a[:3], start, tol, max_iter)
            iterations = max(iterations, it)
            x3, y3, z3 = _platform_axes(ArrayMath, t1, t2)
            joints[s:e] = np.stack(_legs(ArrayMath, g, x3, y3, z3, t3) + [t1, t2, t3, *a[3:6]], 1)
            pos, rot = _tcp(ArrayMath, g, t1, t2, t3, *a[3:6])
            positions[s:e] = np.stack(pos, 1)
            rotations[s:e] = np.stack(rot, 1)
            residual[s:e] = res
    converged = (residual < tol) & (joints[:, COLUMN["central_slide"]] > 0)
    converged &= np.isfinite(joints).all(axis=1)
    joints[~converged] = np.nan
    positions[~converged] = np.nan
    rotations[~converged] = np.nan
    return ForwardBatch(joints, positions, rotations.reshape(n, 3, 3), converged, residual,
                        iterations)


def peak_abs_angles(joints: np.ndarray) -> dict[str, float]:
    """Largest |angle| [rad] of each passive joint family of :data:`FAMILIES`.

    ``joints``: (N, 24) in ``JOINT_NAMES`` order.
    """
    j = np.asarray(joints, float)
    return {family: float(np.abs(j[:, [COLUMN[n] for n in names]]).max())
            for family, names in FAMILIES.items()}


def platform_configurations(model, points: np.ndarray, *,
                            tool_rotation: np.ndarray | None = None) -> np.ndarray:
    """Closed configurations q (N, nq) of ``model`` with O3 at ``points`` (N, 3) [m] in {0}.

    The tool is held at R06 = ``tool_rotation`` (default the working orientation of
    :mod:`pmwm_pin.task`); ``model`` is a :class:`pmwm_pin.model.core.PmwmModel` (its geometry and
    its joint-name mapping). No range checks.
    """
    from pmwm_pin.task import working_rotation

    rot = working_rotation() if tool_rotation is None else np.asarray(tool_rotation, float)
    r = tuple(float(x) for x in rot.ravel())
    pts = np.asarray(points, dtype=float).T.copy()
    with np.errstate(all="ignore"):
        joints = np.stack(platform_joints(ArrayMath, model.geometry, pts, r), axis=1)
    return model.q_from_joints(joints)


def leg_mismatch(g: Geometry, joints: np.ndarray) -> np.ndarray:
    """How far the leg joints of ``joints`` (N, 24) are from closing the loops, (N,).

    The largest difference between each leg's joint values and those the closed form gives
    for the same central axis (m or rad, angles wrapped): zero for a closed configuration.
    """
    j = np.asarray(joints, dtype=float)
    t1, t2, t3 = j[:, COLUMN["central_ux"]], j[:, COLUMN["central_uy"]], \
        j[:, COLUMN["central_slide"]]
    with np.errstate(all="ignore"):
        legs = np.stack(_legs(ArrayMath, g, *_platform_axes(ArrayMath, t1, t2), t3), axis=1)
        return np.abs(wrap(legs - j[:, :18])).max(axis=1)
