"""The design study of the paper's section 4: ``pmwm study``, the project's main job.

For each design (default: the three cases of Table I): the URDF, the workspace and the
desired-workspace test (Fig. 3), the screw motion with the working load (Fig. 4: actuator forces
and wrist torques; Fig. 5: spherical, universal and central-axis joints), and the choice of
design parameters (Table II) derived from them, printed beside the paper's.

Output folder (default ``study/``), written as a whole: built in a temporary folder beside it
and swapped in at the end, so an interrupted or failed study leaves the previous one intact.
``report.md`` and ``report.html`` (figures embedded) carry the numbers of ``summary.json``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from . import report as rp
from .design import CASES, Design
from .exceptions import InvalidInput
from .files import built_folder, read_settings, write_atomic
from .task import DESIRED_HEIGHT, DESIRED_RADIUS, WORKING_FORCE
from .validation import MAX_FEED, MAX_FORCE, boolean, integer, real, text_list
from .workspace import sweep_axes

PAPER_TABLE_II = {"r_B": 0.500, "r_P": 0.250, "l_min": 0.900, "l_max": 1.700, "stroke": 0.800}
PAPER_RANGES_DEG = {"spherical": 25.0, "universal": 20.0, "central": 25.0}
PAPER_PERCENT_LESS = 24.0


#: Admissible ranges of the numeric settings (SI; a lower bound 0 is excluded).
_BOUNDS = {"force": (0.0, MAX_FORCE), "turns": (0.0, 100.0), "radius": (0.0, 2.0),
           "height": (0.0, 2.0), "resolution": (1e-4, 0.05), "sweep_spacing": (0.0, 0.5),
           "figure_spacing": (0.002, 0.1), "feed": (0.0, MAX_FEED)}


@dataclass(frozen=True)
class StudyConfig:
    """Choices of the study (SI units). Defaults are the paper's.

    Attributes:
        designs: name -> design; default the three cases of Table I.
        force: push of the tool on the work along its axis [N].
        turns, samples: the screw motion's helix.
        radius, height: the desired cylinder [m].
        resolution: resolution of the depth band [m].
        sweep_spacing: grid of the dense workspace sweep [m].
        figure_spacing: grid of the workspace figures [m].
        collision: check self-collision with coal.
        feed: speed of O3 along the screw motion for the dynamics [m/s].
        output: output folder.
    """

    designs: Mapping[str, Design] = field(
        default_factory=lambda: {c: Design.case(c) for c in CASES})
    force: float = WORKING_FORCE
    turns: float = 2.0
    samples: int = 401
    radius: float = DESIRED_RADIUS
    height: float = DESIRED_HEIGHT
    resolution: float = 0.001
    sweep_spacing: float = 0.025
    figure_spacing: float = 0.008
    collision: bool = True
    feed: float = 0.1
    output: Path = Path("study")

    def __post_init__(self) -> None:
        for name, (lo, hi) in _BOUNDS.items():
            real(name, getattr(self, name), lo, hi, lo_open=lo == 0.0)
        integer("samples", self.samples, 2, 100_000)
        boolean("collision", self.collision)
        if not isinstance(self.output, str | os.PathLike) or str(self.output) == "":
            raise InvalidInput("output", f"must be a folder path, got {self.output!r}")
        if not isinstance(self.designs, Mapping) or not self.designs:
            raise InvalidInput("cases", "no design to study")
        for name, design in self.designs.items():
            if not isinstance(design, Design):
                raise InvalidInput(f"designs.{name}", f"expected a Design, got {design!r}")
            sweep_axes(design, self.sweep_spacing, "sweep_spacing")  # its size, before any work
        object.__setattr__(self, "output", Path(self.output))

    @classmethod
    def from_file(cls, path: str | os.PathLike, **overrides) -> StudyConfig:
        """Read a TOML or YAML file (see ``README``); ``overrides`` win over the file.

        Keys: the fields above except ``designs``, plus ``cases`` (names of Table I) and
        ``designs`` (name -> parameters, optionally ``case = "II"`` as the starting point).
        """
        data = read_settings(path, "--config")
        return cls.from_mapping({**data, **{k: v for k, v in overrides.items()
                                            if v is not None}})

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> StudyConfig:
        """Build from a mapping of settings (unknown keys are rejected by name)."""
        known = {f.name for f in fields(cls)} | {"cases"}
        for key in data:
            if key not in known:
                raise InvalidInput(f"config key {key!r}",
                                   f"unknown; valid: {', '.join(sorted(known))}")
        kwargs = {k: v for k, v in data.items() if k not in ("cases", "designs")}
        designs: dict[str, Design] = {}
        for name in text_list("config key 'cases'", data.get("cases", [])):
            designs[name] = Design.case(name)
        table = data.get("designs", {})
        if not isinstance(table, Mapping):
            raise InvalidInput("config key 'designs'", "expected a table of designs (name = "
                               f"{{parameters}}), got {type(table).__name__}")
        for name, params in table.items():
            if not isinstance(params, Mapping):
                raise InvalidInput(f"designs.{name}", "expected a table of parameters, got "
                                   f"{type(params).__name__}")
            params = dict(params)
            base = params.pop("case", None)
            start = Design.case(base).parameters() if base is not None else {}
            designs[str(name)] = replace(Design.from_mapping({**start, **params}), name=str(name))
        if designs:
            kwargs["designs"] = designs
        return cls(**kwargs)


# ---------------------------------------------------------------------------- running
@dataclass
class CaseResult:
    """Everything computed for one design."""

    name: str
    design: Design
    fit: object
    sweep: object
    motion: object | None
    cylinder_peaks: dict[str, float] | None
    dynamics: object | None = None
    stiffness: object | None = None


def _cylinder_peaks(robot, depth: float, radius: float, height: float) -> dict[str, float]:
    """Largest |angle| [rad] of the passive joint families over the whole desired cylinder."""
    from .kinematics import peak_abs_angles, platform_configurations
    from .task import cylinder_grid

    pts = cylinder_grid(depth, radius, height, 0.01)
    return peak_abs_angles(robot.joints_from_q(platform_configurations(robot, pts)))


#: The steps of one design, as the progress bar counts them; the last three need a band.
STAGES = ("URDF", "desired workspace", "workspace sweep", "Fig. 3", "screw motion",
          "dynamics", "stiffness")


def run_case(name: str, design: Design, config: StudyConfig, folder: Path,
             bar=None) -> CaseResult:
    """Compute one design and write its URDF and figures into ``folder``.

    ``bar``: a tqdm bar advanced once per step of :data:`STAGES` (a design that does not
    meet the desired workspace takes the last three off its total).
    """
    from . import figures
    from . import workspace as ws
    from .description import write_urdf
    from .robot import load
    from .screw import screw_dynamics, screw_motion
    from .stiffness import stiffness_map
    from .task import working_wrench

    done = [0]

    def step(text: str) -> None:  # the previous step is complete; name the next
        if bar is not None:
            bar.update(1 if done[0] else 0)
            bar.set_postfix_str(f"{name}: {text}")
        done[0] += 1

    step("URDF")
    robot = load(design, q0="reference")
    write_urdf(design, folder / "urdf" / f"pmwm_{name}.urdf")
    step("desired workspace")
    fit = ws.desired_fit(robot, radius=config.radius, height=config.height,
                         resolution=config.resolution, collision=config.collision)
    step("workspace sweep")
    sweep = ws.sweep(robot, spacing=config.sweep_spacing, collision=config.collision)
    step("Fig. 3")
    figures.workspace_figure(robot, folder / "figures" / f"workspace_{name}.png",
                             working_depth=fit.working_depth, spacing=config.figure_spacing,
                             radius=config.radius, height=config.height)
    motion = peaks = dynamics = smap = None
    if fit.meets:
        step("screw motion")
        motion = screw_motion(robot, fit.working_depth, force=config.force,
                              radius=config.radius, height=config.height,
                              turns=config.turns, samples=config.samples)
        peaks = _cylinder_peaks(robot, fit.working_depth, config.radius, config.height)
        figures.joints_figure(motion, folder / "figures" / f"joints_{name}.png", name=name)
        step("dynamics")
        dynamics = screw_dynamics(robot, fit.working_depth, feed=config.feed,
                                  force=config.force, radius=config.radius,
                                  height=config.height, turns=config.turns,
                                  samples=min(config.samples, 201))
        figures.dynamics_figure(dynamics, folder / "figures" / f"dynamics_{name}.png",
                                name=name)
        step("stiffness")
        smap = stiffness_map(robot, fit.working_depth, radius=config.radius,
                             height=config.height,
                             wrench=working_wrench(force=config.force))
        figures.stiffness_figure(smap, folder / "figures" / f"stiffness_{name}.png", name=name)
    if bar is not None:
        bar.total -= len(STAGES) - done[0]  # the steps a design without a band skips
        bar.update(1)
    return CaseResult(name, design, fit, sweep, motion, peaks, dynamics, smap)


def summary(results: list[CaseResult]) -> dict:
    """The ``summary.json`` content (SI units)."""
    cases = {}
    for r in results:
        f = r.fit
        entry = {
            "design": {k: (list(v) if isinstance(v, tuple) else v)
                       for k, v in r.design.parameters().items()},
            "meets_desired_workspace": bool(f.meets),
            "depth_band": list(f.depth_band) if f.depth_band else None,
            "working_depth": f.working_depth,
            "workspace_volume": r.sweep.volume,
            "band_limits": [{"depth": c.depth, "binding": c.binding} for c in f.limits],
        }
        if r.motion is not None:
            m = r.motion
            entry["screw_motion"] = {
                "peak_leg_force": m.peak_leg_force,
                "rms_leg_force": m.rms_leg_force,
                "peak_wrist_torque": m.peak_wrist_torque,
                "peak_abs_angle": m.peak_abs_angle(),
                "peak_central_bending": float(m.central.bending.max()),
                "peak_central_torsion": float(np.abs(m.central.torsion).max()),
            }
            entry["margins"] = f.margins()
            entry["collision_pair"] = list(f.working.collision_pair or ())
            entry["peak_abs_angle_cylinder"] = r.cylinder_peaks
        if r.stiffness is not None:
            entry["stiffness"] = {
                "max_deflection": float(r.stiffness.displacement.max()),
                "min_stiffness": float(r.stiffness.min_stiffness.min()),
            }
        if r.dynamics is not None:
            dyn = r.dynamics
            entry["dynamics"] = {
                "feed": dyn.feed, "duration": float(dyn.t[-1]),
                "peak_leg_force": {k: float(np.abs(v[:, :3]).max()) for k, v in
                                   {**dyn.parts(), "total": dyn.total}.items()},
                "requirements": dyn.requirements(),
            }
        cases[r.name] = entry
    comparison = {}
    meeting = [r for r in results if r.motion is not None]
    for i, a in enumerate(meeting):
        for b in meeting[i + 1:]:
            pa, pb = a.motion.peak_leg_force, b.motion.peak_leg_force
            comparison[f"{a.name}_vs_{b.name}_peak_leg_force_percent_less"] = \
                100.0 * (pb - pa) / pb
    return {"cases": cases, "comparison": comparison}


def select(summary_: dict) -> str | None:
    """The design a designer would pick.

    It meets the desired workspace with the smallest peak leg force on the screw motion (the
    paper's criterion, which picks case II).
    """
    meeting = {n: c for n, c in summary_["cases"].items() if c["meets_desired_workspace"]}
    if not meeting:
        return None
    return min(meeting, key=lambda n: meeting[n]["screw_motion"]["peak_leg_force"])


# ---------------------------------------------------------------------------- the report
def _mm(x: float | None) -> str:
    return "–" if x is None else f"{x * 1e3:.1f}"


def _kn(x: float) -> str:
    return f"{x / 1e3:.2f}"


def _deg(x: float) -> str:
    return f"{math.degrees(x):.2f}"


def report_blocks(s: dict, config: StudyConfig) -> list[rp.Block]:
    """The report's content, from the summary (so both carry the same numbers)."""
    cases = s["cases"]
    chosen = select(s)
    blocks: list[rp.Block] = [
        rp.Heading("PMWM design study", 1),
        rp.Paragraph(
            "Reproduction of the design study of section 4 of the paper with pmwm_pin, in the "
            "frames and units of shared/design/conventions.md. Desired workspace: a cylinder "
            f"of diameter {config.radius * 2e3:.0f} mm and height {config.height * 1e3:.0f} mm "
            "on z0 for the platform centre O3; a design meets it when some centre depth lets "
            "every point of the cylinder be reached within every joint range, away from "
            "singularities (scaled σ_min ≥ 0.05) and free of self-collision. Screw motion: "
            f"helix of {config.turns:g} turns, {config.samples} samples, on the cylinder at "
            f"its working depth; the tool pushes on the work with {config.force / 1e3:g} kN "
            "along its axis, held at the working orientation R06 = Ry(45°)."),
        rp.Heading("Results", 2),
        rp.Table(("case", "meets", "depth band [mm]", "working depth [mm]",
                  "peak leg force [kN]", "RMS leg force [kN]", "peak wrist torque [N·m]",
                  "peak spherical [°]", "peak universal [°]", "peak central U [°]"),
                 tuple(_result_row(n, c) for n, c in cases.items())),
    ]
    agree = _agreement(s)
    blocks += [rp.Heading("Agreement with the paper", 2), rp.Bullets(tuple(agree))]
    for name, c in cases.items():
        blocks.append(rp.Heading(f"Design {name}", 2))
        d = c["design"]
        blocks.append(rp.Paragraph(
            f"r_B = {_mm(d['r_B'])} mm, r_P = {_mm(d['r_P'])} mm, l_min = {_mm(d['l_min'])} mm, "
            f"l_max = {_mm(d['l_min'] + d['stroke'])} mm, stroke = {_mm(d['stroke'])} mm. "
            f"Workspace volume {c['workspace_volume']:.3f} m³."))
        if c["meets_desired_workspace"]:
            lo, hi = c["depth_band"]
            lim = c["band_limits"]
            blocks.append(rp.Paragraph(
                f"**Meets** the desired workspace for centre depths {_mm(lo)} to {_mm(hi)} mm "
                f"(working depth {_mm(c['working_depth'])} mm); the shallow end is limited by "
                f"{lim[0]['binding']}, the deep end by {lim[1]['binding']}."))
            rows = tuple((k, f"{v * 1e3:.2f}") for k, v in list(c["margins"].items())[:8])
            blocks.append(rp.Table(("constraint (at the working depth)", "margin [mm]"), rows))
            m = c["screw_motion"]
            blocks.append(rp.Paragraph(
                f"Central axis along the screw motion (to size it): peak bending moment "
                f"{m['peak_central_bending']:.0f} N·m at the platform, peak torsion "
                f"{m['peak_central_torsion']:.0f} N·m."))
            if "self-collision" in c["margins"]:
                a, b = c["collision_pair"]
                blocks.append(rp.Paragraph(
                    f"Closest bodies over the cylinder: {a} and {b}, "
                    f"{c['margins']['self-collision'] * 1e3:.0f} mm apart."))
        else:
            lim = c["band_limits"][0]
            blocks.append(rp.Paragraph(
                f"**Does not meet** the desired workspace: at its best centre depth "
                f"({_mm(lim['depth'])} mm) the cylinder still violates {lim['binding']}."))
        blocks.append(rp.Figure(f"figures/workspace_{name}.png",
                                f"Fig. 3, design {name}: workspace sections, binding "
                                "constraints and the desired cylinder"))
        if c["meets_desired_workspace"]:
            blocks.append(rp.Figure(f"figures/joints_{name}.png",
                                    f"Fig. 5, design {name}: joint motions along the screw "
                                    "motion"))
    if any(c["meets_desired_workspace"] for c in cases.values()):
        blocks.append(rp.Heading("Actuator loads (Fig. 4)", 2))
        blocks.append(rp.Figure("figures/efforts.png", "Fig. 4: leg forces and wrist torques "
                                "along the screw motion"))
    blocks += _dynamics_blocks(s)
    blocks += _stiffness_blocks(s)
    blocks += _table_two(s, chosen)
    return blocks


def _stiffness_blocks(s: dict) -> list[rp.Block]:
    cases = {n: c["stiffness"] for n, c in s["cases"].items() if "stiffness" in c}
    if not cases:
        return []
    rows = tuple((n, f"{c['max_deflection'] * 1e3:.3f}", f"{c['min_stiffness'] / 1e6:.2f}")
                 for n, c in cases.items())
    blocks: list[rp.Block] = [
        rp.Heading("Stiffness (the paper's first claim, measured)", 2),
        rp.Paragraph("Linear elastic model (pmwm_pin.stiffness): actuators as steel bars of the "
                     "actuator tube's diameter in series with a 200 N/µm drive, the central "
                     "axis as a steel beam of the central tube's diameter in bending and "
                     "torsion, wrist joints of 10⁵ N·m/rad; Cartesian compliance by the "
                     "unit-load method. Over the desired cylinder at the working depth, under "
                     "the working push:"),
        rp.Table(("case", "largest TCP deflection [mm]", "smallest stiffness [N/µm]"), rows),
    ]
    blocks += [rp.Figure(f"figures/stiffness_{n}.png", f"Stiffness map, design {n}")
               for n in cases]
    return blocks


def _dynamics_blocks(s: dict) -> list[rp.Block]:
    dyn_cases = {n: c["dynamics"] for n, c in s["cases"].items() if "dynamics" in c}
    if not dyn_cases:
        return []
    feed = next(iter(dyn_cases.values()))["feed"]
    rows = []
    for name, d in dyn_cases.items():
        p = d["peak_leg_force"]
        legs = d["requirements"]["legs"]
        rows.append((name, _kn(p["total"]), f"{p['gravity']:.0f}", f"{p['inertial']:.1f}",
                     _kn(p["process"]), f"{max(r['peak_power'] for r in legs.values()):.0f}",
                     f"{max(r['peak_speed'] for r in legs.values()) * 1e3:.1f}"))
    blocks: list[rp.Block] = [
        rp.Heading("Dynamics (the paper's future work)", 2),
        rp.Paragraph(f"The screw motion run with O3 at {feed * 1e3:.0f} mm/s along the helix, "
                     "with gravity (base mounted at the tilt of the conventions), the inertia "
                     "of every body and the process push; inverse dynamics of the closed chain "
                     "with Pinocchio (see pmwm_pin.dynamics)."),
        rp.Table(("case", "peak leg force [kN]", "gravity part [N]", "inertial part [N]",
                  "process part [kN]", "peak leg power [W]", "peak leg speed [mm/s]"),
                 tuple(rows)),
    ]
    for name in dyn_cases:
        blocks.append(rp.Figure(f"figures/dynamics_{name}.png",
                                f"Dynamics of the screw motion, design {name}"))
    return blocks


def _result_row(name: str, c: dict) -> tuple[str, ...]:
    if not c["meets_desired_workspace"]:
        return (name, "no", "–", "–", "–", "–", "–", "–", "–", "–")
    m = c["screw_motion"]
    lo, hi = c["depth_band"]
    a = m["peak_abs_angle"]
    return (name, "yes", f"{_mm(lo)} – {_mm(hi)}", _mm(c["working_depth"]),
            _kn(m["peak_leg_force"]), _kn(m["rms_leg_force"]), f"{m['peak_wrist_torque']:.2f}",
            _deg(a["spherical"]), _deg(a["universal"]), _deg(a["central"]))


def _agreement(s: dict) -> list[str]:
    cases = s["cases"]
    out = []
    paper_meets = {"I": False, "II": True, "III": True}
    for name, expected in paper_meets.items():
        if name in cases:
            got = cases[name]["meets_desired_workspace"]
            verdict = "agrees" if got == expected else "DISAGREES"
            out.append(f"Case {name} {'meets' if got else 'does not meet'} the desired "
                       f"workspace; the paper says it {'does' if expected else 'does not'}: "
                       f"{verdict}.")
    key = "II_vs_III_peak_leg_force_percent_less"
    if key in s["comparison"]:
        x = s["comparison"][key]
        out.append(f"Case II needs {x:.1f} % less peak leg force than case III on the screw "
                   f"motion; the paper reports {PAPER_PERCENT_LESS:.0f} % less motor torque. "
                   f"{'Same direction' if x > 0 else 'Opposite direction'}; the digits differ "
                   "because the paper does not give its wrist or its path in full (here a "
                   "spherical roll-pitch-roll wrist and the helix of the conventions).")
    for name, c in cases.items():
        if c.get("screw_motion"):
            a = c["screw_motion"]["peak_abs_angle"]
            inside = all(math.degrees(a[k]) <= PAPER_RANGES_DEG[k] + 1e-9 for k in a)
            out.append(f"Case {name}: along the screw motion the spherical joints reach "
                       f"{_deg(a['spherical'])}°, the universal joints {_deg(a['universal'])}° "
                       f"and the central U joint {_deg(a['central'])}°; the paper reports "
                       f"the passive joints within ±25°: "
                       f"{'agrees' if inside else 'DISAGREES'}.")
            if c["screw_motion"]["peak_wrist_torque"] < 1e-6:
                out.append(f"Case {name}: the wrist torques vanish (to rounding): the push "
                           "acts along the tool axis, whose line passes through the wrist "
                           "centre of the spherical wrist, so it loads only the legs and the "
                           "central axis. The paper's Fig. 4 shows rotary-actuator torques; "
                           "its wrist is not specified.")
    return out


def _table_two(s: dict, chosen: str | None) -> list[rp.Block]:
    if chosen is None:
        return [rp.Heading("Table II", 2),
                rp.Paragraph("No design meets the desired workspace: no parameters chosen.")]
    c = s["cases"][chosen]
    d = c["design"]
    ours = {"r_B": d["r_B"], "r_P": d["r_P"], "l_min": d["l_min"],
            "l_max": d["l_min"] + d["stroke"], "stroke": d["stroke"]}
    rows = [(k, _mm(PAPER_TABLE_II[k]), _mm(ours[k])) for k in PAPER_TABLE_II]
    path = c["screw_motion"]["peak_abs_angle"]
    cyl = c["peak_abs_angle_cylinder"]
    labels = {"spherical": "spherical joints", "universal": "universal joints",
              "central": "central U joint"}
    for key, label in labels.items():
        rows.append((f"range of the {label} [°]", f"±{PAPER_RANGES_DEG[key]:.0f}",
                     f"±{_deg(cyl[key])} needed over the cylinder, ±{_deg(path[key])} on "
                     "the screw motion"))
    return [rp.Heading("Table II: chosen design parameters", 2),
            rp.Paragraph(f"Chosen: design {chosen}, the design that meets the desired "
                         "workspace with the smallest peak leg force on the screw motion "
                         "(lengths in mm)."),
            rp.Table(("parameter", "paper (Table II)", "this study"), tuple(rows))]


# ---------------------------------------------------------------------------- entry point
def run_study(config: StudyConfig | None = None, *, progress: bool = False) -> Path:
    """Run the study and write its folder; returns the path of ``report.md``.

    The folder is built beside ``config.output`` and swapped in when complete
    (:func:`pmwm_pin.files.built_folder`: an existing folder is replaced only when pmwm
    made everything in it). ``progress`` shows a progress bar (tqdm) on stderr.
    """
    from tqdm import tqdm

    from .figures import efforts_figure

    config = config or StudyConfig()
    with built_folder(config.output, "study") as tmp:
        (tmp / "urdf").mkdir()
        (tmp / "figures").mkdir()
        with tqdm(total=len(STAGES) * len(config.designs), desc="study", unit="step",
                  disable=not progress) as bar:
            results = [run_case(n, d, config, tmp, bar) for n, d in config.designs.items()]
        motions = {r.name: r.motion for r in results if r.motion is not None}
        if motions:
            efforts_figure(motions, tmp / "figures" / "efforts.png")
        s = summary(results)
        write_atomic(tmp / "summary.json", _json(s))
        blocks = report_blocks(s, config)
        write_atomic(tmp / "report.md", rp.to_markdown(blocks))
        write_atomic(tmp / "report.html", rp.to_html(blocks, tmp, "PMWM design study"))
    return config.output.resolve() / "report.md"


def _json(data: dict) -> str:
    """``summary.json``'s text; a non-finite number is an error (JSON has none)."""
    from .exceptions import NonFiniteResult

    try:
        return json.dumps(data, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise NonFiniteResult("the study's summary") from None
