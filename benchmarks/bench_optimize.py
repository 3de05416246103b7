"""Design-search benchmark: one candidate's evaluation, fast route against today's, the
search's throughput serial and on a local Dask cluster, and the desired fit against a
per-depth baseline.

One candidate is the study's own evaluation at its default resolution (desired fit with
self-collision to 1 mm, screw motion with the 10 kN push, motor torques, stiffness map), on a
Latin hypercube of the default bounds. Today's route builds each candidate's model from the
rendered xacro, as version 0.1 did (the analyses after it are the current ones, shared by
both routes); the fast route re-dimensions a template model (pmwm_pin.model.template). Both run
here, on the same candidates, one after the other, and their records are compared (to
1e-9). The baseline of the desired fit is the simple route: every scan depth's cylinder
checked whole (cells to the 10 mm scan step), then the widest run's ends bisected to 1 mm
with whole-cylinder checks.

Run: ``python benchmarks/bench_optimize.py [--samples 24] [--workers 2] [--method nsga2]``.
"""

from __future__ import annotations

import os

# per core: one thread for coal's collision batches and for numpy's linear algebra (as the
# search's Dask workers run), set before numpy is imported
for _name in ("PMWM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import pmwm_pin
from pmwm_pin.analysis import workspace as ws
from pmwm_pin.tasks import optimize as opt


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


TARGET = 0.12  #: seconds a candidate on one core (the design search's target)


def equal(a: dict, b: dict) -> bool:
    """Two records the same to 1e-9 (relative for the objectives), times aside."""
    if {k for k in a if k != "seconds"} != {k for k in b if k != "seconds"}:
        return False
    for key in a:
        if key == "seconds":
            continue
        x, y = a[key], b[key]
        if key == "objectives":
            if any(abs(x[k] - y[k]) > 1e-9 * max(1.0, abs(y[k])) for k in y):
                return False
        elif isinstance(x, float) or key == "depth_band":
            if np.max(np.abs(np.subtract(x, y))) > 1e-9:
                return False
        elif x != y:
            return False
    return True


def routes(cfg: opt.SearchConfig) -> None:
    """Time both routes on the Latin hypercube; print the per-candidate times and ratio."""
    cands = opt.lhs_candidates(cfg)
    times = {"today": [], "fast": []}
    same = 0
    for cid, params in cands:
        records = {}
        for route in ("today", "fast"):
            t0 = time.perf_counter()
            records[route] = opt.evaluate_candidate(cid, params, cfg.base, cfg.task,
                                                    reference=route == "today")
            times[route].append(time.perf_counter() - t0)
        same += equal(records["fast"], records["today"])
    today, fast = float(np.mean(times["today"])), float(np.mean(times["fast"]))
    print(f"today's route (xacro model) {today:.3f} s a candidate (mean of {len(cands)})")
    print(f"fast route (template model) {fast:.3f} s a candidate, {today / fast:.2f}× today; "
          f"target ≤ {TARGET} s ({'met' if fast <= TARGET else 'MISSED'})")
    print(f"records equal to 1e-9: {same} of {len(cands)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--method", choices=("lhs", "nsga2"), default="lhs",
                        help="the searches timed serial and on Dask; default lhs")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--baseline", action=argparse.BooleanOptionalAction, default=True,
                        help="time the per-depth baseline of the desired fit (case II)")
    args = parser.parse_args()
    cfg = opt.SearchConfig(method="lhs", evaluations=args.samples, seed=7)
    searched = opt.SearchConfig(method=args.method, evaluations=args.samples, seed=7)
    for reference in (True, False):  # warm both routes (imports, the template model)
        opt.evaluate_candidate("r0-00000", {}, cfg.base, cfg.task, reference=reference)
    print(f"pmwm_pin design search benchmark: a Latin hypercube of {args.samples} candidates "
          f"over {', '.join(cfg.parameters)}")
    routes(cfg)
    folder = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    serial = opt.search(searched, folder / "serial.jsonl", opt.serial_runner(searched))
    t_serial = time.perf_counter() - t0
    client = opt.local_client(args.workers)
    t_dask = {}
    try:
        client.run(lambda: opt.evaluate_candidate("r0-00000", {}, cfg.base, cfg.task))
        for batched in (False, True):
            t0 = time.perf_counter()
            par = opt.search(searched, folder / f"dask-{batched}.jsonl",
                             opt.dask_runner(searched, client, batched=batched))
            t_dask[batched] = time.perf_counter() - t0
            assert all(equal(a, b) for a, b in zip(par.records, serial.records, strict=True))
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    n = len(serial.records)
    rs = n / t_serial
    print(f"serial search              {rs:6.2f} candidates/s  ({1 / rs:.3f} s a candidate)")
    for batched, label in ((False, "a task a candidate"), (True, "batched tasks")):
        rd = n / t_dask[batched]
        print(f"local Dask, {args.workers} workers, {label:18s} {rd:6.2f} candidates/s  "
              f"({rd / rs:.2f}× serial)")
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
