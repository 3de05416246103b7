"""The design space of a search: its parameters and their bounds, the objectives, the config.

Parameters (SI): the radii r_B and r_P, the shortest leg length l_min and the stroke, the
wrist offsets d4, d5 and d6 [m], and ``spherical_limit`` [rad], the half-range of the
spherical joints (the design's ``spherical_range`` is ±spherical_limit; the range the paper's
designs bind on). A search varies a chosen subset (by default the first four, as version 0.1
did); every other parameter comes from the base design.

Objectives, each with its sense: ``margin`` (the smallest distance to any constraint over the
desired cylinder at the working depth [m], larger is better), ``force`` (the peak leg force
on the screw motion [N]), ``deflection`` (the largest tool deflection over the cylinder [m])
and ``torque`` (the peak *static* motor torque on the screw motion: the push alone through
the drive trains, :func:`pmwm_pin.model.drives.peak_static_motor_torque` [N·m]),
smaller is better. The hypervolume is measured on the objectives in minimisation form scaled
so that the *ideal* point maps to 0 and the *reference* point to 1 on every axis, a design
beyond the ideal counted at it (a value in [0, 1]: the fraction of that box the designs
dominate).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from pmwm_pin.design.parameters import Design, limited_range, limits_of, searchable
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.support.files import read_settings
from pmwm_pin.task import DEFAULT_TASK, Task
from pmwm_pin.validation import integer, real

#: Every parameter a search can vary -> its unit, and the default bounds of a search; both
#: from the design parameters' own description (:func:`pmwm_pin.design.parameters.searchable`).
UNITS = {key: unit for key, (unit, _) in searchable().items()}
DEFAULT_BOUNDS = {key: bounds for key, (_, bounds) in searchable().items()}
PARAMETERS = tuple(UNITS)
DEFAULT_PARAMETERS = ("r_B", "r_P", "l_min", "stroke")  #: the set a search varies by default


def _upper(key: str) -> float:
    """Largest value of a searched parameter's bounds: the design's own physical limit."""
    rng = limited_range(key)
    if rng:  # the half width of a range: within both its ends' limits
        return min(abs(v) for v in limits_of(rng))
    return limits_of(key)[1]


@dataclass(frozen=True)
class Objective:
    """One objective: its sense, SI unit, and how people read it (label, unit, factor, digits)."""

    sense: str
    unit: str
    label: str
    shown_unit: str
    factor: float
    digits: int

    def text(self, value: float) -> str:
        """``value`` [SI] as people read it: ``peak leg force 21.67 kN``."""
        return f"{self.label} {value * self.factor:.{self.digits}f} {self.shown_unit}"


#: The four objectives, described once (see the module doc).
OBJECTIVE_TABLE = {
    "margin": Objective("max", "m", "margin", "mm", 1e3, 1),
    "force": Objective("min", "N", "peak leg force", "kN", 1e-3, 2),
    "deflection": Objective("min", "m", "deflection", "mm", 1e3, 3),
    "torque": Objective("min", "N·m", "peak static motor torque", "N·m", 1.0, 2),
}
OBJECTIVES = {k: o.sense for k, o in OBJECTIVE_TABLE.items()}  #: each objective's sense
OBJECTIVE_UNITS = {k: o.unit for k, o in OBJECTIVE_TABLE.items()}  #: each one's SI unit
#: The hypervolume's box, in each objective's own sense and unit: the ideal point (every
#: design is worse) and the reference point (a design must beat it to count).
IDEAL_POINT = {"margin": 0.25, "force": 0.0, "deflection": 0.0, "torque": 0.0}
REFERENCE_POINT = {"margin": 0.0, "force": 30_000.0, "deflection": 0.01, "torque": 50.0}
METHODS = ("nsga2", "lhs")


def bound_pair(where: str, key: str, pair: object) -> tuple[float, float]:
    """A validated (lower, upper) pair of bounds of parameter ``key``."""
    if isinstance(pair, str | bytes) or not isinstance(pair, Sequence) or len(pair) != 2:
        raise InvalidInput(where, f"expected [lower, upper], got {pair!r}")
    lo, hi = (real(where, v, 0.0, _upper(key), lo_open=True) for v in pair)
    if not lo < hi:
        raise InvalidInput(where, f"need lower < upper, got ({lo}, {hi})")
    return lo, hi


def _check_names(names: object) -> None:
    """The searched parameters: a non-empty list of known names, each once."""
    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        raise InvalidInput("parameters", f"expected a list of names, got {names!r}")
    for key in names:
        if key not in PARAMETERS:
            raise InvalidInput("parameters", f"{key!r} is unknown; valid: {', '.join(PARAMETERS)}")
    if len(set(names)) != len(names):
        raise InvalidInput("parameters", f"a name is given twice: {list(names)}")


def _bounds(bounds: object) -> dict[str, tuple[float, float]]:
    """Every parameter's search bounds: those given (validated), the defaults for the rest."""
    if not isinstance(bounds, Mapping):
        raise InvalidInput("bounds", f"expected a table, got {type(bounds).__name__}")
    for key in bounds:
        if key not in PARAMETERS:
            raise InvalidInput(f"bounds.{key}", f"unknown; valid: {', '.join(PARAMETERS)}")
    return {k: bound_pair(f"bounds.{k}", k, bounds.get(k, DEFAULT_BOUNDS[k]))
            for k in PARAMETERS}


