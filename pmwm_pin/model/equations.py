"""The closed-form kinematics of the PMWM, written once on components (eq. 1-2).

The design's constant :class:`Geometry` and the formulas of :mod:`pmwm_pin.model.kinematics`
(the wrist centre, the central axis, the wrist's ZYZ angles, the legs, the passive angles,
Newton's step on eq. 2, the TCP), each taking a math back end ``xp``
(:mod:`pmwm_pin.model.backends`) so that one pose and a chunk of poses run the same
operations. Base frame {0}; lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.calibration import Calibration
from pmwm_pin.design.parameters import LEG_ANGLES, Design
from pmwm_pin.model.backends import wrap

#: |sin θ5| below which the wrist is singular: θ4 is kept by the branch rule, and the pose is
#: reproduced to this (far inside the 1e-9 promised for every returned pose)
SINGULAR_SIN = 1e-10
#: A roll angle within this of -π is returned as π [rad] (it turns the tool by < 1e-12 rad)
SEAM = 1e-12


@dataclass(frozen=True)
class Geometry:
    """Constant geometry of a design, in the frames of the conventions (m, rad).

    Attributes:
        r_B: base joint circle radius; B_i = r_B (cos φ_i, sin φ_i, 0) in {0} on the drawing.
        r_P: platform joint circle radius; P_i = r_P (cos φ_i, sin φ_i, 0) in {3}.
        cos_phi, sin_phi: cos and sin of φ_i = 0°, 120°, 240°.
        d4, d5, d6: wrist offsets (of the machine as built when calibrated).
        errors: None for the drawing; else the built machine's per-leg deviations, leg by
            leg ``(dB_x, dB_y, dB_z, dP_x, dP_y, dP_z, length offset)`` (dB in {0}, dP in {3},
            true length = slide value + offset), see :mod:`pmwm_pin.design.calibration`.
        zeros: the wrist joints' zero offsets (true angle = joint value + zero) [rad].
    """

    r_B: float
    r_P: float
    cos_phi: tuple[float, float, float]
    sin_phi: tuple[float, float, float]
    d4: float
    d5: float
    d6: float
    errors: tuple[tuple[float, ...], ...] | None = None
    zeros: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_design(cls, design: Design, calibration: Calibration | None = None) -> Geometry:
        """Geometry of ``design``, as built when a ``calibration`` is given."""
        cos_phi = tuple(math.cos(p) for p in LEG_ANGLES)
        sin_phi = tuple(math.sin(p) for p in LEG_ANGLES)
        if calibration is None or calibration.is_zero:
            return cls(design.r_B, design.r_P, cos_phi, sin_phi, design.d4, design.d5,
                       design.d6)
        legs = np.column_stack([calibration.base, calibration.platform,
                                calibration.length_offsets])
        d4, d5, d6 = np.array([design.d4, design.d5, design.d6]) + calibration.wrist_lengths
        return cls(design.r_B, design.r_P, cos_phi, sin_phi, float(d4), float(d5), float(d6),
                   tuple(tuple(float(x) for x in row) for row in legs),
                   tuple(float(x) for x in calibration.zero_offsets))

    def _ring(self, radius: float, columns: slice) -> np.ndarray:
        ring = radius * np.column_stack([self.cos_phi, self.sin_phi, np.zeros(3)])
        return ring if self.errors is None else ring + np.array(self.errors)[:, columns]

    @property
    def base_points(self) -> np.ndarray:
        """(3, 3) rows B_i in {0} [m]."""
        return self._ring(self.r_B, slice(0, 3))

    @property
    def platform_points(self) -> np.ndarray:
        """(3, 3) rows P_i in {3} [m]."""
        return self._ring(self.r_P, slice(3, 6))

    @property
    def length_offsets(self) -> np.ndarray:
        """(3,) true leg length minus the slide joint's value [m]."""
        return np.zeros(3) if self.errors is None else np.array(self.errors)[:, 6]


