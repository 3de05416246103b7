"""What ``pmwm calibrate plan`` writes: poses.csv, summary.json, figures/poses.png.

- ``poses.csv``: the planned encoder readings, columns ``l1,l2,l3,theta4,theta5,theta6``
  [m, rad], one measurement pose a row;
- ``summary.json``: the design, the count, the observability index O1 (Borm and Menq), the
  condition number and the singular values of the scaled identification Jacobian, the first
  two for as many poses drawn at random from the same candidates, the identified
  parameters, the unidentifiable ones (what each does instead) and the weak directions, the
  candidates;
- ``figures/poses.png``: the planned TCP positions (two views in {0}).

The folder follows :mod:`pmwm_pin.support.folders` (built beside, swapped in whole).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.analysis import calibration as cal
from pmwm_pin.analysis import measurement as ms
from pmwm_pin.support.folders import json_text, write_texts
from pmwm_pin.support.tables import csv_text

POSE_COLUMNS = ("l1", "l2", "l3", "theta4", "theta5", "theta6")
INDEX = "O1 of Borm and Menq: (σ1 ⋯ σr)^(1/r) / √n of the identification Jacobian, columns " \
        "scaled by their RMS over the candidates"


def identifiability_table(ident: cal.Identifiability) -> dict:
    """What poses identify, as summary.json gives it."""
    return {"identified": list(ident.names), "unidentifiable": list(ident.combinations),
            "weak": list(ident.weak), "condition_number": ident.condition_number,
            "observability_index": ident.observability,
            "singular_values": ident.singular_values.tolist()}


def summary(robot, plan: ms.PosePlan) -> dict:
    """summary.json's table (see the module doc)."""
    planned, randomly = plan.identifiability, plan.random
    return {
        "design": robot.design.name, "poses": len(plan.a), "index": INDEX,
        **identifiability_table(planned),
        "random_observability_index": randomly.observability,
        "random_condition_number": randomly.condition_number,
        "candidates_feasible": plan.candidates[0], "candidates_drawn": plan.candidates[1],
        "margin": ms.MARGIN,
    }


def write_plan(robot, plan: ms.PosePlan, folder, *, figures: bool = True) -> Path:
    """Write the plan's folder (see the module doc); returns it."""
    return write_texts(folder, "calibrate", {
        "poses.csv": csv_text(POSE_COLUMNS, plan.a),
        "summary.json": json_text(summary(robot, plan))},
        (lambda out: _figure(robot, plan, out / "poses.png")) if figures else None)


def _figure(robot, plan: ms.PosePlan, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    zero = np.zeros(len(cal.NAMES))
    points = cal.tcp(robot.design, zero, plan.a).positions * 1e3
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2)), strict=True):
        ax.scatter(points[:, i], points[:, j], s=14, c="tab:red")
        ax.set_xlabel(f"{'xyz'[i]}0 [mm]")
        ax.set_ylabel(f"{'xyz'[j]}0 [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{len(plan.a)} measurement poses (TCP in {{0}}), design "
                 f"{robot.design.name}: O1 {plan.identifiability.observability:.3g}, random "
                 f"{plan.random.observability:.3g}")
    fig.tight_layout()
    return save_figure(fig, path)
