"""Shared fixtures: one loaded robot per design case, built once per session."""

import pytest

import pmwm_pin

CASE_NAMES = ("I", "II", "III")


@pytest.fixture(scope="session")
def robots():
    return {case: pmwm_pin.load(case) for case in CASE_NAMES}


@pytest.fixture(params=CASE_NAMES)
def case(request):
    return request.param


@pytest.fixture
def robot(robots, case):
    return robots[case]

# CI runs hypothesis derandomized, so that a submission's result does not depend on luck;
# locally every run explores new examples.
import os  # noqa: E402

from hypothesis import settings  # noqa: E402

settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")
