"""``pmwm urdf``: the URDF of a design."""

from __future__ import annotations

import argparse
import sys

from pmwm_pin.cli.flags import design_from


def urdf(args: argparse.Namespace) -> int:
    """``pmwm urdf``: the URDF of a design (as built, with ``--calibration``)."""
    from pmwm_pin.design.calibration import read_calibration
    from pmwm_pin.design.description import urdf
    from pmwm_pin.support.files import file_target, write_atomic

    design = design_from(args)
    built = None if args.calibration is None else read_calibration(args.calibration, design)
    xml = urdf(design, calibration=built)
    if args.output in (None, "-"):
        sys.stdout.write(xml)
    else:
        file_target(args.output, "URDF")
        path = write_atomic(args.output, xml)
        print(f"wrote {path}")
    return 0
