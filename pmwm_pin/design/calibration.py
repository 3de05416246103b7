"""The geometric errors of a built PMWM, in numbers alone (no Pinocchio).

How far its joint centres, lengths and zeros are from the drawing.

A :class:`Calibration` holds 27 deviations from a :class:`~pmwm_pin.design.parameters.Design`
(all zero: the drawing), named in :data:`NAMES`:

- ``leg{i}_base_{x,y,z}``: the spherical joint centre B_i, in {0} [m];
- ``leg{i}_platform_{x,y,z}``: the universal joint centre P_i, in {3} [m];
- ``leg{i}_length_offset``: true length |B_i P_i| = encoder + offset [m];
- ``d4``, ``d5``, ``d6``: the wrist lengths [m] (the deviation is added to the design's);
- ``wrist_roll_zero``, ``wrist_pitch_zero``, ``tool_roll_zero``: true angle = encoder + zero
  [rad].

The joints' orientations (the mount frames Rz(φ_i), the axes of the central axis and of the
wrist) stay the drawing's. The xacro takes the per-leg centres, the offsets and the zeros as
arguments (:meth:`Calibration.xacro_args`); a calibrated URDF is rendered like any design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.parameters import LEG_ANGLES, Design
from pmwm_pin.exceptions import InvalidInput

LEGS = (1, 2, 3)
WRIST_ZEROS = ("wrist_roll_zero", "wrist_pitch_zero", "tool_roll_zero")
#: The 27 parameters in their order: base centres, platform centres, length offsets, wrist
#: lengths, wrist zeros
NAMES: tuple[str, ...] = (
    tuple(f"leg{i}_base_{c}" for i in LEGS for c in "xyz")
    + tuple(f"leg{i}_platform_{c}" for i in LEGS for c in "xyz")
    + tuple(f"leg{i}_length_offset" for i in LEGS)
    + ("d4", "d5", "d6") + WRIST_ZEROS)
#: unit and frame of each parameter
UNITS: tuple[str, ...] = ("m",) * 24 + ("rad",) * 3
FRAMES: tuple[str, ...] = (("{0}",) * 9 + ("{3}",) * 9 + ("leg axis",) * 3
                           + ("z3", "z3", "z6") + ("about z3", "about y4", "about z6"))
#: the largest deviation taken as a build error [m or rad]: beyond, it is another design
MAX_LENGTH, MAX_ANGLE = 0.05, 0.2


@dataclass(frozen=True)
class Calibration:
    """Deviations of a built machine from its design (see the module docstring).

    Attributes:
        values: the 27 deviations in :data:`NAMES` order (m, rad).
    """

    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.values) != len(NAMES):
            raise InvalidInput("calibration", f"expected {len(NAMES)} values "
                                              f"({', '.join(NAMES)}), got {len(self.values)}")
        for name, unit, value in zip(NAMES, UNITS, self.values, strict=True):
            bound = MAX_LENGTH if unit == "m" else MAX_ANGLE
            if not (isinstance(value, float) and math.isfinite(value)) or abs(value) > bound:
                raise InvalidInput(name, f"{value!r} is not a finite deviation within "
                                         f"±{bound} {unit} of the drawing")

    @classmethod
    def zero(cls) -> Calibration:
        """The drawing itself: every deviation zero."""
        return cls((0.0,) * len(NAMES))

    @classmethod
    def from_vector(cls, vector) -> Calibration:
        """From a vector of the 27 deviations in :data:`NAMES` order."""
        return cls(tuple(float(x) for x in np.asarray(vector, dtype=float).ravel()))

    @property
    def vector(self) -> np.ndarray:
        """(27,) the deviations."""
        return np.array(self.values)

    @property
    def is_zero(self) -> bool:
        """Whether this is the drawing."""
        return not any(self.values)

    def part(self, first: str, count: int) -> np.ndarray:
        """``count`` deviations from the one named ``first``."""
        k = NAMES.index(first)
        return self.vector[k:k + count]

    @property
    def base(self) -> np.ndarray:
        """(3, 3) rows: deviations of B_i in {0} [m]."""
        return self.part("leg1_base_x", 9).reshape(3, 3)

    @property
    def platform(self) -> np.ndarray:
        """(3, 3) rows: deviations of P_i in {3} [m]."""
        return self.part("leg1_platform_x", 9).reshape(3, 3)

    @property
    def length_offsets(self) -> np.ndarray:
        """(3,) true leg length minus encoder reading [m]."""
        return self.part("leg1_length_offset", 3)

    @property
    def wrist_lengths(self) -> np.ndarray:
        """(3,) deviations of d4, d5, d6 [m]."""
        return self.part("d4", 3)

    @property
    def zero_offsets(self) -> np.ndarray:
        """(3,) true wrist angles minus encoder readings [rad]."""
        return self.part("wrist_roll_zero", 3)

    def xacro_args(self, design: Design) -> dict[str, str]:
        """The xacro mappings of ``design`` as built: the design's, the centres, offsets, zeros."""
        args = design.xacro_args()
        if self.is_zero:
            return args
        value = drawing(design) + self.vector
        for i in LEGS:
            k = 3 * (i - 1)
            args[f"leg{i}_base"] = " ".join(repr(float(x)) for x in value[k:k + 3])
            args[f"leg{i}_platform"] = " ".join(repr(float(x)) for x in value[9 + k:12 + k])
            args[f"leg{i}_length_offset"] = repr(float(value[17 + i]))
        for name in ("d4", "d5", "d6", *WRIST_ZEROS):
            args[name] = repr(float(value[NAMES.index(name)]))
        return args


