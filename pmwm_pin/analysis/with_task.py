"""The analyses with a task's settings: as the study and the design search both run them.

The desired fit, the screw motion and the stiffness map of a model, each given the desired
cylinder, the push, the helix, the resolutions, the singularity threshold and the collision
switch of one :class:`~pmwm_pin.task.Task`, so that a design the search found is studied
with the numbers it was found with.
"""

from __future__ import annotations

from pmwm_pin.task import Task, working_wrench


def _cylinder(task: Task) -> dict[str, float]:
    return {"radius": task.radius, "height": task.height}


def desired_fit_of(model, task: Task, **options):
    """:func:`~pmwm_pin.analysis.workspace.desired_fit` with ``task``'s settings.

    ``options``: the fit's own (``explain``, ``smallest_margin``, ``progress``, ...).
    """
    from pmwm_pin.analysis.workspace import desired_fit

    return desired_fit(model, **_cylinder(task), resolution=task.resolution,
                       scan_step=task.scan_step, sigma_threshold=task.sigma_threshold,
                       collision=task.collision, **options)


def screw_motion_of(model, depth: float, task: Task):
    """:func:`~pmwm_pin.analysis.screw.screw_motion` at ``depth`` [m] with ``task``'s helix."""
    from pmwm_pin.analysis.screw import screw_motion

    return screw_motion(model, depth, force=task.force, **_cylinder(task), turns=task.turns,
                        samples=task.samples)


def stiffness_map_of(model, depth: float, task: Task):
    """:func:`~pmwm_pin.analysis.stiffness.stiffness_map` at ``depth`` [m] under ``task``'s push."""
    from pmwm_pin.analysis.stiffness import stiffness_map

    return stiffness_map(model, depth, **_cylinder(task), spacing=task.stiffness_spacing,
                         wrench=working_wrench(force=task.force))
