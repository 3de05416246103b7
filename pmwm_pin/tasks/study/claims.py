"""The paper's statements of section 4 beside what the study measured, from ``summary.json``.

The paper's numbers (Table II, the joint ranges of Fig. 5, the 24 % of Fig. 4) are written
here once; each claim row says what was measured and whether it agrees.
"""

from __future__ import annotations

import math

from pmwm_pin.design.parameters import CASES
from pmwm_pin.outputs import report as rp
from pmwm_pin.tasks.study.summary import select

PAPER_TABLE_II = {"r_B": 0.500, "r_P": 0.250, "l_min": 0.900, "l_max": 1.700, "stroke": 0.800}


PAPER_RANGES_DEG = {"spherical": 25.0, "universal": 20.0, "central": 25.0}


PAPER_PERCENT_LESS = 24.0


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
                         f"spherical {deg(a['spherical'])}°, universal "
                         f"{deg(a['universal'])}°, central {deg(a['central'])}°",
                         _yes(inside)))
    if table_one:  # the paper chose among its three cases: so does this row
        chosen = select({"cases": {c: cases[c] for c in CASES}})
        rows.append(("Table II: design II chosen", f"design {chosen or 'none'} chosen among "
                     "the cases of Table I", _yes(chosen == "II")))
    return rows


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def agreement(s: dict) -> list[str]:
    """Sentences saying where the study agrees with the paper's section 4 and where not."""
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
                       f"{deg(a['spherical'])}°, the universal joints {deg(a['universal'])}° "
                       f"and the central U joint {deg(a['central'])}°; the paper reports "
                       f"the passive joints within ±25°: "
                       f"{'agrees' if inside else 'DISAGREES'}.")
            if c["screw_motion"]["peak_wrist_torque"] < 1e-6:
                out.append(f"Case {name}: the wrist torques vanish (to rounding): the push "
                           "acts along the tool axis, whose line passes through the wrist "
                           "centre of the spherical wrist, so it loads only the legs and the "
                           "central axis. The paper's Fig. 4 shows rotary-actuator torques; "
                           "its wrist is not specified.")
    return out


def table_two_blocks(s: dict, chosen: str | None) -> list[rp.Block]:
    """Table II of the paper beside the chosen design's parameters and needed ranges."""
    if chosen is None:
        return [rp.Heading("Table II", 2),
                rp.Paragraph("No design meets the desired workspace: no parameters chosen.")]
    c = s["cases"][chosen]
    d = c["design"]
    ours = {"r_B": d["r_B"], "r_P": d["r_P"], "l_min": d["l_min"],
            "l_max": d["l_min"] + d["stroke"], "stroke": d["stroke"]}
    rows = [(k, mm(PAPER_TABLE_II[k]), mm(ours[k])) for k in PAPER_TABLE_II]
    path = c["screw_motion"]["peak_abs_angle"]
    cyl = c["peak_abs_angle_cylinder"]
    labels = {"spherical": "spherical joints", "universal": "universal joints",
              "central": "central U joint"}
    for key, label in labels.items():
        rows.append((f"range of the {label} [°]", f"±{PAPER_RANGES_DEG[key]:.0f}",
                     f"±{deg(cyl[key])} needed over the cylinder, ±{deg(path[key])} on "
                     "the screw motion"))
    return [rp.Heading("Table II: chosen design parameters", 2),
            rp.Paragraph(f"Chosen: design {chosen}, the design that meets the desired "
                         "workspace with the smallest peak leg force on the screw motion "
                         "(lengths in mm)."),
            rp.Table(("parameter", "paper (Table II)", "this study"), tuple(rows))]


# ---------------------------------------------------------------------------- formats
def mm(x: float | None) -> str:
    """A length [m] in mm, one decimal ("–" for none)."""
    return "–" if x is None else f"{x * 1e3:.1f}"


def kn(x: float) -> str:
    """A force [N] in kN, two decimals."""
    return f"{x / 1e3:.2f}"


def deg(x: float) -> str:
    """An angle [rad] in degrees, two decimals."""
    return f"{math.degrees(x):.2f}"
