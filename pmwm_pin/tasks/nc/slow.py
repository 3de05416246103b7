"""Where a timed program runs slower than programmed, and why: runs of lines, one line."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pmwm_pin.tasks.nc.analysis import NcResult


def _runs(lines: list[int]) -> list[list[int]]:
    """Consecutive program lines grouped: [2, 3, 7] -> [[2, 3], [7]]."""
    out: list[list[int]] = []
    for line in lines:
        if out and line == out[-1][-1] + 1:
            out[-1].append(line)
        else:
            out.append([line])
    return out


#: a line is slower than programmed when its time exceeds the programmed one by this share,
#: and by SLOW_SECONDS: the ramps at a move's start and end alone are not worth a line
SLOW_SHARE = 0.02
SLOW_SECONDS = 0.005


def slow_runs(res: NcResult, rapid_speed: float, lines: np.ndarray, dt: np.ndarray,
               at_cap: np.ndarray, causes: np.ndarray) -> list[dict]:
    """The runs of lines that take longer than programmed, with their share and cause.

    A line is slow when its time (moving, dwells apart) exceeds its programmed time by
    SLOW_SHARE and SLOW_SECONDS. Each run's cause is the bound holding the speed below F
    longest on it: an actuator's velocity, acceleration or effort. ``lines``, ``dt``,
    ``at_cap``, ``causes``: per interval of the law, its line, duration, whether it runs at
    F, and the bound that holds it (the ceiling's when at it, else the ramp's).
    """
    path = res.path
    programmed = path.programmed_steps(rapid_speed)
    uniq, interval_line = np.unique(lines, return_inverse=True)
    achieved = np.bincount(interval_line, weights=dt, minlength=len(uniq))
    at = np.minimum(np.searchsorted(uniq, path.line), len(uniq) - 1)  # each point's line
    mine = uniq[at] == path.line
    planned = np.bincount(at[mine], weights=programmed[mine], minlength=len(uniq))
    slow = (achieved > planned * (1 + SLOW_SHARE) + SLOW_SECONDS)
    res.actuator_limited_lines = [int(x) for x in uniq[slow]]
    out = []
    for run in _runs(res.actuator_limited_lines):
        on = np.isin(lines, run) & ~at_cap
        if not on.any():
            continue
        names, where = np.unique(causes[on], return_inverse=True)
        weight = np.bincount(where, weights=dt[on])
        cause = str(names[int(np.argmax(weight))])
        inside = np.isin(uniq, run)
        words = sorted({str(x) for x in path.n[np.isin(path.line, run)] if str(x)})
        out.append({"lines": [run[0], run[-1]], "n": [words[0], words[-1]] if words else None,
                    "percent": 100.0 * float(planned[inside].sum() / achieved[inside].sum()),
                    "cause": cause})
    return out


def slow_line(res: NcResult, most: int = 3) -> str | None:
    """One line saying where and why the program runs slower than programmed, or None."""
    if not res.slow_runs:
        return None
    parts = []
    for run in res.slow_runs[:most]:
        a, b = run["lines"]
        where = f"line {a}" if a == b else f"lines {a}-{b}"
        if run["n"]:
            n0, n1 = run["n"]
            where += f" (N{n0})" if n0 == n1 else f" (N{n0}-N{n1})"
        parts.append(f"{where}: {run['percent']:.0f} % of the programmed speed, {run['cause']}")
    more = len(res.slow_runs) - most
    return ("slower than programmed: " + "; ".join(parts)
            + (f"; and {more} more runs (summary.json)" if more > 0 else ""))
