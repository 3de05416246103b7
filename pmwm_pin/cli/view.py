"""``pmwm view``: meshcat, live or as a page."""

from __future__ import annotations

import argparse

from pmwm_pin.cli.flags import design_from
from pmwm_pin.validation import integer


def view(args: argparse.Namespace) -> int:
    """``pmwm view``: meshcat, live or as a page."""
    import contextlib
    import io

    from pmwm_pin.outputs.viz import screw_motion_scene
    from pmwm_pin.robot import load
    from pmwm_pin.tasks.nc.results import program_frames

    integer("--samples", args.samples, 2, 10_000)
    if args.html:
        from pmwm_pin.support.files import file_target

        file_target(args.html, "page")
    robot = load(design_from(args))
    workspace = None
    if args.workspace:
        from pmwm_pin.analysis.workspace import sweep

        workspace = sweep(robot, spacing=0.04, collision=False)
    program = program_frames(robot, args.nc, args.samples) if args.nc else None
    quiet = contextlib.redirect_stdout(io.StringIO()) if args.html else contextlib.nullcontext()
    with quiet:  # meshcat prints its server's address; a page written to a file has none
        viewer, qs = screw_motion_scene(robot, samples=args.samples, frames=args.frames,
                                        cylinder=not args.no_cylinder, workspace=workspace,
                                        colour_by=args.colour_by, collisions=args.collisions)
        if program is not None:  # the program instead of the screw motion
            qs, points = program
            viewer.show_path(points)
            viewer.animate(qs)
    try:
        if args.html:
            path = viewer.save_html(args.html)
            print(f"wrote {path}")
            return 0
        print(f"meshcat: {viewer.url}  (Ctrl-C to stop)")
        viewer.display(robot.q0)
        viewer.play(qs, loop=True)
        return 0
    finally:
        viewer.close()
