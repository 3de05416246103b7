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


#: Fig. 3 of the paper: which case meets the desired workspace.
PAPER_MEETS = {"I": False, "II": True, "III": True}

Row = tuple[str, str, str]  #: a claim: the paper's statement, what was measured, agrees?


def claims(s: dict) -> list[Row]:
    """Each statement of the paper's section 4 beside what the study measured."""
    table_one = all(s["cases"].get(c, {}).get("case") == c for c in CASES)
    rows: list[Row] = []
    if table_one:
        rows.append(("Table I: three designs (r_B, r_P, l_min, l_max)",
                     "the same three designs, from Table I", "yes"))
    rows += _meets_rows(s) + _singular_rows(s) + _torque_rows(s) + _range_rows(s)
    if table_one:  # the paper chose among its three cases: so does this row
        chosen = select({"cases": {c: s["cases"][c] for c in CASES}})
        rows.append(("Table II: design II chosen", f"design {chosen or 'none'} chosen among "
                     "the cases of Table I", _yes(chosen == "II")))
    return rows


def _as_paper(s: dict) -> dict[str, bool]:
    """Whether each case of Table I the study studied as given meets the workspace."""
    cases = s["cases"]
    return {n: cases[n]["meets_desired_workspace"] for n in PAPER_MEETS
            if cases.get(n, {}).get("case") == n}


def _meets_rows(s: dict) -> list[Row]:
    return [(f"Fig. 3: design {n} {'meets' if PAPER_MEETS[n] else 'fails'} the desired "
             "workspace", "meets" if got else "fails", _yes(got == PAPER_MEETS[n]))
            for n, got in _as_paper(s).items()]


def _singular_rows(s: dict) -> list[Row]:
    sing = [c["singularity"]["singular_points_desired"] for c in s["cases"].values()
            if c["meets_desired_workspace"] and c.get("singularity")]
    if not sing:
        return []
    return [("Fig. 3: no singular point in the workspace",
             f"{sum(sing)} singular samples inside the desired cylinders of the designs that "
             "meet it", _yes(sum(sing) == 0))]


def _torque_rows(s: dict) -> list[Row]:
    x = s["comparison"].get("II_vs_III_peak_motor_torque_percent_less")
    if x is None:
        return []
    verdict = "direction yes, size no: the paper gives neither its wrist, its drives nor " \
        "its path in full" if x > 0 else "no"
    return [(f"Fig. 4: II needs {PAPER_PERCENT_LESS:.0f} % less motor torque than III",
             f"{x:.1f} % less peak dynamic motor torque", verdict)]


def _within_ranges(angles: dict[str, float]) -> bool:
    """The passive joints' peak angles [rad] within the paper's ranges (Fig. 5)."""
    return all(math.degrees(angles[k]) <= PAPER_RANGES_DEG[k] + 1e-9 for k in angles)


def _range_rows(s: dict) -> list[Row]:
    return [(f"Fig. 5: passive joints within ±25° (design {name})",
             f"spherical {deg(a['spherical'])}°, universal {deg(a['universal'])}°, central "
             f"{deg(a['central'])}°", _yes(_within_ranges(a)))
            for name, a in _peak_angles(s).items()]


def _peak_angles(s: dict) -> dict[str, dict[str, float]]:
    """The passive joints' peak angles on each design's screw motion [rad]."""
    return {name: c["screw_motion"]["peak_abs_angle"] for name, c in s["cases"].items()
            if c.get("screw_motion")}


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def agreement(s: dict) -> list[str]:
    """Sentences saying where the study agrees with the paper's section 4 and where not."""
    out = [f"Case {n} {'meets' if got else 'does not meet'} the desired workspace; the paper "
           f"says it {'does' if PAPER_MEETS[n] else 'does not'}: "
           f"{'agrees' if got == PAPER_MEETS[n] else 'DISAGREES'}." for n, got in
           _as_paper(s).items()]
    x = s["comparison"].get("II_vs_III_peak_leg_force_percent_less")
    if x is not None:
        out.append(f"Case II needs {x:.1f} % less peak leg force than case III on the screw "
                   f"motion; the paper reports {PAPER_PERCENT_LESS:.0f} % less motor torque. "
                   f"{'Same direction' if x > 0 else 'Opposite direction'}; the digits differ "
                   "because the paper does not give its wrist or its path in full (here a "
                   "spherical roll-pitch-roll wrist and the helix of the conventions).")
    for name, a in _peak_angles(s).items():
        out.append(f"Case {name}: along the screw motion the spherical joints reach "
                   f"{deg(a['spherical'])}°, the universal joints {deg(a['universal'])}° "
                   f"and the central U joint {deg(a['central'])}°; the paper reports "
                   f"the passive joints within ±25°: "
                   f"{'agrees' if _within_ranges(a) else 'DISAGREES'}.")
        if s["cases"][name]["screw_motion"]["peak_wrist_torque"] < 1e-6:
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
