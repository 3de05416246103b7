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
from .optimize import DEFAULT_BOUNDS
from .validation import MAX_FEED, MAX_FORCE, MAX_LENGTH, MAX_MASS, integer, real


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit code 2."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse API
        raise _UsageError(message)


class _UsageError(Exception):
    pass


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every ``finally`` runs (servers, temps)."""


def _on_sigterm(signum, frame) -> None:
    raise _Terminated()


_UNITS = {"mount_tilt": "rad"}


def _unit(name: str) -> str:
    if name.startswith("m_"):
        return "kg"
    if name.endswith("_range"):
        return "m" if name == "central_slide_range" else "rad"
    return _UNITS.get(name, "m")


# ---------------------------------------------------------------------------- shared flags
def _design_parent() -> argparse.ArgumentParser:
    """The design flags every command that builds a robot takes (``parents=``)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--case", default="II", help=f"design case of Table I ({', '.join(CASES)}); "
                   "default II")
    g = p.add_argument_group("design parameters (SI), overriding the case's")
    case_ii = Design.case("II")
    for f in fields(Design):
        if f.name == "name":
            continue
        flag = "--" + f.name.replace("_", "-")
        value = getattr(case_ii, f.name)
        if f.name.endswith("_range"):
            g.add_argument(flag, dest=f"design_{f.name}", nargs=2, type=float,
                           metavar=("LOWER", "UPPER"), default=None,
                           help=f"{f.name} [{_unit(f.name)}]; default from --case (II: "
                           f"{value[0]:.6g} {value[1]:.6g})")
        else:
            g.add_argument(flag, dest=f"design_{f.name}", type=float, metavar="X", default=None,
                           help=f"{f.name} [{_unit(f.name)}]; default from --case (II: "
                           f"{value:.6g})")
    return p


def _json_parent() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--json", action="store_true", help="print JSON instead of tables "
                   "(default: tables)")
    return p


def _design(args: argparse.Namespace) -> Design:
    overrides = {k[len("design_"):]: v for k, v in vars(args).items()
                 if k.startswith("design_") and v is not None}
    return Design.case(args.case, **overrides)


def _real(flag: str, value: float, lo: float, hi: float, *, lo_open: bool = False) -> float:
    return real(flag, value, lo, hi, lo_open=lo_open)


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

    from .task import working_rotation

    if args.rotation is not None:
        r = np.array(args.rotation, dtype=float).reshape(3, 3)
    elif args.rpy is not None:
        r = pin.rpy.rpyToMatrix(*args.rpy)
    else:  # the working orientation of the conventions: R06 = Ry(45°)
        r = working_rotation()
    return r


# ---------------------------------------------------------------------------- commands
def _singularity_note(robot, q) -> dict:
    """The singularity measures of ``q``; a warning on stderr when one is below threshold.

    The threshold is the workspace's, on the scaled σ_min.
    """
    from .workspace import SIGMA_THRESHOLD

    sing = robot.singularity(q)
    note = {"threshold": SIGMA_THRESHOLD,
            "sigma_min_serial": float(sing.sigma_min_serial),
            "sigma_min_parallel": float(sing.sigma_min_parallel),
            "serial": bool(sing.sigma_min_serial < SIGMA_THRESHOLD),
            "parallel": bool(sing.sigma_min_parallel < SIGMA_THRESHOLD)}
    for kind, what in (("serial", "wrist_pitch near 0: θ4 and θ6 act about one axis"),
                       ("parallel", "the legs do not hold the platform")):
        if note[kind]:
            print(f"pmwm: warning: {kind} singularity ({what}); scaled σ_min "
                  f"{note[f'sigma_min_{kind}']:.3g} < {SIGMA_THRESHOLD}", file=sys.stderr)
    return note


def _cmd_urdf(args: argparse.Namespace) -> int:
    from .description import urdf, write_urdf
    from .files import file_target

    design = _design(args)
    if args.output in (None, "-"):
        sys.stdout.write(urdf(design))
    else:
        file_target(args.output, "URDF")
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
    note = _singularity_note(robot, res.q)
    if args.json:
        _print_json({"a": dict(zip(ACTUATED_NAMES, res.a.tolist(), strict=True)),
                     "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                     "passive": passive, "singular_wrist": res.singular_wrist,
                     "singularity": note})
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
    note = _singularity_note(robot, res.q)
    if args.json:
        _print_json({"position": res.pose.translation.tolist(),
                     "rotation": res.pose.rotation.tolist(), "rpy": rpy.tolist(),
                     "s": dict(zip(SERIAL_NAMES, res.s.tolist(), strict=True)),
                     "passive": passive, "iterations": res.iterations, "singularity": note})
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
        "resolution": fit.resolution,
        "band_limits": [{"depth": c.depth, "binding": c.binding, "clearance": c.clearance}
                        for c in fit.limits],
        "margins": fit.margins(),
        "fit": fit,
    }


