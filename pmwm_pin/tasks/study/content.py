"""The study's content: ``summary.json`` and the report's blocks, from the results."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.parameters import CASES, Design
from pmwm_pin.model.drives import motor_torques, peak_dynamic_motor_torques
from pmwm_pin.outputs import report as rp
from pmwm_pin.tasks.study.config import StudyConfig

PAPER_TABLE_II = {"r_B": 0.500, "r_P": 0.250, "l_min": 0.900, "l_max": 1.700, "stroke": 0.800}
PAPER_RANGES_DEG = {"spherical": 25.0, "universal": 20.0, "central": 25.0}
PAPER_PERCENT_LESS = 24.0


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
    singularity: object | None = None


def summary(results: list[CaseResult]) -> dict:
    """The ``summary.json`` content (SI units)."""
    cases = {}
    for r in results:
        f = r.fit
        entry = {
            "design": r.design.as_json(),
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
        if r.singularity is not None:
            entry["singularity"] = r.singularity.as_dict()
        entry["fragile"] = _fragility(f)
        if r.dynamics is not None:
            dyn = r.dynamics
            peak = peak_dynamic_motor_torques(r.design, dyn.total)
            dynamic = {"legs": float(peak[:3].max()), "wrist": float(peak[3:].max())}
            entry["screw_motion"]["peak_dynamic_motor_torque"] = dynamic
            entry["screw_motion"]["peak_motor_torque"] = dict(dynamic)  # 0.3's name of it
        if r.motion is not None:
            static = np.abs(motor_torques(r.design, r.motion.efforts)).max(axis=0)
            entry["screw_motion"]["peak_static_motor_torque"] = {
                "legs": float(static[:3].max()), "wrist": float(static[3:].max())}
            entry["dynamics"] = {
                "feed": dyn.feed, "duration": float(dyn.t[-1]),
                "peak_leg_force": {k: float(np.abs(v[:, :3]).max()) for k, v in
                                   {**dyn.parts(), "total": dyn.total}.items()},
                "requirements": dyn.requirements(),
            }
        entry["case"] = table_i_case(r.name, r.design)
        cases[r.name] = entry
    comparison = {}
    meeting = [r for r in results if r.motion is not None]
    for i, a in enumerate(meeting):
        for b in meeting[i + 1:]:
            pa, pb = a.motion.peak_leg_force, b.motion.peak_leg_force
            comparison[f"{a.name}_vs_{b.name}_peak_leg_force_percent_less"] = \
                100.0 * (pb - pa) / pb
            ta = cases[a.name]["screw_motion"].get("peak_dynamic_motor_torque")
            tb = cases[b.name]["screw_motion"].get("peak_dynamic_motor_torque")
            if ta and tb:
                top_a, top_b = max(ta.values()), max(tb.values())
                comparison[f"{a.name}_vs_{b.name}_peak_motor_torque_percent_less"] = \
                    100.0 * (top_b - top_a) / top_b
    return {"cases": cases, "comparison": comparison}


def table_i_case(name: str, design: Design) -> str | None:
    """The case of Table I that the design named ``name`` is (name and parameters), or None."""
    return name if name in CASES and design == Design.case(name) else None


#: A fit is fragile when its band is narrower, or its smallest margin at the working depth
#: smaller, than these [m]: a small change of the design or of the task loses it.
FRAGILE_BAND, FRAGILE_MARGIN = 0.05, 0.01


def _fragility(fit) -> str | None:
    """Why the fit is fragile, or None (no band: not a fit at all)."""
    if not fit.meets:
        return None
    lo, hi = fit.depth_band
    margin = min(fit.margins().values())
    why = []
    if hi - lo < FRAGILE_BAND:
        why.append(f"a {(hi - lo) * 1e3:.0f} mm band")
    if margin < FRAGILE_MARGIN:
        why.append(f"a {margin * 1e3:.1f} mm margin")
    return " and ".join(why) or None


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
    agree = _agreement(s)
    blocks += [rp.Heading("Section 4 of the paper, claim by claim", 2),
               rp.Table(("paper (section 4)", "this study", "agrees"), tuple(claims(s))),
               rp.Heading("Agreement with the paper", 2), rp.Bullets(tuple(agree))]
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
    blocks += _table_two(s, chosen)
    return blocks


def first_screen(s: dict) -> list[str]:
    """The study's verdict in a few lines: what meets, what is chosen, what is fragile."""
    cases = s["cases"]
    meet = [n for n, c in cases.items() if c["meets_desired_workspace"]]
    miss = [n for n in cases if n not in meet]
    out = [f"Meet the desired workspace: {', '.join(meet) or 'none'}; do not: "
           f"{', '.join(miss) or 'none'}."]
    chosen = select(s)
    if chosen:
        out.append(f"Chosen: design {chosen} (meets it with the smallest peak leg force, "
                   f"{cases[chosen]['screw_motion']['peak_leg_force'] / 1e3:.2f} kN).")
    for n in meet:
        if cases[n].get("fragile"):
            out.append(f"Fragile fit for design {n}: {cases[n]['fragile']} (under "
                       f"{FRAGILE_BAND * 1e3:.0f} mm of band or {FRAGILE_MARGIN * 1e3:.0f} mm "
                       "of margin, a small change of the design or the task loses it).")
    return out


