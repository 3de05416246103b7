"""``pmwm ik``: inverse kinematics of a TCP pose."""

from __future__ import annotations

import argparse

import numpy as np

from pmwm_pin.cli.flags import design_from
from pmwm_pin.cli.output import joint_rows, print_json, print_table, rotation_of, singularity_note


def ik(args: argparse.Namespace) -> int:
    """``pmwm ik``: inverse kinematics of a TCP pose."""
    import pinocchio as pin

    from pmwm_pin.model.joints import ACTUATED_NAMES, SERIAL_NAMES
    from pmwm_pin.robot import load

    robot = load(design_from(args), q0="reference", calibration=args.calibration)
    pose = pin.SE3(rotation_of(args), np.array(args.position, dtype=float))
    res = robot.inverse_kinematics(pose)
    passive = robot.passive_angles(res.q)
    note = singularity_note(robot, res.q)
    if args.json:
        print_json({"a": dict(zip(ACTUATED_NAMES, res.a.tolist(), strict=True)),
                     "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                     "passive": passive, "singular_wrist": res.singular_wrist,
                     "singularity": note})
        return 0
    print_table("actuated coordinates a", joint_rows(ACTUATED_NAMES, res.a))
    print_table("serial coordinates s", joint_rows(SERIAL_NAMES, res.s))
    print_table("passive joints", joint_rows(list(passive), list(passive.values())))
    return 0
