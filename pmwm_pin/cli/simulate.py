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
    robot = load(config.design, identified=args.identified)
    res = sim.simulate(robot, config, progress=not args.quiet)  # bad input: one line
    folder = sim.write_results(res, args.output, figures=not args.no_figures)
    s = sim.results.summary(res)
    um = {k: s[f"max_{k}_m"] * 1e6 for k in ("tcp_error", "contour_error", "tcp_drift")}
    print(f"{s['reference']} with {config.controller} in {config.engine}: largest closed-loop "
          f"real part {s['max_closed_loop_real_part']:+.4g} 1/s; TCP error at most "
          f"{um['tcp_error']:.4g} µm, contour {um['contour_error']:.4g} µm, drift "
          f"{um['tcp_drift']:.4g} µm; results in {folder}")
    if res.diverged_at is not None:
        print(f"unstable: the TCP left its reference at t = {res.diverged_at:g} s")
        return 1
    return 0
