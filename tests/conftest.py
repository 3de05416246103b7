"""Shared fixtures: one loaded robot per design case, built once per session; system tools.

Hypothesis: CI runs derandomized, so that a submission's result does not depend on luck;
locally every run explores new examples. Tests that name no ``max_examples`` take the
profile's: 100 by default, 150 on CI, 2,000 in the long profile
(``HYPOTHESIS_PROFILE=long python -m pytest -k edge``) for a deeper search of the edges;
``tools/fuzz.py`` fuzzes the command line for as long as it is given.
"""

import math
import os
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import settings

import pmwm_pin

CASE_NAMES = ("I", "II", "III")

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=150)
settings.register_profile("long", deadline=None, max_examples=2000)
if os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])
elif os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def robots():
    return {case: pmwm_pin.load(case) for case in CASE_NAMES}


@pytest.fixture(params=CASE_NAMES)
def case(request):
    return request.param


@pytest.fixture
def robot(robots, case):
    return robots[case]


# System packages that pip cannot bring. Without one, its tests are skipped with the way to
# install it; .ci/run installs them all and sets PMWM_REQUIRE_SYSTEM=1, so CI never skips.
SYSTEM_TOOLS = {"chromium": ("chromium", "apt-get install chromium"),
                "check_urdf": ("check_urdf", "apt-get install liburdfdom-tools"),
                "rs274": ("rs274", "sudo tools/install_rs274.sh (LinuxCNC's rs274)")}


def system_tool(name):
    """The path of a system tool, or a skip (a failure under PMWM_REQUIRE_SYSTEM=1)."""
    command, install = SYSTEM_TOOLS[name]
    path = shutil.which(command)
    if name == "rs274":
        from pmwm_pin.tasks.nc import InterpreterMissing, find_rs274

        try:
            path = find_rs274()[0]
        except InterpreterMissing:
            path = None
    if path:
        return path
    reason = f"needs Debian's {name}: {install} (.ci/run installs it)"
    if os.environ.get("PMWM_REQUIRE_SYSTEM") == "1":
        pytest.fail(f"PMWM_REQUIRE_SYSTEM=1 and {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def chromium():
    return system_tool("chromium")


@pytest.fixture(scope="session")
def check_urdf():
    return system_tool("check_urdf")


@pytest.fixture(scope="session")
def rs274():
    return system_tool("rs274")


def _random_configurations(robot, rng, n):
    """Closed configurations from IK of random reachable poses around mid-stroke."""
    d = robot.design
    mid = math.sqrt((d.l_min + d.stroke / 2) ** 2 - (d.r_B - d.r_P) ** 2)
    out = []
    while len(out) < n:
        s = [*rng.uniform(-0.15, 0.15, 2), mid + rng.uniform(-0.1, 0.1),
             rng.uniform(-3, 3), rng.uniform(0.2, 1.4) * rng.choice([-1, 1]), rng.uniform(-3, 3)]
        pose = (pin.SE3(pin.utils.rotate("x", s[0]) @ pin.utils.rotate("y", s[1]), np.zeros(3))
                * pin.SE3(np.eye(3), np.array([0, 0, s[2] + d.d4]))
                * pin.SE3(pin.utils.rotate("z", s[3]), np.array([0, 0, d.d5]))
                * pin.SE3(pin.utils.rotate("y", s[4]) @ pin.utils.rotate("z", s[5]),
                          np.zeros(3)) * pin.SE3(np.eye(3), np.array([0, 0, d.d6])))
        try:
            out.append(robot.inverse_kinematics(pose).q)
        except pmwm_pin.Unreachable:
            continue
    return out


@pytest.fixture(scope="session")
def random_configurations():
    """``f(robot, rng, n)``: n closed configurations of random reachable poses."""
    return _random_configurations


def _meshcat_servers() -> set[int]:
    out = set()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                cmd = (proc / "cmdline").read_bytes()
            except OSError:
                continue
            if b"meshcat" in cmd and b"zmqserver" in cmd:
                out.add(int(proc.name))
    return out


@pytest.fixture(scope="session")
def meshcat_servers():
    """``f()``: the process ids of the meshcat servers running now."""
    return _meshcat_servers
