"""Kinematics benchmark: rates on one core and ratios to a baseline measured in the same run.

Baseline: per-pose closing of the loops with Pinocchio's constraint Jacobian (damped
Gauss-Newton from the previous solution, actuated joints held), as a generic closed-chain
toolbox does: ``pmwm_pin.model.closure.close_loops``.

Run: ``python benchmarks/bench_kinematics.py [--case II] [--n 1000000]``.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

import pmwm_pin  # noqa: E402
from pmwm_pin.model import closure  # noqa: E402


def best_rate(fn, count: int, repeat: int = 3) -> float:
    """Best of ``repeat`` runs of ``fn`` (which handles ``count`` poses), in poses per second."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return count / best


def sample_poses(robot, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """N TCP positions (N, 3) around the mid-stroke depth and rotations (N, 3, 3) = Ry(45°)."""
    d = robot.design
    mid = d.l_min + d.stroke / 2
    depth = math.sqrt(mid**2 - (d.r_B - d.r_P) ** 2) + d.d4 + d.d5
    pos = np.column_stack([rng.uniform(-0.35, 0.35, n), rng.uniform(-0.35, 0.35, n),
                           depth + rng.uniform(-0.3, 0.3, n)])
    rot = np.empty((n, 3, 3))
    rot[:] = pin.utils.rotate("y", math.pi / 4)
    return pos, rot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="II")
    parser.add_argument("--n", type=int, default=1_000_000, help="poses in the batched runs")
    parser.add_argument("--baseline-n", type=int, default=300, help="poses for the baseline")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core

    robot = pmwm_pin.load(args.case)
    rng = np.random.default_rng(0)
    pos, rot = sample_poses(robot, args.n, rng)
    ik = robot.inverse_kinematics_batch(pos, rot)
    a = ik.a[ik.reachable]
    n_fk = min(len(a), max(args.n // 5, 1))
    a_fk = a[:n_fk]

    # baseline: close the loops pose by pose with the constraint Jacobian
    base_a = a[: args.baseline_n]
    q = robot.q0.copy()

    def baseline():
        nonlocal q
        for row in base_a:
            q[robot.actuated_v] = row  # one-DOF joints: v index = q index
            q, _ = closure.close_loops(robot.model, robot.data, robot.closures, q,
                                       robot.passive_v)

    base = best_rate(baseline, len(base_a), repeat=2)
    poses = [pin.SE3(rot[k], pos[k]) for k in np.flatnonzero(ik.reachable)[:2000]]
    singles_a = a[:2000]

    def ik_single():
        for p in poses:
            robot.inverse_kinematics(p)

    def fk_single():
        for row in singles_a:
            robot.forward_kinematics(row)

    rows = [
        ("batched IK + limit checks", best_rate(lambda: robot.inverse_kinematics_batch(pos, rot),
                                                 args.n), 1_000_000, "poses/s >="),
        ("batched FK (Newton) + full q", best_rate(lambda: robot.forward_kinematics_batch(a_fk),
                                                    n_fk), 200_000, "poses/s >="),
        ("single-pose IK + full q", best_rate(ik_single, len(poses)), 1 / 50e-6, "≤ 50 µs"),
        ("single-pose FK + full q", best_rate(fk_single, len(singles_a)), 1 / 100e-6,
         "≤ 100 µs"),
    ]
    print(f"pmwm_pin kinematics benchmark, case {args.case}, one core, {args.n} poses "
          f"({ik.reachable.mean():.0%} reachable)")
    print(f"baseline: per-pose loop closing with Pinocchio's constraint Jacobian: "
          f"{base:,.0f} poses/s ({1e6 / base:.0f} µs/pose)")
    print(f"{'operation':32s} {'poses/s':>12s} {'µs/pose':>9s} {'× baseline':>11s}  target")
    for name, rate, target, label in rows:
        ok = "met" if rate >= target else "MISSED"
        tgt = f"{label} {target:,.0f}" if "poses" in label else label
        print(f"{name:32s} {rate:12,.0f} {1e6 / rate:9.2f} {rate / base:11.0f}  {tgt} ({ok})")
    fk_ratio = rows[1][1] / base
    print(f"batched FK vs baseline: {fk_ratio:,.0f}× (target ≥ 100×: "
          f"{'met' if fk_ratio >= 100 else 'MISSED'})")
    kept, peak = ik_memory(robot, pos, rot)
    print(f"batched IK memory: {kept:.0f} bytes a pose kept, {peak:.0f} at the peak (target "
          f"≤ 200: {'met' if peak <= 200 else 'MISSED'})")


def ik_memory(robot, pos: np.ndarray, rot: np.ndarray) -> tuple[float, float]:
    """Bytes a pose that a batched IK keeps, and at its peak (tracemalloc), inputs aside."""
    import tracemalloc

    tracemalloc.start()
    try:
        res = robot.inverse_kinematics_batch(pos, rot)
        kept, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    del res
    return kept / len(pos), peak / len(pos)


if __name__ == "__main__":
    main()
