"""The benchmark scripts run and print a ratio for every operation (no timing is asserted)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_kinematics_benchmark_runs_and_reports_ratios():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_kinematics.py"),
                          "--n", "4000", "--baseline-n", "5"], capture_output=True, text=True,
                         check=True).stdout
    assert "baseline: per-pose loop closing" in out
    for op in ("batched IK", "batched FK", "single-pose IK", "single-pose FK"):
        line = next(line for line in out.splitlines() if line.startswith(op))
        assert "(met)" in line or "(MISSED)" in line
        rate, per_pose, ratio = (float(x.replace(",", "")) for x in line[33:].split()[:3])
        assert rate > 0 and ratio > 0
        assert abs(per_pose - 1e6 / rate) <= 0.01 + 1e-3 * per_pose
    assert "batched FK vs baseline" in out


def test_design_search_benchmark_runs_and_reports_rates():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_optimize.py"),
                          "--samples", "3", "--workers", "2"], capture_output=True, text=True,
                         check=True).stdout
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "candidates/s" in lines["serial"] and "× serial" in lines["local"]
    today = float(lines["today's"].split("model) ")[1].split()[0])
    fast, ratio = lines["fast"].split("model) ")[1].split()[0:5:4]
    assert float(ratio.rstrip("×")) == pytest.approx(today / float(fast), rel=0.02)
    assert "(met)" in lines["fast"] or "(MISSED)" in lines["fast"]
    assert lines["records"].endswith("3 of 3")  # the fast route gives today's records
    assert float(lines["serial"].split()[2]) > 0
    fit = lines["desired"]
    assert "per-depth baseline" in fit and "faster" in fit
    ours, base = (tuple(float(x) for x in part.split("]")[0].split(", "))
                  for part in fit.split("band [")[1:2] + fit.split("baseline [")[1:2])
    assert all(abs(a - b) <= 2.0 for a, b in zip(ours, base, strict=True))  # mm, two routes


def test_nc_benchmark_runs_and_reports(rs274):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_nc.py"),
                          "--blocks", "200", "--baseline-n", "50"], capture_output=True,
                         text=True, check=True, timeout=600).stdout
    assert "points/s" in out and "baseline: single-pose IK" in out
    assert re.search(r"pmwm nc [\d.]+ s, pmwm urdf --case II [\d.]+ s \(medians of \d+\): "
                     r"[\d.]+× \(target ≤ 2×: (met|MISSED)\)", out)
    assert re.search(r"target ≤ 10 s: (met|MISSED)", out)
