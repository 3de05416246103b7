"""Validation of every value that enters pmwm_pin: numbers, arrays, settings.

One rule for all: a real number is an ``int`` or a ``float`` (numpy's included), never a
``bool``, a string, bytes, ``Decimal``, ``Fraction`` or a complex number; it must be finite
and within the bounds of what it stands for. Arrays must have real dtype (complex input is
refused, not cast with a warning), the expected shape and finite entries. Anything else
raises :class:`~pmwm_pin.exceptions.InvalidInput` (or ``InvalidDesign`` through ``error``)
naming the argument, the value and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from pmwm_pin.exceptions import InvalidInput, NonFiniteResult

Error = Callable[[str, object, str], Exception]


def _input_error(name: str, value: object, reason: str) -> Exception:
    return InvalidInput(name, f"{reason}, got {_show(value)}")


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def is_real(value: object) -> bool:
    """True for an int or float (numpy's included), not a bool, Decimal or Fraction."""
    if isinstance(value, bool | np.bool_):
        return False
    return isinstance(value, int | float | np.integer | np.floating)


def real(name: str, value: object, lo: float = -math.inf, hi: float = math.inf, *,
         lo_open: bool = False, error: Error = _input_error) -> float:
    """``value`` as a finite float in [lo, hi] ((lo, hi] with ``lo_open``)."""
    if not is_real(value):
        raise error(name, value, "must be a real number")
    try:
        x = float(value)
    except OverflowError:
        raise error(name, value, "is too large") from None
    if not math.isfinite(x):
        raise error(name, value, "must be finite")
    below = x <= lo if lo_open else x < lo
    if below or x > hi:
        if lo_open and lo == 0.0:
            raise error(name, value, f"must be positive and at most {hi:g}")
        left = "(" if lo_open else "["
        raise error(name, value, f"must be in {left}{lo:g}, {hi:g}]")
    return x


def integer(name: str, value: object, lo: int, hi: int, *,
            error: Error = _input_error) -> int:
    """``value`` as an int in [lo, hi] (a float is refused, even 3.0)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise error(name, value, "must be an integer")
    if not lo <= int(value) <= hi:
        raise error(name, value, f"must be an integer in [{lo}, {hi}]")
    return int(value)


def boolean(name: str, value: object) -> bool:
    """``value`` when it is a bool (``"no"``, 0 and 1 are refused)."""
    if not isinstance(value, bool | np.bool_):
        raise _input_error(name, value, "must be true or false")
    return bool(value)


def text_list(name: str, value: object) -> list[str]:
    """A list of strings (a lone string is refused: it is not a list of names)."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence):
        raise _input_error(name, value, "must be a list of names")
    if not all(isinstance(v, str) for v in value):
        raise _input_error(name, value, "must be a list of names (strings)")
    return list(value)


def real_array(name: str, value: object, shape: Sequence[int | None]) -> np.ndarray:
    """``value`` as a float array of ``shape`` (None: any length), finite.

    Raises:
        InvalidInput: not numeric, complex, boolean, wrong shape, or a non-finite entry
            (the first one is named).
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(name, f"not an array of numbers: {exc}") from None
    if arr.dtype.kind not in "iuf":
        what = {"c": "complex", "b": "boolean"}.get(arr.dtype.kind, f"not numeric "
                                                                  f"({arr.dtype})")
        raise InvalidInput(name, f"expected real numbers, got {what} values")
    _check_shape(name, arr, shape)
    arr = arr.astype(float, copy=False)
    finite = np.isfinite(arr)
    if not finite.all():
        where = np.unravel_index(int(np.argmin(finite.ravel())), arr.shape)
        index = tuple(int(i) for i in where) if arr.ndim > 1 else int(where[0])
        raise InvalidInput(name, f"non-finite value {arr[where]} at index {index}")
    return arr


def _check_shape(name: str, arr: np.ndarray, shape: Sequence[int | None]) -> None:
    """``arr`` has ``shape`` (None: any length there)."""
    fits = arr.ndim == len(shape) and all(s is None or s == n for s, n in
                                          zip(shape, arr.shape, strict=False))
    if not fits:
        want = ", ".join("N" if s is None else str(s) for s in shape)
        trail = "," if len(shape) == 1 else ""
        raise InvalidInput(name, f"expected shape ({want}{trail}), got {arr.shape}")


def finite_result(quantity: str, value: np.ndarray) -> np.ndarray:
    """``value`` when every entry is finite; else :class:`NonFiniteResult`."""
    if not np.isfinite(value).all():
        raise NonFiniteResult(quantity)
    return value


# ---------------------------------------------------------------------------- physical bounds
#: The largest values accepted for a machining robot of a few metres (SI). Beyond them an
#: input is a typing error, and the results would overflow or mean nothing.
MAX_FORCE = 1e6  #: process push or payload weight [N]
MAX_FEED = 10.0  #: tool or platform speed [m/s]
MIN_FEED = 1e-6  #: the slowest programmed feed [m/s] (0.06 mm/min; a slower one is a typo)
MAX_MASS = 1000.0  #: payload [kg]
MAX_LENGTH = 10.0  #: any length or offset [m]
MAX_SAMPLES = 1_000_000  #: samples of a path
