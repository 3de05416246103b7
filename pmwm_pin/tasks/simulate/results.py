"""What a simulation writes: summary.json, simulation.csv and its figures (SI units).

The output folder follows :mod:`pmwm_pin.support.folders` (built beside, swapped in whole,
replacing only a folder ``pmwm simulate`` made):

- ``summary.json``: the settings (design, reference, engine, controller, gains, duration),
  the verdicts ``stable``, ``max_closed_loop_real_part`` [1/s] (and where it was found), the
  errors ``max_tcp_error_m``, ``max_contour_error_m``, ``max_tcp_drift_m``, the peak efforts
  and motor torques beside their limits, the samples each drive was clipped, and
  ``diverged_at_s`` (null for a run that stayed on its reference);
- ``simulation.csv``: per sample ``t,l1,l2,l3,theta4,theta5,theta6,x,y,z`` (the TCP in {0}),
  the reference of each (``l1_ref`` … ``z_ref``) and the efforts ``f1,f2,f3,tau4,tau5,tau6``;
- ``figures/tracking.png`` (TCP, contour and actuated errors) and ``figures/efforts.png``
  (efforts over their limits).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.analysis.control import effort_table
from pmwm_pin.model import drives
from pmwm_pin.model.joints import ACTUATED_NAMES
from pmwm_pin.support.folders import json_text, write_texts
from pmwm_pin.support.tables import csv_text

COORDINATES = ("l1", "l2", "l3", "theta4", "theta5", "theta6")
EFFORTS = ("f1", "f2", "f3", "tau4", "tau5", "tau6")
WRITES = ("summary.json", "simulation.csv", "figures")


def summary(res) -> dict:
    """The run's ``summary.json`` table (see the module doc)."""
    cfg, ctrl, design = res.config, res.controller, res.config.design
    peak = np.abs(res.efforts).max(axis=0)
    return {
        "design": design.name, "parameters": design.as_json(),
        "reference": Path(str(cfg.reference)).name if res.reference.kind == "table"
        else cfg.reference,
        "engine": cfg.engine, "controller": cfg.controller, "duration_s": cfg.duration,
        "identified": getattr(res.controller.robot, "identified", None) is not None,
        "gains": {"bandwidth_hz": cfg.gains.bandwidth, "damping": cfg.gains.damping,
                  "sample_rate_hz": cfg.gains.sample_rate, "kp": effort_table(ctrl.kp),
                  "kd": effort_table(ctrl.kd),
                  "units": "pd: N/m and N·s/m (legs), N·m/rad and N·m·s/rad (wrist); "
                           "computed-torque: 1/s² and 1/s"},
        "task": {"feed": cfg.task.feed, "force": cfg.task.force},
        "process_wrench": _wrench_note(res),
        "stable": res.stable,
        "max_closed_loop_real_part": res.spectrum.max_real_part,
        "linearised_at_s": list(res.spectrum.at),
        "max_tcp_error_m": float(res.tcp_error.max()),
        "max_contour_error_m": float(res.contour_error.max()),
        "max_tcp_drift_m": float(res.drift.max()),
        "peak_efforts": effort_table(peak),
        "effort_limits": effort_table(ctrl.limits),
        "peak_motor_torques": effort_table(drives.motor_torques(design, peak)),
        "motor_torque_limits": effort_table(drives.motor_torques(design, ctrl.limits)),
        "saturated_samples": {n: int(c) for n, c in zip(ACTUATED_NAMES, ctrl.saturated,
                                                        strict=True)},
        "samples": len(res.t),
        "diverged_at_s": res.diverged_at,
    }


def _wrench_note(res) -> str:
    ref = res.reference
    if ref.kind == "hold":
        return "none (a hold)"
    if ref.kind == "screw":
        return f"a {res.config.task.force:g} N push along the tool axis, all along"
    if ref.has_feed:
        return f"a {res.config.task.force:g} N push along the tool axis on the feed rows"
    return "none (the table has no feed column)"


def simulation_csv(res) -> str:
    """``simulation.csv``: the samples (see the module doc), numbers to 12 digits."""
    header = ["t", *COORDINATES, "x", "y", "z", *(f"{c}_ref" for c in COORDINATES),
              "x_ref", "y_ref", "z_ref", *EFFORTS]
    rows = np.column_stack([res.t, res.a, res.tcp, res.a_ref, res.tcp_ref, res.efforts])
    return csv_text(header, rows)


def write_results(res, folder, *, figures: bool = True) -> Path:
    """Write the run's folder (see the module doc); returns it."""
    from pmwm_pin.outputs.simulation_figures import simulation_figures

    return write_texts(folder, "simulate", {"summary.json": json_text(summary(res)),
                                            "simulation.csv": simulation_csv(res)},
                       (lambda out: simulation_figures(res, out)) if figures else None)