def _cmd_workspace(args: argparse.Namespace) -> int:
    from .robot import load
    from .workspace import sweep_axes

    design = _design(args)
    sweep_axes(design, args.spacing, "--spacing")  # the grid's size, before any work
    if args.plot:
        from .files import figure_target

        figure_target(args.plot)
    robot = load(design, q0="reference")
    rep = workspace_report(robot, spacing=args.spacing, collision=not args.no_collision,
                           progress=not args.json)
    fit = rep.pop("fit")
    if args.plot:
        from .figures import workspace_figure

        workspace_figure(robot, args.plot, working_depth=fit.working_depth)
    if args.json:
        _print_json(rep)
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
        print(f"desired cylinder ⌀{2 * fit.radius:.1f} × {fit.height:.1f} m: MEETS; centre depths "
              f"verified to fit [{lo:.4f}, {hi:.4f}] m (resolution {fit.resolution * 1e3:g} mm), "
              f"working depth {fit.working_depth:.4f} m")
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
    import contextlib
    import io

    from .robot import load
    from .viz import screw_motion_scene

    integer("--samples", args.samples, 2, 10_000)
    if args.html:
        from .files import file_target

        file_target(args.html, "page")
    robot = load(_design(args))
    workspace = None
    if args.workspace:
        from .workspace import sweep

        workspace = sweep(robot, spacing=0.04, collision=False)
    quiet = contextlib.redirect_stdout(io.StringIO()) if args.html else contextlib.nullcontext()
    with quiet:  # meshcat prints its server's address; a page written to a file has none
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

    feed = _real("--feed", args.feed, 0.0, MAX_FEED, lo_open=True)
    force = _real("--force", args.force, -MAX_FORCE, MAX_FORCE)
    samples = integer("--samples", args.samples, 2, 100_000)
    payload = None
    if args.payload is not None:
        mass = _real("--payload", args.payload, 0.0, MAX_MASS)
        com = tuple(_real("--payload-com", c, -MAX_LENGTH, MAX_LENGTH) for c in args.payload_com)
        payload = Payload(mass, com) if mass > 0 else None
    if args.plot:
        from .files import figure_target

        figure_target(args.plot)
    robot = load(_design(args), q0="reference")
    depth = working_depth(robot.design)
    if depth is None:
        raise InvalidInput("--case", f"design {robot.design.name} does not meet the desired "
                           "workspace: no working placement for the screw motion")
    dyn = screw_dynamics(robot, depth, feed=feed, force=force, payload=payload, samples=samples)
    parts = {k: {"peak": np.abs(v).max(axis=0).tolist(),
                 "rms": np.sqrt((v**2).mean(axis=0)).tolist()} for k, v in dyn.parts().items()}
    rep = {"design": robot.design.name, "working_depth": depth, "feed": feed,
           "duration": float(dyn.t[-1]), "parts": parts,
           "total": {"peak": np.abs(dyn.total).max(axis=0).tolist(),
                     "rms": np.sqrt((dyn.total**2).mean(axis=0)).tolist()},
           "requirements": dyn.requirements()}
    if args.plot:
        from .figures import dynamics_figure

        dynamics_figure(dyn, args.plot, name=robot.design.name)
    if args.json:
        _print_json(rep)
        return 0
    print(f"design {rep['design']}: screw motion at {feed * 1e3:.0f} mm/s "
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
    from .files import check_output_folder

    bounds = opt.read_bounds(args.bounds) if args.bounds else {}
    for key in opt.PARAMETERS:
        value = getattr(args, f"bound_{key}")
        if value is not None:
            bounds[key] = tuple(value)
    workers = integer("--workers", args.workers, 1, 256)
    config = opt.SearchConfig(bounds={**opt.DEFAULT_BOUNDS, **bounds},
                              base=_design(args), objective=args.objective,
                              samples=args.samples, rounds=args.rounds,
                              per_round=args.per_round, seed=args.seed)
    out = Path(args.output)
    check_output_folder(out, "optimize", replace=False)
    opt.ResultsFile.check(out / "results.jsonl", config.fingerprint())
    client = None
    if args.serial:
        runner = opt.serial_runner(config)
    else:
        if args.scheduler:
            from distributed import Client

            try:
                client = Client(args.scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InvalidInput("--scheduler", f"cannot reach {args.scheduler}: "
                                   f"{exc}") from None
        else:
            client = opt.local_client(workers)
        runner = opt.dask_runner(config, client)
    from tqdm import tqdm

    bar = tqdm(total=config.samples + config.rounds * config.per_round, desc="candidates",
               unit="design", disable=args.quiet)
    try:
        result = opt.search(config, out / "results.jsonl", runner,
                            progress=lambda rec: bar.update(1))
    finally:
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
    from .files import check_output_folder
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
    check_output_folder(config.output, "study", replace=True)
    path = run_study(config, progress=not args.quiet)
    print(f"report: {path}")
    return 0


def _print_json(data: dict) -> None:
    """Print ``data`` as JSON; a non-finite number is an error, never ``NaN`` in the output."""
    from .exceptions import NonFiniteResult

    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise NonFiniteResult("a result") from None
    print(text)


def build_parser() -> argparse.ArgumentParser:
    """The ``pmwm`` argument parser."""
    parser = _Parser(prog="pmwm", description="Design and analysis of the PMWM machining robot "
                     "(SI units: m, rad, N, N·m). Commands that write replace only what pmwm "
                     "made itself.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    design, js = _design_parent(), _json_parent()

    p = sub.add_parser("urdf", help="write the URDF of a design", parents=[design])
    p.add_argument("-o", "--output", help="output file (written atomically); default: stdout")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("ik", help="inverse kinematics of a TCP pose in {0}", parents=[design, js])
    p.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="TCP position O6 in {0} [m] (required)")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--rotation", nargs=9, type=float, metavar="R",
                     help="tool rotation R06, 9 numbers row by row; default: Ry(45°)")
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"),
                     help="tool rotation as roll, pitch, yaw [rad]; default: (0, π/4, 0)")
    p.set_defaults(func=_cmd_ik)

    p = sub.add_parser("fk", help="forward kinematics of actuated coordinates",
                       parents=[design, js])
    p.add_argument("--actuated", nargs=6, type=float, required=True,
                   metavar=("L1", "L2", "L3", "T4", "T5", "T6"),
                   help="leg lengths [m] and wrist angles [rad] (required)")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser("workspace", help="workspace, singularities, collisions and the "
                       "desired-workspace test (Fig. 3)", parents=[design, js])
    p.add_argument("--spacing", type=float, default=0.02, help="dense sweep grid [m]; "
                   "default 0.02")
    p.add_argument("--no-collision", action="store_true", help="skip the coal checks "
                   "(default: checked)")
    p.add_argument("--plot", help="write the Fig. 3-like figure here (.png, .pdf or .svg); "
                   "default: none")
    p.set_defaults(func=_cmd_workspace)

    p = sub.add_parser("dynamics", help="inverse dynamics of the screw motion at a feed rate",
                       parents=[design, js])
    p.add_argument("--feed", type=float, default=0.1, help="speed of O3 along the path [m/s]; "
                   f"default 0.1, at most {MAX_FEED:g}")
    p.add_argument("--force", type=float, default=10_000.0, help="process push [N]; default "
                   f"10000, |force| at most {MAX_FORCE:g}")
    p.add_argument("--payload", type=float, help="payload mass on the tool [kg]; default: none")
    p.add_argument("--payload-com", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="payload centre of mass in the tool frame "
                   "[m]; default 0 0 0")
    p.add_argument("--samples", type=int, default=201, help="samples along the path; "
                   "default 201")
    p.add_argument("--plot", help="write the figure of the efforts here (.png, .pdf or .svg); "
                   "default: none")
    p.set_defaults(func=_cmd_dynamics)

    p = sub.add_parser("optimize", help="search r_B, r_P, l_min, stroke for the best design",
                       parents=[design])
    p.add_argument("--objective", choices=("margin", "force", "deflection"), default="force",
                   help="what ranks the candidates; default force")
    p.add_argument("--samples", type=int, default=16, help="Latin-hypercube candidates; "
                   "default 16")
    p.add_argument("--rounds", type=int, default=1, help="refinement rounds; default 1")
    p.add_argument("--per-round", type=int, default=8, help="candidates per round; default 8")
    p.add_argument("--seed", type=int, default=0, help="random seed (≥ 0); default 0")
    p.add_argument("--bounds", help="TOML or YAML file with a [bounds] table: r_B = [lo, hi] "
                   "...; default: the built-in bounds")
    for key in ("r_B", "r_P", "l_min", "stroke"):
        lo, hi = DEFAULT_BOUNDS[key]
        p.add_argument(f"--bound-{key.replace('_', '-')}", dest=f"bound_{key}", type=float,
                       nargs=2, metavar=("LO", "HI"),
                       help=f"search range of {key} [m]; default {lo:g} {hi:g}")
    p.add_argument("--scheduler", help="address of a Dask scheduler (tcp://host:port); "
                   "default: a local cluster")
    p.add_argument("--workers", type=int, default=2, help="local cluster workers; default 2")
    p.add_argument("--serial", action="store_true", help="no Dask: evaluate in this process "
                   "(default: Dask)")
    p.add_argument("--output", default="optimize", help="output folder (resumable); default "
                   "optimize/")
    p.add_argument("--no-study", action="store_true", help="skip the winner's study "
                   "(default: run it)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=_cmd_optimize)

    p = sub.add_parser("view", help="meshcat: the robot playing the screw motion",
                       parents=[design])
    p.add_argument("--html", help="write a self-contained page with the animation and exit; "
                   "default: serve it live")
    p.add_argument("--samples", type=int, default=121, help="frames of the screw motion; "
                   "default 121")
    p.add_argument("--frames", action="store_true", help="show the loop-closure frames "
                   "(default: hidden)")
    p.add_argument("--workspace", action="store_true", help="show the workspace points "
                   "(default: hidden)")
    p.add_argument("--colour-by", choices=("binding", "singularity"), default="binding",
                   help="colour of the workspace points; default binding")
    p.add_argument("--collisions", action="store_true",
                   help="highlight the bodies that collide at the first frame (default: off)")
    p.add_argument("--no-cylinder", action="store_true", help="hide the desired cylinder "
                   "(default: shown)")
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser("study", help="the design study of the paper (main job): report, "
                       "figures, URDFs, summary.json")
    p.add_argument("--cases", nargs="+", metavar="CASE", help=f"cases of Table I "
                   f"({', '.join(CASES)}); default: all")
    p.add_argument("--config", help="TOML or YAML file of settings and custom designs; "
                   "default: none")
    p.add_argument("--output", help="output folder; default study/")
    p.add_argument("--force", type=float, help="push along the tool axis [N]; default 10000")
    p.add_argument("--turns", type=float, help="helix turns; default 2")
    p.add_argument("--samples", type=int, help="helix samples; default 401")
    p.add_argument("--resolution", type=float, help="depth band resolution [m]; default 0.001")
    p.add_argument("--sweep-spacing", type=float, help="workspace sweep grid [m]; "
                   "default 0.025")
    p.add_argument("--figure-spacing", type=float, help="workspace figure grid [m]; "
                   "default 0.008")
    p.add_argument("--feed", type=float, help="O3 speed for the dynamics [m/s]; default 0.1")
    p.add_argument("--no-collision", action="store_true", help="skip the coal checks "
                   "(default: checked)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=_cmd_study)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pmwm``; returns the exit code.

    0 on success; 2 on bad input or failure (one line on stderr, nothing written); 130 on
    Ctrl-C and 143 on SIGTERM (one line; temporary files removed, servers stopped); 141,
    silently, when the reader of the output went away (``pmwm ... | head -1``).
    """
    import signal
    import threading

    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    flags: dict[str, str] = {}
    try:
        args = parser.parse_args(argv)
        flags = _given_flags(parser, args.command, argv)
        return args.func(args)
    except BrokenPipeError:
        _silence_stdout()
        return 141
    except KeyboardInterrupt:
        print("pmwm: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("pmwm: terminated", file=sys.stderr)
        return 143
    except InvalidInput as exc:  # named by the flag the user typed, where it came from one
        name = flags.get(exc.argument, exc.argument)
        print(f"pmwm: error: {_one_line(f'{name}: {exc.reason}')}", file=sys.stderr)
    except (_UsageError, PmwmError) as exc:
        print(f"pmwm: error: {_one_line(exc)}", file=sys.stderr)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"pmwm: error: {where}{exc.strerror or exc}", file=sys.stderr)
    except MemoryError:
        print("pmwm: error: out of memory: use a coarser grid or fewer samples", file=sys.stderr)
    except ValueError as exc:  # e.g. numpy rejecting a malformed rotation
        print(f"pmwm: error: {_one_line(InvalidInput('input', str(exc)))}", file=sys.stderr)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 2


def _given_flags(parser: argparse.ArgumentParser, command: str,
                 argv: Sequence[str]) -> dict[str, str]:
    """Setting name -> flag, for the flags of ``command`` present in ``argv``."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = {}
    for action in sub.choices[command]._actions:
        for opt in action.option_strings:
            if any(tok == opt or tok.startswith(opt + "=") for tok in argv):
                out[action.dest] = opt
    return out


def _one_line(exc: BaseException | str) -> str:
    return " ".join(str(exc).split())


def _silence_stdout() -> None:
    """After a broken pipe: send what is still buffered for stdout nowhere (no second error)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or closed
        pass


if __name__ == "__main__":
    sys.exit(main())
