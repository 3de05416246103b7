"""The two search methods: a Latin hypercube (the baseline) and NSGA-II (pymoo).

Both produce candidates in *generations*: lists of ``(id, parameters)`` evaluated together
(on Dask, in parallel). A candidate's id is ``r<generation>-<index>``; its parameters are
rounded to 1e-6 (µm and µrad) and kept within the bounds. ``evaluate(candidates)`` returns
their records in order, from ``results.jsonl`` when they are there. Everything random is
drawn from the config's seed and the records told back, so a search started again replays
the same candidates and evaluates only the missing ones.

NSGA-II (``pymoo.algorithms.moo.nsga2.NSGA2``, Latin-hypercube initial population, duplicates
eliminated) is driven by its ask-and-tell interface: the objectives are told in minimisation
form, and a failed design is told as infeasible with its violation as the constraint value,
so that it is ranked below every design that meets the workspace, nearer misses first.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from pmwm_pin.tasks.optimize.evaluation import NO_DISTANCE
from pmwm_pin.tasks.optimize.front import minimized
from pmwm_pin.tasks.optimize.space import OBJECTIVES, SearchConfig

Evaluate = Callable[[list[tuple[str, dict]]], list[dict]]


def _candidates(config: SearchConfig, generation: int, x: np.ndarray) -> list[tuple[str, dict]]:
    names = config.parameters
    return [(f"r{generation}-{k:05d}", dict(zip(names, row.tolist(), strict=True)))
            for k, row in enumerate(x)]


def _bounds(config: SearchConfig) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([config.range_of(k)[0] for k in config.parameters])
    hi = np.array([config.range_of(k)[1] for k in config.parameters])
    return lo, hi


def _rounded(config: SearchConfig, x: np.ndarray) -> np.ndarray:
    lo, hi = _bounds(config)
    return np.clip(np.round(x, 6), lo, hi)


def lhs_candidates(config: SearchConfig) -> list[tuple[str, dict]]:
    """The Latin hypercube: ``evaluations`` candidates over the bounds, one generation."""
    from scipy.stats import qmc

    lo, hi = _bounds(config)
    unit = qmc.LatinHypercube(d=len(config.parameters), seed=config.seed).random(
        config.evaluations)
    return _candidates(config, 0, _rounded(config, lo + unit * (hi - lo)))


def told(records: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) of records for pymoo: minimisation-form objectives and the constraint.

    A design that meets the workspace has G = 0 (feasible); one that fails has its violation
    [m] as G (> 0, infeasible) and F = 0 (never compared: infeasible designs are ranked by G).
    """
    f = np.zeros((len(records), len(OBJECTIVES)))
    g = np.zeros((len(records), 1))
    for i, rec in enumerate(records):
        if rec["status"] == "ok":
            f[i] = minimized([rec])[0]
        else:
            g[i, 0] = rec.get("violation", NO_DISTANCE)
    return f, g


def nsga2(config: SearchConfig, evaluate: Evaluate) -> None:
    """NSGA-II over the config's parameters until ``evaluations`` candidates are evaluated.

    The last generation is cut to the budget. The search stops early if NSGA-II has no new
    candidate to offer (every offspring a duplicate: a space too small for the budget).
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.problems.static import StaticProblem

    lo, hi = _bounds(config)
    problem = Problem(n_var=len(lo), n_obj=len(OBJECTIVES), n_ieq_constr=1, xl=lo, xu=hi)
    algorithm = NSGA2(pop_size=config.pop_size, sampling=LHS(), eliminate_duplicates=True)
    algorithm.setup(problem, termination=("n_eval", config.evaluations), seed=config.seed)
    generation = 0
    while algorithm.has_next():
        pop = algorithm.ask()
        pop = pop[:config.evaluations - algorithm.evaluator.n_eval]
        if not len(pop):
            break
        x = _rounded(config, pop.get("X"))
        pop.set("X", x)
        f, g = told(evaluate(_candidates(config, generation, x)))
        algorithm.evaluator.eval(StaticProblem(problem, F=f, G=g), pop)
        algorithm.tell(infills=pop)
        generation += 1


def run(config: SearchConfig, evaluate: Evaluate) -> None:
    """Run the config's method."""
    if config.method == "lhs":
        evaluate(lhs_candidates(config))
    else:
        nsga2(config, evaluate)
