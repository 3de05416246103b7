"""The ``pmwm`` argument parser: one sub-parser a command, shared parent parsers."""

from __future__ import annotations

import argparse

from pmwm_pin.cli import (
    calibrate,
    dynamics,
    export,
    fk,
    identify,
    ik,
    nc,
    optimize,
    simulate,
    study,
    urdf,
    view,
    workspace,
)
from pmwm_pin.cli.flags import (
    Parser,
    calibration_parent,
    design_parent,
    identified_parent,
    json_parent,
    steps_flags,
    task_parent,
)
from pmwm_pin.design.parameters import CASES
from pmwm_pin.task import DEFAULT_TASK
from pmwm_pin.tasks.optimize.space import (
    DEFAULT_BOUNDS,
    DEFAULT_PARAMETERS,
    METHODS,
    OBJECTIVES,
    PARAMETERS,
    REFERENCE_POINT,
    UNITS,
)
from pmwm_pin.validation import MAX_FEED, MAX_FORCE


def build_parser() -> argparse.ArgumentParser:
    """The ``pmwm`` argument parser."""
    parser = Parser(prog="pmwm", description="Design and analysis of the PMWM machining robot "
                     "(SI units: m, rad, N, N·m). Commands that write replace only what pmwm "
                     "made itself.")
    from pmwm_pin import __version__

    parser.add_argument("--version", action="version", version=f"pmwm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    parser.commands = sub.choices  # name -> the command's Parser, as they are added
    design, js = design_parent(), json_parent()

    p = sub.add_parser("urdf", help="write the URDF of a design",
                       parents=[design, calibration_parent()])
    p.add_argument("-o", "--output", help="output file (written atomically); default: stdout")
    p.set_defaults(func=urdf.urdf)

    p = sub.add_parser("ik", help="inverse kinematics of a TCP pose in {0}",
                       parents=[design, js, calibration_parent()])
    p.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="TCP position O6 in {0} [m] (required)")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--rotation", nargs=9, type=float, metavar="R",
                     help="tool rotation R06, 9 numbers row by row; default: Ry(45°)")
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"),
                     help="tool rotation as roll, pitch, yaw [rad]; default: (0, π/4, 0)")
    p.set_defaults(func=ik.ik)

    p = sub.add_parser("fk", help="forward kinematics of actuated coordinates",
                       parents=[design, js, calibration_parent()])
    p.add_argument("--actuated", nargs=6, type=float, required=True,
                   metavar=("L1", "L2", "L3", "T4", "T5", "T6"),
                   help="leg lengths [m] and wrist angles [rad] (required)")
    p.set_defaults(func=fk.fk)

    p = sub.add_parser("workspace", help="workspace, singularities, collisions and the "
                       "desired-workspace test (Fig. 3)", parents=[design, js])
    p.add_argument("--spacing", type=float, default=DEFAULT_TASK.sweep_spacing,
                   help=f"dense sweep grid [m]; default {DEFAULT_TASK.sweep_spacing:g}")
    p.add_argument("--no-collision", action="store_true", help="skip the coal checks "
                   "(default: checked)")
    p.add_argument("--plot", help="write the Fig. 3-like figure here (.png, .pdf or .svg); "
                   "default: none")
    p.set_defaults(func=workspace.workspace)

    p = sub.add_parser("dynamics", help="inverse dynamics of the screw motion at a feed rate",
                       parents=[design, js, identified_parent()])
    p.add_argument("--feed", type=float, default=DEFAULT_TASK.feed, help="speed of O3 along "
                   f"the path [m/s]; default {DEFAULT_TASK.feed:g}, at most {MAX_FEED:g}")
    p.add_argument("--force", type=float, default=DEFAULT_TASK.force, help="process push [N]; "
                   f"default {DEFAULT_TASK.force:g}, |force| at most {MAX_FORCE:g}")
    p.add_argument("--payload", type=float, help="payload mass on the tool [kg]; default: none")
    p.add_argument("--payload-com", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="payload centre of mass in the tool frame "
                   "[m]; default 0 0 0")
    p.add_argument("--samples", type=int, default=DEFAULT_TASK.dynamics_samples,
                   help=f"samples along the path; default {DEFAULT_TASK.dynamics_samples}")
    p.add_argument("--plot", help="write the figure of the efforts here (.png, .pdf or .svg); "
                   "default: none")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=dynamics.dynamics)

    p = sub.add_parser("optimize", help="multi-objective design search (NSGA-II or a Latin "
                       "hypercube) over up to eight parameters",
                       parents=[design, task_parent("optimize")])
    p.add_argument("--method", choices=METHODS, default="nsga2",
                   help="nsga2 (pymoo's NSGA-II) or lhs (a Latin hypercube, the baseline); "
                   "default nsga2")
    p.add_argument("--evaluations", type=int, default=400, help="candidates to evaluate; "
                   "default 400")
    p.add_argument("--population", type=int, help="NSGA-II population; default evaluations/10 "
                   "within 20 … 100")
    p.add_argument("--parameters", help="comma-separated parameters to vary, or 'all' "
                   f"({', '.join(PARAMETERS)}); a parameter given bounds is varied too; "
                   f"default {','.join(DEFAULT_PARAMETERS)}")
    p.add_argument("--objective", choices=tuple(OBJECTIVES), default="force",
                   help="what picks the winner among the Pareto designs; default force")
    p.add_argument("--seed", type=int, default=0, help="random seed (≥ 0); default 0")
    p.add_argument("--bounds", help="TOML or YAML file with a [bounds] table: r_B = [lo, hi] "
                   "...; default: the built-in bounds")
    for key in PARAMETERS:
        lo, hi = DEFAULT_BOUNDS[key]
        p.add_argument(f"--bound-{key.replace('_', '-')}", dest=f"bound_{key}", type=float,
                       nargs=2, metavar=("LO", "HI"),
                       help=f"search range of {key} [{UNITS[key]}]; default {lo:.6g} {hi:.6g}")
    p.add_argument("--reference", nargs="+", metavar="OBJECTIVE=VALUE",
                   help="the hypervolume's reference point (SI); default " + " ".join(
                       f"{k}={v:g}" for k, v in REFERENCE_POINT.items()))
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
    p.set_defaults(func=optimize.optimize)

    p = sub.add_parser("export", help="write a relocatable description bundle (URDF, SRDF, "
                       "meshes, closures.yaml, MJCF)", parents=[design])
    p.add_argument("--output", required=True, help="bundle folder (replaced only if pmwm "
                   "made it) (required)")
    p.add_argument("--no-mjcf", action="store_true", help="skip the MuJoCo model (default: "
                   "written)")
    p.set_defaults(func=export.export)

    p = sub.add_parser("nc", help="run an RS274NGC program (LinuxCNC's rs274) or a CSV of CAM "
                       "points through the robot", parents=[design, task_parent("nc"),
                                                            identified_parent(),
                                                            calibration_parent()])
    p.add_argument("program", help="the program (.ngc, .nc, …) or CAM points (.csv: x, y, z "
                   "[mm], optional i, j, k, feed [mm/min])")
    p.add_argument("--output", default="nc", help="results folder; default nc/")
    p.add_argument("--origin", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="program zero from the working TCP [mm, along "
                   "{P}]; default 0 0 0")
    p.add_argument("--rotate", type=float, default=0.0, help="part rotation about z_P [deg]; "
                   "default 0")
    p.add_argument("--tolerance", type=float, default=0.01, help="chordal tolerance of arcs "
                   "[mm]; default 0.01")
    p.add_argument("--tool-table", metavar="FILE", help="LinuxCNC tool table (.tbl: T, P, D, "
                   "X-W offsets, ...); default one tool, T1 P1 D10 Z0 (mm)")
    p.add_argument("--subroutine-path", metavar="DIR", action="append", help="folder where "
                   "o<name> call finds name.ngc (repeatable); default the program's folder")
    p.add_argument("--wrench", type=float, nargs=6, metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"),
                   help="process wrench on feed moves, tool frame [N, N·m]; default 0 0 "
                   f"{DEFAULT_TASK.force:g} 0 0 0 (the task's push)")
    p.add_argument("--figures", action="store_true", help="draw figures/path.png and "
                   "figures/actuators.png into the results and the report (matplotlib: about "
                   "1.5 s more; default: not drawn)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=nc.nc)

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
    p.add_argument("--nc", metavar="PROGRAM", help="animate an NC program (or CAM points, "
                   ".csv) instead of the screw motion; default: the screw motion")
    p.set_defaults(func=view.view)

    _simulate_parser(sub, design)
    _identify_parser(sub, design)
    _calibrate_parser(sub, design)

    p = sub.add_parser("study", help="the design study of the paper (main job): report, "
                       "figures, URDFs, summary.json", parents=[task_parent("study")])
    p.add_argument("--cases", nargs="+", metavar="CASE", help=f"cases of Table I "
                   f"({', '.join(CASES)}); default: all")
    p.add_argument("--config", help="TOML or YAML file of settings and custom designs; "
                   "default: none")
    p.add_argument("--output", help="output folder; default study/")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=study.study)
    return parser


