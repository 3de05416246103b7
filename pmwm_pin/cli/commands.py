"""The ``pmwm`` commands: each takes the parsed arguments, prints, returns the exit code."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

import numpy as np

from ..exceptions import InvalidInput
from ..validation import MAX_FEED, MAX_FORCE, MAX_LENGTH, MAX_MASS, integer
from .flags import bounded, design_from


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

    from ..task import working_rotation

    if args.rotation is not None:
        r = np.array(args.rotation, dtype=float).reshape(3, 3)
    elif args.rpy is not None:
        r = pin.rpy.rpyToMatrix(*args.rpy)
    else:  # the working orientation of the conventions: R06 = Ry(45°)
        r = working_rotation()
    return r


def _singularity_note(robot, q) -> dict:
    """The singularity measures of ``q``; a warning on stderr when one is below threshold.

    The threshold is the workspace's, on the scaled σ_min.
    """
    from ..workspace import SIGMA_THRESHOLD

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


def urdf(args: argparse.Namespace) -> int:
    """``pmwm urdf``: the URDF of a design, to stdout or a file."""
    from ..description import urdf, write_urdf
    from ..files import file_target

    design = design_from(args)
    if args.output in (None, "-"):
        sys.stdout.write(urdf(design))
    else:
        file_target(args.output, "URDF")
        path = write_urdf(design, args.output)
        print(f"wrote {path}")
    return 0


def ik(args: argparse.Namespace) -> int:
    """``pmwm ik``: inverse kinematics of a TCP pose."""
    import pinocchio as pin

    from ..kinematics import ACTUATED_NAMES, SERIAL_NAMES
    from ..robot import load

    robot = load(design_from(args), q0="reference")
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


def fk(args: argparse.Namespace) -> int:
    """``pmwm fk``: forward kinematics of actuated coordinates."""
    import pinocchio as pin

    from ..kinematics import SERIAL_NAMES
    from ..robot import load

    robot = load(design_from(args), q0="reference")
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


def workspace(args: argparse.Namespace) -> int:
    """``pmwm workspace``: sweep, sections and the desired fit."""
    from ..robot import load
    from ..workspace import sweep_axes, workspace_report

    design = design_from(args)
    sweep_axes(design, args.spacing, "--spacing")  # the grid's size, before any work
    if args.plot:
        from ..files import figure_target

        figure_target(args.plot)
    robot = load(design, q0="reference")
    rep = workspace_report(robot, spacing=args.spacing, collision=not args.no_collision,
                           progress=not args.json)
    fit = rep.pop("fit")
    if args.plot:
        from ..figures import workspace_figure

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


def export(args: argparse.Namespace) -> int:
    """``pmwm export``: the relocatable description bundle of a design."""
    from ..bundle import export as write_bundle

    design = design_from(args)  # the bundle's folder is checked before anything is written
    folder = write_bundle(design, args.output, mjcf=not args.no_mjcf)
    print(f"wrote {folder} (pmwm.urdf, pmwm.srdf, meshes/, closures.yaml"
          f"{'' if args.no_mjcf else ', pmwm.xml'}, design.json, README.md)")
    return 0


def nc(args: argparse.Namespace) -> int:
    """``pmwm nc``: an NC program or CAM points through the robot (0 runs, 1 cannot, 2 bad)."""
    from tqdm import tqdm

    from .. import nc as machining
    from ..files import check_output_folder
    from ..robot import load

    tol = bounded("--tolerance", args.tolerance, 0.0, 10.0, lo_open=True) * 1e-3
    rapid = bounded("--rapid", args.rapid, 0.0, MAX_FEED, lo_open=True)
    origin = np.array([bounded("--origin", v, -1e4, 1e4) for v in args.origin]) * 1e-3
    rotate = math.radians(bounded("--rotate", args.rotate, -360.0, 360.0))
    wrench = [bounded("--wrench", v, -MAX_FORCE, MAX_FORCE) for v in args.wrench]
    check_output_folder(args.output, "nc", replace=True)
    robot = load(design_from(args))
    path = machining.load_path(args.program, tolerance=tol, tool_table=args.tool_table,
                               subroutine_path=args.subroutine_path)  # bad input: one line
    steps = len(machining.analysis.STEPS) + 1  # the analysis, the results
    with tqdm(total=steps, desc="nc", unit="step", leave=False, disable=args.quiet) as bar:
        res = machining.analyse(robot, path, origin=origin, rotate=rotate,
                                rapid_speed=rapid, collision=not args.no_collision,
                                wrench=wrench, bar=bar)
        bar.set_postfix_str("results")
        folder = machining.write_results(res, args.output, figures=args.figures)
        bar.update()
    for line in machining.results.failure_lines(res):
        print(line)
    if res.reachable:
        print(f"runs: {res.path.moves} moves, cycle time {res.cycle_time:.2f} s (programmed "
              f"{res.programmed_time:.2f} s); results in {folder}")
        slow = machining.slow.slow_line(res)
        if slow:
            print(slow)
        return 0
    print(f"cannot run: {len(res.failures)} failing lines; results in {folder}")
    return 1


def view(args: argparse.Namespace) -> int:
    """``pmwm view``: meshcat, live or as a page."""
    import contextlib
    import io

    from ..robot import load
    from ..viz import screw_motion_scene

    integer("--samples", args.samples, 2, 10_000)
    if args.html:
        from ..files import file_target

        file_target(args.html, "page")
    robot = load(design_from(args))
    workspace = None
    if args.workspace:
        from ..workspace import sweep

        workspace = sweep(robot, spacing=0.04, collision=False)
    program = _program_motion(robot, args.nc, args.samples) if args.nc else None
    quiet = contextlib.redirect_stdout(io.StringIO()) if args.html else contextlib.nullcontext()
    with quiet:  # meshcat prints its server's address; a page written to a file has none
        viewer, qs = screw_motion_scene(robot, samples=args.samples, frames=args.frames,
                                        cylinder=not args.no_cylinder, workspace=workspace,
                                        colour_by=args.colour_by, collisions=args.collisions)
        if program is not None:  # the program instead of the screw motion
            qs, points = program
            viewer.show_path(points)
            viewer.animate(qs)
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


def _program_motion(robot, program: str, frames: int):
    """Closed configurations (≤ ``frames``, evenly in time) and the TCP path of a program."""
    from .. import nc as machining

    res = machining.analyse(robot, machining.load_path(program), collision=False)
    if not res.reachable:
        first = machining.results.failure_lines(res)[0]
        raise InvalidInput(program, f"the robot cannot run it ({first}); see pmwm nc")
    t = np.linspace(0.0, res.times[-1], frames)
    pick = np.minimum(np.searchsorted(res.times, t), len(res.times) - 1)
    return res.q[pick], res.positions


def dynamics(args: argparse.Namespace) -> int:
    """``pmwm dynamics``: the efforts of the screw motion at a feed."""
    from ..dynamics import Payload
    from ..robot import load
    from ..screw import screw_dynamics
    from ..workspace import working_depth

    feed = bounded("--feed", args.feed, 0.0, MAX_FEED, lo_open=True)
    force = bounded("--force", args.force, -MAX_FORCE, MAX_FORCE)
    samples = integer("--samples", args.samples, 2, 100_000)
    payload = None
    if args.payload is not None:
        mass = bounded("--payload", args.payload, 0.0, MAX_MASS)
        com = tuple(bounded("--payload-com", c, -MAX_LENGTH, MAX_LENGTH) for c in args.payload_com)
        payload = Payload(mass, com) if mass > 0 else None
    if args.plot:
        from ..files import figure_target

        figure_target(args.plot)
    robot = load(design_from(args), q0="reference")
    depth = working_depth(robot)
    if depth is None:
        raise InvalidInput("--case", f"design {robot.design.name} does not meet the desired "
                           "workspace: no working placement for the screw motion")
    dyn = screw_dynamics(robot, depth, feed=feed, force=force, payload=payload, samples=samples,
                         progress=not args.quiet)
    rep = dyn.report(robot.design.name, depth)
    parts = rep["parts"]
    if args.plot:
        from ..figures import dynamics_figure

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


def _search_config(args: argparse.Namespace):
    """The search the ``optimize`` flags ask for (every value checked, named by its flag)."""
    from .. import optimize as opt
    from ..optimize.space import bound_pair

    bounds = opt.read_bounds(args.bounds) if args.bounds else {}
    for key in opt.PARAMETERS:
        value = getattr(args, f"bound_{key}")
        if value is not None:
            bounds[key] = bound_pair(f"--bound-{key.replace('_', '-')}", key, value)
    if args.parameters is None:
        names = list(opt.DEFAULT_PARAMETERS)
    elif args.parameters.strip() == "all":
        names = list(opt.PARAMETERS)
    else:
        names = [n.strip() for n in args.parameters.split(",")]
        bad = [n for n in names if n not in opt.PARAMETERS]
        if bad or len(set(names)) != len(names):
            raise InvalidInput("--parameters", f"{args.parameters!r}: give names of "
                               f"{', '.join(opt.PARAMETERS)} once each, or 'all'")
    names += [k for k in opt.PARAMETERS if k in bounds and k not in names]
    reference = dict(opt.REFERENCE_POINT)
    for item in args.reference or ():
        key, sep, value = item.partition("=")
        if not sep or key not in opt.OBJECTIVES:
            raise InvalidInput("--reference", f"{item!r}: expected OBJECTIVE=VALUE with an "
                               f"objective of {', '.join(opt.OBJECTIVES)}")
        try:
            number = float(value)
        except ValueError:
            raise InvalidInput("--reference", f"{item!r}: {value!r} is not a number") from None
        reference[key] = bounded(f"--reference {key}", number, -MAX_FORCE, MAX_FORCE)
    return opt.SearchConfig(
        method=args.method, parameters=tuple(names), bounds=bounds, base=design_from(args),
        objective=args.objective, reference=reference, seed=integer("--seed", args.seed, 0,
                                                                    2**32 - 1),
        evaluations=integer("--evaluations", args.evaluations, 1, 10_000_000),
        population=None if args.population is None else integer(
            "--population", args.population, 4, 100_000))


def _runner(args: argparse.Namespace, config, workers: int):
    """The runner of ``optimize`` and the Dask client it uses (None when serial)."""
    from .. import optimize as opt

    if args.serial:
        return opt.serial_runner(config), None
    if args.scheduler:
        from distributed import Client

        from ..optimize.run import WORKER_MALLOC, workers_without_malloc

        try:
            client = Client(args.scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InvalidInput("--scheduler", f"cannot reach {args.scheduler}: {exc}") from None
        slow = workers_without_malloc(client)
        if slow and not args.quiet:
            settings = " ".join(f"{k}={v}" for k, v in WORKER_MALLOC.items())
            print(f"pmwm: note: {len(slow)} worker(s) of {args.scheduler} started without "
                  f"{settings}; a candidate takes about a third longer there", file=sys.stderr)
    else:
        client = opt.local_client(workers)
    return opt.dask_runner(config, client), client


def optimize(args: argparse.Namespace) -> int:
    """``pmwm optimize``: the design search."""
    from pathlib import Path

    from tqdm import tqdm

    from .. import optimize as opt
    from ..files import check_output_folder

    config = _search_config(args)
    workers = integer("--workers", args.workers, 1, 256)  # checked before any work
    out = Path(args.output)
    check_output_folder(out, "optimize", replace=False, writes=opt.report.WRITES)
    config = opt.continuing(config, out / "results.jsonl")  # more --evaluations go on
    opt.ResultsFile.check(out / "results.jsonl", config.fingerprint())
    runner, client = _runner(args, config, workers)
    bar = tqdm(total=config.evaluations, desc=f"{config.method} candidates", unit="design",
               disable=args.quiet)
    stopped = True
    try:
        result = opt.search(config, out / "results.jsonl", runner,
                            progress=lambda rec: bar.update(1))
        stopped = False
    finally:
        bar.close()
        if client is not None:
            opt.close_client(client, stopped=stopped, own_cluster=not args.scheduler)
    path = opt.write_outputs(config, result, out, study=not args.no_study,
                             progress=not args.quiet)
    summary = json.loads(path.read_text())
    ok = len(result.records) - len(result.failures)
    print(f"{config.method}: {len(result.records)} candidates over "
          f"{', '.join(config.parameters)}; {ok} {'meets' if ok == 1 else 'meet'} the "
          f"desired workspace, {len(result.failures)} failed (reasons in {path}); "
          f"{result.seconds_per_candidate:.3f} s a candidate on one core")
    print(f"hypervolume {summary['hypervolume']['final']:.4f}; Pareto set: "
          f"{len(result.front)} design{'' if len(result.front) == 1 else 's'}")
    if result.best is None:
        print("no candidate meets the desired workspace")
        return 0
    if summary["hypervolume"]["final"] == 0.0:
        print(f"(no design beats the reference point on every objective: "
              f"{_objectives_text(config.reference)}; --reference moves it)")
    params = ", ".join(f"{k} {v:.4g} {opt.UNITS[k]}" for k, v in result.best["params"].items())
    print(f"best by {config.objective}: {params} -> "
          f"{_objectives_text(result.best['objectives'])}")
    return 0


def _objectives_text(o) -> str:
    """The four objectives of a design or point, in the units people read."""
    return (f"margin {o['margin'] * 1e3:.1f} mm, peak leg force {o['force'] / 1e3:.2f} kN, "
            f"deflection {o['deflection'] * 1e3:.3f} mm, peak motor torque {o['torque']:.2f} N·m")


def study(args: argparse.Namespace) -> int:
    """``pmwm study``: the design study (the main job)."""
    from ..study import StudyConfig, first_screen, run_study

    settings = {"cases": args.cases, "force": args.force, "turns": args.turns,
                "feed": args.feed,
                "samples": args.samples, "resolution": args.resolution,
                "sweep_spacing": args.sweep_spacing, "figure_spacing": args.figure_spacing,
                "output": args.output, "collision": False if args.no_collision else None}
    if args.config:
        config = StudyConfig.from_file(args.config, **settings)
    else:
        config = StudyConfig.from_mapping({k: v for k, v in settings.items() if v is not None})
    path = run_study(config, progress=not args.quiet)  # checks its folder before the work
    for line in first_screen(json.loads((path.parent / "summary.json").read_text())):
        print(line)
    print(f"report: {path}")
    return 0


def _print_json(data: dict) -> None:
    """Print ``data`` as JSON; a non-finite number is an error, never ``NaN`` in the output."""
    from ..exceptions import NonFiniteResult

    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise NonFiniteResult("a result") from None
    print(text)