def platform_axes(xp, t1, t2):
    """Columns of R03 = Rx(θ1) Ry(θ2): x3, y3, z3 as component triples."""
    return axes(xp.cos(t1), xp.sin(t1), xp.cos(t2), xp.sin(t2))


def axes(c1, s1, c2, s2):
    """Columns of R03 from the cosines and sines of θ1 and θ2."""
    return (c2, s1 * s2, -c1 * s2), (0.0 * c1, c1, s1), (s2, -s1 * c2, c1 * c2)


#: arrays of at most this many poses compute the three legs in one numpy call (fewer calls
#: pay for the (3, n) temporaries up to about here; beyond, they leave the cache)
STACKED = 1024


def mounts(g: Geometry, like) -> list:
    """The legs' ``(cos φ_i, sin φ_i, errors)`` for the formulas below, given an input ``like``.

    ``errors`` is None on the drawing, else the leg's row of :attr:`Geometry.errors`. Three
    such triples of floats; or, for an array of at most :data:`STACKED` poses, one triple of
    (3, 1) columns, so that each formula computes the three legs in one numpy call as (3, n)
    arrays (the same operations on each element, so the same values, in a third of the
    calls).
    """
    if isinstance(like, np.ndarray) and like.ndim == 1 and like.size <= STACKED:
        errors = None if g.errors is None else tuple(np.array(g.errors).T[:, :, None])
        return [(np.array(g.cos_phi)[:, None], np.array(g.sin_phi)[:, None], errors)]
    return list(zip(g.cos_phi, g.sin_phi, g.errors or (None,) * 3, strict=True))


def moved(errors, x3, y3, z3, w, bx, by) -> tuple:
    """A built leg's P_i (``w`` on the drawing, moved by R03 dP) and c = P_i - B_i.

    ``errors`` the leg's :attr:`Geometry.errors` row; ``bx, by`` the drawing's B_i.
    """
    dbx, dby, dbz, dpx, dpy, dpz = errors[:6]
    wx = w[0] + dpx * x3[0] + dpy * y3[0] + dpz * z3[0]
    wy = w[1] + dpx * x3[1] + dpy * y3[1] + dpz * z3[1]
    wz = w[2] + dpx * x3[2] + dpy * y3[2] + dpz * z3[2]
    return (wx, wy, wz), (wx - bx - dbx, wy - by - dby, wz - dbz)


def per_leg(rows: list) -> list:
    """The values of :func:`mounts`' legs, leg by leg (a (3, n) value holds three legs)."""
    if len(rows) == 1:
        return [v[i] for i in range(3) for v in rows[0]]
    return [v for leg in rows for v in leg]


def leg_joints(xp, g: Geometry, x3, y3, z3, t3, rates: bool = False) -> list:
    """The 18 leg joint values (sx, sy, sz, slide, ux, uy per leg) of a platform placement.

    ``x3, y3, z3`` are the columns of R03 and ``t3 = |O0 O3|``, so ``O3 = t3 z3``.
    ``rates``: also the 9 entries (row-major) of K = ∂(l1, l2, l3)/∂(θ1, θ2, θ3) from the
    same leg vectors (:func:`leg_gradients`' formulas, the same values bit for bit):
    returns (joints, K).
    """
    rp, rb = g.r_P, g.r_B
    x0, x1, x2 = x3
    y0, y1, y2 = y3
    z0, z1, z2 = z3
    o0, o1, o2 = t3 * z0, t3 * z1, t3 * z2
    out, k = [], []
    for cf, sf, errors in mounts(g, t3):
        # g0, g1: first two columns of R03 Rz(φ) (the platform frame at P_i); z3 is the third
        g00, g01, g02 = cf * x0 + sf * y0, cf * x1 + sf * y1, cf * x2 + sf * y2
        g10, g11, g12 = cf * y0 - sf * x0, cf * y1 - sf * x1, cf * y2 - sf * x2
        # leg vector B_i -> P_i in {0}, eq. (2)
        wx, wy, wz = o0 + rp * g00, o1 + rp * g01, o2 + rp * g02  # P_i
        if errors is None:
            vx, vy, vz = wx - rb * cf, wy - rb * sf, wz
        else:
            (wx, wy, wz), (vx, vy, vz) = moved(errors, x3, y3, z3, (wx, wy, wz), rb * cf,
                                               rb * sf)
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
        slide = length if errors is None else length - errors[6]
        out.append([sx, sy, xp.arctan2(-m01, m11), slide, xp.arcsin(m21),
                    xp.arctan2(-m20, m22)])
        if rates:  # c·(e_x × P), c·((Rx e_y) × P), c·z3 over l, c = v
            k.append([(vz * wy - vy * wz) * inv,
                      (vx * (y1 * wz - y2 * wy) + vy * y2 * wx - vz * y1 * wx) * inv, m22])
    return (per_leg(out), per_leg(k)) if rates else per_leg(out)


