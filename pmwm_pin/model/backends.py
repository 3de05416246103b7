"""The math back ends the closed form is written against (see :mod:`pmwm_pin.model.equations`).

The formulas are written once, on components (scalars or arrays), against a small math
namespace: :class:`FloatMath` runs them on Python floats with :mod:`math` (one pose, a few
µs), :class:`ArrayMath` on numpy arrays in chunks of :data:`CHUNK` poses.
"""

from __future__ import annotations

import math

import numpy as np

CHUNK = 4096  #: poses per numpy chunk (keeps the temporaries in cache)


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
