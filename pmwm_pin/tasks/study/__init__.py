"""The design study of the paper's section 4: ``pmwm study``, the project's main job.

For each design (default: the three cases of Table I): the URDF, the workspace and the
desired-workspace test (Fig. 3), the screw motion with the working load (Fig. 4: actuator forces
and wrist torques; Fig. 5: spherical, universal and central-axis joints), and the choice of
design parameters (Table II) derived from them, printed beside the paper's.

Output folder (default ``study/``), written as a whole: built in a temporary folder beside it
and swapped in at the end, so an interrupted or failed study leaves the previous one intact.
``report.md`` and ``report.html`` (figures embedded) carry the numbers of ``summary.json``.

The package: :mod:`.config` (the settings), :mod:`.run` (computing each design and
building the folder), :mod:`.summary` (``summary.json`` and the verdict), :mod:`.claims`
(the paper's statements beside the measurements), :mod:`.blocks` (the report's blocks;
:mod:`pmwm_pin.outputs.report` renders them as Markdown and HTML).
"""

from pmwm_pin.tasks.study.blocks import report_blocks
from pmwm_pin.tasks.study.claims import PAPER_PERCENT_LESS, PAPER_RANGES_DEG, PAPER_TABLE_II, claims
from pmwm_pin.tasks.study.config import StudyConfig
from pmwm_pin.tasks.study.run import STAGES, run_case, run_study
from pmwm_pin.tasks.study.summary import CaseResult, first_screen, select, summary

__all__ = ["PAPER_PERCENT_LESS", "PAPER_RANGES_DEG", "PAPER_TABLE_II", "STAGES", "CaseResult",
           "StudyConfig", "claims", "first_screen", "report_blocks", "run_case", "run_study",
           "select", "summary"]
