"""Figures a designer reads: workspace sections (the paper's Fig. 3), saved as PNG files.

Matplotlib with the non-interactive Agg backend; every file is written atomically. Lengths on
the axes are in mm, angles in degrees, forces in kN (labelled).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pmwm_pin.analysis.workspace import Problem, candidate_box, evaluate, sections
from pmwm_pin.exceptions import FigureError
from pmwm_pin.outputs.legend import BINDING_GROUPS, GROUP_OF, binding_labels
from pmwm_pin.support.files import figure_format, write_atomic
from pmwm_pin.task import DEFAULT_TASK


def empty_axes(fig) -> list[str]:
    """Titles of the axes of ``fig`` that show no data (axes turned off are legends)."""
    return [ax.get_title() or ax.get_ylabel() or "(untitled)" for ax in fig.axes
            if ax.axison and not _shows_data(ax)]


def _shows_data(ax) -> bool:
    """A line with a finite point, an image, or a collection with offsets or values."""
    lines = any(len(ln.get_xdata()) and np.isfinite(np.asarray(ln.get_xdata(), float)).any()
                for ln in ax.lines)
    return bool(lines or ax.images or any(_holds_data(c) for c in ax.collections))


def _holds_data(collection) -> bool:
    """A collection with points or with values mapped to colours."""
    values = getattr(collection, "get_array", lambda: None)()
    return bool(len(collection.get_offsets())) or values is not None


def save_figure(fig, path: str | Path) -> Path:
    """Write ``fig`` atomically in the type of ``path``'s extension (png, pdf, svg).

    Raises:
        FigureError: a panel of the figure shows no data (a defect of the figure).
    """
    buf = io.BytesIO()
    try:
        empty = empty_axes(fig)
        if empty:
            raise FigureError(f"{path}: panels without data: {', '.join(empty)}")
        fig.savefig(buf, format=figure_format(path), dpi=110)
    finally:  # released from pyplot when pyplot made it (a bare Figure needs nothing)
        if getattr(fig.canvas, "manager", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return write_atomic(path, buf.getvalue())


def finish(fig, axes, title: str, path: str | Path) -> Path:
    """A time-series figure's finish: grids, legends outside on the right, the title, saved."""
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def _plane(ax, prob: Problem, pts: np.ndarray, u: np.ndarray, v: np.ndarray, shape,
           coords: tuple[int, int]) -> None:
    """Colour a planar grid: feasible points by binding family, others light grey.

    ``coords``: the two point coordinates (0 x, 1 y, 2 z) along ``u`` and ``v``.
    """
    from matplotlib.colors import ListedColormap

    ev = evaluate(prob, pts)
    fam = GROUP_OF[ev.binding].astype(float)
    fam[~ev.feasible] = len(BINDING_GROUPS)  # infeasible
    colors = [c for _, c in BINDING_GROUPS] + ["#eeeeee"]
    ax.pcolormesh(u * 1e3, v * 1e3, fam.reshape(shape), cmap=ListedColormap(colors),
                  vmin=-0.5, vmax=len(BINDING_GROUPS) + 0.5, shading="nearest", rasterized=True)
    sing = ev.singular & ev.reachable  # singular points the joint ranges would allow
    if sing.any():
        ax.plot(pts[sing, coords[0]] * 1e3, pts[sing, coords[1]] * 1e3, "kx", ms=3)
    par = ev.sigma_parallel < prob.sigma_threshold  # parallel singularities, reachable or not
    if par.any():
        ax.plot(pts[par, coords[0]] * 1e3, pts[par, coords[1]] * 1e3, ".", color="#d62728",
                ms=1.5)


