"""``pmwm nc``: an NC program or CAM points through the robot."""

from __future__ import annotations

import argparse
import math

import numpy as np

from pmwm_pin.cli.flags import bounded, design_from, task_from
from pmwm_pin.validation import MAX_FORCE


def nc(args: argparse.Namespace) -> int:
    """``pmwm nc``: an NC program or CAM points through the robot (0 runs, 1 cannot, 2 bad)."""
    from tqdm import tqdm

    from pmwm_pin.robot import load
    from pmwm_pin.support.folders import check_output_folder
    from pmwm_pin.tasks import nc as machining

    tol = bounded("--tolerance", args.tolerance, 0.0, 10.0, lo_open=True) * 1e-3
    task = task_from(args)
    origin = np.array([bounded("--origin", v, -1e4, 1e4) for v in args.origin]) * 1e-3
    rotate = math.radians(bounded("--rotate", args.rotate, -360.0, 360.0))
    wrench = None if args.wrench is None else \
        [bounded("--wrench", v, -MAX_FORCE, MAX_FORCE) for v in args.wrench]
    check_output_folder(args.output, "nc", replace=True)
    robot = load(design_from(args), identified=args.identified,
                 calibration=args.calibration)
    path = machining.load_path(args.program, tolerance=tol, tool_table=args.tool_table,
                               subroutine_path=args.subroutine_path)  # bad input: one line
    steps = len(machining.analysis.STEPS) + 1  # the analysis, the results
    with tqdm(total=steps, desc="nc", unit="step", leave=False, disable=args.quiet) as bar:
        res = machining.analyse(robot, path, origin=origin, rotate=rotate, task=task,
                                wrench=wrench, bar=bar)
        bar.set_postfix_str("results")
        folder = machining.write_results(res, args.output, figures=args.figures)
        bar.update()
    for line in machining.results.failure_lines(res):
        print(line)
    if res.reachable:
        print(f"runs: {res.path.moves} moves, cycle time {res.cycle_time:.2f} s (programmed "
              f"{res.programmed_time:.2f} s); results in {folder}")
        slow = machining.slow.slow_line(res)
        if slow:
            print(slow)
        return 0
    print(f"cannot run: {len(res.failures)} failing lines; results in {folder}")
    return 1
