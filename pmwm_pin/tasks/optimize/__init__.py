"""Optimal design: a multi-objective search over up to eight design parameters.

The parameters (:mod:`~pmwm_pin.tasks.optimize.space`): r_B, r_P, l_min, stroke, d4, d5, d6 and
the spherical joints' half-range, each with bounds (the default search varies the first
four). Every candidate is evaluated by the study's own analyses
(:mod:`~pmwm_pin.tasks.optimize.evaluation`) into four objectives: margin (larger is better), peak
leg force, deflection and peak motor torque (smaller is better); a design that fails is a
record with its reason, never a crash.

Methods (:mod:`~pmwm_pin.tasks.optimize.methods`): NSGA-II from pymoo (``"nsga2"``) or a Latin
hypercube (``"lhs"``, the baseline), both reproducible from the seed. Each record is appended
to ``results.jsonl`` (:mod:`~pmwm_pin.tasks.optimize.results`) as soon as it is known; a search
started again with the same settings replays the same candidates and evaluates only the
missing ones. Evaluations run on Dask (:mod:`~pmwm_pin.tasks.optimize.run`): a local cluster or any
scheduler; a worker that dies loses no result. The output (:mod:`~pmwm_pin.tasks.optimize.outcome`):
``summary.json`` (the hypervolume, final and as it grew, and the Pareto designs), figures,
and the winner's URDF and study.
"""

from pmwm_pin.tasks.optimize.evaluation import design_of, evaluate_candidate
from pmwm_pin.tasks.optimize.front import hypervolume, pareto
from pmwm_pin.tasks.optimize.methods import lhs_candidates
from pmwm_pin.tasks.optimize.outcome import write_outputs
from pmwm_pin.tasks.optimize.results import ResultsFile, order
from pmwm_pin.tasks.optimize.run import (
    SearchResult,
    close_client,
    continuing,
    dask_runner,
    local_client,
    score,
    search,
    serial_runner,
)
from pmwm_pin.tasks.optimize.space import (
    DEFAULT_BOUNDS,
    DEFAULT_PARAMETERS,
    IDEAL_POINT,
    METHODS,
    OBJECTIVES,
    PARAMETERS,
    REFERENCE_POINT,
    UNITS,
    SearchConfig,
    read_bounds,
)

__all__ = ["DEFAULT_BOUNDS", "DEFAULT_PARAMETERS", "IDEAL_POINT", "METHODS", "OBJECTIVES",
           "PARAMETERS", "REFERENCE_POINT", "UNITS", "ResultsFile",
           "SearchConfig", "SearchResult", "close_client", "continuing",
           "dask_runner", "design_of", "evaluate_candidate",
           "hypervolume", "lhs_candidates", "local_client", "order", "pareto", "read_bounds",
           "score", "search", "serial_runner", "write_outputs"]
