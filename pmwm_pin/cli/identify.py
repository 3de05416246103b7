"""``pmwm identify``: the dynamic identification of the closed chain (``plan`` for now)."""

from __future__ import annotations

import argparse


def identify(args: argparse.Namespace) -> int:
    """``pmwm identify plan``: an excitation trajectory (0 written, 2 bad input)."""
    from pmwm_pin.analysis import excitation as ex
    from pmwm_pin.cli.flags import design_from
    from pmwm_pin.robot import load
    from pmwm_pin.support.folders import check_output_folder
    from pmwm_pin.tasks.identify import write_plan

    design = design_from(args)
    check_output_folder(args.output, "identify", replace=True)
    robot = load(design)
    plan = ex.plan(robot, args.duration, harmonics=args.harmonics,
                   candidates=args.candidates, refinements=args.refinements,
                   seed=args.seed, progress=not args.quiet)
    folder = write_plan(robot, plan, args.output, figures=not args.no_figures)
    print(f"excitation of {plan.excitation.period:g} s, {plan.base.count} base parameters: "
          f"condition number {plan.condition_number:.4g} (columns scaled; raw "
          f"{plan.condition_number_raw:.4g}); results in {folder}")
    return 0
