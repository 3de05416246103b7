"""The figures of a machining program's analysis (matplotlib, written atomically)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES

#: Points drawn at most in a panel of the path figure
PLOTTED = 50_000


def thinned(values: np.ndarray, worst: str) -> np.ndarray:
    """Indices of at most :data:`PLOTTED` of ``values``: the worst of each run of points.

    A longer path is cut into runs of consecutive points and each run shows its ``worst``
    ("min" or "max") value, so thinning never hides an extreme. Shorter paths: every index.
    """
    n = len(values)
    k = -(-n // PLOTTED)
    if k <= 1:
        return np.arange(n)
    sign = 1.0 if worst == "max" else -1.0
    padded = np.full(-(-n // k) * k, -np.inf)
    padded[:n] = sign * np.asarray(values, float)
    return padded.reshape(-1, k).argmax(axis=1) + np.arange(0, len(padded), k)


def _figure(width: float, height: float):
    """A matplotlib figure outside pyplot (Agg), laid out by hand.

    pyplot's import and layout engines cost more than the drawing of these figures.
    """
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height))


def path_figure(res, path: str | Path) -> Path:
    """The tool path in {P} [mm] from above and from the side, coloured twice.

    Views (x_P, y_P) and (x_P, z_P), coloured by the TCP deflection and by the joint margin.

    A path of more than :data:`PLOTTED` points shows the worst point of each run
    (:func:`thinned`): the largest deflection, the smallest margin.
    """
    from pmwm_pin.outputs.figures import save_figure as save

    p = res.path.points * 1e3
    panels = [("smallest joint-range margin [mm or mrad]", np.clip(res.clearance, -1, 1) * 1e3,
               "min")]
    if res.deflection is not None:
        panels.insert(0, ("TCP deflection under the process wrench [mm]", res.deflection * 1e3,
                          "max"))
    fig = _figure(12, 3.6 * len(panels))
    fig.subplots_adjust(left=0.07, right=0.93, bottom=0.1, top=0.92, wspace=0.35, hspace=0.45)
    for k, (label, values, worst) in enumerate(panels):
        shown = thinned(values, worst)
        for col, (j, name) in enumerate(((1, "y_P"), (2, "z_P"))):
            ax = fig.add_subplot(len(panels), 2, 2 * k + col + 1)
            sc = ax.scatter(p[shown, 0], p[shown, j], c=values[shown], s=2, cmap="viridis")
            ax.set_xlabel("x_P [mm]")
            ax.set_ylabel(f"{name} [mm]")
            ax.set_title(f"{label}, {'from above' if j == 1 else 'from the side'}", fontsize=9)
            ax.set_aspect("equal", adjustable="datalim")
            fig.colorbar(sc, ax=ax)
    return save(fig, path)


def actuators_figure(res, path: str | Path) -> Path:
    """Actuator positions and speeds along the timed path, and the efforts at their samples."""
    from pmwm_pin.outputs.figures import save_figure as save
    from pmwm_pin.tasks.nc.law import point_rates

    t = res.times
    a = res.joints[:, ACTUATED_COLUMNS]
    kept, rates, _ = point_rates(res.law, len(res.positions))
    fig = _figure(13, 9)
    axes = fig.subplots(3, 2, sharex=True)
    fig.subplots_adjust(left=0.08, right=0.86, bottom=0.07, top=0.97, wspace=0.55, hspace=0.12)
    units = ("m", "m/s", "N")
    for col, (lo, hi, kind) in enumerate(((0, 3, "legs"), (3, 6, "wrist"))):
        series = [(t, a[:, lo:hi]), (t[kept], rates[:, lo:hi])]
        if res.efforts is not None:
            series.append((t[res.effort_points], res.efforts[:, lo:hi]))
        for row, (x, y) in enumerate(series):
            ax = axes[row, col]
            for j in range(hi - lo):
                ax.plot(x, y[:, j], label=ACTUATED_NAMES[lo + j], lw=1)
            unit = units[row] if kind == "legs" else ("rad", "rad/s", "N·m")[row]
            ax.set_ylabel(f"{('position', 'speed', 'effort')[row]} [{unit}]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return save(fig, path)
