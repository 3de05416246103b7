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
