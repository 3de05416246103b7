"""Running the study: each design computed and drawn, the folder built and swapped in."""

from __future__ import annotations

from pathlib import Path

from pmwm_pin.design.parameters import Design
from pmwm_pin.outputs import report as rp
from pmwm_pin.support.files import file_name_part, inside, write_atomic
from pmwm_pin.support.folders import built_folder
from pmwm_pin.tasks.study.blocks import report_blocks
from pmwm_pin.tasks.study.config import StudyConfig
from pmwm_pin.tasks.study.summary import CaseResult, summary


def _cylinder_peaks(robot, depth: float, task) -> dict[str, float]:
    """Largest |angle| [rad] of the passive joint families over the whole desired cylinder."""
    from pmwm_pin.model.joints import peak_abs_angles
    from pmwm_pin.model.kinematics import platform_configurations
    from pmwm_pin.task import cylinder_grid

    pts = cylinder_grid(depth, task.radius, task.height, task.peak_spacing)
    return peak_abs_angles(robot.joints_from_q(platform_configurations(robot, pts)))


#: The steps of one design, as the progress bar counts them; the last three need a band.
STAGES = ("URDF", "desired workspace", "workspace sweep", "Fig. 3", "screw motion",
          "dynamics", "stiffness")


def run_case(name: str, design: Design, config: StudyConfig, folder: Path,
             bar=None) -> CaseResult:
    """Compute one design and write its URDF and figures into ``folder``.

    ``bar``: a tqdm bar advanced once per step of :data:`STAGES` (a design that does not
    meet the desired workspace counts its last three as done, skipped: the total stays).
    """
    from pmwm_pin.analysis import workspace as ws
    from pmwm_pin.analysis.screw import screw_dynamics
    from pmwm_pin.analysis.with_task import desired_fit_of, screw_motion_of, stiffness_map_of
    from pmwm_pin.design.description import write_urdf
    from pmwm_pin.model.core import PmwmModel
    from pmwm_pin.outputs import figures

    file_name_part(name, "design name")  # it names files: no separator, no '..'
    done = [0]

    def step(text: str) -> None:  # the previous step is complete; name the next
        if bar is not None:
            bar.update(1 if done[0] else 0)
            bar.set_postfix_str(f"{name}: {text}")
        done[0] += 1

    step("URDF")
    robot = PmwmModel(design)
    write_urdf(design, inside(folder, "urdf", f"pmwm_{name}.urdf"))
    task, cylinder = config.task, {"radius": config.task.radius, "height": config.task.height}
    step("desired workspace")
    fit = desired_fit_of(robot, task)
    step("workspace sweep")
    sweep = ws.sweep(robot, spacing=task.sweep_spacing, collision=task.collision,
                     sigma_threshold=task.sigma_threshold)
    prob = ws.Problem.from_robot(robot, sigma_threshold=task.sigma_threshold)
    singular = ws.singularity_report(prob, sweep, fit.shown_depth, **cylinder,
                                     spacing=task.peak_spacing)
    step("Fig. 3")
    figures.workspace_figure(robot, inside(folder, "figures", f"workspace_{name}.png"),
                             working_depth=fit.shown_depth, spacing=task.figure_spacing,
                             **cylinder, meets=fit.meets)
    motion = peaks = dynamics = smap = None
    if fit.meets:
        step("screw motion")
        motion = screw_motion_of(robot, fit.working_depth, task)
        peaks = _cylinder_peaks(robot, fit.working_depth, task)
        figures.joints_figure(motion, inside(folder, "figures", f"joints_{name}.png"),
                              name=name)
        step("dynamics")
        dynamics = screw_dynamics(robot, fit.working_depth, feed=task.feed, force=task.force,
                                  **cylinder, turns=task.turns,
                                  samples=min(task.samples, task.dynamics_samples))
        figures.dynamics_figure(dynamics, inside(folder, "figures", f"dynamics_{name}.png"),
                                name=name)
        step("stiffness")
        smap = stiffness_map_of(robot, fit.working_depth, task)
        figures.stiffness_figure(smap, inside(folder, "figures", f"stiffness_{name}.png"),
                                 name=name)
    if bar is not None:  # the steps a design without a band skips count as done
        skipped = len(STAGES) - done[0]
        if skipped:
            bar.set_postfix_str(f"{name}: no band, {', '.join(STAGES[-skipped:])} skipped")
        bar.update(1 + skipped)
    return CaseResult(name, design, fit, sweep, motion, peaks, dynamics, smap, singular)


def run_study(config: StudyConfig | None = None, *, progress: bool = False) -> Path:
    """Run the study and write its folder; returns the path of ``report.md``.

    The folder is built beside ``config.output`` and swapped in when complete
    (:func:`pmwm_pin.support.folders.built_folder`: an existing folder is replaced only when pmwm
    made everything in it). ``progress`` shows a progress bar (tqdm) on stderr.
    """
    from tqdm import tqdm

    from pmwm_pin.outputs.figures import efforts_figure, motor_torque_figure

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
            motor_torque_figure({r.name: (r.dynamics, r.design) for r in results
                                 if r.dynamics is not None}, tmp / "figures" / "motors.png")
        s = {**summary(results), "task": config.task.as_json()}
        write_atomic(tmp / "summary.json", _json(s))
        blocks = report_blocks(s, config)
        write_atomic(tmp / "report.md", rp.to_markdown(blocks))
        write_atomic(tmp / "report.html", rp.to_html(blocks, tmp, "PMWM design study"))
    return config.output.resolve() / "report.md"


def _json(data: dict) -> str:
    """``summary.json``'s text; a non-finite number is an error (JSON has none)."""
    from pmwm_pin.exceptions import NonFiniteResult
    from pmwm_pin.support.folders import json_text

    try:
        return json_text(data)
    except ValueError:
        raise NonFiniteResult("the study's summary") from None