def wrist_angles(xp, r00, r01, r10, r11, r02, r12, r22, previous):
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
    return seamed(xp, t4), t5, seamed(xp, t6), singular


def seamed(xp, roll):
    """A roll angle in (-π, π] with those within :data:`SEAM` of -π returned as π."""
    return xp.where(roll < SEAM - math.pi, math.pi, roll)


def axis_frame(xp, ax, ay, az):
    """θ1, θ2 and the columns of R03 for a central axis along (ax, ay, az) (any length)."""
    # axis = |axis| (sin θ2, -sin θ1 cos θ2, cos θ1 cos θ2): the axes need no trigonometry
    ryz = xp.sqrt(ay * ay + az * az)
    dist = xp.sqrt(ax * ax + ryz * ryz)
    return (xp.arctan2(-ay, az), xp.arcsin(ax / dist),
            axes(az / ryz, -ay / ryz, ryz / dist, ax / dist))


def along_axis(xp, g: Geometry, ax, ay, az, reach, r, previous,
                rates: bool = False) -> tuple[list, object, list | None]:
    """All 24 joint values when the central axis points along (ax, ay, az) (any length).

    ``reach`` is |O0 O3| = θ3; ``r`` the 9 entries of R06 (row-major). Also returns whether
    the wrist is singular (θ4 kept by the branch rule), and the entries of K when ``rates``
    (else None; see :func:`legs`).
    """
    t1, t2, (x3, y3, z3) = axis_frame(xp, ax, ay, az)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    # R36 = R03ᵀ R06: entry (i, j) is (column i of R03) · (column j of R06)
    c0, c1, c2 = (r00, r10, r20), (r01, r11, r21), (r02, r12, r22)

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    zeros = g.zeros if any(g.zeros) else None
    if zeros is not None and previous is not None:  # the joints' values -> true angles
        previous = tuple(p + z for p, z in zip(previous, zeros, strict=True))
    *wrist, singular = wrist_angles(xp, dot(x3, c0), dot(x3, c1), dot(y3, c0), dot(y3, c1),
                              dot(x3, c2), dot(y3, c2), dot(z3, c2), previous)
    if zeros is not None:  # true angles -> the joints' values, rolls in (-π, π] as there
        wrist = [seamed(xp, wrap(w - z)) if k != 1 else w - z
                 for k, (w, z) in enumerate(zip(wrist, zeros, strict=True))]
    legs, k = leg_joints(xp, g, x3, y3, z3, reach, True) if rates else \
        (leg_joints(xp, g, x3, y3, z3, reach), None)
    return legs + [t1, t2, reach, *wrist], singular, k


def inverse(xp, g: Geometry, p, r, previous) -> tuple[list, object]:
    """All 24 joint values of one TCP pose (or a chunk), and the wrist-singular flag.

    ``p`` (x, y, z), ``r`` the 9 entries of R06.
    """
    o5x, o5y, o5z = p[0] - g.d6 * r[2], p[1] - g.d6 * r[5], p[2] - g.d6 * r[8]
    # θ3 < 0 when the wrist centre is too close to O0: the central_slide range flags it
    reach = xp.sqrt(o5x * o5x + o5y * o5y + o5z * o5z) - (g.d4 + g.d5)
    return along_axis(xp, g, o5x, o5y, o5z, reach, r, previous)[:2]


