"""The results of a machining program's analysis: the folder, the report, the failures, frames.

``write_results`` builds the output folder (owned by ``pmwm nc``, swapped in whole):
``summary.json``, ``trajectory.csv`` (the time law's rows, :meth:`.law.TimeLaw.rows`),
``report.md`` and ``report.html``, and with ``figures`` the figures of :mod:`.figures`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.tasks.nc.slow import slow_line

if TYPE_CHECKING:
    from pmwm_pin.tasks.nc.analysis import NcResult


def write_results(res: NcResult, folder: str | os.PathLike, *, figures: bool = False) -> Path:
    """The output folder (owned, swapped in): summary.json, trajectory.csv, report.md/html.

    ``figures``: draw figures/path.png and figures/actuators.png into it and the report.
    """
    from pmwm_pin.support.files import write_atomic
    from pmwm_pin.support.folders import built_folder, json_text

    with built_folder(folder, "nc") as tmp:
        write_atomic(tmp / "summary.json", json_text(res.summary()))
        if res.times is not None:
            write_atomic(tmp / "trajectory.csv", _trajectory_csv(res))
        if figures:
            (tmp / "figures").mkdir()
        blocks = _blocks(res, tmp / "figures" if figures else None)
        from pmwm_pin.outputs import report as rp

        write_atomic(tmp / "report.md", rp.to_markdown(blocks))
        write_atomic(tmp / "report.html", rp.to_html(blocks, tmp, Path(res.path.source).name))
    return Path(folder)


def _trajectory_csv(res: NcResult) -> str:
    """trajectory.csv: the time law's rows (:meth:`TimeLaw.rows`), or the one point at t 0.

    ``feed`` is 1 where a feed move reaches the row: ``pmwm simulate --reference`` pushes there.
    """
    if res.law is not None:
        rows = res.law.rows()
    else:
        rows = np.column_stack([res.times, res.joints[:, ACTUATED_COLUMNS], res.positions,
                                res.path.line, ~res.path.rapid])
    header = "t,l1,l2,l3,theta4,theta5,theta6,x,y,z,line,feed\n"
    fmt = ",".join(["%.12g"] * 10) + ",%d,%d"
    return header + "\n".join([fmt % tuple(r) for r in rows.tolist()]) + "\n"


def _blocks(res: NcResult, figures: Path | None) -> list:
    """The report: the verdict, the failures or the timing and loads, and the figures.

    The figures are drawn into ``figures``; None gives a line saying how to get them.
    """
    from pmwm_pin.outputs import report as rp

    s = res.summary()
    verdict = "The robot can run it." if s["reachable"] else "The robot cannot run it."
    out = [rp.Heading(f"{Path(s['program']).name} on the PMWM", 1),
           rp.Paragraph(f"{s['moves']} moves, {s['points']} points. {verdict}")]
    out += _timing_blocks(res, s) if s["reachable"] else [rp.Table(
        ("line", "N", "constraint", "excess"),
        tuple((str(f["line"]), f["n"] or "", f["joint"], _excess(f) or "–")
              for f in s["failures"]))]
    out.append(rp.Paragraph(f"Smallest singularity measure along the path: "
                            f"{s['min_sigma']:.3f}; self-collisions: {s['collisions']}."))
    if s["loads"]:
        out.append(_loads_block(s["loads"]))
    return out + _figure_blocks(res, figures)


def _timing_blocks(res: NcResult, s: dict) -> list:
    """The cycle time against the programmed one, and where the path runs slower."""
    from pmwm_pin.outputs import report as rp

    limited = s["actuator_limited_lines"]
    out = [rp.Paragraph(
        f"Cycle time {s['cycle_time_s']:.2f} s achievable against "
        f"{s['programmed_time_s']:.2f} s programmed; F sets the speed on "
        f"{100 * s['feed_limited_share']:.0f} % of the path, the actuators' limits on the "
        f"rest{f' (lines {_lines(limited)})' if limited else ''}.")]
    slow = slow_line(res)
    if slow:
        out.append(rp.Paragraph(slow[0].upper() + slow[1:] + "."))
    return out


def _loads_block(ld: dict):
    """The loads along the path: leg forces, dynamic motor torques, deflection, contour."""
    from pmwm_pin.outputs import report as rp

    return rp.Paragraph(
        f"Under the process wrench, gravity and inertia: peak leg force "
        f"{ld['peak_leg_force_N'] / 1e3:.2f} kN (line {ld['peak_leg_force_line']}), "
        f"peak dynamic motor torques {ld['peak_leg_motor_torque_Nm']:.2f} N·m (legs) and "
        f"{ld['peak_wrist_motor_torque_Nm']:.3g} N·m (wrist); largest TCP deflection "
        f"{ld['max_deflection_m'] * 1e3:.3f} mm (line {ld['max_deflection_line']}), "
        f"largest contour error {ld['max_contour_error_m'] * 1e3:.3f} mm (line "
        f"{ld['max_contour_error_line']}).")


def _figure_blocks(res: NcResult, figures: Path | None) -> list:
    """The figures drawn into ``figures``, or how to get them."""
    from pmwm_pin.outputs import report as rp
    from pmwm_pin.tasks.nc.figures import actuators_figure, path_figure

    if figures is None:
        return [rp.Paragraph("Figures of the path and of the actuators against time: run "
                             "again with --figures.")]
    path_figure(res, figures / "path.png")
    out = [rp.Figure("figures/path.png", "The tool path in the workpiece frame, from above "
                     "and from the side, coloured by the TCP deflection and by the smallest "
                     "joint-range margin")]
    if res.times is not None:
        actuators_figure(res, figures / "actuators.png")
        out.append(rp.Figure("figures/actuators.png", "Actuator positions, speeds and efforts "
                             "against time"))
    return out


def _excess(f: dict) -> str:
    """A failure's excess in its unit (mm, °, N, N·m, σ), or '' when it has none."""
    if f["excess"] is None:
        return ""
    if f["unit"] == "m":
        return f"{f['excess'] * 1e3:.1f} mm"
    if f["unit"] == "rad":
        return f"{math.degrees(f['excess']):.2f}°"
    if f["unit"] in ("N", "N·m"):
        return f"{f['excess']:.0f} {f['unit']}"
    return f"{f['excess']:.3g} {f['unit']}".rstrip()


