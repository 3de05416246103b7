"""Design parameters of the PMWM and the design cases of Table I of the paper.

Every length is in metres, every angle in radians, every mass in kg. A :class:`Design` is
frozen, hashable and validated on construction: it is the one input from which the description
(``description/pmwm.urdf.xacro``) and every analysis are derived.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields

from pmwm_pin.design.bodies import check_sizes
from pmwm_pin.exceptions import InvalidDesign, SizelessBody
from pmwm_pin.validation import MAX_LENGTH, real

_DEG = math.pi / 180.0

#: The legs' angles φ_i about z0 (and z3) of the conventions [rad]: B_i = r_B (cos φ_i,
#: sin φ_i, 0) in {0}, P_i = r_P (cos φ_i, sin φ_i, 0) in {3}
LEG_ANGLES = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)
#: Table I of the paper (metres): r_B, r_P, l_min, stroke (l_max = l_min + stroke).
CASES: dict[str, dict[str, float]] = {
    "I": {"r_B": 0.300, "r_P": 0.150, "l_min": 0.600, "stroke": 0.800},
    "II": {"r_B": 0.500, "r_P": 0.250, "l_min": 0.900, "stroke": 0.800},
    "III": {"r_B": 0.500, "r_P": 0.250, "l_min": 1.200, "stroke": 0.800},
}

#: Physical bound of a body's mass [kg] (lengths: validation.MAX_LENGTH). A PMWM is a
#: machine of a few metres; values beyond these are typing errors, not designs.
MASS_LIMIT = 10_000.0
_HALF_TURN = (-math.pi, math.pi)
_QUARTER = (-math.pi / 2, math.pi / 2)
_MASSES = (0.0, MASS_LIMIT)


def _parameter(default, unit: str, text: str, limits: tuple[float, float], *,
               closed: bool = False, search: tuple[float, float] | None = None):
    """A design parameter, described once: everything else about it derives from this.

    ``default`` (case II's value), ``unit`` ("1" for a pure number), ``text`` (what it is),
    ``limits`` the physical bounds of its values (a range parameter: of both its ends; a
    scalar: lower bound excluded unless ``closed``), ``search`` the default bounds of a
    design search that varies it (a range parameter is searched as its symmetric half
    width ``<stem>_limit``), None when a search does not vary it. The CLI's flags and help,
    validation, the search space and the JSON of a design all read these.
    """
    return field(default=default, metadata={"unit": unit, "help": text, "limits": limits,
                                            "closed": closed, "search": search})


def unit_of(name: str) -> str:
    """The unit of design parameter ``name`` ("1": a pure number)."""
    return _FIELDS[name].metadata["unit"]


LIMIT = "_limit"  #: a range searched as its symmetric half width: ``<stem>_limit``


def searchable() -> dict[str, tuple[str, tuple[float, float]]]:
    """What a design search can vary: name -> (unit, default search bounds).

    A scalar parameter by its own name; a range parameter ``<stem>_range`` as its symmetric
    half width ``<stem>_limit`` (the range is then ±limit).
    """
    out = {}
    for name, f in _FIELDS.items():
        if f.metadata["search"] is not None:
            key = name[: -len("_range")] + LIMIT if name.endswith("_range") else name
            out[key] = (f.metadata["unit"], f.metadata["search"])
    return out


def limited_range(key: str) -> str | None:
    """The range parameter a searched ``<stem>_limit`` stands for; None for another key."""
    return key[: -len(LIMIT)] + "_range" if key.endswith(LIMIT) else None


def limits_of(name: str) -> tuple[float, float]:
    """The physical bounds of design parameter ``name`` (of each end of a range)."""
    return _FIELDS[name].metadata["limits"]


@dataclass(frozen=True)
class Design:
    """Parameters of one PMWM design (SI units). Defaults are design case II.

    Attributes:
        r_B: radius of the base joint circle, |O0 B_i| [m].
        r_P: radius of the platform joint circle, |O3 P_i| [m].
        l_min: shortest leg length |B_i P_i| [m].
        stroke: actuator stroke [m]; ``l_max = l_min + stroke``.
        d4: offset O3 -> O4 (wrist roll axis origin) along z3 [m].
        d5: offset O4 -> O5 (wrist centre) along z3 [m].
        d6: offset O5 -> O6 (tool centre point) along z6 [m].
        mount_tilt: tilt of the base about y, R_W0 = Ry(-mount_tilt) [rad].
        spherical_range: range of ``leg{i}_sx/sy/sz`` [rad] (Table II: ±25°).
        universal_range: range of ``leg{i}_ux/uy`` [rad] (Table II: ±20°).
        central_u_range: range of ``central_ux/uy`` [rad] (Table II: ±25°).
        central_slide_range: range of ``central_slide`` = θ3 = |O0 O3| [m].
        wrist_roll_range, wrist_pitch_range, tool_roll_range: wrist ranges [rad].
        m_housing, m_rod: actuator tube and piston rod masses [kg].
        m_joint: mass of each small joint body (spherical and universal crosses) [kg].
        m_central_tube, m_central_rod, m_platform: central axis and platform masses [kg].
        m_wrist_roll, m_wrist_pitch, m_spindle: wrist body masses [kg].
        leg_screw_lead: lead of each actuator's ball screw [m/rev] (10 mm, usual for a
            20 kN screw of this length).
        leg_gear_ratio: motor turns per screw turn (a 2:1 belt or gear stage).
        leg_efficiency: of the screw and its stage together (0.9, a ground ball screw).
        wrist_gear_ratio: motor turns per wrist-joint turn (100:1, a strain-wave gear).
        wrist_efficiency: of the wrist gears (0.85).
        leg_accel_limit: largest leg acceleration [m/s²] (5, a ball-screw axis of this size).
        wrist_accel_limit: largest wrist-joint acceleration [rad/s²] (20).
        leg_rotor_inertia, wrist_rotor_inertia: of each motor's rotor [kg·m²] (1.5e-4, a
            2 kW servo; 2e-5, a 400 W one); reflected to the joint by the reduction squared.
        leg_motor_torque, wrist_motor_torque: the peak torque of each motor [N·m] (20, 6):
            with the reduction and efficiency, the largest effort a controller can command.
    """

    r_B: float = _parameter(0.5, "m", "radius of the base joint circle |O0 B_i|",
                              (0.0, MAX_LENGTH), search=(0.35, 0.65))
    r_P: float = _parameter(0.25, "m", "radius of the platform joint circle |O3 P_i|",
                              (0.0, MAX_LENGTH), search=(0.15, 0.35))
    l_min: float = _parameter(0.9, "m", "shortest leg length |B_i P_i|", (0.0, MAX_LENGTH),
                                search=(0.7, 1.4))
    stroke: float = _parameter(0.8, "m", "actuator stroke (l_max = l_min + stroke)",
                                 (0.0, MAX_LENGTH), search=(0.5, 1.0))
    d4: float = _parameter(0.10, "m", "offset O3 -> O4 along z3", (0.0, MAX_LENGTH),
                             search=(0.05, 0.2))
    d5: float = _parameter(0.20, "m", "offset O4 -> O5 (wrist centre) along z3",
                             (0.0, MAX_LENGTH), search=(0.1, 0.3))
    d6: float = _parameter(0.25, "m", "offset O5 -> O6 (TCP) along z6", (0.0, MAX_LENGTH),
                             search=(0.17, 0.35))
    mount_tilt: float = _parameter(45.0 * _DEG, "rad", "tilt of the base about y",
                                     (0.0, math.pi / 2), closed=True)
    spherical_range: tuple[float, float] = _parameter((-25.0 * _DEG, 25.0 * _DEG), "rad",
                                                      "range of leg{i}_sx/sy/sz", _QUARTER,
                                                      search=(20.0 * _DEG, 35.0 * _DEG))
    universal_range: tuple[float, float] = _parameter((-20.0 * _DEG, 20.0 * _DEG), "rad",
                                                      "range of leg{i}_ux/uy", _QUARTER)
    central_u_range: tuple[float, float] = _parameter((-25.0 * _DEG, 25.0 * _DEG), "rad",
                                                      "range of central_ux/uy", _QUARTER)
    central_slide_range: tuple[float, float] = _parameter((0.2, 2.6), "m",
                                                          "range of central_slide = |O0 O3|",
                                                          (0.0, MAX_LENGTH))
    wrist_roll_range: tuple[float, float] = _parameter((-math.pi, math.pi), "rad",
                                                       "range of wrist_roll", _HALF_TURN)
    wrist_pitch_range: tuple[float, float] = _parameter((-math.pi / 2, math.pi / 2), "rad",
                                                        "range of wrist_pitch", _HALF_TURN)
    tool_roll_range: tuple[float, float] = _parameter((-math.pi, math.pi), "rad",
                                                      "range of tool_roll", _HALF_TURN)
    m_housing: float = _parameter(12.0, "kg", "mass of each actuator tube", _MASSES)
    m_rod: float = _parameter(6.0, "kg", "mass of each piston rod", _MASSES)
    m_joint: float = _parameter(0.8, "kg", "mass of each small joint body", _MASSES)
    m_central_tube: float = _parameter(15.0, "kg", "mass of the central tube", _MASSES)
    m_central_rod: float = _parameter(8.0, "kg", "mass of the central rod", _MASSES)
    m_platform: float = _parameter(25.0, "kg", "mass of the platform", _MASSES)
    m_wrist_roll: float = _parameter(8.0, "kg", "mass of the wrist roll body", _MASSES)
    m_wrist_pitch: float = _parameter(5.0, "kg", "mass of the wrist pitch body", _MASSES)
    m_spindle: float = _parameter(12.0, "kg", "mass of the spindle", _MASSES)
    leg_screw_lead: float = _parameter(0.01, "m/rev", "lead of each actuator's ball screw",
                                         (0.0, 0.1))
    leg_gear_ratio: float = _parameter(2.0, "1", "motor turns per screw turn", (0.0, 1000.0))
    leg_efficiency: float = _parameter(0.9, "1", "efficiency of the screw and its stage",
                                         (0.0, 1.0))
    wrist_gear_ratio: float = _parameter(100.0, "1", "motor turns per wrist-joint turn",
                                           (0.0, 10_000.0))
    wrist_efficiency: float = _parameter(0.85, "1", "efficiency of the wrist gears", (0.0, 1.0))
    leg_accel_limit: float = _parameter(5.0, "m/s²", "largest leg acceleration", (0.0, 1000.0))
    wrist_accel_limit: float = _parameter(20.0, "rad/s²", "largest wrist-joint acceleration",
                                            (0.0, 10_000.0))
    leg_rotor_inertia: float = _parameter(1.5e-4, "kg·m²", "rotor inertia of each leg motor",
                                            (0.0, 1.0), closed=True)
    wrist_rotor_inertia: float = _parameter(2e-5, "kg·m²", "rotor inertia of each wrist motor",
                                              (0.0, 1.0), closed=True)
    leg_motor_torque: float = _parameter(20.0, "N·m", "peak torque of each leg motor",
                                           (0.0, 10_000.0))
    wrist_motor_torque: float = _parameter(6.0, "N·m", "peak torque of each wrist motor",
                                             (0.0, 10_000.0))
    name: str = field(default="custom", compare=False)

    # ----------------------------------------------------------------- construction
    @classmethod
    def case(cls, name: str, **overrides: float) -> Design:
        """Design case ``"I"``, ``"II"`` or ``"III"`` of Table I, with optional overrides."""
        key = name.strip().upper() if isinstance(name, str) else None
        if key not in CASES:
            raise InvalidDesign("case", name, f"unknown design case; valid: {', '.join(CASES)}")
        label = "custom" if overrides else key
        try:
            return cls.from_mapping({**CASES[key], **overrides}, name=label)
        except SizelessBody as exc:  # name the parameter given, not the case's
            raise exc.naming(overrides) from None

    @classmethod
    def from_mapping(cls, values: Mapping[str, object], *, name: str = "custom") -> Design:
        """Build a design from ``{parameter: value}``, rejecting unknown names.

        Ranges may be given as a pair or as ``<range>_lower`` / ``<range>_upper`` entries,
        which is how the xacro args spell them.
        """
        if not isinstance(values, Mapping):
            raise InvalidDesign("design", values, "expected a table of parameters")
        kwargs: dict[str, object] = {}
        pending: dict[str, list[object | None]] = {}  # a range's ends given one by one
        for key, value in values.items():
            field_name, end = _parameter_of(key, value)
            if end is None:
                kwargs[field_name] = value
            else:
                pending.setdefault(field_name, [None, None])[end] = value
        defaults = cls()
        for rng, (lo, hi) in pending.items():
            base = _check_range(rng, kwargs.get(rng, getattr(defaults, rng)))
            kwargs[rng] = (base[0] if lo is None else lo, base[1] if hi is None else hi)
        return cls(**kwargs, name=name)

    def replace(self, **changes: object) -> Design:
        """A copy with ``changes`` applied (validated; unknown names rejected)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "name"}
        unknown = set(changes) - set(values)
        if unknown:
            bad = sorted(unknown)[0]
            raise InvalidDesign(bad, changes[bad], f"unknown parameter; valid: {', '.join(values)}")
        try:
            return dataclasses.replace(self, **changes, name="custom")
        except SizelessBody as exc:  # name a parameter changed, not one kept
            raise exc.naming(changes) from None

    # ----------------------------------------------------------------- validation
    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "name":
                continue
            value = getattr(self, f.name)
            if f.name.endswith("_range"):
                object.__setattr__(self, f.name, _check_range(f.name, value))
            else:
                object.__setattr__(self, f.name, _check_positive(f.name, value))
        if self.r_P >= self.r_B:
            raise InvalidDesign("r_P", self.r_P, f"must be smaller than r_B={self.r_B}")
        if not 0.0 <= self.mount_tilt < math.pi / 2:
            raise InvalidDesign("mount_tilt", self.mount_tilt, "must be in [0, pi/2) rad")
        check_sizes(self)  # the description's bodies must all have a size

    # ----------------------------------------------------------------- derived
    @property
    def l_max(self) -> float:
        """Longest leg length, ``l_min + stroke`` [m]."""
        return self.l_min + self.stroke

    @property
    def mid_depth(self) -> float:
        """Depth of O3 with every leg at mid-stroke and the platform parallel to the base [m].

        The depth shown when a design has no working depth (no desired-fit band).
        """
        mid = self.l_min + self.stroke / 2
        return math.sqrt(max(mid * mid - (self.r_B - self.r_P) ** 2, 0.0))

    def parameters(self) -> dict[str, object]:
        """Every parameter by name (ranges as ``(lower, upper)`` tuples), SI units."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "name"}

    def as_json(self) -> dict[str, object]:
        """Every parameter by name as JSON holds it (ranges as [lower, upper]), SI units."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.parameters().items()}

    def xacro_args(self) -> dict[str, str]:
        """The xacro mappings for ``description/pmwm.urdf.xacro`` (strings, full precision)."""
        args: dict[str, str] = {}
        for key, value in self.parameters().items():
            if key.endswith("_range"):
                stem = key[: -len("_range")]
                args[f"{stem}_lower"] = repr(float(value[0]))
                args[f"{stem}_upper"] = repr(float(value[1]))
            else:
                args[key] = repr(float(value))
        return args


