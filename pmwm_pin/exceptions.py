"""The errors pmwm_pin raises: one base class, each subclass carrying its diagnostics.

The library never prints or exits; the CLI turns a :class:`PmwmError` into one line and exit
code 2.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass


class PmwmError(Exception):
    """Base class of every error raised by pmwm_pin."""


class InvalidDesign(PmwmError, ValueError):
    """A design parameter is unknown, non-finite, out of its range, or inconsistent.

    Attributes:
        parameter: name of the offending parameter.
        value: the value given.
        reason: what is wrong with it.
    """

    def __init__(self, parameter: str, value: object, reason: str):
        self.parameter = parameter
        self.value = value
        self.reason = reason
        shown = repr(value)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        super().__init__(f"design parameter {parameter}={shown}: {reason}")


class SizelessBody(InvalidDesign):
    """A design leaves a body of the description without a size (a length or radius ≤ 0).

    Several parameters may size one body (a leg housing's length is l_min - 0.14 - 0.16 r_B):
    ``parameter`` is one of them, and the message gives the others' values.

    Attributes (beyond :class:`InvalidDesign`'s):
        sizes: every parameter that sizes the body -> its value.
        detail: the body and its size.
    """

    def __init__(self, parameter: str, sizes: dict[str, float], detail: str):
        self.sizes, self.detail = dict(sizes), detail
        others = ", ".join(f"{k}={v!r}" for k, v in self.sizes.items() if k != parameter)
        super().__init__(parameter, self.sizes[parameter],
                         f"with {others}, {detail}" if others else detail)

    def naming(self, changed) -> SizelessBody:
        """The error naming a parameter in ``changed`` that sizes the body (``self`` if none)."""
        if self.parameter in changed:
            return self
        return next((SizelessBody(k, self.sizes, self.detail) for k in self.sizes
                     if k in changed), self)


class InvalidInput(PmwmError, ValueError):
    """An argument that is not a design parameter is malformed (shape, finiteness, name).

    Attributes:
        argument: name of the offending argument.
        reason: what is wrong with it.
    """

    def __init__(self, argument: str, reason: str):
        self.argument = argument
        self.reason = reason
        super().__init__(f"{argument}: {reason}")


class UsageError(PmwmError):
    """A command line that argparse rejects (the CLI prints it as one line, exit 2)."""


class DescriptionError(PmwmError):
    """The robot description could not be rendered, parsed or written."""


class OutputError(PmwmError):
    """A file or folder cannot be written, or writing it would replace what pmwm did not make.

    Attributes:
        path: the path as the user gave it.
        reason: what is wrong.
    """

    def __init__(self, path: os.PathLike | str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class FigureError(PmwmError):
    """A figure would show an empty panel (a defect: nothing is written)."""


class NonFiniteResult(PmwmError, ArithmeticError):
    """A computation overflowed: its result holds infinities or NaN (the inputs are too large).

    Attributes:
        quantity: what was computed.
    """

    def __init__(self, quantity: str, detail: str = ""):
        self.quantity = quantity
        extra = f" ({detail})" if detail else ""
        super().__init__(f"{quantity} is not finite{extra}: the inputs are too large")


@dataclass(frozen=True)
class Violation:
    """One violated constraint of a configuration.

    Attributes:
        name: joint name (``leg2_slide``, ``leg1_sy``) or constraint name.
        value: the value reached (m for prismatic joints, rad for revolute ones).
        lower: lower bound of the range, same unit.
        upper: upper bound of the range, same unit.
    """

    name: str
    value: float
    lower: float
    upper: float

    @property
    def is_length(self) -> bool:
        """True for a prismatic joint (value in metres)."""
        return self.name.endswith("_slide")

    def __str__(self) -> str:
        if self.is_length:
            v, lo, hi, unit = self.value, self.lower, self.upper, " m"
            fmt = "{:.4f}"
        else:
            v, lo, hi = (math.degrees(x) for x in (self.value, self.lower, self.upper))
            unit, fmt = "°", "{:.2f}"
        bound = f"> {fmt.format(hi)}{unit}" if self.value > self.upper else (
            f"< {fmt.format(lo)}{unit}"
        )
        return f"{self.name} at {fmt.format(v)}{unit} {bound}"


class Unreachable(PmwmError):
    """A pose or actuated coordinate vector is outside the workspace.

    Attributes:
        violations: every violated joint range, in the order of the model's joints.
    """

    def __init__(self, violations: list[Violation] | tuple[Violation, ...], detail: str = ""):
        self.violations = tuple(violations)
        text = "; ".join(str(v) for v in self.violations)
        if detail:
            text = f"{detail}; {text}" if text else detail
        super().__init__(f"unreachable: {text}")


class NoConvergence(PmwmError):
    """An iterative solver stopped before reaching its tolerance.

    Attributes:
        iterations: iterations performed.
        residual: norm of the residual at the last iterate.
    """

    def __init__(self, iterations: int, residual: float, what: str = "solver"):
        self.iterations = iterations
        self.residual = residual
        super().__init__(
            f"{what} did not converge: residual {residual:.3e} after {iterations} iterations"
        )


class SingularConfiguration(PmwmError):
    """A map was to be inverted at a singular configuration.

    Attributes:
        sigma_min: smallest singular value of the (scaled) matrix.
        kind: which part is singular (``"parallel"``, ``"serial"``).
    """

    def __init__(self, sigma_min: float, kind: str = ""):
        self.sigma_min = sigma_min
        self.kind = kind
        label = f"{kind} " if kind else ""
        super().__init__(f"{label}singular configuration: smallest singular value {sigma_min:.3e}")
