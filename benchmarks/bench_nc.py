"""pmwm nc end to end, against two baselines measured in the same run.

1. A program of a few moves through the command itself (``pmwm nc``, a fresh process, the
   median of REPEATS runs) against ``pmwm urdf --case II`` the same way: target ≤ 2×.
2. A 3-D finishing program of BLOCKS blocks: the seconds of each stage (interpreter,
   discretisation, solve, checks, timing and loads, the results folder), the points per
   second for 1/4, 1/2 and all of the blocks (cost linear in points), and the ratio to a
   baseline that solves the same points one by one with the single-pose IK. Target: 5,000
   blocks (about 10^5 points) in at most 10 s on a 2-core machine.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pmwm_pin
from pmwm_pin.tasks import nc


def program(blocks: int) -> str:
    """A zigzag finishing pass over a 40 × (blocks × 0.05) mm patch with a wavy depth."""
    lines = ["G21 G90", "G0 X0 Y0 Z2", "G1 Z0 F3000"]
    for k in range(blocks):
        lines.append(f"G1 X{40.0 if k % 2 == 0 else 0.0:.3f} Y{0.05 * k:.3f} "
                     f"Z{-0.5 * math.sin(k / 300):.4f}")
    return "\n".join(lines + ["M2"]) + "\n"


def run(robot, blocks: int, folder: Path) -> tuple[dict, nc.NcResult]:
    path_file = folder / f"p{blocks}.ngc"
    path_file.write_text(program(blocks))
    stages = {}
    t = time.perf_counter()
    calls = nc.canonical(path_file)
    stages["interpreter (rs274)"] = time.perf_counter() - t
    t = time.perf_counter()
    path = nc.from_calls(calls, source=str(path_file))
    stages["discretisation"] = time.perf_counter() - t
    t = time.perf_counter()
    res = nc.analyse(robot, path)
    stages["solve, check, time, load"] = time.perf_counter() - t
    t = time.perf_counter()
    nc.write_results(res, folder / f"out{blocks}")
    stages["results folder"] = time.perf_counter() - t
    return stages, res


SHORT = "G21 G90\nG0 X0 Y0 Z2\nG1 Z0 F600\nG2 X20 Y0 I10 J0 F1200\nG1 Y10\nM2\n"
REPEATS = 5


def command_seconds(args: list[str], cwd: Path) -> float:
    """The median wall time [s] of ``pmwm ARGS`` in a fresh process, over REPEATS runs.

    As an installed package runs: bytecode cached (a first run, not timed, writes it where
    PYTHONDONTWRITEBYTECODE had kept it from being written).
    """
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    times = []
    for k in range(REPEATS + 1):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pmwm_pin.cli", *args], cwd=cwd, check=True,
                       stdout=subprocess.DEVNULL, env=env)
        if k:
            times.append(time.perf_counter() - t)
    return statistics.median(times)


def short_program(folder: Path) -> None:
    """Section 1: a few moves through ``pmwm nc`` against ``pmwm urdf --case II``."""
    (folder / "short.ngc").write_text(SHORT)
    urdf = command_seconds(["urdf", "--case", "II", "--output", "u.urdf"], folder)
    short = command_seconds(["nc", "short.ngc", "--output", "short", "--quiet"], folder)
    ratio = short / urdf
    print(f"a program of 4 moves: pmwm nc {short:.2f} s, pmwm urdf --case II {urdf:.2f} s "
          f"(medians of {REPEATS}): {ratio:.2f}× (target ≤ 2×: "
          f"{'met' if ratio <= 2 else 'MISSED'})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=5000)
    parser.add_argument("--baseline-n", type=int, default=2000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        short_program(Path(tmp))
    robot = pmwm_pin.load("II")
    robot.q0  # noqa: B018 - the working placement, outside the timings
    with tempfile.TemporaryDirectory() as tmp:
        run(robot, 20, Path(tmp))  # warm-up: imports and caches outside the timings
        rates = []
        for blocks in (max(1, args.blocks // 4), max(1, args.blocks // 2), args.blocks):
            stages, res = run(robot, blocks, Path(tmp))
            total = sum(stages.values())
            rates.append((blocks, len(res.positions), total))
        for name, sec in stages.items():
            print(f"{name:28s} {sec:8.2f} s")
    for blocks, points, total in rates:
        print(f"{blocks:6d} blocks {points:8d} points {total:8.2f} s  {points / total:10.0f} "
              "points/s")
    blocks, points, total = rates[-1]
    n = min(args.baseline_n, len(res.positions))
    idx = np.linspace(0, len(res.positions) - 1, n).astype(int)
    t = time.perf_counter()
    for k in idx:
        robot.inverse_kinematics(pin.SE3(res.rotations[k], res.positions[k]),
                                 check_limits=False)
    per_point = (time.perf_counter() - t) / n
    print(f"baseline: single-pose IK, {per_point * 1e6:.1f} µs a point "
          f"({per_point * points:.2f} s for the {points} points, IK alone)")
    print(f"end to end {total:.2f} s for {blocks} blocks, every check and the timing included; "
          f"the baseline's IK alone would take {per_point * points / total:.2f}× that; "
          f"target ≤ 10 s: {'met' if total <= 10 else 'MISSED'}")


if __name__ == "__main__":
    main()