def _simulate_parser(sub, design: argparse.ArgumentParser) -> None:
    """``pmwm simulate``'s flags."""
    from pmwm_pin.analysis.control import CONTROLLERS, Gains
    from pmwm_pin.tasks.simulate.engines import ENGINES
    from pmwm_pin.tasks.simulate.run import MAX_DURATION

    gains = Gains()
    p = sub.add_parser("simulate", help="the robot under control (PD or computed torque) in "
                       "Pinocchio or MuJoCo: a hold, the screw motion or a trajectory",
                       parents=[design, task_parent("simulate"), identified_parent()])
    p.add_argument("--reference", default="hold", metavar="{hold,screw,TABLE.csv}",
                   help="hold (the working placement), screw (the screw motion at --feed, "
                   "pushing --force) or a CSV of t,l1,l2,l3,theta4,theta5,theta6 (pmwm nc's "
                   "trajectory.csv); default hold")
    p.add_argument("--engine", choices=ENGINES, default="pinocchio",
                   help="pinocchio (rigid loops, RK4) or mujoco (the exported MJCF); default "
                   "pinocchio")
    p.add_argument("--controller", choices=CONTROLLERS, default="pd",
                   help="pd (with gravity compensation) or computed-torque; default pd")
    p.add_argument("--duration", type=float, default=1.0, help="simulated time [s]; default "
                   f"1, at most {MAX_DURATION:g}")
    p.add_argument("--bandwidth", type=float, default=gains.bandwidth, help="closed-loop "
                   f"bandwidth [Hz]; default {gains.bandwidth:g}")
    p.add_argument("--damping", type=float, default=gains.damping, help="damping ratio [1]; "
                   f"default {gains.damping:g}")
    p.add_argument("--sample-rate", type=float, default=gains.sample_rate,
                   help=f"controller sample rate [Hz]; default {gains.sample_rate:g}")
    p.add_argument("--output", default="simulate", help="results folder; default simulate/")
    p.add_argument("--no-figures", action="store_true", help="skip figures/ (default: drawn)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: shown)")
    p.set_defaults(func=simulate.simulate)


