"""``pmwm calibrate``: the geometric calibration of the closed chain.

:mod:`.plan` writes measurement poses chosen for observability
(:mod:`pmwm_pin.analysis.measurement`); :mod:`.fit` reads measured TCP positions and writes
the calibrated machine (:mod:`pmwm_pin.analysis.calibration`).
"""

from pmwm_pin.tasks.calibrate.fit import read_measurements, write_fit
from pmwm_pin.tasks.calibrate.plan import write_plan

__all__ = ["read_measurements", "write_fit", "write_plan"]
