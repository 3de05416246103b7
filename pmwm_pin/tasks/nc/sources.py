"""Where a tool path comes from: an RS274NGC program through LinuxCNC's rs274, or CAM points.

CAM points: a CSV with columns x, y, z [mm] in {P}, optional i, j, k (the tool axis from the
tip into the holder, in {P}) and feed [mm/min]; rows joined by lines.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.support.files import read_input
from pmwm_pin.tasks.nc.interpreter import canonical
from pmwm_pin.tasks.nc.toolpath import (
    MAX_AXIS_COMPONENT,
    ToolPath,
    budget,
    check_feed,
    from_calls,
    within_reach,
)
from pmwm_pin.validation import MAX_FEED, MAX_SAMPLES, MIN_FEED

DEFAULT_FEED = 0.05  #: a CSV's feed without a feed column [m/s] (3000 mm/min)


def load_path(program: str | os.PathLike, *, tolerance: float = 1e-5,
              tool_table: str | os.PathLike | None = None,
              subroutine_path: list[str | os.PathLike] | None = None) -> ToolPath:
    """The tool path of a file: CAM points (``.csv``) or an RS274NGC program.

    A program goes through LinuxCNC's interpreter (:func:`canonical`, with the tool table
    and the subroutine folders given).
    """
    source = Path(program)
    if source.suffix.lower() == ".csv":
        return from_csv(source)
    calls = canonical(source, tool_table=tool_table, subroutine_path=subroutine_path)
    return from_calls(calls, tolerance=tolerance, source=str(source))


def from_csv(path: str | os.PathLike, *, step: float = 0.002) -> ToolPath:
    """CAM tool points from a CSV: columns x, y, z [mm] (in {P}).

    Optional i, j, k (the tool axis, from the tip into the holder, in {P}) and feed
    [mm/min] (default 3000). Rows are joined by lines sampled every ``step`` [m]; the tool
    axis is interpolated between rows.
    """
    p = Path(path)
    header, table = _table(p)
    xyz = within_reach(table[:, :3] * 1e-3, str(p), first_row=2)
    n = len(table)
    ijk = table[:, 3:6] if "i" in header else np.tile([0.0, 0.0, 1.0], (n, 1))
    feed = table[:, -1] * 1e-3 / 60 if "feed" in header else np.full(n, DEFAULT_FEED)
    for k in np.flatnonzero(~((feed >= MIN_FEED) & (feed <= MAX_FEED)))[:1]:
        check_feed(feed[k], f"{p}: row {k + 2}, column feed", f"{table[k, -1]:g}")
    axes = _tool_axes(ijk, p)
    seg = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    counts = np.maximum(1, np.ceil(seg / step))
    total = 1 + np.cumsum(counts)
    if len(total) and total[-1] > MAX_SAMPLES:  # refused before a point is built
        k = int(np.argmax(total > MAX_SAMPLES))  # the first row past the budget: it raises
        budget(counts[k], int(total[k] - counts[k]), float(seg[k]), f"{p}: row {k + 3}", step)
    return _joined(xyz, axes, feed, counts.astype(int), str(p))


def _table(p: Path) -> tuple[list[str], np.ndarray]:
    """A CSV's columns used (x, y, z [, i, j, k][, feed]) and their numbers, row by row."""
    text = _text(read_input(p, str(p)))  # a regular file
    try:
        rows = list(csv.DictReader(text.splitlines()))
    except csv.Error as exc:
        raise InvalidInput(str(p), f"cannot read the CSV: {exc}") from None
    if not rows or not {"x", "y", "z"} <= set(rows[0]):
        raise InvalidInput(str(p), "expected a header with x, y, z [mm] (optional i, j, k, feed)")
    columns = ["x", "y", "z", *("ijk" if "i" in rows[0] else ""),
               *(["feed"] if "feed" in rows[0] else [])]
    return columns, np.array([[_number(r, c, f"{p}: row {k + 2}, column {c}") for c in columns]
                              for k, r in enumerate(rows)])


def _tool_axes(ijk: np.ndarray, p: Path) -> np.ndarray:
    """The unit tool axes z6 (from the holder to the tip) of a CSV's i, j, k."""
    huge = np.argwhere(~(np.abs(ijk) <= MAX_AXIS_COMPONENT))
    if len(huge):
        k, j = huge[0]
        raise InvalidInput(f"{p}: row {k + 2}, column {'ijk'[j]}",
                           f"{ijk[k, j]:g} is beyond {MAX_AXIS_COMPONENT:g} (the tool axis "
                           "is a direction; give its components of a unit vector)")
    norm = np.linalg.norm(ijk, axis=1)
    if (norm < 1e-9).any():
        raise InvalidInput(str(p), f"row {int(np.argmin(norm)) + 2}: the tool axis is zero")
    return -ijk / norm[:, None]


def _joined(xyz: np.ndarray, axes: np.ndarray, feed: np.ndarray, counts: np.ndarray,
            source: str) -> ToolPath:
    """The rows joined by lines of ``counts`` points each, the tool axis interpolated."""
    pts, ax, line, speed = [xyz[0]], [axes[0]], [2], [feed[0]]
    for k in range(1, len(xyz)):
        s = (np.arange(1, counts[k - 1] + 1) / counts[k - 1])[:, None]
        a = axes[k - 1] + s * (axes[k] - axes[k - 1])
        pts.extend(xyz[k - 1] + s * (xyz[k] - xyz[k - 1]))
        ax.extend(a / np.linalg.norm(a, axis=1)[:, None])
        line.extend([k + 2] * len(s))
        speed.extend([feed[k]] * len(s))
    count = len(pts)
    return ToolPath(np.array(pts), np.array(ax), np.array(line), np.full(count, ""),
                    np.zeros(count, bool), np.array(speed), len(xyz), source,
                    move=np.array(line) - 2)


def _text(data: bytes) -> str:
    """A CSV's text: UTF-8 (a spreadsheet's byte-order mark dropped), else Latin-1."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _number(row: dict, column: str, where: str) -> float:
    """The finite number in ``column`` of a CSV row; ``where`` names the row and column."""
    text = row.get(column)
    if text is None or not text.strip():
        raise InvalidInput(where, "missing")
    try:
        value = float(text)
    except ValueError:
        raise InvalidInput(where, f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise InvalidInput(where, f"{text!r} is not finite")
    return value
