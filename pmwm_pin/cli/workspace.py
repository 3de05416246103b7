"""``pmwm workspace``: the sweep, sections and the desired-workspace test."""

from __future__ import annotations

import argparse

from pmwm_pin.cli.flags import design_from
from pmwm_pin.cli.output import print_json


def workspace(args: argparse.Namespace) -> int:
    """``pmwm workspace``: sweep, sections and the desired fit."""
    from pmwm_pin.analysis.workspace import sweep_axes, workspace_report
    from pmwm_pin.robot import load

    design = design_from(args)
    sweep_axes(design, args.spacing, "--spacing")  # the grid's size, before any work
    if args.plot:
        from pmwm_pin.support.files import figure_target

        figure_target(args.plot)
    robot = load(design, q0="reference")
    rep = workspace_report(robot, spacing=args.spacing, collision=not args.no_collision,
                           progress=not args.json)
    fit = rep.pop("fit")
    if args.plot:
        from pmwm_pin.outputs.figures import workspace_figure

        workspace_figure(robot, args.plot, working_depth=fit.working_depth)
    if args.json:
        print_json(rep)
        return 0
    print(f"design {rep['design']}: workspace volume {rep['volume_sweep']:.4f} m³ "
          f"(dense sweep, {rep['sweep_spacing'] * 1e3:.0f} mm grid)")
    for sec in rep["sections"]:
        x0, x1, y0, y1 = sec["extents"]
        print(f"  section z = {sec['z']:.3f} m: area {sec['area']:.4f} m², x [{x0:.3f}, "
              f"{x1:.3f}] m, y [{y0:.3f}, {y1:.3f}] m")
    print(f"  singular points {rep['singular_points']}, colliding points "
          f"{rep['colliding_points']}")
    if fit.meets:
        lo, hi = fit.depth_band
        print(f"desired cylinder ⌀{2 * fit.radius:.1f} × {fit.height:.1f} m: MEETS; centre depths "
              f"verified to fit [{lo:.4f}, {hi:.4f}] m (resolution {fit.resolution * 1e3:g} mm), "
              f"working depth {fit.working_depth:.4f} m")
        for lim, end in zip(fit.limits, ("shallow", "deep"), strict=False):
            print(f"  {end} end limited by {lim.binding}")
        print("  smallest margins at the working depth:")
        for name, value in list(rep["margins"].items())[:6]:
            print(f"    {name:28s} {value * 1e3:9.2f} mm")
    else:
        best = fit.limits[0]
        print(f"desired cylinder ⌀{2 * fit.radius:.1f} × {fit.height:.1f} m: DOES NOT MEET; "
              f"closest at centre depth {best.depth:.3f} m, where {best.binding} is violated "
              f"by {-best.clearance * 1e3:.1f} mm")
    if args.plot:
        print(f"figure: {args.plot}")
    return 0
