"""Where the calibration stops working, and what planned poses buy over random ones.

A simulated case II built with known errors (a few tenths of a millimetre at each joint
centre and offset, a milliradian at each zero) is measured at ``n`` poses with Gaussian noise
of ``σ`` per coordinate, calibrated, and judged on 1,000-odd held-out poses by the RMS of the
norm of the calibrated model's TCP error (the model's error alone: the held-out positions
are exact). Each cell is the RMS over ``--trials`` machines; planned poses (O1, the same for
every machine) against as many drawn at random from the same candidates.

    python tools/calibration_limits.py --trials 4

docs/calibration.md quotes its table.
"""

from __future__ import annotations

import argparse

import numpy as np

import pmwm_pin
from pmwm_pin.analysis import calibration as cal
from pmwm_pin.analysis import measurement as ms
from pmwm_pin.design.calibration import NAMES, UNITS


def held_out_error(design, a, noise, truth, held, rng) -> float:
    """The calibrated model's RMS error on ``held`` after a fit at ``a`` [m]."""
    measured = cal.tcp(design, truth, a).positions + rng.normal(0, noise, (len(a), 3))
    found = cal.fit(design, a, measured)
    return cal.rms(cal.errors_of(design, found.calibration.vector, held,
                                 cal.tcp(design, truth, held).positions))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=4, help="machines a cell; default 4")
    p.add_argument("--poses", type=int, nargs="+", default=[9, 12, 20, 30, 50])
    p.add_argument("--noise", type=float, nargs="+", default=[1e-5, 3e-5, 1e-4],
                   help="σ per coordinate [m]; default 1e-5 3e-5 1e-4")
    args = p.parse_args()
    robot = pmwm_pin.load("II", q0="reference")
    rng = np.random.default_rng(11)
    held = ms.candidates(robot, 3000, rng)
    pool = ms.candidates(robot, 4000, np.random.default_rng(3))
    print("| poses | σ [µm] | planned [µm] | random [µm] |\n|---|---|---|---|")
    for n in args.poses:
        plan = ms.plan(robot, n)
        for noise in args.noise:
            planned, randomly = [], []
            for _ in range(args.trials):
                truth = np.where(np.array(UNITS) == "m", rng.normal(0, 3e-4, len(NAMES)),
                                 rng.normal(0, 1e-3, len(NAMES)))
                planned.append(held_out_error(robot.design, plan.a, noise, truth, held, rng))
                pick = pool[rng.choice(len(pool), n, replace=False)]
                randomly.append(held_out_error(robot.design, pick, noise, truth, held, rng))
            print(f"| {n} | {noise * 1e6:g} | {1e6 * np.sqrt(np.mean(np.square(planned))):.1f} "
                  f"| {1e6 * np.sqrt(np.mean(np.square(randomly))):.1f} |", flush=True)


if __name__ == "__main__":
    main()
