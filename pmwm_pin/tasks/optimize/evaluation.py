"""The evaluation of one candidate design: the study's own analyses, as one record.

A candidate is its parameters applied to the base design (:func:`design_of`). It is evaluated
by the study's code: the desired fit (joint ranges, singularities, self-collision, to the
study's resolution), the screw motion with the working load at the working depth, the motor
torques through the drive trains, and the stiffness map. The record holds the four
objectives (see :mod:`pmwm_pin.tasks.optimize.space`), or, for a design that fails, the reason and
a *violation* [m]: how far the desired cylinder misses at the depth where it misses least
(1 when there is no such distance: an invalid design, an unreachable screw motion), which
lets the optimiser tell near misses from far ones.

The model of each candidate is the process's template model re-dimensioned
(:mod:`pmwm_pin.model.template`; no xacro rendering); ``reference=True`` builds it from the xacro
instead, as version 0.1 did. Both give the same record (``tests/test_optimize.py``).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Mapping

from pmwm_pin.design.parameters import Design, limited_range
from pmwm_pin.exceptions import PmwmError
from pmwm_pin.task import Task

#: The violation of a failure that has no distance (invalid design, unreachable path) [m].
NO_DISTANCE = 1.0


def design_of(base: Design, params: Mapping[str, float]) -> Design:
    """The design of a candidate: ``base`` with the searched parameters replaced.

    A ``<stem>_limit`` [its range's unit] sets ``<stem>_range`` to ±limit
    (:func:`pmwm_pin.design.parameters.searchable`).
    """
    changes: dict[str, object] = {}
    for key, value in params.items():
        rng = limited_range(key)
        changes[rng or key] = (-value, value) if rng else value
    return base.replace(**changes)


@functools.lru_cache(maxsize=1)
def _template():
    """The template model of this process (case II), built once (one per Dask worker)."""
    from pmwm_pin.model.core import PmwmModel

    return PmwmModel(Design.case("II"))


def evaluate_candidate(cid: str, params: Mapping[str, float], base: Design, task: Task, *,
                       reference: bool = False) -> dict:
    """Evaluate one candidate; never raises: a failure is a record with its reason.

    ``seconds`` in the record is the evaluation's time on its core [s].
    """
    start = time.perf_counter()
    record = {"id": cid, "params": {k: float(v) for k, v in params.items()}}
    try:
        out = _evaluate(design_of(base, params), task, reference)
    except PmwmError as exc:
        out = {"status": "failed", "reason": str(exc), "violation": NO_DISTANCE}
    except Exception as exc:  # a bug must not stop the search; it is recorded
        out = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}",
               "violation": NO_DISTANCE}
    return {**record, **out, "seconds": time.perf_counter() - start}


def _evaluate(design: Design, task: Task, reference: bool) -> dict:
    from pmwm_pin.analysis.with_task import desired_fit_of, screw_motion_of, stiffness_map_of
    from pmwm_pin.model.core import PmwmModel
    from pmwm_pin.model.drives import peak_static_motor_torque

    model = PmwmModel(design, template=None if reference else _template())
    fit = desired_fit_of(model, task, explain=False, smallest_margin=True)
    if not fit.meets:
        best = fit.limits[0]
        miss = -best.clearance if math.isfinite(best.clearance) else NO_DISTANCE
        return {"status": "failed", "violation": max(miss, 1e-9),
                "reason": f"does not meet the desired workspace (least violated at centre "
                          f"depth {best.depth:.3f} m: {best.binding})"}
    motion = screw_motion_of(model, fit.working_depth, task)
    smap = stiffness_map_of(model, fit.working_depth, task)
    margins = fit.margins()
    binding = min(margins, key=margins.get)
    return {"status": "ok", "reason": "", "depth_band": list(fit.depth_band),
            "working_depth": fit.working_depth, "binding": binding,
            "objectives": {"margin": float(margins[binding]), "force": motion.peak_leg_force,
                           "deflection": float(smap.displacement.max()),
                           "torque": peak_static_motor_torque(design, motion.efforts)}}
