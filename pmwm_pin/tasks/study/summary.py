"""The study's ``summary.json``: each design's results in SI units, and the study's verdict."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmwm_pin.design.parameters import CASES, Design
from pmwm_pin.model.drives import peak_motor_torques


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
    cases = {r.name: _entry(r) for r in results}
    return {"cases": cases, "comparison": _comparison(results, cases)}


def _entry(r: CaseResult) -> dict:
    """One design's entry: its design, the desired fit and what was computed at its depth."""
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
        entry["screw_motion"] = _screw_entry(r)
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
        entry["screw_motion"].update(_motor_torques(r))
        entry["dynamics"] = _dynamics_entry(r.dynamics)
    entry["case"] = table_i_case(r.name, r.design)
    return entry


def _screw_entry(r: CaseResult) -> dict:
    """The screw motion's loads and passive angles (quasi-static, under the push)."""
    m = r.motion
    return {"peak_leg_force": m.peak_leg_force, "rms_leg_force": m.rms_leg_force,
            "peak_wrist_torque": m.peak_wrist_torque, "peak_abs_angle": m.peak_abs_angle(),
            "peak_central_bending": float(m.central.bending.max()),
            "peak_central_torsion": float(np.abs(m.central.torsion).max())}


def _legs_and_wrist(peaks: np.ndarray) -> dict[str, float]:
    """The largest of the legs' three and of the wrist's three drives [N·m]."""
    return {"legs": float(peaks[:3].max()), "wrist": float(peaks[3:].max())}


def _motor_torques(r: CaseResult) -> dict:
    """The peak motor torques, dynamic (the timed motion) and static (the push alone)."""
    dynamic = _legs_and_wrist(peak_motor_torques(r.design, r.dynamics.total))
    return {"peak_dynamic_motor_torque": dynamic,
            "peak_motor_torque": dict(dynamic),  # 0.3's name of the dynamic one
            "peak_static_motor_torque": _legs_and_wrist(peak_motor_torques(
                r.design, r.motion.efforts))}


def _dynamics_entry(dyn) -> dict:
    """The timed screw motion: its feed, duration, leg-force parts and drive requirements."""
    return {"feed": dyn.feed, "duration": float(dyn.t[-1]),
            "peak_leg_force": {k: float(np.abs(v[:, :3]).max()) for k, v in
                               {**dyn.parts(), "total": dyn.total}.items()},
            "requirements": dyn.requirements()}


def _comparison(results: list[CaseResult], cases: dict) -> dict[str, float]:
    """Each pair of designs that meet the workspace: how much less one needs [%]."""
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
    return comparison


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