def _lines(lines: list[int], most: int = 20) -> str:
    shown = ", ".join(str(x) for x in lines[:most])
    return shown + (f" and {len(lines) - most} more" if len(lines) > most else "")


def failure_lines(res: NcResult) -> list[str]:
    """One line a failure, as the CLI prints them (``line 21 (N120): leg2_slide upper …``)."""
    out = []
    for f in res.failures:
        where = f"line {f['line']}" + (f" (N{f['n']})" if f["n"] else "")
        excess = _excess(f)
        verb = "by" if f["unit"] == "σ" else "exceeded by"
        out.append(f"{where}: {f['joint']}" + (f" {verb} {excess}" if excess else ""))
    return out


def program_frames(robot, program: str, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed configurations (``frames``, evenly in time) and the TCP path of a program.

    For an animation (``pmwm view --nc``): the program analysed without the coal checks.

    Raises:
        InvalidInput: the robot cannot run the program (its first failing line named).
    """
    from pmwm_pin.exceptions import InvalidInput
    from pmwm_pin.task import Task
    from pmwm_pin.tasks.nc.analysis import analyse
    from pmwm_pin.tasks.nc.sources import load_path

    res = analyse(robot, load_path(program), task=Task(collision=False))
    if not res.reachable:
        raise InvalidInput(program, f"the robot cannot run it ({failure_lines(res)[0]}); "
                           "see pmwm nc")
    t = np.linspace(0.0, res.times[-1], frames)
    pick = np.minimum(np.searchsorted(res.times, t), len(res.times) - 1)
    return res.q[pick], res.positions
