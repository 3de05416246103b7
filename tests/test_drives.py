"""Drive trains: motor torques from joint efforts, against the transmission and virtual work."""

import math

import numpy as np
import pytest

import pmwm_pin
from pmwm_pin import Design
from pmwm_pin.model import drives
from pmwm_pin.model.joints import ACTUATED_NAMES


def test_motor_torques_follow_the_screw_and_the_gears():
    d = Design.case("II", leg_screw_lead=0.02, leg_gear_ratio=3.0, leg_efficiency=0.8,
                    wrist_gear_ratio=50.0, wrist_efficiency=0.7)
    efforts = np.array([1000.0, -2000.0, 500.0, 10.0, -4.0, 1.0])
    tau = drives.motor_torques(d, efforts)
    # a ball screw: F = 2π T / lead per turn of the screw, the gears multiply T by i
    legs = efforts[:3] * 0.02 / (2 * math.pi * 3.0 * 0.8)
    assert tau[:3] == pytest.approx(legs, rel=1e-15)
    assert tau[3:] == pytest.approx(efforts[3:] / (50.0 * 0.7), rel=1e-15)


def test_motor_power_is_the_joint_power_over_the_efficiency():
    """Virtual work: τ_motor ω_motor = τ_joint q̇ / η for every drive."""
    d = Design.case("III")
    rng = np.random.default_rng(4)
    efforts, rates = rng.normal(0, 1000, (20, 6)), rng.normal(0, 0.2, (20, 6))
    motor = drives.motor_torques(d, efforts) * drives.motor_speeds(d, rates)
    assert motor == pytest.approx(efforts * rates / drives.efficiencies(d), rel=1e-12)


def test_the_description_carries_the_reductions():
    import xml.etree.ElementTree as ET

    d = Design.case("II", leg_screw_lead=0.005, wrist_gear_ratio=120.0)
    root = ET.fromstring(pmwm_pin.urdf(d))
    found = {t.find("joint").attrib["name"]: float(t.find("actuator/mechanicalReduction").text)
             for t in root.iter("transmission")}
    expected = dict(zip(ACTUATED_NAMES, drives.reductions(d), strict=True))
    assert found == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(("name", "value"), [("leg_screw_lead", 0.0), ("leg_efficiency", 1.2),
                                             ("wrist_gear_ratio", -5.0),
                                             ("wrist_efficiency", float("nan"))])
def test_drive_parameters_are_validated(name, value):
    with pytest.raises(pmwm_pin.InvalidDesign, match=name):
        Design.case("II", **{name: value})
