"""``pmwm identify``: the dynamic identification of the closed chain.

:mod:`.plan` writes an excitation trajectory (:mod:`pmwm_pin.analysis.excitation`);
:mod:`.fit` reads logs and writes the identified model
(:mod:`pmwm_pin.analysis.identification`).
"""

from pmwm_pin.tasks.identify.fit import read_log, write_fit
from pmwm_pin.tasks.identify.plan import write_plan

__all__ = ["read_log", "write_fit", "write_plan"]
