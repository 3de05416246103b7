"""What ``pmwm calibrate fit`` reads and writes (SI units).

Reads ``MEASURED.csv`` with the columns :data:`MEASURED_COLUMNS`: the encoder readings
(l1, l2, l3 [m], θ4, θ5, θ6 [rad]) and the measured TCP position in {0} [m], a pose a row;
optionally a held-out file of the same form. Writes:

- ``calibration.json``: every parameter of :mod:`pmwm_pin.design.calibration` by name, unit
  and frame: the drawing's value, the calibrated value, the deviation, its standard
  deviation, whether the measurements identified it; the unidentifiable parameters (what
  each does instead) and the weak directions;
- ``pmwm_<design>_calibrated.urdf``: the design's URDF as built;
- ``summary.json``: ``rms_before_m``, ``rms_after_m`` (on the fitted poses),
  ``validation_rms_before_m``, ``validation_rms_after_m`` (on the held-out ones, null
  without): the RMS over the poses of the norm of the position error [m], by the drawing
  and by the calibrated model; ``condition_number``, ``observability_index``,
  ``unidentifiable``, ``weak``; the residuals' standard deviation per coordinate;
- ``figures/residuals.png``: each pose's position error, drawing against calibrated;
- ``report.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.analysis import calibration as cal
from pmwm_pin.design import description
from pmwm_pin.design.calibration import FRAMES, NAMES, UNITS, drawing
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.support.folders import json_text, write_texts
from pmwm_pin.support.tables import (
    check_magnitude,
    check_ranges,
    read_columns,
    read_text,
)
from pmwm_pin.tasks.calibrate.plan import POSE_COLUMNS, identifiability_table

MEASURED_COLUMNS = (*POSE_COLUMNS, "x", "y", "z")
#: a measured TCP this far from the drawing's at the same readings is another frame or unit [m]
MAX_ERROR = 0.05
MAX_POSITION = 100.0  #: the largest coordinate a measurement may hold [m]


def read_measurements(robot, path) -> tuple[np.ndarray, np.ndarray]:
    """Encoder readings (N, 6) and measured TCP positions (N, 3) of a measurements file.

    Raises:
        InvalidInput: naming the file, and the line and column where it applies: a missing or
            unknown column, a cell that is not a finite number, a reading outside its
            joint's range, readings that do not assemble or put a passive joint out of its
            range, a measured position farther than :data:`MAX_ERROR` from the drawing's.
    """
    source = str(path)
    _, rows = read_columns(read_text(path, "measurements"), source, MEASURED_COLUMNS,
                           what="measurements table")
    a, measured = rows[:, :6], rows[:, 6:]
    check_magnitude(measured, MAX_POSITION, source, "xyz", "m")
    check_ranges(a, robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS], source,
                 POSE_COLUMNS)
    fk = cal.tcp(robot.design, np.zeros(len(NAMES)), a)
    for row in range(len(a)):
        if not fk.converged[row]:
            raise InvalidInput(source, f"line {row + 2}: the encoder readings do not "
                               "assemble (unreachable)")
        bad = robot.violations(fk.joints[row])
        if bad:
            raise InvalidInput(source, f"line {row + 2}: the readings put {bad[0]}")
    far = np.linalg.norm(measured - fk.positions, axis=1)
    if (far > MAX_ERROR).any():
        row = int(np.argmax(far > MAX_ERROR))
        raise InvalidInput(source, f"line {row + 2}: the measured TCP is {far[row]:.4g} m from "
                           f"the drawing's at these readings (more than {MAX_ERROR:g} m: "
                           "positions must be in {0}, in metres)")
    return a, measured


def calibration_table(robot, found: cal.Fit) -> dict:
    """calibration.json's table (see the module doc)."""
    nominal, deviation = drawing(robot.design), found.calibration.vector
    ident = set(found.identifiability.names)
    return {
        "design": robot.design.name,
        "conventions": "value = drawing + deviation; B_i in {0}, P_i in {3}; true leg length "
                       "= encoder + length offset; true wrist angle = encoder + zero",
        "parameters": [{"name": n, "unit": u, "frame": f, "drawing": float(nominal[k]),
                        "value": float(nominal[k] + deviation[k]),
                        "deviation": float(deviation[k]), "std": float(found.std[k]),
                        "identified": n in ident}
                       for k, (n, u, f) in enumerate(zip(NAMES, UNITS, FRAMES, strict=True))],
        "unidentifiable": list(found.identifiability.combinations),
        "weak": list(found.identifiability.weak),
    }


