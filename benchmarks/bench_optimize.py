"""Design-search benchmark: candidates evaluated per second, serial and on a local Dask cluster.

One candidate is the study's own evaluation at its default resolution (desired fit with
self-collision to 1 mm, screw motion with the 10 kN push, stiffness map).

Run: ``python benchmarks/bench_optimize.py [--samples 8]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from pmwm_pin import optimize as opt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    cfg = opt.SearchConfig(samples=args.samples, rounds=0, seed=7)
    folder = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    serial = opt.search(cfg, folder / "serial.jsonl", opt.serial_runner(cfg))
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
    rs, rd = n / t_serial, n / t_dask
    print(f"pmwm_pin design search benchmark: {n} candidates "
          f"({n - len(serial.failures)} meet the desired workspace)")
    print(f"serial (baseline)          {rs:6.2f} candidates/s  ({1 / rs:.2f} s a candidate)")
    print(f"local Dask, {args.workers} workers     {rd:6.2f} candidates/s  ({rd / rs:.2f}× serial)")


if __name__ == "__main__":
    main()
