"""The description and the design: what is built, in numbers and as a URDF.

``parameters`` (:class:`Design`, the cases of Table I), ``bodies`` (the bodies a design sizes),
``description`` (xacro -> URDF and SRDF). ``pmwm_pin.design`` itself needs numpy alone.
"""

from .parameters import CASES, Design

__all__ = ["CASES", "Design"]
