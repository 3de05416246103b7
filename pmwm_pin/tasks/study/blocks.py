"""The study's report: its blocks (headings, paragraphs, tables, figures) from ``summary.json``.

Rendered as Markdown and HTML by :mod:`pmwm_pin.outputs.report`; the report and the summary
carry the same numbers.
"""

from __future__ import annotations

from pmwm_pin.outputs import report as rp
from pmwm_pin.tasks.study.claims import (
    PAPER_PERCENT_LESS,
    agreement,
    claims,
    deg,
    kn,
    mm,
    table_two_blocks,
)
from pmwm_pin.tasks.study.config import StudyConfig
from pmwm_pin.tasks.study.summary import first_screen, select


def report_blocks(s: dict, config: StudyConfig) -> list[rp.Block]:
    """The report's content, from the summary (so both carry the same numbers)."""
    cases = s["cases"]
    chosen, task = select(s), config.task
    blocks: list[rp.Block] = [
        rp.Heading("PMWM design study", 1),
        rp.Bullets(tuple(first_screen(s))),
        rp.Paragraph(
            "Reproduction of the design study of section 4 of the paper with pmwm_pin, in the "
            "frames and units of pmwm_pin's conventions (base frame {0}, SI units). Desired "
            f"workspace: a cylinder of diameter {task.radius * 2e3:.0f} mm and height "
            f"{task.height * 1e3:.0f} mm "
            "on z0 for the platform centre O3; a design meets it when some centre depth lets "
            "every point of the cylinder be reached within every joint range, away from "
            "singularities and free of self-collision. The singularity measures are "
            f"dimensionless smallest singular values, each required ≥ {task.sigma_threshold:g}: "
            "for parallel "
            "singularities, of the legs' positional Jacobian ∂l/∂O3 (the smallest leg-length "
            "rate per unit speed of O3; 1/σ bounds the amplification of a platform force in "
            "the legs); for serial ones, of the wrist's axes (√(1 − |cos θ5|), zero at "
            "wrist_pitch = 0). Screw motion: "
            f"helix of {task.turns:g} turns, {task.samples} samples, on the cylinder at its "
            f"working depth; the tool pushes on the work with {task.force / 1e3:g} kN "
            "along its axis, held at the working orientation R06 = Ry(45°)."),
        rp.Heading("Results", 2),
        rp.Table(("case", "meets", "depth band [mm]", "working depth [mm]",
                  "peak leg force [kN]", "RMS leg force [kN]", "peak wrist torque [N·m]",
                  "peak spherical [°]", "peak universal [°]", "peak central U [°]"),
                 tuple(_result_row(n, c) for n, c in cases.items())),
    ]
    agree = agreement(s)
    blocks += [rp.Heading("Section 4 of the paper, claim by claim", 2),
               rp.Table(("paper (section 4)", "this study", "agrees"), tuple(claims(s))),
               rp.Heading("Agreement with the paper", 2), rp.Bullets(tuple(agree))]
    for name, c in cases.items():
        blocks.append(rp.Heading(f"Design {name}", 2))
        d = c["design"]
        blocks.append(rp.Paragraph(
            f"r_B = {mm(d['r_B'])} mm, r_P = {mm(d['r_P'])} mm, l_min = {mm(d['l_min'])} mm, "
            f"l_max = {mm(d['l_min'] + d['stroke'])} mm, stroke = {mm(d['stroke'])} mm. "
            f"Workspace volume {c['workspace_volume']:.3f} m³."))
        if c["meets_desired_workspace"]:
            lo, hi = c["depth_band"]
            lim = c["band_limits"]
            blocks.append(rp.Paragraph(
                f"**Meets** the desired workspace for centre depths {mm(lo)} to {mm(hi)} mm "
                f"(working depth {mm(c['working_depth'])} mm); the shallow end is limited by "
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
                f"({mm(lim['depth'])} mm) the cylinder still violates {lim['binding']}."))
        blocks += _singularity_blocks(c)
        blocks.append(rp.Figure(f"figures/workspace_{name}.png",
                                f"Fig. 3, design {name}: workspace sections, binding "
                                "constraints, singular points and loci, and the desired "
                                "cylinder. Where two constraints are about equally near (the "
                                "corners of the lobes), the binding colour changes from pixel "
                                "to pixel: that speckle is the tie, not noise"))
        if c["meets_desired_workspace"]:
            blocks.append(rp.Figure(f"figures/joints_{name}.png",
                                    f"Fig. 5, design {name}: joint motions along the screw "
                                    "motion"))
    if any(c["meets_desired_workspace"] for c in cases.values()):
        blocks.append(rp.Heading("Actuator loads (Fig. 4)", 2))
        blocks += _motor_blocks(s)
        blocks.append(rp.Figure("figures/efforts.png", "Leg forces and wrist torques along "
                                "the screw motion (statics of the push alone)"))
    blocks += _dynamics_blocks(s)
    blocks += _stiffness_blocks(s)
    blocks += table_two_blocks(s, chosen)
    return blocks


