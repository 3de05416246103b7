"""``pmwm study``: the design study, the main job."""

from __future__ import annotations

import argparse
import json


def study(args: argparse.Namespace) -> int:
    """``pmwm study``: the design study (the main job)."""
    from pmwm_pin.cli.flags import task_settings
    from pmwm_pin.tasks.study import StudyConfig, first_screen, run_study

    given = {k: v for k, v in (("cases", args.cases), ("output", args.output)) if v is not None}
    settings = {**given, **task_settings(args)}
    if args.config:
        config = StudyConfig.from_file(args.config, **settings)
    else:
        config = StudyConfig.from_mapping(settings)
    path = run_study(config, progress=not args.quiet)  # checks its folder before the work
    for line in first_screen(json.loads((path.parent / "summary.json").read_text())):
        print(line)
    print(f"report: {path}")
    return 0