def workspace_figure(robot, path: str | Path, *, working_depth: float | None = None,
                     spacing: float = DEFAULT_TASK.figure_spacing,
                     radius: float = DEFAULT_TASK.radius,
                     height: float = DEFAULT_TASK.height, n_rays: int = 180,
                     meets: bool = True) -> Path:
    """Fig. 3-like figure: horizontal sections and a vertical section of the workspace.

    Feasible points are coloured by the constraint family that binds there (the nearest
    boundary), infeasible points are grey, singular points are crosses, and the boundary found
    by the sections' ray method is drawn in black on the horizontal sections. The desired
    cylinder is drawn at ``working_depth`` (dashed when the design does not meet it: then the
    depth where it misses least), the wrist-singularity locus (θ5 = 0) as a red dashed line.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Patch, Rectangle

    d = robot.design
    prob = Problem.from_robot(robot)
    (lo, hi), (zlo, zhi) = candidate_box(d)
    zc = working_depth if working_depth is not None else d.mid_depth
    depths, secs = section_depths(robot, zc, height, n_rays=n_rays)
    fig = plt.figure(figsize=(15, 8.5))
    grid = fig.add_gridspec(2, 4, height_ratios=[1, 1.15])
    xs = np.arange(lo, hi + 1e-12, spacing)
    for k, (z, sec) in enumerate(zip(depths, secs, strict=True)):
        ax = fig.add_subplot(grid[0, k])
        x, y = np.meshgrid(xs, xs, indexing="xy")
        pts = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])
        _plane(ax, prob, pts, xs, xs, x.shape, (0, 1))
        b = sec.boundary_points()
        ax.plot(b[:, 0] * 1e3, b[:, 1] * 1e3, "k.", ms=1.2)
        inside = abs(z - zc) <= height / 2 + 1e-9
        ax.add_patch(Circle((0, 0), radius * 1e3, fill=False, lw=1.8,
                            ls="-" if inside else ":", color="k"))
        ax.set_title(f"z = {z * 1e3:.0f} mm, area {sec.area:.3f} m²", fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlabel("x0 [mm]")
        ax.set_ylabel("y0 [mm]")
    ax = fig.add_subplot(grid[1, :3])
    zs = np.arange(zlo + spacing / 2, zhi, spacing)
    x, z = np.meshgrid(xs, zs, indexing="xy")
    pts = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    _plane(ax, prob, pts, xs, zs, x.shape, (0, 2))
    ax.add_patch(Rectangle((-radius * 1e3, (zc - height / 2) * 1e3), 2 * radius * 1e3,
                           height * 1e3, fill=False, lw=1.8, color="k",
                           ls="-" if meets else "--"))
    z6 = prob.tool_rotation[:, 2]  # θ5 = 0 where the central axis is along the tool axis z6
    if abs(z6[1]) < 1e-12 and z6[2] > 0:
        ax.plot([0.0, zhi * z6[0] / z6[2] * 1e3], [0.0, zhi * 1e3], "--", color="#d62728",
                lw=1.4)
    ax.set_xlim(lo * 1e3, hi * 1e3)
    ax.set_ylim(zlo * 1e3, zhi * 1e3)
    ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("x0 [mm]")
    ax.set_ylabel("z0 (depth) [mm]")
    ax.set_title("vertical section y0 = 0 (z0 points down, toward the work)", fontsize=10)
    lax = fig.add_subplot(grid[1, 3])
    lax.axis("off")
    handles = [Patch(color=c, label=f"binds: {n}") for n, (_, c) in
               zip(binding_labels(robot.design), BINDING_GROUPS, strict=True)]
    handles.append(Patch(color="#eeeeee", label="unreachable"))
    where = "working depth" if meets else "depth where it misses least"
    handles.append(plt.Line2D([], [], color="k", lw=1.8, ls="-" if meets else "--",
                              label=f"desired cylinder ⌀{2e3 * radius:.0f}×{1e3 * height:.0f} "
                              f"at its {where}"))
    handles.append(plt.Line2D([], [], color="#d62728", ls="--", lw=1.4,
                              label="wrist singularity locus (θ5 = 0)"))
    handles.append(plt.Line2D([], [], color="k", marker=".", ls="", label="boundary by rays"))
    handles.append(plt.Line2D([], [], color="k", marker="x", ls="",
                             label="singular (joint ranges met)"))
    handles.append(plt.Line2D([], [], color="#d62728", marker=".", ls="",
                              label="parallel singularity (σ of ∂l/∂O3 < 0.05, any point)"))
    lax.legend(handles=handles, loc="center left", fontsize=9, frameon=False)
    fig.suptitle(f"PMWM design {d.name}: positional workspace of the platform centre O3 "
                 f"(tool at the working orientation)", fontsize=12)
    fig.tight_layout()
    return save_figure(fig, path)


def section_depths(robot, depth: float, height: float, *,
                   n_rays: int = 180) -> tuple[list[float], list]:
    """Up to four section depths [m] around the cylinder at ``depth``, with their sections.

    Its faces and middle, then 150 mm beyond either face; sections with no area are left out
    (no empty panel).
    """
    wanted = [depth, depth - height / 2, depth + height / 2, depth + height / 2 + 0.15,
              depth - height / 2 - 0.15]
    secs = sections(robot, wanted, n_rays=n_rays, samples=240)
    kept = [(z, s) for z, s in zip(wanted, secs, strict=True) if s.area > 0][:4]
    kept.sort(key=lambda zs: zs[0])
    return [z for z, _ in kept], [s for _, s in kept]


def _path_axis(motion) -> np.ndarray:
    """Helix angle of each sample [turns], for the x axis of path plots."""
    angle = np.unwrap(np.arctan2(motion.points[:, 1], motion.points[:, 0]))
    return angle / (2 * np.pi)


def efforts_figure(motions: dict, path: str | Path) -> Path:
    """Fig. 4-like: leg forces [kN] and wrist torques [N·m] along the screw motion, per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    styles = ["-", "--", ":", "-."]
    for (name, m), ls in zip(motions.items(), styles, strict=False):
        t = _path_axis(m)
        for i in range(3):
            axes[0].plot(t, m.efforts[:, i] / 1e3, ls, color=f"C{i}",
                         label=f"case {name}, leg {i + 1}")
        for i, joint in enumerate(("wrist_roll", "wrist_pitch", "tool_roll")):
            axes[1].plot(t, m.efforts[:, 3 + i], ls, color=f"C{3 + i}",
                         label=f"case {name}, {joint}")
    axes[0].set_ylabel("leg force [kN] (+ pushes)")
    axes[0].set_title("actuator forces along the screw motion, 10 kN push along the tool axis")
    axes[1].set_ylabel("wrist torque [N·m]")
    axes[1].set_xlabel("helix angle [turns]")
    peak = max(float(np.abs(m.efforts[:, 3:]).max()) for m in motions.values())
    if peak < 1e-6:  # rounding noise only: say so instead of magnifying it
        axes[1].set_ylim(-1, 1)
        axes[1].text(0.5, 0.75, f"zero to rounding (|τ| < {peak:.0e} N·m): the push along the "
                     "tool axis passes through the wrist centre", transform=axes[1].transAxes,
                     ha="center", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return save_figure(fig, path)


def motor_torque_figure(cases: dict, path: str | Path) -> Path:
    """Fig. 4: the torques of the six motors along the screw motion, per case.

    ``cases``: name -> (the :class:`~pmwm_pin.analysis.screw.ScrewDynamics` of the case, its
    :class:`~pmwm_pin.design.parameters.Design`); the efforts are the dynamics' totals (gravity,
    inertia and the push), turned into motor torques by :mod:`pmwm_pin.model.drives`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.model.drives import motor_torques

    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    styles = ["-", "--", ":", "-."]
    for (name, (dyn, design)), ls in zip(cases.items(), styles, strict=False):
        tau = motor_torques(design, dyn.total)
        for i in range(3):
            axes[0].plot(dyn.t, tau[:, i], ls, color=f"C{i}", label=f"{name}: leg {i + 1}")
        for i, joint in enumerate(("wrist_roll", "wrist_pitch", "tool_roll")):
            axes[1].plot(dyn.t, tau[:, 3 + i], ls, color=f"C{3 + i}", label=f"{name}: {joint}")
    axes[0].set_ylabel("leg motor torque [N·m]")
    axes[0].set_title("motor torques along the screw motion (gravity, inertia and the 10 kN "
                      "push; drive trains of the design)", fontsize=10)
    axes[1].set_ylabel("wrist motor torque [N·m]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return save_figure(fig, path)


def joints_figure(motion, path: str | Path, *, name: str = "") -> Path:
    """Fig. 5-like: spherical, universal and central-axis joints along the screw motion."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.model.joints import COLUMN

    t = _path_axis(motion)
    deg = np.degrees(motion.joints)
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for i in (1, 2, 3):
        for j, ls in zip(("sx", "sy", "sz"), ("-", "--", ":"), strict=True):
            axes[0].plot(t, deg[:, COLUMN[f"leg{i}_{j}"]], ls, color=f"C{i - 1}",
                         label=f"leg{i}_{j}")
        for j, ls in zip(("ux", "uy"), ("-", "--"), strict=True):
            axes[1].plot(t, deg[:, COLUMN[f"leg{i}_{j}"]], ls, color=f"C{i - 1}",
                         label=f"leg{i}_{j}")
    design = motion.robot.design
    for ax, pair in ((axes[0], design.spherical_range), (axes[1], design.universal_range),
                     (axes[2], design.central_u_range)):
        for limit in np.degrees(pair):
            ax.axhline(limit, color="k", lw=0.8)
    axes[0].set_ylabel("spherical joints [°]")
    axes[1].set_ylabel("universal joints [°]")
    axes[2].plot(t, deg[:, COLUMN["central_ux"]], label="central_ux (θ1)")
    axes[2].plot(t, deg[:, COLUMN["central_uy"]], label="central_uy (θ2)")
    axes[2].set_ylabel("central U joint [°]")
    twin = axes[2].twinx()
    twin.plot(t, motion.joints[:, COLUMN["central_slide"]] * 1e3, "k--",
              label="central_slide (θ3)")
    twin.set_ylabel("θ3 [mm]")
    axes[2].set_xlabel("helix angle [turns]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    twin.legend(fontsize=8, loc="lower left", bbox_to_anchor=(1.01, 0.0), frameon=False)
    fig.suptitle(f"joint motions along the screw motion{f', case {name}' if name else ''} "
                 "(ranges of Table II in black)")
    fig.tight_layout()
    return save_figure(fig, path)


def dynamics_figure(dyn, path: str | Path, *, name: str = "") -> Path:
    """Leg forces along the timed screw motion split into their causes, and leg powers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for i in range(3):
        c = f"C{i}"
        axes[0].plot(dyn.t, dyn.total[:, i] / 1e3, color=c, label=f"leg {i + 1}, total")
        axes[0].plot(dyn.t, dyn.process[:, i] / 1e3, "--", color=c, lw=0.9,
                     label=f"leg {i + 1}, process only")
        for part, ls in (("gravity", "-"), ("inertial", ":"), ("payload", "-.")):
            axes[1].plot(dyn.t, getattr(dyn, part)[:, i], ls, color=c,
                         label=f"leg {i + 1}, {part}")
        axes[2].plot(dyn.t, dyn.total[:, i] * dyn.rates[:, i], color=c, label=f"leg {i + 1}")
    axes[0].set_ylabel("leg force [kN]")
    axes[1].set_ylabel("leg force parts [N]")
    axes[2].set_ylabel("leg power [W]")
    axes[2].set_xlabel("time [s]")
    return finish(fig, axes, f"dynamics of the screw motion{f', case {name}' if name else ''} "
                  f"at {dyn.feed * 1e3:.0f} mm/s: gravity (tilted mount), inertia, payload, "
                  "process", path)


def stiffness_figure(smap, path: str | Path, *, name: str = "") -> Path:
    """Tool deflection under the working load and smallest stiffness over the cylinder.

    Top: the cylinder's lateral surface unrolled (angle about z0 against depth); bottom: its
    middle section (x0, y0). "Smallest stiffness" is the smallest eigenvalue of the 3×3
    translational stiffness at the TCP, the inverse of the largest translational compliance:
    the force per unit deflection in the softest direction.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = smap.points
    r = np.hypot(p[:, 0], p[:, 1])
    rim = r >= r.max() * (1 - 1e-9)
    mid_z = p[np.argmin(np.abs(p[:, 2] - 0.5 * (p[:, 2].min() + p[:, 2].max()))), 2]
    disc = np.abs(p[:, 2] - mid_z) < 1e-9
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    for col, (values, label) in enumerate(((smap.displacement * 1e3, "TCP deflection [mm]"),
                                           (smap.min_stiffness / 1e6,
                                            "smallest stiffness [N/µm]"))):
        ax = axes[0, col]
        ang = np.degrees(np.arctan2(p[rim, 1], p[rim, 0]))
        sc = ax.scatter(ang, p[rim, 2] * 1e3, c=values[rim], s=16, cmap="viridis")
        fig.colorbar(sc, ax=ax, label=label)
        ax.invert_yaxis()
        ax.set_xlabel("angle about z0 from x0 [°]")
        ax.set_ylabel("z0 (depth) [mm]")
        ax.set_title(f"{label}: lateral surface, unrolled", fontsize=10)
        ax = axes[1, col]
        sc = ax.scatter(p[disc, 0] * 1e3, p[disc, 1] * 1e3, c=values[disc], s=22,
                        cmap="viridis")
        fig.colorbar(sc, ax=ax, label=label)
        ax.set_aspect("equal")
        ax.set_xlabel("x0 [mm]")
        ax.set_ylabel("y0 [mm]")
        ax.set_title(f"{label}: section z0 = {mid_z * 1e3:.0f} mm", fontsize=10)
    fig.suptitle(f"stiffness over the desired cylinder{f', case {name}' if name else ''} "
                 "(10 kN push along the tool axis)")
    fig.tight_layout()
    return save_figure(fig, path)
