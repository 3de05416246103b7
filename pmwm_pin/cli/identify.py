"""``pmwm identify``: the dynamic identification of the closed chain (plan, fit)."""

from __future__ import annotations

import argparse


def identify(args: argparse.Namespace) -> int:
    """``pmwm identify plan`` or ``fit`` (0 written, 2 bad input)."""
    from pmwm_pin.cli.flags import plan_or_fit
    from pmwm_pin.robot import load

    robot = load(plan_or_fit(args, args.data, "identify", "the log DATA.csv"))
    return (_fit if args.action == "fit" else _plan)(robot, args)


def _plan(robot, args: argparse.Namespace) -> int:
    from pmwm_pin.analysis import excitation as ex
    from pmwm_pin.tasks.identify import write_plan

    plan = ex.plan(robot, args.duration, harmonics=args.harmonics,
                   candidates=args.candidates, refinements=args.refinements,
                   seed=args.seed, progress=not args.quiet)
    folder = write_plan(robot, plan, args.output, figures=not args.no_figures)
    print(f"excitation of {plan.excitation.period:g} s, {plan.base.count} base parameters: "
          f"condition number {plan.condition_number:.4g} (columns scaled; raw "
          f"{plan.condition_number_raw:.4g}); results in {folder}")
    return 0


def _fit(robot, args: argparse.Namespace) -> int:
    import warnings

    from pmwm_pin.analysis import identification as idn
    from pmwm_pin.tasks.identify import read_log, write_fit

    data = read_log(robot, args.data)
    held = None if args.validate is None else read_log(robot, args.validate)
    with warnings.catch_warnings():  # Levenberg-Marquardt's trial steps may overflow
        warnings.simplefilter("ignore", RuntimeWarning)
        found = idn.identify(robot, data)
    folder = write_fit(robot, found, data, held, args.output, figures=not args.no_figures)
    print(f"{found.base.count} base parameters (condition number "
          f"{found.condition_number:.4g}); effort error over each actuator's spread: drawing "
          f"{found.relative_rms(data, nominal=True):.4g}, identified "
          f"{found.relative_rms(data):.4g}; results in {folder}")
    return 0
