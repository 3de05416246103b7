"""The ``pmwm`` command line: a thin layer over the library.

Every input and output is SI (m, rad, N, N·m). Errors print one line ``pmwm: error: …`` on
stderr and exit with code 2; nothing is written on error (files are written atomically).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import fields

import numpy as np

from .design import CASES, Design
from .exceptions import InvalidInput, PmwmError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit code 2."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse API
        raise _UsageError(message)


class _UsageError(Exception):
    pass


# ---------------------------------------------------------------------------- design flags
def _add_design_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", default="II", help=f"design case of Table I ({', '.join(CASES)}); "
                   "default II")
    g = p.add_argument_group("design parameters (SI: m, rad, kg), overriding the case")
    for f in fields(Design):
        if f.name == "name":
            continue
        flag = "--" + f.name.replace("_", "-")
        if f.name.endswith("_range"):
            g.add_argument(flag, dest=f"design_{f.name}", nargs=2, type=float,
                           metavar=("LOWER", "UPPER"), default=None)
        else:
            g.add_argument(flag, dest=f"design_{f.name}", type=float, metavar="X", default=None)


def _design(args: argparse.Namespace) -> Design:
    overrides = {k[len("design_"):]: v for k, v in vars(args).items()
                 if k.startswith("design_") and v is not None}
    return Design.case(args.case, **overrides)


# ---------------------------------------------------------------------------- output
def _print_table(title: str, rows: Sequence[tuple[str, float, str]]) -> None:
    print(title)
    width = max(len(r[0]) for r in rows)
    for name, value, unit in rows:
        print(f"  {name:<{width}}  {value:>12.6f} {unit}")


def _joint_rows(names: Sequence[str], values: Sequence[float]) -> list[tuple[str, float, str]]:
    rows = []
    for n, v in zip(names, values, strict=True):
        if n.endswith("_slide"):
            rows.append((n, float(v) + 0.0, "m"))
        else:
            rows.append((n, float(v) + 0.0, f"rad  ({math.degrees(v) + 0.0:9.4f}°)"))
    return rows


def _rotation(args: argparse.Namespace) -> np.ndarray:
    import pinocchio as pin

    if args.rotation is not None:
        r = np.array(args.rotation, dtype=float).reshape(3, 3)
    elif args.rpy is not None:
        r = pin.rpy.rpyToMatrix(*args.rpy)
    else:  # the working orientation of the conventions: R06 = Ry(45°)
        r = pin.rpy.rpyToMatrix(0.0, math.pi / 4, 0.0)
    return r


# ---------------------------------------------------------------------------- commands
def _cmd_urdf(args: argparse.Namespace) -> int:
    from .description import urdf, write_urdf

    design = _design(args)
    if args.output in (None, "-"):
        sys.stdout.write(urdf(design))
    else:
        path = write_urdf(design, args.output)
        print(f"wrote {path}")
    return 0


def _cmd_ik(args: argparse.Namespace) -> int:
    import pinocchio as pin

    from .kinematics import ACTUATED_NAMES, SERIAL_NAMES
    from .robot import load

    robot = load(_design(args), q0="reference")
    pose = pin.SE3(_rotation(args), np.array(args.position, dtype=float))
    res = robot.inverse_kinematics(pose)
    passive = robot.passive_angles(res.q)
    if args.json:
        print(json.dumps({"a": dict(zip(ACTUATED_NAMES, res.a.tolist(), strict=True)),
                          "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                          "passive": passive, "singular_wrist": res.singular_wrist}, indent=2))
        return 0
    _print_table("actuated coordinates a", _joint_rows(ACTUATED_NAMES, res.a))
    _print_table("serial coordinates s", _joint_rows(SERIAL_NAMES, res.s))
    _print_table("passive joints", _joint_rows(list(passive), list(passive.values())))
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    import pinocchio as pin

    from .kinematics import SERIAL_NAMES
    from .robot import load

    robot = load(_design(args), q0="reference")
    res = robot.forward_kinematics(np.array(args.actuated, dtype=float))
    rpy = pin.rpy.matrixToRpy(res.pose.rotation)
    passive = robot.passive_angles(res.q)
    if args.json:
        print(json.dumps({"position": res.pose.translation.tolist(),
                          "rotation": res.pose.rotation.tolist(), "rpy": rpy.tolist(),
                          "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                          "passive": passive, "iterations": res.iterations}, indent=2))
        return 0
    _print_table("TCP position in {0}", [(c, float(v), "m") for c, v in
                                         zip("xyz", res.pose.translation, strict=True)])
    _print_table("TCP orientation (roll, pitch, yaw)",
                 [(c, float(v), f"rad  ({math.degrees(v):9.4f}°)")
                  for c, v in zip(("roll", "pitch", "yaw"), rpy, strict=True)])
    _print_table("serial coordinates s", _joint_rows(SERIAL_NAMES, res.s))
    _print_table("passive joints", _joint_rows(list(passive), list(passive.values())))
    return 0


def workspace_report(robot, *, spacing: float, collision: bool, progress: bool) -> dict:
    """The workspace figures of one design as a JSON-ready dict (SI units)."""
    from . import workspace as ws

    fit = ws.desired_fit(robot, collision=collision, progress=progress)
    sw = ws.sweep(robot, spacing=spacing, collision=collision, progress=progress)
    zc = fit.working_depth or robot.design.l_min + robot.design.stroke / 2
    depths = [zc - 0.2, zc, zc + 0.2]
    secs = ws.sections(robot, depths)
    ev = sw.evaluation
    return {
        "design": robot.design.name,
        "volume_sweep": sw.volume,
        "sweep_spacing": spacing,
        "sections": [{"z": s.z, "area": s.area, "extents": list(s.extents)} for s in secs],
        "singular_points": int((ev.singular & ev.reachable).sum()),
        "colliding_points": int(sw.collision.sum()),
        "meets_desired_workspace": fit.meets,
        "depth_band": list(fit.depth_band) if fit.depth_band else None,
        "working_depth": fit.working_depth,
        "band_limits": [{"depth": c.depth, "binding": c.binding, "clearance": c.clearance}
                        for c in fit.limits],
        "margins": fit.margins(),
        "fit": fit,
    }


def _cmd_workspace(args: argparse.Namespace) -> int:
    from .robot import load

    if not args.spacing > 0:
        raise InvalidInput("--spacing", f"must be positive, got {args.spacing}")
    robot = load(_design(args), q0="reference")
    rep = workspace_report(robot, spacing=args.spacing, collision=not args.no_collision,
                           progress=not args.json)
    fit = rep.pop("fit")
    if args.plot:
        from .figures import workspace_figure

        workspace_figure(robot, args.plot, working_depth=fit.working_depth)
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    print(f"design {rep['design']}: workspace volume {rep['volume_sweep']:.4f} m³ "
          f"(dense sweep, {rep['sweep_spacing'] * 1e3:.0f} mm grid)")
    for sec in rep["sections"]:
        x0, x1, y0, y1 = sec["extents"]
        print(f"  section z = {sec['z']:.3f} m: area {sec['area']:.4f} m², x [{x0:.3f}, "
              f"{x1:.3f}] m, y [{y0:.3f}, {y1:.3f}] m")
    print(f"  singular points {rep['singular_points']}, colliding points "
          f"{rep['colliding_points']}")
    if fit.meets:
        lo, hi = fit.depth_band
        print(f"desired cylinder ⌀{2 * fit.radius:.1f} × {fit.height:.1f} m: MEETS; centre depth "
              f"band [{lo:.4f}, {hi:.4f}] m, working depth {fit.working_depth:.4f} m")
        for lim, end in zip(fit.limits, ("shallow", "deep"), strict=False):
            print(f"  {end} end limited by {lim.binding}")
        print("  smallest margins at the working depth:")
        for name, value in list(rep["margins"].items())[:6]:
            print(f"    {name:28s} {value * 1e3:9.2f} mm")
    else:
        best = fit.limits[0]
        print(f"desired cylinder ⌀{2 * fit.radius:.1f} × {fit.height:.1f} m: DOES NOT MEET; "
              f"closest at centre depth {best.depth:.3f} m, where {best.binding} is violated "
              f"by {-best.clearance * 1e3:.1f} mm")
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from .robot import load
    from .viz import screw_motion_scene

    robot = load(_design(args))
    workspace = None
    if args.workspace:
        from .workspace import sweep

        workspace = sweep(robot, spacing=0.04, collision=False)
    viewer, qs = screw_motion_scene(robot, samples=args.samples, frames=args.frames,
                                    cylinder=not args.no_cylinder, workspace=workspace,
                                    colour_by=args.colour_by, collisions=args.collisions)
    try:
        if args.html:
            path = viewer.save_html(args.html)
            print(f"wrote {path}")
            return 0
        print(f"meshcat: {viewer.url}  (Ctrl-C to stop)")
        viewer.display(robot.q0)
        viewer.play(qs, loop=True)
        return 0
    finally:
        viewer.close()


def _cmd_dynamics(args: argparse.Namespace) -> int:
    from .dynamics import Payload
    from .robot import load, working_depth
    from .screw import screw_dynamics

    if not args.feed > 0:
        raise InvalidInput("--feed", f"must be positive, got {args.feed}")
    robot = load(_design(args), q0="reference")
    depth = working_depth(robot.design)
    if depth is None:
        raise InvalidInput("--case", f"design {robot.design.name} does not meet the desired "
                           "workspace: no working placement for the screw motion")
    payload = None
    if args.payload:
        payload = Payload(args.payload, tuple(args.payload_com))
    dyn = screw_dynamics(robot, depth, feed=args.feed, force=args.force,
                         payload=payload, samples=args.samples)
    parts = {k: {"peak": np.abs(v).max(axis=0).tolist(),
                 "rms": np.sqrt((v**2).mean(axis=0)).tolist()} for k, v in dyn.parts().items()}
    rep = {"design": robot.design.name, "working_depth": depth, "feed": args.feed,
           "duration": float(dyn.t[-1]), "parts": parts,
           "total": {"peak": np.abs(dyn.total).max(axis=0).tolist(),
                     "rms": np.sqrt((dyn.total**2).mean(axis=0)).tolist()},
           "requirements": dyn.requirements()}
    if args.plot:
        from .figures import dynamics_figure

        dynamics_figure(dyn, args.plot, name=robot.design.name)
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    print(f"design {rep['design']}: screw motion at {args.feed * 1e3:.0f} mm/s "
          f"({rep['duration']:.1f} s), working depth {depth:.4f} m")
    print(f"  {'effort':12s} " + " ".join(f"{n:>14s}" for n in
                                            ("leg1 [N]", "leg2 [N]", "leg3 [N]", "roll [N·m]",
                                             "pitch [N·m]", "tool [N·m]")))
    for name, values in list(parts.items()) + [("total", rep["total"])]:
        print(f"  {name + ' peak':12s} " + " ".join(f"{v:14.2f}" for v in values["peak"]))
    req = rep["requirements"]
    for leg, r in req["legs"].items():
        print(f"  {leg}: peak force {r['peak_force'] / 1e3:.2f} kN, peak power "
              f"{r['peak_power']:.1f} W, peak speed {r['peak_speed'] * 1e3:.1f} mm/s")
    for joint, r in req["wrist"].items():
        print(f"  {joint}: peak torque {r['peak_torque']:.3f} N·m, peak speed "
              f"{r['peak_speed']:.3f} rad/s")
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


def _cmd_optimize(args: argparse.Namespace) -> int:
    from pathlib import Path

    from . import optimize as opt

    bounds = {}
    if args.bounds:
        from .study import read_settings

        data = read_settings(args.bounds)
        try:
            bounds.update({k: tuple(float(x) for x in v)
                           for k, v in data.get("bounds", data).items()})
        except (TypeError, ValueError):
            raise InvalidInput("--bounds", "each bound must be [lower, upper]") from None
    for key in opt.PARAMETERS:
        value = getattr(args, f"bound_{key}")
        if value is not None:
            bounds[key] = tuple(value)
    config = opt.SearchConfig(bounds={**opt.DEFAULT_BOUNDS, **bounds},
                              base=_design(args), objective=args.objective,
                              samples=args.samples, rounds=args.rounds,
                              per_round=args.per_round, seed=args.seed)
    out = Path(args.output)
    client = None
    if args.serial:
        runner = opt.serial_runner(config)
    else:
        if args.scheduler:
            from distributed import Client

            client = Client(args.scheduler)
        else:
            client = opt.local_client(args.workers)
        runner = opt.dask_runner(config, client)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=config.samples + config.rounds * config.per_round, desc="candidates",
                   unit="design")
    try:
        result = opt.search(config, out / "results.jsonl", runner,
                            progress=None if bar is None else (lambda rec: bar.update(1)))
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            cluster = client.cluster
            client.close()
            if cluster is not None and not args.scheduler:
                cluster.close()
    path = opt.write_outputs(config, result, out, study=not args.no_study,
                             progress=not args.quiet)
    ok = len(result.records) - len(result.failures)
    print(f"{len(result.records)} candidates, {ok} meet the desired workspace, "
          f"{len(result.failures)} failed (reasons in {path})")
    if result.best is None:
        print("no candidate meets the desired workspace")
        return 0
    b = result.best
    p = b["params"]
    o = b["objectives"]
    print(f"best by {config.objective}: r_B {p['r_B']:.3f} m, r_P {p['r_P']:.3f} m, l_min "
          f"{p['l_min']:.3f} m, stroke {p['stroke']:.3f} m -> margin {o['margin'] * 1e3:.1f} "
          f"mm, peak leg force {o['force'] / 1e3:.2f} kN, deflection "
          f"{o['deflection'] * 1e3:.3f} mm")
    print(f"Pareto set: {len(result.front)} designs; results: {out / 'results.jsonl'}")
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from .study import StudyConfig, run_study

    settings = {"cases": args.cases, "force": args.force, "turns": args.turns,
                "feed": args.feed,
                "samples": args.samples, "resolution": args.resolution,
                "sweep_spacing": args.sweep_spacing, "figure_spacing": args.figure_spacing,
                "output": args.output, "collision": False if args.no_collision else None}
    if args.config:
        config = StudyConfig.from_file(args.config, **settings)
    else:
        config = StudyConfig.from_mapping({k: v for k, v in settings.items() if v is not None})
    path = run_study(config, progress=not args.quiet)
    print(f"report: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``pmwm`` argument parser."""
    parser = _Parser(prog="pmwm", description="Design and analysis of the PMWM machining robot "
                     "(SI units: m, rad, N, N·m).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("urdf", help="write the URDF of a design")
    _add_design_flags(p)
    p.add_argument("-o", "--output", help="output file (written atomically); default stdout")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("ik", help="inverse kinematics of a TCP pose in {0}")
    _add_design_flags(p)
    p.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="TCP position O6 in {0} [m]")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--rotation", nargs=9, type=float, metavar="R",
                     help="tool rotation R06, 9 numbers row by row; default Ry(45°)")
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"),
                     help="tool rotation as roll, pitch, yaw [rad]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_ik)

    p = sub.add_parser("fk", help="forward kinematics of actuated coordinates")
    _add_design_flags(p)
    p.add_argument("--actuated", nargs=6, type=float, required=True,
                   metavar=("L1", "L2", "L3", "T4", "T5", "T6"),
                   help="leg lengths [m] and wrist angles [rad]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser("workspace", help="workspace, singularities, collisions and the "
                       "desired-workspace test (Fig. 3)")
    _add_design_flags(p)
    p.add_argument("--spacing", type=float, default=0.02, help="dense sweep grid [m]")
    p.add_argument("--no-collision", action="store_true", help="skip the coal checks")
    p.add_argument("--plot", help="write the Fig. 3-like PNG here")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_workspace)

    p = sub.add_parser("dynamics", help="inverse dynamics of the screw motion at a feed rate")
    _add_design_flags(p)
    p.add_argument("--feed", type=float, default=0.1, help="speed of O3 along the path [m/s]")
    p.add_argument("--force", type=float, default=10_000.0, help="process push [N]")
    p.add_argument("--payload", type=float, help="payload mass on the tool [kg]")
    p.add_argument("--payload-com", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="payload centre of mass in the tool frame [m]")
    p.add_argument("--samples", type=int, default=201, help="samples along the path")
    p.add_argument("--plot", help="write the PNG of the efforts here")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_dynamics)

    p = sub.add_parser("optimize", help="search r_B, r_P, l_min, stroke for the best design")
    _add_design_flags(p)
    p.add_argument("--objective", choices=("margin", "force", "deflection"), default="force")
    p.add_argument("--samples", type=int, default=16, help="Latin-hypercube candidates")
    p.add_argument("--rounds", type=int, default=1, help="refinement rounds")
    p.add_argument("--per-round", type=int, default=8, help="candidates per round")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bounds", help="TOML file with a [bounds] table: r_B = [lo, hi] ...")
    for key in ("r_B", "r_P", "l_min", "stroke"):
        p.add_argument(f"--bound-{key.replace('_', '-')}", dest=f"bound_{key}", type=float,
                       nargs=2, metavar=("LO", "HI"), help=f"search range of {key} [m]")
    p.add_argument("--scheduler", help="address of a Dask scheduler (tcp://host:port)")
    p.add_argument("--workers", type=int, default=2, help="local cluster workers")
    p.add_argument("--serial", action="store_true", help="no Dask: evaluate in this process")
    p.add_argument("--output", default="optimize", help="output folder (resumable)")
    p.add_argument("--no-study", action="store_true", help="skip the winner's study")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_optimize)

    p = sub.add_parser("view", help="meshcat: the robot playing the screw motion")
    _add_design_flags(p)
    p.add_argument("--html", help="write a self-contained page with the animation and exit")
    p.add_argument("--samples", type=int, default=121, help="frames of the screw motion")
    p.add_argument("--frames", action="store_true", help="show the loop-closure frames")
    p.add_argument("--workspace", action="store_true", help="show the workspace points")
    p.add_argument("--colour-by", choices=("binding", "singularity"), default="binding",
                   help="colour of the workspace points")
    p.add_argument("--collisions", action="store_true",
                   help="highlight the bodies that collide at the first frame")
    p.add_argument("--no-cylinder", action="store_true", help="hide the desired cylinder")
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser("study", help="the design study of the paper (main job): report, "
                       "figures, URDFs, summary.json")
    p.add_argument("--cases", nargs="+", metavar="CASE", help=f"cases of Table I "
                   f"({', '.join(CASES)}); default all")
    p.add_argument("--config", help="TOML or YAML file of settings and custom designs")
    p.add_argument("--output", help="output folder (default study/)")
    p.add_argument("--force", type=float, help="push along the tool axis [N] (default 10000)")
    p.add_argument("--turns", type=float, help="helix turns (default 2)")
    p.add_argument("--samples", type=int, help="helix samples (default 401)")
    p.add_argument("--resolution", type=float, help="depth band resolution [m] (0.001)")
    p.add_argument("--sweep-spacing", type=float, help="workspace sweep grid [m] (0.025)")
    p.add_argument("--figure-spacing", type=float, help="workspace figure grid [m] (0.008)")
    p.add_argument("--feed", type=float, help="O3 speed for the dynamics [m/s] (0.1)")
    p.add_argument("--no-collision", action="store_true", help="skip the coal checks")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_study)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pmwm``; returns the exit code (0 on success, 2 on bad input or failure)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except _UsageError as exc:
        print(f"pmwm: error: {exc}", file=sys.stderr)
    except PmwmError as exc:
        print(f"pmwm: error: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"pmwm: error: {exc}", file=sys.stderr)
    except ValueError as exc:  # e.g. numpy rejecting a malformed rotation
        print(f"pmwm: error: {InvalidInput('input', str(exc))}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
