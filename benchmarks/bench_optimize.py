"""Design-search benchmark: one candidate's evaluation time, candidates per second serial and
on a local Dask cluster, and the desired fit against a per-depth baseline.

One candidate is the study's own evaluation at its default resolution (desired fit with
self-collision to 1 mm, screw motion with the 10 kN push, stiffness map). The baseline of
the desired fit is the simple route: every scan depth's cylinder checked whole (cells to the
10 mm scan step), then the widest run's ends bisected to 1 mm with whole-cylinder checks.

Run: ``python benchmarks/bench_optimize.py [--samples 8] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import pmwm_pin
from pmwm_pin import optimize as opt
from pmwm_pin import workspace as ws


def per_depth_fit(robot, resolution: float = 0.001, scan_step: float = 0.01):
    """The baseline band (lo, hi) [m] of the desired cylinder, without self-collision."""
    prob = ws.Problem.from_robot(robot)
    d = robot.design
    depths = np.arange(0.25, d.l_max + d.r_P - 0.2 + 1e-12, scan_step)

    def fits(z: float, finest: float) -> bool:  # verified to fit at the resolution
        return ws.check_cylinder(robot, prob, z, finest=finest, collision=False).fits

    def clean(z: float) -> bool:  # the coarse scan: no violating sample at scan_step cells
        return ws.check_cylinder(robot, prob, z, finest=scan_step,
                                 collision=False).clearance >= 0

    ok = np.array([clean(float(z)) for z in depths] + [False])
    # the widest run of fitting depths
    starts = [i for i in range(len(depths)) if ok[i] and (i == 0 or not ok[i - 1])]
    first, last = max(((i, i + int(np.argmin(ok[i:])) - 1) for i in starts),
                      key=lambda r: r[1] - r[0])
    while not fits(float(depths[first]), resolution):  # the run's ends, checked to 1 mm
        first += 1
    while not fits(float(depths[last]), resolution):
        last -= 1
    ends = []
    for inside, sign in ((first, -1), (last, +1)):
        a, b = float(depths[inside]), float(depths[inside]) + sign * scan_step
        while abs(b - a) > resolution:
            mid = 0.5 * (a + b)
            a, b = (mid, b) if fits(mid, resolution) else (a, mid)
        ends.append(a)
    return tuple(ends)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--baseline", action=argparse.BooleanOptionalAction, default=True,
                        help="time the per-depth baseline of the desired fit (case II)")
    args = parser.parse_args()
    cfg = opt.SearchConfig(samples=args.samples, rounds=0, seed=7)
    folder = Path(tempfile.mkdtemp())
    opt.evaluate_candidate("warm-up", {}, cfg.base, cfg.settings)
    seconds: dict[str, float] = {}
    serial_run = opt.serial_runner(cfg)

    def timed_run(candidates, done):
        clock = [time.perf_counter()]

        def timed_done(record):
            now = time.perf_counter()
            seconds[record["id"]], clock[0] = now - clock[0], now
            done(record)
        serial_run(candidates, timed_done)

    t0 = time.perf_counter()
    serial = opt.search(cfg, folder / "serial.jsonl", timed_run)
    t_serial = time.perf_counter() - t0
    client = opt.local_client(args.workers)
    try:
        client.run(lambda: __import__("pmwm_pin.robot"))  # warm the workers' imports
        t0 = time.perf_counter()
        par = opt.search(cfg, folder / "dask.jsonl", opt.dask_runner(cfg, client))
        t_dask = time.perf_counter() - t0
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert par.records == serial.records
    n = len(serial.records)
    meet = [seconds[r["id"]] for r in serial.records if r["status"] == "ok"]
    miss = [seconds[r["id"]] for r in serial.records if r["status"] != "ok"]
    rs, rd = n / t_serial, n / t_dask
    print(f"pmwm_pin design search benchmark: {n} candidates ({len(meet)} meet the desired "
          f"workspace)")
    if meet:
        print(f"one candidate that meets it  mean {np.mean(meet):.2f} s, max {np.max(meet):.2f} s"
              f"  target well under 1 s ({'met' if np.max(meet) < 1 else 'MISSED'})")
    if miss:
        print(f"one candidate that misses it mean {np.mean(miss):.2f} s, max {np.max(miss):.2f} s")
    print(f"serial (baseline)          {rs:6.2f} candidates/s  ({1 / rs:.2f} s a candidate)")
    print(f"local Dask, {args.workers} workers     {rd:6.2f} candidates/s  ({rd / rs:.2f}× serial)")
    if args.baseline:
        robot = pmwm_pin.load("II", q0="reference")
        t0 = time.perf_counter()
        fit = ws.desired_fit(robot, collision=False)
        t_fit = time.perf_counter() - t0
        t0 = time.perf_counter()
        band = per_depth_fit(robot)
        t_base = time.perf_counter() - t0
        lo, hi = fit.depth_band
        print(f"desired fit case II, no collision: slabs {t_fit:.2f} s, per-depth baseline "
              f"{t_base:.2f} s ({t_base / t_fit:.1f}× faster); band [{lo * 1e3:.2f}, "
              f"{hi * 1e3:.2f}] mm vs baseline [{band[0] * 1e3:.2f}, {band[1] * 1e3:.2f}] mm")


if __name__ == "__main__":
    main()
