"""``pmwm urdf``: the URDF of a design."""

from __future__ import annotations

import argparse
import sys

from pmwm_pin.cli.flags import design_from


def urdf(args: argparse.Namespace) -> int:
    """``pmwm urdf``: the URDF of a design, to stdout or a file."""
    from pmwm_pin.design.description import urdf, write_urdf
    from pmwm_pin.support.files import file_target

    design = design_from(args)
    if args.output in (None, "-"):
        sys.stdout.write(urdf(design))
    else:
        file_target(args.output, "URDF")
        path = write_urdf(design, args.output)
        print(f"wrote {path}")
    return 0