def drawing(design: Design) -> np.ndarray:
    """(27,) the drawing's values of the parameters: the centres, 0, d4-d6, 0 (m, rad)."""
    ring = np.column_stack([np.cos(LEG_ANGLES), np.sin(LEG_ANGLES), np.zeros(3)])
    return np.concatenate([(design.r_B * ring).ravel(), (design.r_P * ring).ravel(),
                           np.zeros(3), [design.d4, design.d5, design.d6], np.zeros(3)])


def read_calibration(path, design: Design) -> Calibration:
    """The :class:`Calibration` of a ``calibration.json`` (``pmwm calibrate fit``) for ``design``.

    Raises:
        InvalidInput: naming the file: not such a table with every parameter's deviation, or
            made for another design (its name or its drawing's values differ).
    """
    from pmwm_pin.support.tables import read_text

    source = str(path)
    table, deviations, theirs = _parsed(read_text(path, "calibration"), source)
    if table.get("design") != design.name:
        raise InvalidInput(source, f"was made for design {table.get('design')!r}, not for "
                           f"{design.name!r}")
    if not np.allclose(theirs, drawing(design), rtol=0, atol=1e-12):
        raise InvalidInput(source, f"its drawing values are not design {design.name!r}'s "
                           f"(made for another version of it)")
    try:
        return Calibration(tuple(deviations))
    except InvalidInput as exc:
        raise InvalidInput(source, f"{exc}") from None


def _parsed(text: str, source: str) -> tuple[dict, list[float], np.ndarray]:
    """A calibration.json's table, its deviations and its drawing values (NAMES order)."""
    import json

    try:
        table = json.loads(text)
        names = [row["name"] for row in table["parameters"]]
        rows = {row["name"]: row for row in table["parameters"]}
        deviations = [_number(rows[n], "deviation") for n in NAMES]
        theirs = np.array([_number(rows[n], "drawing") for n in NAMES])
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
        raise InvalidInput(source, f"is not a calibration.json of pmwm calibrate fit "
                           f"({type(exc).__name__}: {exc})") from None
    if sorted(names) != sorted(NAMES):
        odd = sorted({n for n in names if names.count(n) > 1 or n not in NAMES}, key=str)
        raise InvalidInput(source, f"holds parameters other than the {len(NAMES)} of a "
                           f"calibration, or some twice: {', '.join(map(str, odd))}")
    return table, deviations, theirs


def _number(row: dict, key: str) -> float:
    """A JSON number of a parameter's row (not a boolean, a string or null)."""
    value = row[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{row.get('name')}: {key} {value!r} is not a number")
    return float(value)