def _singularity_blocks(c: dict) -> list[rp.Block]:
    sg = c.get("singularity")
    if not sg:
        return []
    where = "working depth" if c["meets_desired_workspace"] else "depth where it misses least"
    text = (f"Singularities, over the desired cylinder at its {where} "
            f"({_mm(sg['depth'])} mm, {sg['samples_desired']} samples every 10 mm): smallest "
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
            rows.append((n, _kn(c["screw_motion"]["peak_leg_force"]), f"{t['legs']:.2f}",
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


def claims(s: dict) -> list[tuple[str, str, str]]:
    """Each statement of the paper's section 4 beside what the study measured."""
    cases = s["cases"]
    rows = []
    table_one = all(cases.get(c, {}).get("case") == c for c in CASES)
    if table_one:
        rows.append(("Table I: three designs (r_B, r_P, l_min, l_max)",
                     "the same three designs, from Table I", "yes"))
    for name, expected in (("I", False), ("II", True), ("III", True)):
        if cases.get(name, {}).get("case") == name:
            got = cases[name]["meets_desired_workspace"]
            rows.append((f"Fig. 3: design {name} {'meets' if expected else 'fails'} the desired "
                         "workspace", "meets" if got else "fails", _yes(got == expected)))
    sing = [c["singularity"]["singular_points_desired"] for c in cases.values()
            if c["meets_desired_workspace"] and c.get("singularity")]
    if sing:
        rows.append(("Fig. 3: no singular point in the workspace",
                     f"{sum(sing)} singular samples inside the desired cylinders of the "
                     "designs that meet it", _yes(sum(sing) == 0)))
    key = "II_vs_III_peak_motor_torque_percent_less"
    if key in s["comparison"]:
        x = s["comparison"][key]
        rows.append(("Fig. 4: II needs 24 % less motor torque than III",
                     f"{x:.1f} % less peak dynamic motor torque",
                     "direction yes, size no: the paper gives neither its wrist, its drives "
                     "nor its path in full" if x > 0
                     else "no"))
    for name, c in cases.items():
        if c.get("screw_motion"):
            a = c["screw_motion"]["peak_abs_angle"]
            inside = all(math.degrees(a[k]) <= PAPER_RANGES_DEG[k] + 1e-9 for k in a)
            rows.append((f"Fig. 5: passive joints within ±25° (design {name})",
                         f"spherical {_deg(a['spherical'])}°, universal "
                         f"{_deg(a['universal'])}°, central {_deg(a['central'])}°",
                         _yes(inside)))
    if table_one:  # the paper chose among its three cases: so does this row
        chosen = select({"cases": {c: cases[c] for c in CASES}})
        rows.append(("Table II: design II chosen", f"design {chosen or 'none'} chosen among "
                     "the cases of Table I", _yes(chosen == "II")))
    return rows


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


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
        rows.append((name, _kn(p["total"]), f"{p['gravity']:.0f}", f"{p['inertial']:.1f}",
                     _kn(p["process"]),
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
    return (name, "yes", f"{_mm(lo)} – {_mm(hi)}", _mm(c["working_depth"]),
            _kn(m["peak_leg_force"]), _kn(m["rms_leg_force"]), f"{m['peak_wrist_torque']:.2f}",
            _deg(a["spherical"]), _deg(a["universal"]), _deg(a["central"]))


def _agreement(s: dict) -> list[str]:
    cases = s["cases"]
    out = []
    paper_meets = {"I": False, "II": True, "III": True}
    for name, expected in paper_meets.items():
        if cases.get(name, {}).get("case") == name:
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
