"""What ``pmwm identify fit`` reads and writes (SI units).

Reads a log ``DATA.csv`` with the columns :data:`DATA_COLUMNS`: time [s], the actuated
positions [m, rad] and the efforts at the six actuated joints [N, N·m], as drives log them,
at a constant rate; and optionally a held-out log of the same form. Writes:

- ``identified.json``: every base parameter by name (a combination of links' quantities,
  :mod:`pmwm_pin.analysis.regressor`) with its value, standard deviation and the drawing's
  value; each drive's viscous and Coulomb friction and rotor inertia; the payload (mass,
  centre of mass and inertia about it in the tool frame); every body's physically
  consistent parameters;
- ``summary.json``: ``rms_before``, ``rms_after`` (on the fitted log),
  ``validation_rms_before``, ``validation_rms_after`` (on the held-out log, null without
  one): the RMS over the samples and the six actuators of the effort error over that
  actuator's standard deviation of the measured effort, by the drawing and by the
  identified model; ``condition_number`` (the weighted base regressor, columns scaled);
  the samples, the filter, the unidentifiable parameters;
- ``pmwm_<design>_identified.urdf``: the design's URDF with the identified bodies
  (:func:`identified_urdf`);
- ``figures/efforts.png``: measured against predicted efforts (the held-out log if given);
- ``report.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from pmwm_pin.analysis import identification as idn
from pmwm_pin.analysis import regressor as reg
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES
from pmwm_pin.support.folders import json_text, write_texts
from pmwm_pin.support.tables import (
    check_magnitude,
    check_ranges,
    read_columns,
    read_text,
)

MAX_EFFORT = 1e7  #: the largest effort a log may hold [N, N·m]
DATA_COLUMNS = ("t", "l1", "l2", "l3", "theta4", "theta5", "theta6", "f1", "f2", "f3",
                "tau4", "tau5", "tau6")


def read_log(robot, path) -> idn.Data:
    """A log file made ready for a fit (:func:`pmwm_pin.analysis.identification.prepare`).

    Raises:
        InvalidInput: a missing or unknown column, a cell that is not a number (line and
            column), a position outside its joint's range (line), times not evenly
            spaced, a rate too low for the filter.
    """
    source = str(path)
    _, rows = read_columns(read_text(path, "log"), source, DATA_COLUMNS, what="log",
                           min_rows=4)
    t, a, efforts = rows[:, 0], rows[:, 1:7], rows[:, 7:13]
    check_magnitude(efforts, MAX_EFFORT, source, DATA_COLUMNS[7:], "(N, N·m)")
    check_ranges(a, robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS], source,
                 DATA_COLUMNS[1:7])
    return idn.prepare(robot, t, a, efforts, source=source)


def identified_table(robot, found: idn.Identified) -> dict:
    """identified.json's table (see the module doc)."""
    names = reg.parameter_names(robot)
    bodies = reg.body_names(robot.model)
    pi, nb = found.parameters, len(bodies)
    tail = 10 * (nb + 1)
    return {
        "design": robot.design.name,
        "base_parameters": [{"name": n, "value": float(v), "std": float(s),
                             "drawing": float(found.base.combination[k] @ found.nominal)}
                            for k, (n, v, s) in enumerate(zip(found.base.names,
                                                              found.base_values,
                                                              found.base_std, strict=True))],
        "drives": {j: {"viscous": float(pi[tail + 2 * k]), "coulomb": float(pi[tail + 2 * k + 1]),
                       "rotor": float(pi[tail + 12 + k])} for k, j in enumerate(ACTUATED_NAMES)},
        "drive_units": "viscous N·s/m (legs), N·m·s/rad (wrist); coulomb N, N·m; rotor kg, "
                       "kg·m² (reflected)",
        "payload": _body(pi[10 * nb:10 * nb + 10]),
        "bodies": {b: _body(pi[10 * k:10 * k + 10]) for k, b in enumerate(bodies)},
        "body_frame": "each body in its joint's frame (the URDF link's); the payload in the "
                      "tool frame",
        "unidentifiable": found.base.unidentifiable,
        "parameters": {n: float(v) for n, v in zip(names, pi, strict=True)},
    }


def _body(pi10: np.ndarray) -> dict:
    """A body's mass, centre of mass and inertia about it (Pinocchio's own conversion)."""
    if not pi10[0] > 0:  # no payload
        return {"mass_kg": 0.0, "com_m": [0.0, 0.0, 0.0],
                "inertia_kg_m2": dict.fromkeys(("xx", "yy", "zz", "xy", "xz", "yz"), 0.0)}
    body = pin.Inertia.FromDynamicParameters(pi10)
    i = body.inertia
    return {"mass_kg": float(body.mass), "com_m": body.lever.tolist(),
            "inertia_kg_m2": {"xx": i[0, 0], "yy": i[1, 1], "zz": i[2, 2], "xy": i[0, 1],
                              "xz": i[0, 2], "yz": i[1, 2]}}


