"""The figures of a closed-loop simulation (``pmwm simulate``), saved as PNG files.

``tracking.png``: the TCP's error against its reference at the same time and its distance to
the reference path [µm], and the actuated coordinates' errors [µm, µrad]; ``efforts.png``:
each drive's effort as a fraction of its limit. Time in s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmwm_pin.outputs.figures import finish

LABELS = ("leg 1", "leg 2", "leg 3", "wrist roll", "wrist pitch", "tool roll")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _title(res) -> str:
    cfg = res.config
    verdict = "stable" if res.stable else f"UNSTABLE (diverged at {res.diverged_at:g} s)"
    return (f"{cfg.reference if res.reference.kind != 'table' else 'table'}, "
            f"{cfg.controller} at {cfg.gains.bandwidth:g} Hz in {cfg.engine}, design "
            f"{cfg.design.name}: {verdict}")


def tracking_figure(res, path: str | Path) -> Path:
    """TCP and contour errors, and the actuated errors, against time."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    axes[0].plot(res.t, res.tcp_error * 1e6, label="TCP error (same time)")
    axes[0].plot(res.t, res.contour_error * 1e6, "--", label="contour error (to the path)")
    axes[0].set_ylabel("error [µm]")
    err = (res.a_ref - res.a) * 1e6
    for k in range(6):
        axes[1].plot(res.t, err[:, k], label=LABELS[k])
    axes[1].set_ylabel("reference - actual [µm, µrad]")
    axes[1].set_xlabel("time [s]")
    return finish(fig, axes, _title(res), path)


def efforts_figure(res, path: str | Path) -> Path:
    """Each effort over its drive's limit (1: the drive gives all it has)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
    share = res.efforts / res.controller.limits
    for k in range(6):
        ax.plot(res.t, share[:, k], label=LABELS[k])
    for bound in (-1.0, 1.0):
        ax.axhline(bound, color="k", lw=0.8, ls=":")
    ax.set_ylabel("effort / drive limit [1]")
    ax.set_xlabel("time [s]")
    ax.set_ylim(min(-1.05, float(np.nanmin(share)) - 0.05), max(1.05, float(np.nanmax(share)))
                + 0.05)
    return finish(fig, [ax], _title(res), path)


def simulation_figures(res, folder: Path) -> list[Path]:
    """Both figures into ``folder``."""
    return [tracking_figure(res, folder / "tracking.png"),
            efforts_figure(res, folder / "efforts.png")]
