"""Machining programs on the robot: RS274NGC (through LinuxCNC's ``rs274``) or CAM points.

:mod:`.interpreter` runs LinuxCNC's interpreter on the copy :mod:`.marking` makes, into
canonical calls tied to their lines; :mod:`.canon` is LinuxCNC's canonical layer for them
(offsets, units, feeds, dwells, what is refused) and :mod:`.spline` its G5, G5.1 and G5.2;
:mod:`.toolpath` discretises them (or a CSV of CAM points) in the workpiece frame {P};
:mod:`.analysis` places the part, solves every point and checks it; :mod:`.timing` builds
the time law (:mod:`.law`) under every limit and :mod:`.slow` says where it is slower than
programmed; :mod:`.results` writes the results (:mod:`.figures` on request).
"""

from pmwm_pin.tasks.nc.analysis import NcResult, analyse
from pmwm_pin.tasks.nc.interpreter import InterpreterMissing, canonical, find_rs274
from pmwm_pin.tasks.nc.results import write_results
from pmwm_pin.tasks.nc.sources import from_csv, load_path
from pmwm_pin.tasks.nc.toolpath import ToolPath, from_calls

__all__ = ["InterpreterMissing", "NcResult", "ToolPath", "analyse", "canonical", "find_rs274",
           "from_calls", "from_csv", "load_path", "write_results"]
