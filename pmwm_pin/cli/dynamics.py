"""``pmwm dynamics``: the closed chain's dynamics along the screw motion."""

from __future__ import annotations

import argparse

from pmwm_pin.cli.flags import bounded, design_from
from pmwm_pin.cli.output import print_json
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.validation import MAX_FEED, MAX_FORCE, MAX_LENGTH, MAX_MASS, integer


def dynamics(args: argparse.Namespace) -> int:
    """``pmwm dynamics``: the efforts of the screw motion at a feed."""
    from pmwm_pin.analysis.screw import screw_dynamics
    from pmwm_pin.analysis.workspace import working_depth
    from pmwm_pin.robot import load

    feed = bounded("--feed", args.feed, 0.0, MAX_FEED, lo_open=True)
    force = bounded("--force", args.force, -MAX_FORCE, MAX_FORCE)
    samples = integer("--samples", args.samples, 2, 100_000)
    payload = _payload(args)
    if args.plot:
        from pmwm_pin.support.files import figure_target

        figure_target(args.plot)
    robot = load(design_from(args), q0="reference", identified=args.identified)
    depth = working_depth(robot)
    if depth is None:
        raise InvalidInput("--case", f"design {robot.design.name} does not meet the desired "
                           "workspace: no working placement for the screw motion")
    dyn = screw_dynamics(robot, depth, feed=feed, force=force, payload=payload, samples=samples,
                         progress=not args.quiet)
    rep = dyn.report(robot.design.name, depth)
    if args.plot:
        from pmwm_pin.outputs.figures import dynamics_figure

        dynamics_figure(dyn, args.plot, name=robot.design.name)
    if args.json:
        print_json(rep)
        return 0
    _print_table(rep, feed, depth)
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


def _payload(args: argparse.Namespace):
    """The payload of ``--payload`` and ``--payload-com`` (None without one, or of 0 kg)."""
    from pmwm_pin.analysis.dynamics import Payload

    if args.payload is None:
        return None
    mass = bounded("--payload", args.payload, 0.0, MAX_MASS)
    com = tuple(bounded("--payload-com", c, -MAX_LENGTH, MAX_LENGTH) for c in args.payload_com)
    return Payload(mass, com) if mass > 0 else None


def _print_table(rep: dict, feed: float, depth: float) -> None:
    """The report as a table: each part's peaks, then each drive's requirements."""
    print(f"design {rep['design']}: screw motion at {feed * 1e3:.0f} mm/s "
          f"({rep['duration']:.1f} s), working depth {depth:.4f} m")
    print(f"  {'effort':12s} " + " ".join(f"{n:>14s}" for n in
                                            ("leg1 [N]", "leg2 [N]", "leg3 [N]", "roll [N·m]",
                                             "pitch [N·m]", "tool [N·m]")))
    for name, values in list(rep["parts"].items()) + [("total", rep["total"])]:
        print(f"  {name + ' peak':12s} " + " ".join(f"{v:14.2f}" for v in values["peak"]))
    req = rep["requirements"]
    for leg, r in req["legs"].items():
        print(f"  {leg}: peak force {r['peak_force'] / 1e3:.2f} kN, peak power "
              f"{r['peak_power']:.1f} W, peak speed {r['peak_speed'] * 1e3:.1f} mm/s")
    for joint, r in req["wrist"].items():
        print(f"  {joint}: peak torque {r['peak_torque']:.3f} N·m, peak speed "
              f"{r['peak_speed']:.3f} rad/s")