def _parameter_of(key: object, value: object) -> tuple[str, int | None]:
    """The parameter a mapping's key sets: (field, None), or (range field, 0 lower / 1 upper)."""
    if not isinstance(key, str):
        raise InvalidDesign(str(key), value, "parameter names are strings")
    if key in _FIELDS:
        return key, None
    stem, _, side = key.rpartition("_")
    if side in ("lower", "upper") and f"{stem}_range" in _FIELDS:
        return f"{stem}_range", 0 if side == "lower" else 1
    raise InvalidDesign(key, value, f"unknown parameter; valid: {', '.join(sorted(_FIELDS))}")


def _check_positive(name: str, value: object) -> float:
    lo, hi = limits_of(name)
    return real(name, value, lo, hi, lo_open=not _FIELDS[name].metadata["closed"],
                error=InvalidDesign)


def _check_range(name: str, value: object) -> tuple[float, float]:
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 2:
        raise InvalidDesign(name, value, "must be a pair (lower, upper) of numbers")
    amin, amax = limits_of(name)
    try:
        lo, hi = (real(name, v, error=InvalidDesign) for v in value)
    except InvalidDesign as exc:  # name the pair, not the entry
        raise InvalidDesign(name, value, exc.reason) from None
    if not lo < hi:
        raise InvalidDesign(name, value, "empty or inverted range: lower must be < upper")
    if lo < amin - 1e-12 or hi > amax + 1e-12:
        raise InvalidDesign(name, value, f"must lie within [{amin:.6g}, {amax:.6g}]")
    return (lo, hi)


_FIELDS = {f.name: f for f in fields(Design) if f.name != "name"}  #: each parameter's field