def summary(robot, found: cal.Fit, data, held) -> dict:
    """summary.json's table (see the module doc)."""
    zero, v = np.zeros(len(NAMES)), found.calibration.vector

    def rms(pair, deviations):
        return None if pair is None else cal.rms(cal.errors_of(robot.design, deviations,
                                                               *pair))

    return {
        "design": robot.design.name, "poses": len(data[0]),
        "validation_poses": None if held is None else len(held[0]),
        "rms_before_m": rms(data, zero), "rms_after_m": rms(data, v),
        "validation_rms_before_m": rms(held, zero), "validation_rms_after_m": rms(held, v),
        "residual_std_m": found.noise, "solver_evaluations": found.iterations,
        **identifiability_table(found.identifiability),
    }


def write_fit(robot, found: cal.Fit, data, held, folder, *, figures: bool = True) -> Path:
    """Write the fit's folder (see the module doc); returns it."""
    table = calibration_table(robot, found)
    facts = summary(robot, found, data, held)
    return write_texts(folder, "calibrate", {
        "calibration.json": json_text(table), "summary.json": json_text(facts),
        "report.md": _report(robot, facts, table),
        f"pmwm_{robot.design.name}_calibrated.urdf": description.urdf(
            robot.design, calibration=found.calibration)},
        (lambda out: _figure(robot, found, data, held, out / "residuals.png")) if figures
        else None)


def _report(robot, facts: dict, table: dict) -> str:
    um = 1e6
    lines = [f"# Geometric calibration, design {robot.design.name}", "",
             f"- {facts['poses']} measured poses; TCP position error (RMS of the norm): "
             f"drawing {facts['rms_before_m'] * um:.1f} µm, calibrated "
             f"{facts['rms_after_m'] * um:.1f} µm"]
    if facts["validation_rms_after_m"] is not None:
        lines.append(f"- {facts['validation_poses']} held-out poses: drawing "
                     f"{facts['validation_rms_before_m'] * um:.1f} µm, calibrated "
                     f"{facts['validation_rms_after_m'] * um:.1f} µm")
    lines += [f"- condition number {facts['condition_number']:.4g} (columns scaled), "
              f"observability index O1 {facts['observability_index']:.4g}", "",
              "| parameter | unit | frame | drawing | calibrated | deviation | std |",
              "|---|---|---|---|---|---|---|"]
    lines += [f"| {p['name']} | {p['unit']} | {p['frame']} | {p['drawing']:.6g} | "
              f"{p['value']:.9g} | {p['deviation']:.4g} | "
              f"{format(p['std'], '.2g') if p['identified'] else 'not identified'} |"
              for p in table["parameters"]]
    lines += ["", "Not identifiable from TCP positions (held at the drawing):", ""]
    lines += [f"- {c}" for c in table["unidentifiable"]]
    if table["weak"]:
        lines += ["", "Weak directions (decided by the prior of a millimetre):", ""]
        lines += [f"- {w}" for w in table["weak"]]
    return "\n".join(lines) + "\n"


def _figure(robot, found: cal.Fit, data, held, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    sets = [("fitted poses", data)] + ([("held-out poses", held)] if held is not None else [])
    fig, axes = plt.subplots(len(sets), 1, figsize=(10, 3.2 * len(sets)), squeeze=False)
    for ax, (label, pair) in zip(axes[:, 0], sets, strict=True):
        for name, v in (("drawing", np.zeros(len(NAMES))),
                        ("calibrated", found.calibration.vector)):
            err = np.linalg.norm(cal.errors_of(robot.design, v, *pair), axis=1) * 1e6
            ax.semilogy(np.arange(1, len(err) + 1), err, "o-", ms=3, lw=0.8, label=name)
        ax.set_ylabel("|position error| [µm]")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("pose")
    fig.suptitle(f"TCP position errors, design {robot.design.name}")
    fig.tight_layout()
    return save_figure(fig, path)
