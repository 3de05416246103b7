"""The workspace figures of one design as a JSON-ready dict (SI units): ``pmwm workspace``."""

from __future__ import annotations

from pmwm_pin.analysis.workspace.desired import desired_fit
from pmwm_pin.analysis.workspace.sections import sections
from pmwm_pin.analysis.workspace.sweep import sweep


def workspace_report(model, *, spacing: float, collision: bool, progress: bool) -> dict:
    """The workspace report of ``model`` (SI units).

    Sweep volume, three sections around the working depth, singular and colliding points,
    and the desired fit (its band, limits and margins). The ``fit`` entry is the
    :class:`~pmwm_pin.analysis.workspace.desired.DesiredFit` itself (not JSON).
    """
    fit = desired_fit(model, collision=collision, progress=progress)
    sw = sweep(model, spacing=spacing, collision=collision, progress=progress)
    zc = fit.working_depth if fit.meets else model.design.mid_depth
    secs = sections(model, [zc - fit.height / 2, zc, zc + fit.height / 2])
    ev = sw.evaluation
    return {
        "design": model.design.name,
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