def _singularity_blocks(c: dict) -> list[rp.Block]:
    sg = c.get("singularity")
    if not sg:
        return []
    where = "working depth" if c["meets_desired_workspace"] else "depth where it misses least"
    text = (f"Singularities, over the desired cylinder at its {where} "
            f"({mm(sg['depth'])} mm, {sg['samples_desired']} samples every 10 mm): smallest "
            f"σ of ∂l/∂O3 {sg['min_sigma_parallel_desired']:.3f} at "
            f"{_point(sg['where_min_parallel'])}, smallest wrist σ "
            f"{sg['min_sigma_serial_desired']:.3f} at {_point(sg['where_min_serial'])} "
            f"(threshold {sg['threshold']:g}); {sg['singular_points_desired']} samples below "
            f"the threshold inside the cylinder, {sg['singular_points_workspace']} reachable "
            "points of the swept workspace. The whole Jacobian made dimensionless (wrist rows "
            f"and angular columns scaled by L) has σ_min ≥ {sg['min_sigma_J_desired']:.3f} "
            f"and condition number ≤ {sg['max_cond_J_desired']:.1f} over the cylinder. ")
    if sg["singular_points_desired"] == 0:
        text += "No singular point falls inside the desired workspace. "
    if sg["nearest_parallel"] is None:
        text += (f"No parallel singularity anywhere in the swept box (reachable or not): its "
                 f"smallest σ of ∂l/∂O3 is {sg['min_sigma_parallel_box']:.3f}, at "
                 f"{_point(sg['where_min_parallel_box'])}.")
    else:
        text += (f"The nearest parallel singularity of the swept box (reachable or not) lies "
                 f"{sg['nearest_parallel_distance'] * 1e3:.0f} mm from the cylinder, at "
                 f"{_point(sg['nearest_parallel'])}.")
    return [rp.Paragraph(text + " The wrist's locus (θ5 = 0: the central axis along the tool "
                         "axis) is the red dashed line of Fig. 3.")]


def _point(p) -> str:
    return "(" + ", ".join(f"{x * 1e3:.0f}" for x in p) + ") mm"


def _motor_blocks(s: dict) -> list[rp.Block]:
    rows = []
    for n, c in s["cases"].items():
        t = c.get("screw_motion", {}).get("peak_dynamic_motor_torque")
        if t:
            d = c["design"]
            rows.append((n, kn(c["screw_motion"]["peak_leg_force"]), f"{t['legs']:.2f}",
                         f"{t['wrist']:.2g}", f"{d['leg_screw_lead'] * 1e3:g} mm × "
                         f"{d['leg_gear_ratio']:g}:1, η {d['leg_efficiency']:g}",
                         f"{d['wrist_gear_ratio']:g}:1, η {d['wrist_efficiency']:g}"))
    if not rows:
        return []
    key = "II_vs_III_peak_motor_torque_percent_less"
    note = ""
    if key in s["comparison"]:
        note = (f" Case II needs {s['comparison'][key]:.1f} % less peak dynamic motor torque than "
                f"case III (the paper: {PAPER_PERCENT_LESS:.0f} %).")
    return [rp.Paragraph("Fig. 4 of the paper shows motor torques. Here the efforts along the "
                         "screw motion (gravity of every moving body, inertia at the study's "
                         "feed, and the push) pass through each design's drive trains: a "
                         "ball screw behind a gear stage for each leg, gears for each wrist "
                         "joint, τ_motor = τ_joint / (reduction × efficiency)." + note
                         + " The wrist motors carry almost nothing: at the working "
                         "orientation the tool axis is vertical in the world (the 45° mount "
                         "tilt equals the tool's 45° tilt), so the push and the weight of the "
                         "spindle both pass through the wrist centre; what remains is inertia "
                         "along the helix."),
            rp.Table(("case", "peak leg force [kN]", "peak dynamic leg motor torque [N·m]",
                      "peak dynamic wrist motor torque [N·m]", "leg drive", "wrist drive"),
                     tuple(rows)),
            rp.Figure("figures/motors.png", "Fig. 4: the six motors' torques along the screw "
                      "motion")]


def _stiffness_blocks(s: dict) -> list[rp.Block]:
    cases = {n: c["stiffness"] for n, c in s["cases"].items() if "stiffness" in c}
    if not cases:
        return []
    rows = tuple((n, f"{c['max_deflection'] * 1e3:.3f}", f"{c['min_stiffness'] / 1e6:.2f}")
                 for n, c in cases.items())
    blocks: list[rp.Block] = [
        rp.Heading("Stiffness (the paper's first claim, measured)", 2),
        rp.Paragraph("Linear elastic model (pmwm_pin.analysis.stiffness): actuators as steel bars "
                     "of the "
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
        rows.append((name, kn(p["total"]), f"{p['gravity']:.0f}", f"{p['inertial']:.1f}",
                     kn(p["process"]),
                     f"{min(r['min_power'] for r in legs.values()):.0f} to "
                     f"{max(r['max_power'] for r in legs.values()):.0f}",
                     f"{max(r['peak_speed'] for r in legs.values()) * 1e3:.1f}"))
    blocks: list[rp.Block] = [
        rp.Heading("Dynamics (the paper's future work)", 2),
        rp.Paragraph(f"The screw motion run with O3 at {feed * 1e3:.0f} mm/s along the helix, "
                     "with gravity (base mounted at the tilt of the conventions), the inertia "
                     "of every body and the process push; inverse dynamics of the closed chain "
                     "with Pinocchio (see pmwm_pin.analysis.dynamics). Each column's peak is "
                     "taken on "
                     "its own, over the motion and the three legs, so the parts do not add "
                     "up: where gravity pulls against the push, the total is below the "
                     "process part. The process part is the statics of the results table "
                     "(its peak leg force) sampled on the dynamics' time grid. Power is "
                     "signed: negative where the load drives an actuator back."),
        rp.Table(("case", "peak leg force [kN]", "gravity part [N]", "inertial part [N]",
                  "process part [kN]", "leg power range [W]", "peak leg speed [mm/s]"),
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
    return (name, "yes", f"{mm(lo)} – {mm(hi)}", mm(c["working_depth"]),
            kn(m["peak_leg_force"]), kn(m["rms_leg_force"]), f"{m['peak_wrist_torque']:.2f}",
            deg(a["spherical"]), deg(a["universal"]), deg(a["central"]))