def identified_urdf(robot, pi: np.ndarray) -> str:
    """The design's URDF with the identified bodies.

    Each Pinocchio body is its joint's child link plus the links fixed to it (the central
    rod on the platform): the identified body goes to the child link's ``<inertial>`` (its
    frame is the joint's), the fixed links lose theirs, and the payload joins the spindle.
    """
    import xml.etree.ElementTree as ET

    from pmwm_pin.design import description

    root = ET.fromstring(description.urdf(robot.design).encode())
    bodies = reg.body_names(robot.model)
    model = robot.model.copy()
    idn.apply_identified(model, pi)
    fixed = {j.find("child").get("link") for j in root.findall("joint")
             if j.get("type") == "fixed"}
    for link in root.findall("link"):
        name, inertial = link.get("name"), link.find("inertial")
        if name in bodies:
            if inertial is not None:
                link.remove(inertial)
            link.insert(0, _inertial(model.inertias[bodies.index(name) + 1]))
        elif name in fixed and inertial is not None:
            link.remove(inertial)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _inertial(inertia):
    import xml.etree.ElementTree as ET

    el = ET.Element("inertial")
    ET.SubElement(el, "origin", xyz=" ".join(repr(float(x)) for x in inertia.lever),
                  rpy="0 0 0")
    ET.SubElement(el, "mass", value=repr(float(inertia.mass)))
    i = inertia.inertia
    ET.SubElement(el, "inertia", ixx=repr(float(i[0, 0])), ixy=repr(float(i[0, 1])),
                  ixz=repr(float(i[0, 2])), iyy=repr(float(i[1, 1])), iyz=repr(float(i[1, 2])),
                  izz=repr(float(i[2, 2])))
    return el


def summary(found: idn.Identified, data: idn.Data, held: idn.Data | None) -> dict:
    """summary.json's table (see the module doc)."""
    return {
        "rms_before": found.relative_rms(data, nominal=True),
        "rms_after": found.relative_rms(data),
        "validation_rms_before": None if held is None else found.relative_rms(held,
                                                                              nominal=True),
        "validation_rms_after": None if held is None else found.relative_rms(held),
        "condition_number": found.condition_number,
        "base_parameters": found.base.count,
        "samples_used": len(data.t), "filter_cutoff_hz": idn.CUTOFF,
        "unidentifiable": found.base.unidentifiable,
    }


def write_fit(robot, found: idn.Identified, data: idn.Data, held: idn.Data | None, folder, *,
              figures: bool = True) -> Path:
    """Write the fit's folder (see the module doc); returns it."""
    table = identified_table(robot, found)
    facts = summary(found, data, held)
    return write_texts(folder, "identify", {
        "identified.json": json_text(table), "summary.json": json_text(facts),
        "report.md": _report(robot, facts, table),
        f"pmwm_{robot.design.name}_identified.urdf": identified_urdf(robot, found.parameters)},
        (lambda out: _figure(found, held or data, out / "efforts.png")) if figures else None)


def _report(robot, facts: dict, table: dict) -> str:
    lines = [f"# Dynamic identification, design {robot.design.name}", "",
             f"- base parameters: {facts['base_parameters']} (condition number "
             f"{facts['condition_number']:.4g}, columns scaled)",
             f"- effort error over each actuator's spread (RMS): drawing "
             f"{facts['rms_before']:.4g}, identified {facts['rms_after']:.4g} on the fitted log"]
    if facts["validation_rms_after"] is not None:
        lines.append(f"- held-out log: drawing {facts['validation_rms_before']:.4g}, identified "
                     f"{facts['validation_rms_after']:.4g}")
    lines += ["", "| drive | viscous | Coulomb | rotor |", "|---|---|---|---|"]
    lines += [f"| {j} | {d['viscous']:.6g} | {d['coulomb']:.6g} | {d['rotor']:.6g} |"
              for j, d in table["drives"].items()]
    lines += ["", f"Payload: {table['payload']['mass_kg']:.6g} kg at "
              f"{[round(x, 6) for x in table['payload']['com_m']]} m (tool frame).", ""]
    return "\n".join(lines)


def _figure(found: idn.Identified, data: idn.Data, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    predicted, drawing = found.predict(data), found.predict(data, nominal=True)
    fig, axes = plt.subplots(6, 1, figsize=(10, 11), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(data.t, data.efforts[:, k], label="measured", lw=1.2)
        ax.plot(data.t, predicted[:, k], "--", label="identified", lw=1.0)
        ax.plot(data.t, drawing[:, k], ":", label="drawing", lw=1.0)
        ax.set_ylabel(f"{ACTUATED_NAMES[k]}\n[{'N' if k < 3 else 'N·m'}]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("efforts: measured, identified model, drawing")
    fig.tight_layout()
    return save_figure(fig, path)