def _check_box(ideal: dict[str, float], reference: dict[str, float]) -> None:
    """The reference point is worse than the ideal on every objective, in its own sense."""
    for key, sense in OBJECTIVES.items():
        better = ideal[key] > reference[key] if sense == "max" else ideal[key] < reference[key]
        if not better:
            raise InvalidInput(f"reference.{key}", f"{reference[key]} must be worse than the "
                               f"ideal {ideal[key]} ({key}: {sense})")


def _point(where: str, values: Mapping[str, object]) -> dict[str, float]:
    """A validated objective point (every objective, finite)."""
    if not isinstance(values, Mapping):
        raise InvalidInput(where, f"expected a table of objective = value, got {values!r}")
    for key in values:
        if key not in OBJECTIVES:
            raise InvalidInput(f"{where}.{key}", f"unknown; valid: {', '.join(OBJECTIVES)}")
    return {k: real(f"{where}.{k}", values[k]) for k in OBJECTIVES}


@dataclass(frozen=True)
class SearchConfig:
    """A design search.

    Attributes:
        method: ``"nsga2"`` (pymoo's NSGA-II) or ``"lhs"`` (a Latin hypercube, the baseline).
        parameters: the parameters varied (names of :data:`PARAMETERS`).
        bounds: parameter -> (lower, upper), in the parameter's unit; the defaults fill in.
        base: the design supplying every other parameter (default case II).
        objective: the objective that picks the winner among the Pareto designs.
        evaluations: candidates to evaluate in all.
        population: NSGA-II's population (default: evaluations / 10, within 20 … 100).
        seed: the random seed (the search is reproducible from it).
        reference, ideal: the hypervolume's box (each objective in its own sense and unit).
        task: the machining task and the analysis settings a candidate is evaluated with
            (and the winner studied with).
    """

    method: str = "nsga2"
    parameters: tuple[str, ...] = DEFAULT_PARAMETERS
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    base: Design = field(default_factory=lambda: Design.case("II"))
    objective: str = "force"
    evaluations: int = 400
    population: int | None = None
    seed: int = 0
    reference: Mapping[str, float] = field(default_factory=lambda: dict(REFERENCE_POINT))
    ideal: Mapping[str, float] = field(default_factory=lambda: dict(IDEAL_POINT))
    task: Task = DEFAULT_TASK

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InvalidInput("method", f"{self.method!r}; valid: {', '.join(METHODS)}")
        if self.objective not in OBJECTIVES:
            raise InvalidInput("objective", f"{self.objective!r}; valid: {', '.join(OBJECTIVES)}")
        _check_names(self.parameters)
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(self, "bounds", _bounds(self.bounds))
        object.__setattr__(self, "reference", _point("reference", self.reference))
        object.__setattr__(self, "ideal", _point("ideal", self.ideal))
        _check_box(self.ideal, self.reference)
        integer("evaluations", self.evaluations, 1, 10_000_000)
        if self.population is not None:
            integer("population", self.population, 4, 100_000)
        integer("seed", self.seed, 0, 2**32 - 1)

    @property
    def pop_size(self) -> int:
        """NSGA-II's population."""
        return self.population or min(100, max(20, self.evaluations // 10))

    def range_of(self, key: str) -> tuple[float, float]:
        """Bounds of a parameter, in its unit."""
        return self.bounds[key]

    def fingerprint(self) -> str:
        """A text that identifies the search (a results file belongs to one search).

        NSGA-II's budget is not part of it: its generations do not depend on the budget, so
        the same search with more evaluations continues where the results file ends (a
        Latin hypercube of another size is another sample).
        """
        data = {"method": self.method, "parameters": list(self.parameters),
                "bounds": {k: list(self.bounds[k]) for k in self.parameters},
                "base": self.base.as_json(),
                "seed": self.seed, "settings": _settings(self.task)}
        if self.method == "nsga2":
            data["population"] = self.pop_size
        else:
            data["evaluations"] = self.evaluations
        return json.dumps(data, sort_keys=True)


#: The settings a search's fingerprint always names (those of 0.3's evaluation settings): a
#: results file of 0.3 keeps its fingerprint; any other setting is named when not default.
_NAMED = ("resolution", "scan_step", "collision", "force", "samples", "stiffness_spacing")


def _settings(task: Task) -> dict[str, object]:
    """The task settings in a search's fingerprint (see :data:`_NAMED`)."""
    data = task.as_json()
    return {**{k: data[k] for k in _NAMED}, **task.changed()}


def read_bounds(path: str | os.PathLike) -> dict[str, tuple[float, float]]:
    """Search bounds from a TOML or YAML file, in each parameter's unit.

    A ``bounds`` table (or the top level) of ``parameter = [lower, upper]``.
    """
    data = read_settings(path, "--bounds")
    table = data.get("bounds", data)
    if not isinstance(table, Mapping):
        raise InvalidInput("--bounds", f"{path}: 'bounds' must be a table of parameter = "
                           f"[lower, upper], got {type(table).__name__}")
    out = {}
    for key, pair in table.items():
        if key not in PARAMETERS:
            raise InvalidInput(f"--bounds {key}", f"unknown; valid: {', '.join(PARAMETERS)}")
        out[key] = bound_pair(f"--bounds {key}", key, pair)
    return out
