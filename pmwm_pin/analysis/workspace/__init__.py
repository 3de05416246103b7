"""Positional workspace of the platform centre O3, singularity loci and the desired workspace.

The paper's section 3.3 and Fig. 3. A point is the platform centre O3 in {0} [m]; the
platform orientation follows from it (the central axis points at O3) and the tool is held at
the working orientation R06 = Ry(45°), so every joint of the closed chain, wrist included, is
a function of the point. The modules, each on the one below it:

- :mod:`.measures`: the constraints of a point and their first-order distances (clearance);
- :mod:`.sweep` and :mod:`.sections`: the two independent routes to the workspace, a dense
  grid and Gosselin's sections by rays;
- :mod:`.cylinder`: whether the desired cylinder fits at one centre depth (certified cells);
- :mod:`.band`: the search for the bands of centre depths, on checkers given to it;
- :mod:`.desired`: the desired fit of a design, its working depth and placement;
- :mod:`.singular`: the singularity measures over the desired cylinder and the sweep;
- :mod:`.overview`: the workspace figures of one design as a JSON-ready dict.
"""

from pmwm_pin.analysis.workspace.cylinder import (
    COLLISION_CELL,
    SAFETY,
    CylinderCheck,
    check_cylinder,
)
from pmwm_pin.analysis.workspace.desired import (
    DesiredFit,
    desired_fit,
    working_depth,
    working_placement,
)
from pmwm_pin.analysis.workspace.measures import (
    COLLISION,
    CONSTRAINTS,
    FD_STEP,
    Evaluation,
    Problem,
    evaluate,
    feasibility,
    point_measures,
    raw_margins,
    sigma_min_3x3,
)
from pmwm_pin.analysis.workspace.overview import workspace_report
from pmwm_pin.analysis.workspace.screen import prescreen
from pmwm_pin.analysis.workspace.sections import Section, sections, volume_from_sections
from pmwm_pin.analysis.workspace.singular import SingularityReport, singularity_report
from pmwm_pin.analysis.workspace.sweep import (
    MAX_SWEEP_POINTS,
    Sweep,
    candidate_box,
    grid_points,
    sweep,
    sweep_axes,
)

__all__ = [
    "COLLISION", "COLLISION_CELL", "CONSTRAINTS", "FD_STEP", "MAX_SWEEP_POINTS", "SAFETY",
    "CylinderCheck", "DesiredFit", "Evaluation", "Problem", "Section",
    "Sweep", "candidate_box", "check_cylinder", "desired_fit", "evaluate", "feasibility",
    "grid_points", "point_measures", "prescreen", "raw_margins", "sections",
    "SingularityReport", "sigma_min_3x3", "singularity_report", "sweep", "sweep_axes",
    "volume_from_sections", "working_depth", "working_placement", "workspace_report",
]
