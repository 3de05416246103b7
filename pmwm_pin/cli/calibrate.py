"""``pmwm calibrate``: the geometric calibration of the closed chain (plan, fit)."""

from __future__ import annotations

import argparse


def calibrate(args: argparse.Namespace) -> int:
    """``pmwm calibrate plan`` or ``fit`` (0 written, 2 bad input)."""
    from pmwm_pin.cli.flags import plan_or_fit
    from pmwm_pin.robot import load

    robot = load(plan_or_fit(args, args.measured, "calibrate", "the measurements "
                             "MEASURED.csv"), q0="reference")
    return (_fit if args.action == "fit" else _plan)(robot, args)


def _plan(robot, args: argparse.Namespace) -> int:
    from pmwm_pin.analysis import measurement as ms
    from pmwm_pin.tasks.calibrate import write_plan

    plan = ms.plan(robot, args.poses, seed=args.seed, progress=not args.quiet)
    folder = write_plan(robot, plan, args.output, figures=not args.no_figures)
    ident = plan.identifiability
    print(f"{len(plan.a)} poses, {len(ident.identified)} parameters identifiable: "
          f"observability O1 {ident.observability:.4g} (random poses "
          f"{plan.random.observability:.4g}), condition number {ident.condition_number:.4g}; "
          f"results in {folder}")
    return 0


def _fit(robot, args: argparse.Namespace) -> int:
    from pmwm_pin.analysis import calibration as cal
    from pmwm_pin.exceptions import InvalidInput
    from pmwm_pin.tasks.calibrate import read_measurements, write_fit

    data = read_measurements(robot, args.measured)
    held = None if args.validate is None else read_measurements(robot, args.validate)
    try:
        found = cal.fit(robot.design, *data)
    except InvalidInput as exc:  # the poses of the file: name it
        raise InvalidInput(str(args.measured), exc.reason) from None
    folder = write_fit(robot, found, data, held, args.output, figures=not args.no_figures)
    before = cal.rms(cal.errors_of(robot.design, 0.0 * found.calibration.vector, *data))
    print(f"{len(found.identifiability.identified)} parameters identified from "
          f"{len(data[0])} poses; TCP error (RMS) {before * 1e6:.1f} µm on the drawing, "
          f"{cal.rms(found.residuals) * 1e6:.1f} µm calibrated; results in {folder}")
    return 0