def platform_joints(xp, g: Geometry, o3, r, *, rates: bool = False):
    """All 24 joint values with the platform centre at ``o3`` and the tool at R06 = ``r``.

    ``rates``: also the 9 entries (row-major) of K = ∂(l1, l2, l3)/∂(θ1, θ2, θ3) there,
    units m/rad and 1, computed from the same leg vectors: returns (joints, K).
    """
    reach = xp.sqrt(o3[0] * o3[0] + o3[1] * o3[1] + o3[2] * o3[2])
    joints, _, k = along_axis(xp, g, o3[0], o3[1], o3[2], reach, r, None, rates)
    return (joints, k) if rates else joints


def leg_gradients(xp, g: Geometry, x3, y3, z3, t3) -> list:
    """Per leg: ``(c·∂P/∂θ1, c·∂P/∂θ2, c·∂P/∂θ3, |c|²)`` with c = B_i -> P_i.

    ``∂P_i/∂θ`` are the velocities of the platform point P_i per unit rate of θ1, θ2, θ3:
    ``e_x × P_i``, ``(Rx(θ1) e_y) × P_i`` and ``z3``. Hence ``∂l_i/∂θ_j = c·∂P_i/∂θ_j / l_i``.
    """
    rp, rb = g.r_P, g.r_B
    c1, s1 = y3[1], y3[2]
    out = []
    for cf, sf, errors in mounts(g, t3):
        wx = t3 * z3[0] + rp * (cf * x3[0] + sf * y3[0])  # P_i in {0}
        wy = t3 * z3[1] + rp * (cf * x3[1] + sf * y3[1])
        wz = t3 * z3[2] + rp * (cf * x3[2] + sf * y3[2])
        if errors is None:
            cx, cy, cz = wx - rb * cf, wy - rb * sf, wz
        else:
            (wx, wy, wz), (cx, cy, cz) = moved(errors, x3, y3, z3, (wx, wy, wz), rb * cf,
                                               rb * sf)
        out.append([cz * wy - cy * wz,                                      # e_x × P
                    cx * (c1 * wz - s1 * wy) + cy * s1 * wx - cz * c1 * wx,  # (Rx e_y) × P
                    cx * z3[0] + cy * z3[1] + cz * z3[2],                    # z3
                    cx * cx + cy * cy + cz * cz])
    flat = per_leg(out)
    return [tuple(flat[4 * i:4 * i + 4]) for i in range(3)]


def central_axis(xp, g: Geometry, lengths, theta, tol: float, max_iter: int):
    """Newton's method on eq. (2); returns (θ1, θ2, θ3, residual, iterations).

    Residual ``f_i = |c_i|² - l_i²`` with ``c_i = O3 + R03 p_i - b_i``; its gradient is twice
    :func:`leg_gradients`; the 3×3 system is solved by Cramer's rule. ``residual`` is
    max_i | |c_i| - l_i | [m] at the returned iterate.
    """
    t1, t2, t3 = theta
    if g.errors is not None:  # the slides' values plus the offsets: the true lengths
        lengths = [length + e[6] for length, e in zip(lengths, g.errors, strict=True)]
    it = 0
    while True:
        x3, y3, z3 = platform_axes(xp, t1, t2)
        rows, f = [], []
        residual = 0.0 * t1
        for (da, db, dc, sq), length in zip(leg_gradients(xp, g, x3, y3, z3, t3), lengths,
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


def tcp(xp, g: Geometry, t1, t2, t3, t4, t5, t6):
    """TCP position (3 components) and R06 (9 entries, row-major) of serial coordinates.

    ``t4, t5, t6`` are the wrist joints' values (the true angles less the built machine's
    zeros, :attr:`Geometry.zeros`).
    """
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = platform_axes(xp, t1, t2)
    if any(g.zeros):
        t4, t5, t6 = t4 + g.zeros[0], t5 + g.zeros[1], t6 + g.zeros[2]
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
