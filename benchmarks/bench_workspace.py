"""Workspace benchmark: dense sweep, self-collision, desired-workspace fit.

Prints each rate with its ratio to a simple baseline measured in the same run:

- sweep baseline: per point, the single-pose IK of the TCP pose (loops closed) and the
  singularity measures through ``Robot.singularity`` (numpy SVDs), one point at a time;
- collision baseline: ``Robot.in_collision`` (Pinocchio ``computeCollisions`` over every
  active pair) one configuration at a time.

Run: ``python benchmarks/bench_workspace.py [--n 1000000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pmwm_pin
from pmwm_pin.analysis import workspace as ws
from pmwm_pin.model.collision import in_collision_batch
from pmwm_pin.model.kinematics import platform_configurations


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="points in the dense sweep")
    parser.add_argument("--baseline-n", type=int, default=400)
    parser.add_argument("--fit", action=argparse.BooleanOptionalAction, default=True,
                        help="time the desired fit of the three cases")
    args = parser.parse_args()
    robot = pmwm_pin.load("II")
    prob = ws.Problem.from_robot(robot)
    rng = np.random.default_rng(0)
    (lo, hi), (zlo, zhi) = ws.candidate_box(robot.design)
    pts = np.column_stack([rng.uniform(lo, hi, args.n), rng.uniform(lo, hi, args.n),
                           rng.uniform(zlo, zhi, args.n)])
    ev, t_sweep = timed(lambda: ws.evaluate(prob, pts, workers=2))
    feasible = np.flatnonzero(ev.feasible)

    # baseline: one point at a time through the single-pose API
    sample = pts[feasible[: args.baseline_n]]
    q = platform_configurations(robot, sample)

    def baseline_sweep():
        for qq in q:
            pose = robot.tool_placement(qq)
            res = robot.inverse_kinematics(pose, check_limits=False)
            robot.singularity(res.q)

    _, t_base = timed(baseline_sweep)
    base_rate = len(q) / t_base
    rate = args.n / t_sweep
    print(f"pmwm_pin workspace benchmark, case II, {args.n:,} points "
          f"({len(feasible) / args.n:.1%} feasible)")
    print(f"{'operation':44s} {'rate /s':>12s} {'× baseline':>11s}  target")
    print(f"{'dense sweep: limits + singularity, 2 cores':44s} {rate:12,.0f} "
          f"{rate / base_rate:11.0f}  1M in ≤ 5 s: {t_sweep:.2f} s "
          f"({'met' if t_sweep * 1e6 / args.n <= 5 else 'MISSED'})")
    print(f"{'  baseline: single IK + SVDs per point':44s} {base_rate:12,.0f}")

    qc = platform_configurations(robot, pts[feasible[:100_000]])
    _, t1 = timed(lambda: in_collision_batch(robot, qc, threads=1))
    _, t2 = timed(lambda: in_collision_batch(robot, qc, threads=2))
    nb = min(2000, len(qc))
    _, tb = timed(lambda: [robot.in_collision(x) for x in qc[:nb]])
    cb = nb / tb
    for label, t in (("self-collision (coal broad phase), 1 core", t1),
                     ("self-collision (coal broad phase), 2 cores", t2)):
        r = len(qc) / t
        target = "≥ 100,000/s on one core" if "1 core" in label else ""
        ok = f" ({'met' if r >= 100_000 else 'MISSED'})" if target else ""
        print(f"{label:44s} {r:12,.0f} {r / cb:11.1f}  {target}{ok}")
    print(f"{'  baseline: computeCollisions per config':44s} {cb:12,.0f}")

    if args.fit:
        total = 0.0
        for case in ("I", "II", "III"):
            fit, t = timed(lambda c=case: ws.desired_fit(pmwm_pin.load(c)))
            total += t
            band = "none" if fit.depth_band is None else \
                f"[{fit.depth_band[0]:.4f}, {fit.depth_band[1]:.4f}] m"
            print(f"desired fit case {case:4s} {t:6.2f} s  meets={fit.meets}  band {band}")
        print(f"desired fit, three cases: {total:.2f} s (target ≤ 30 s: "
              f"{'met' if total <= 30 else 'MISSED'})")



if __name__ == "__main__":
    main()
