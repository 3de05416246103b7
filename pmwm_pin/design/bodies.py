"""The description's bodies as a design sizes them: derived dimensions, collision primitives.

The xacro (``description/pmwm.urdf.xacro``) derives its bodies' sizes from the design
parameters (its ``xacro:property`` block and ``capsule_collision`` macro); these are the
same formulas in Python, with numbers alone (no Pinocchio, no coal), so that a
:class:`~pmwm_pin.design.parameters.Design` can refuse a design that leaves a body without a size
(:func:`check_sizes`) and :mod:`.template` can re-dimension a model. Lengths in m.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pmwm_pin.exceptions import SizelessBody

if TYPE_CHECKING:
    from pmwm_pin.design.parameters import Design


def dimensions(d: Design) -> dict[str, float]:
    """The xacro's derived dimensions [m] (its ``xacro:property`` block)."""
    r_housing = 0.08 * d.r_B
    r_ctube = 0.1 * d.r_B
    t_plat = 0.04
    z_wrist0 = -d.d4 + t_plat / 2
    return {"r_housing": r_housing, "r_rod": 0.6 * r_housing, "s_housing0": 0.06,
            "L_housing": d.l_min - 0.08, "s_rod1": 0.05, "L_rod": d.l_min - 0.12,
            "r_ctube": r_ctube, "r_crod": 0.6 * r_ctube, "s_ctube0": 0.08,
            "L_ctube": 0.75 * d.l_min, "L_crod": 0.75 * d.l_min, "R_base": d.r_B / 0.87,
            "t_base": 0.04, "z_base": -0.03, "t_plat": t_plat, "r_wrist": 0.07,
            "z_wrist0": z_wrist0, "L_wrist": (d.d5 - z_wrist0) / 0.8, "r_spindle": 0.06,
            "r_joint": 0.03}


def collision_shapes(d: Design) -> dict[str, tuple[str, float, float, float]]:
    """Collision primitives by Pinocchio's geometry name (``<link>_<n>``).

    Each is (kind, radius, length, z) [m]: a ``"capsule"`` or ``"cylinder"`` along z of the
    link frame, centred at z.
    """
    k = dimensions(d)

    def capsule(r, z0, z1):  # the xacro's capsule_collision
        return ("capsule", r, z1 - z0 - 2 * r, 0.5 * (z0 + z1))

    out = {"base_link_0": ("cylinder", k["R_base"], k["t_base"],
                           k["z_base"] - k["t_base"] / 2),
           "central_tube_0": capsule(k["r_ctube"], k["s_ctube0"], k["L_ctube"]),
           "platform_0": ("cylinder", 1.1 * d.r_P, k["t_plat"], 0.0),
           "central_rod_0": capsule(k["r_crod"], -k["L_crod"], -k["t_plat"] / 2),
           "wrist_roll_link_0": ("cylinder", k["r_wrist"], 0.6 * k["L_wrist"],
                                 k["z_wrist0"] + 0.3 * k["L_wrist"]),
           "spindle_0": ("cylinder", k["r_spindle"], 0.55 * d.d6 - 1.3 * k["r_wrist"],
                         0.5 * (1.3 * k["r_wrist"] + 0.55 * d.d6)),
           "spindle_1": ("cylinder", 0.25 * k["r_spindle"], 0.45 * d.d6,
                         0.5 * (0.55 + 1.0) * d.d6)}
    for i in (1, 2, 3):
        out[f"leg{i}_housing_0"] = capsule(k["r_housing"], k["s_housing0"], k["L_housing"])
        out[f"leg{i}_rod_0"] = capsule(k["r_rod"], -k["L_rod"], -k["s_rod1"])
    return out


#: The design parameters that size each collision primitive, the first named when one has
#: no size (a capsule's length is its segment less twice a radius that grows with r_B).
_SIZED_BY = {"base_link_0": ("r_B",), "central_tube_0": ("l_min", "r_B"),
             "platform_0": ("r_P",), "central_rod_0": ("l_min", "r_B"),
             "wrist_roll_link_0": ("d5", "d4"), "spindle_0": ("d6",), "spindle_1": ("d6",),
             **{f"leg{i}_{body}_0": ("l_min", "r_B") for i in (1, 2, 3)
                for body in ("housing", "rod")}}


def check_sizes(d: Design) -> None:
    """Raise :class:`SizelessBody` when a collision primitive of the description has no size.

    The description scales its bodies with the design (tube length ``l_min - 0.08``, the
    spindle's cylinder ``0.55 d6 - 0.091``, ...); a design that leaves one of them with a
    length or radius ≤ 0 has no description.
    """
    for name, (kind, radius, length, _) in collision_shapes(d).items():
        if not (radius > 0 and length > 0):
            keys = _SIZED_BY[name]
            raise SizelessBody(keys[0], {k: getattr(d, k) for k in keys},
                               f"leaves the description's {kind} {name[:-2]} with length "
                               f"{length:.4g} m and radius {radius:.4g} m (both must be > 0)")
