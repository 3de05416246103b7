"""``pmwm export``: the relocatable bundle."""

from __future__ import annotations

import argparse

from pmwm_pin.cli.flags import design_from


def export(args: argparse.Namespace) -> int:
    """``pmwm export``: the relocatable description bundle of a design."""
    from pmwm_pin.outputs.bundle import export as write_bundle

    design = design_from(args)  # the bundle's folder is checked before anything is written
    folder = write_bundle(design, args.output, mjcf=not args.no_mjcf)
    print(f"wrote {folder} (pmwm.urdf, pmwm.srdf, meshes/, closures.yaml"
          f"{'' if args.no_mjcf else ', pmwm.xml'}, design.json, README.md)")
    return 0
