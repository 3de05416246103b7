"""``pmwm simulate``: the closed loop in Pinocchio or MuJoCo.

The run (:mod:`.run`), the engines (:mod:`.engines`) and what a run writes (:mod:`.results`).
"""

from pmwm_pin.tasks.simulate.results import write_results
from pmwm_pin.tasks.simulate.run import SimulationConfig, SimulationResult, simulate

__all__ = ["SimulationConfig", "SimulationResult", "simulate", "write_results"]
