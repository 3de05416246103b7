"""What ``pmwm identify plan`` writes: trajectory.csv, summary.json, figures/excitation.png.

- ``trajectory.csv``: at :data:`pmwm_pin.analysis.excitation.WRITTEN_RATE` (500 Hz) over one
  period, ``t``, ``l1,l2,l3,theta4,theta5,theta6`` [m, rad], their rates ``v_l1`` …
  ``v_theta6`` [m/s, rad/s] and accelerations ``a_l1`` … ``a_theta6`` [m/s², rad/s²];
- ``summary.json``: the design, the duration, the harmonics and the coefficients, the
  ``condition_number`` of the base regressor (columns scaled to unit norm) and the raw one,
  the number of base parameters, the candidates tried and feasible, and each coordinate's
  peak rate and acceleration beside its limit;
- ``figures/excitation.png``: the six coordinates against time.

The folder follows :mod:`pmwm_pin.support.folders` (built beside, swapped in whole).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.analysis import excitation as ex
from pmwm_pin.analysis.control import effort_table
from pmwm_pin.support.folders import json_text, write_texts
from pmwm_pin.support.tables import csv_text

COORDINATES = ("l1", "l2", "l3", "theta4", "theta5", "theta6")
HEADER = ["t", *COORDINATES, *(f"v_{c}" for c in COORDINATES),
          *(f"a_{c}" for c in COORDINATES)]


def trajectory_rows(plan: ex.Plan) -> np.ndarray:
    """(N, 19) the rows of trajectory.csv."""
    t = np.arange(0.0, plan.excitation.period - 1e-12, 1.0 / ex.WRITTEN_RATE)
    return np.column_stack([t, *plan.excitation.at(t)])


def summary(robot, plan: ex.Plan) -> dict:
    """summary.json's table (see the module doc)."""
    rows = trajectory_rows(plan)
    _, _, vel, acc = ex.limits(robot)
    exc = plan.excitation
    return {
        "design": robot.design.name, "parameters": robot.design.as_json(),
        "duration_s": exc.period, "harmonics": int(exc.alpha.shape[1]),
        "rate_hz": ex.WRITTEN_RATE, "samples": len(rows),
        "centre": effort_table(exc.centre), "alpha": exc.alpha.tolist(),
        "beta": exc.beta.tolist(),
        "condition_number": plan.condition_number,
        "condition_number_raw": plan.condition_number_raw,
        "base_parameters": plan.base.count,
        "candidates_tried": plan.tried, "candidates_feasible": plan.feasible,
        "peak_rates": effort_table(np.abs(rows[:, 7:13]).max(axis=0)),
        "rate_limits": effort_table(vel / ex.LIMIT_SHARE),
        "peak_accelerations": effort_table(np.abs(rows[:, 13:19]).max(axis=0)),
        "acceleration_limits": effort_table(acc / ex.LIMIT_SHARE),
    }


def write_plan(robot, plan: ex.Plan, folder, *, figures: bool = True) -> Path:
    """Write the plan's folder (see the module doc); returns it."""
    rows = trajectory_rows(plan)
    return write_texts(folder, "identify", {
        "trajectory.csv": csv_text(HEADER, rows),
        "summary.json": json_text(summary(robot, plan))},
        (lambda out: _figure(rows, out / "excitation.png", robot.design.name)) if figures
        else None)


def _figure(rows: np.ndarray, path: Path, name: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import finish

    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for k in range(3):
        axes[0].plot(rows[:, 0], rows[:, 1 + k] * 1e3, label=f"leg {k + 1}")
        axes[1].plot(rows[:, 0], np.degrees(rows[:, 4 + k]), label=COORDINATES[3 + k])
    axes[0].set_ylabel("leg length [mm]")
    axes[1].set_ylabel("wrist angle [deg]")
    axes[1].set_xlabel("time [s]")
    return finish(fig, axes, f"excitation trajectory, design {name}", path)
