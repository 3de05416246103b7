"""``pmwm fk``: forward kinematics of the actuated coordinates."""

from __future__ import annotations

import argparse
import math

import numpy as np

from pmwm_pin.cli.flags import design_from
from pmwm_pin.cli.output import joint_rows, print_json, print_table, singularity_note


def fk(args: argparse.Namespace) -> int:
    """``pmwm fk``: forward kinematics of actuated coordinates."""
    import pinocchio as pin

    from pmwm_pin.model.joints import SERIAL_NAMES
    from pmwm_pin.robot import load

    robot = load(design_from(args), q0="reference", calibration=args.calibration)
    res = robot.forward_kinematics(np.array(args.actuated, dtype=float))
    rpy = pin.rpy.matrixToRpy(res.pose.rotation)
    passive = robot.passive_angles(res.q)
    note = singularity_note(robot, res.q)
    if args.json:
        print_json({"position": res.pose.translation.tolist(),
                     "rotation": res.pose.rotation.tolist(), "rpy": rpy.tolist(),
                     "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                     "passive": passive, "iterations": res.iterations, "singularity": note})
        return 0
    print_table("TCP position in {0}", [(c, float(v), "m") for c, v in
                                         zip("xyz", res.pose.translation, strict=True)])
    print_table("TCP orientation (roll, pitch, yaw)",
                 [(c, float(v), f"rad  ({math.degrees(v):9.4f}°)")
                  for c, v in zip(("roll", "pitch", "yaw"), rpy, strict=True)])
    print_table("serial coordinates s", joint_rows(SERIAL_NAMES, res.s))
    print_table("passive joints", joint_rows(list(passive), list(passive.values())))
    return 0