def _identify_parser(sub, design: argparse.ArgumentParser) -> None:
    """``pmwm identify``'s flags."""
    p = sub.add_parser("identify", help="dynamic identification: plan an excitation "
                       "trajectory, or fit the model to logged positions and efforts",
                       parents=[design])
    p.add_argument("action", choices=("plan", "fit"), help="plan: an excitation trajectory "
                   "optimised for the base regressor's condition number; fit: identify from "
                   "DATA")
    p.add_argument("data", nargs="?", metavar="DATA.csv", help="fit: the log, columns "
                   "t,l1,l2,l3,theta4,theta5,theta6,f1,f2,f3,tau4,tau5,tau6 (s, m, rad, N, "
                   "N·m); plan: none (default)")
    p.add_argument("--duration", type=float, default=10.0, help="the trajectory's period "
                   "[s]; default 10")
    p.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics; default 5")
    p.add_argument("--candidates", type=int, default=60, help="random coefficient sets "
                   "tried; default 60")
    p.add_argument("--refinements", type=int, default=60, help="random steps from the best "
                   "(each kept when it lowers the condition number); default 60")
    steps_flags(p, "identify", "logs")
    p.set_defaults(func=identify.identify)


def _calibrate_parser(sub, design: argparse.ArgumentParser) -> None:
    """``pmwm calibrate``'s flags."""
    p = sub.add_parser("calibrate", help="geometric calibration: plan measurement poses, or "
                       "fit the machine's geometry to measured TCP positions",
                       parents=[design])
    p.add_argument("action", choices=("plan", "fit"), help="plan: measurement poses chosen "
                   "for the observability index O1; fit: identify the geometry from MEASURED")
    p.add_argument("measured", nargs="?", metavar="MEASURED.csv", help="fit: the "
                   "measurements, columns l1,l2,l3,theta4,theta5,theta6,x,y,z (encoder "
                   "readings in m and rad, the TCP measured in {0} in m); plan: none (default)")
    p.add_argument("--poses", type=int, default=30, help="plan: how many poses; default 30")
    steps_flags(p, "calibrate", "measurements")
    p.set_defaults(func=calibrate.calibrate)
