"""The figures of a machining program's analysis (matplotlib, written atomically)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..kinematics import ACTUATED_COLUMNS, ACTUATED_NAMES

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


def path_figure(res, path: str | Path) -> Path:
    """The tool path in {P} [mm], coloured by the TCP deflection and by the joint margin.

    A path of more than :data:`PLOTTED` points shows the worst point of each run
    (:func:`thinned`): the largest deflection, the smallest margin.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures import save_figure as save

    p = res.path.points * 1e3
    fig = plt.figure(figsize=(13, 5.5))
    panels = [("smallest joint-range margin [mm or mrad]", np.clip(res.clearance, -1, 1) * 1e3,
               "min")]
    if res.deflection is not None:
        panels.insert(0, ("TCP deflection under the process wrench [mm]", res.deflection * 1e3,
                          "max"))
    for k, (label, values, worst) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1, projection="3d")
        shown = thinned(values, worst)
        sc = ax.scatter(p[shown, 0], p[shown, 1], p[shown, 2], c=values[shown], s=2,
                        cmap="viridis")
        fig.colorbar(sc, ax=ax, label=label, shrink=0.7)
        ax.set_xlabel("x_P [mm]")
        ax.set_ylabel("y_P [mm]")
        ax.set_zlabel("z_P [mm]")
        ax.set_title(label, fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def actuators_figure(res, path: str | Path) -> Path:
    """Actuator positions and speeds along the timed path, and the efforts at their samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures import save_figure as save
    from .analysis import timed_rates

    t = res.times
    a = res.joints[:, ACTUATED_COLUMNS]
    kept, rates, _ = timed_rates(res)
    fig, axes = plt.subplots(3, 2, figsize=(13, 9), sharex=True)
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
    fig.tight_layout()
    return save(fig, path)
