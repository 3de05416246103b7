"""Drive trains: from actuated-joint efforts to motor torques, and back (SI units).

Each leg is driven by a motor through a gear stage of ratio ``leg_gear_ratio`` and a ball
screw of lead ``leg_screw_lead`` [m/rev]; each wrist joint by a motor through gears of ratio
``wrist_gear_ratio``. The reduction r (motor angle per joint unit) is 2π i / lead [rad/m]
for a leg and i for a wrist joint; the description carries it as the ``<transmission>``'s
``mechanicalReduction``.

A motor drives its load: it supplies the joint's power plus the losses, so
``τ_motor = τ_joint / (r η)`` (and the motor power is the joint power over η). Where the load
drives the motor back, the real torque is smaller (``τ_joint η / r``); taking the driving
case everywhere sizes the motors safely.
"""

from __future__ import annotations

import math

import numpy as np

from pmwm_pin.design.parameters import Design


def reductions(design: Design) -> np.ndarray:
    """(6,) motor angle per unit of each actuated joint: [rad/m] × 3 legs, [rad/rad] × 3."""
    leg = 2 * math.pi * design.leg_gear_ratio / design.leg_screw_lead
    return np.array([leg] * 3 + [design.wrist_gear_ratio] * 3)


def efficiencies(design: Design) -> np.ndarray:
    """(6,) efficiency of each drive train, in ``ACTUATED_NAMES`` order."""
    return np.array([design.leg_efficiency] * 3 + [design.wrist_efficiency] * 3)


def motor_torques(design: Design, efforts: np.ndarray) -> np.ndarray:
    """Motor torques [N·m] (..., 6) for actuated-joint efforts (..., 6).

    Efforts: leg forces [N] and wrist torques [N·m], in ``ACTUATED_NAMES`` order; the losses
    of a driving motor (see the module doc).
    """
    return np.asarray(efforts, float) / (reductions(design) * efficiencies(design))


def reflected_inertias(design: Design) -> np.ndarray:
    """(6,) each rotor's inertia seen at its joint, J r² [kg for a leg, kg·m² for a wrist].

    The motor turns r times as fast as its joint, so its kinetic energy ½ J (r q̇)² is that
    of an inertia J r² on the joint (the gears' own inertia is neglected).
    """
    rotor = np.array([design.leg_rotor_inertia] * 3 + [design.wrist_rotor_inertia] * 3)
    return rotor * reductions(design) ** 2


def effort_limits(design: Design) -> np.ndarray:
    """(6,) the largest effort each drive gives its joint [N × 3, N·m × 3].

    The motor's peak torque through its reduction, the losses taken off (a driving motor,
    the inverse of :func:`motor_torques`).
    """
    peak = np.array([design.leg_motor_torque] * 3 + [design.wrist_motor_torque] * 3)
    return peak * reductions(design) * efficiencies(design)


def motor_speeds(design: Design, rates: np.ndarray) -> np.ndarray:
    """Motor speeds [rad/s] (..., 6) for actuated-joint rates (..., 6) [m/s, rad/s]."""
    return np.asarray(rates, float) * reductions(design)




def peak_motor_torques(design: Design, efforts: np.ndarray) -> np.ndarray:
    """(6,) the largest |τ_motor| [N·m] of each drive over efforts (N, 6).

    Which torque it is, the efforts say: *static* for the efforts that balance the process
    wrench alone (:attr:`pmwm_pin.analysis.screw.ScrewMotion.efforts`), *dynamic* for the
    total efforts of a timed motion, inertia and gravity included
    (:attr:`pmwm_pin.analysis.screw.ScrewDynamics.total`).
    """
    return np.abs(motor_torques(design, efforts)).max(axis=0)


def peak_static_motor_torque(design: Design, efforts: np.ndarray) -> float:
    """The peak static motor torque [N·m] of all six drives: the search's ``torque``.

    ``efforts`` (N, 6): the quasi-static efforts of the push alone (no inertia, no gravity).
    """
    return float(peak_motor_torques(design, efforts).max())
