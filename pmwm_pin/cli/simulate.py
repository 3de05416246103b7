"""``pmwm simulate``: the robot under control in Pinocchio or MuJoCo."""

from __future__ import annotations

import argparse


def simulate(args: argparse.Namespace) -> int:
    """``pmwm simulate``: 0 the loop held its reference, 1 it diverged (written), 2 bad input."""
    from pmwm_pin.analysis.control import Gains
    from pmwm_pin.cli.flags import design_from, task_from
    from pmwm_pin.robot import load
    from pmwm_pin.support.folders import check_output_folder
    from pmwm_pin.tasks import simulate as sim

    gains = Gains(bandwidth=args.bandwidth, damping=args.damping, sample_rate=args.sample_rate)
    config = sim.SimulationConfig(design=design_from(args), reference=args.reference,
                                  engine=args.engine, controller=args.controller,
                                  duration=args.duration, gains=gains, task=task_from(args))
    check_output_folder(args.output, "simulate", replace=True)
    robot = load(config.design)
    res = sim.simulate(robot, config, progress=not args.quiet)  # bad input: one line
    folder = sim.write_results(res, args.output, figures=not args.no_figures)
    summary = sim.results.summary(res)
    print(f"{config.reference if res.reference.kind != 'table' else 'table'} with "
          f"{config.controller} in {config.engine}: largest closed-loop real part "
          f"{summary['max_closed_loop_real_part']:+.4g} 1/s; TCP error at most "
          f"{summary['max_tcp_error_m'] * 1e6:.4g} µm, contour "
          f"{summary['max_contour_error_m'] * 1e6:.4g} µm, drift {summary['max_tcp_drift_m'] * 1e6:.4g} µm; results in {folder}")
    if res.diverged_at is not None:
        print(f"unstable: the TCP left its reference at t = {res.diverged_at:g} s")
        return 1
    return 0
