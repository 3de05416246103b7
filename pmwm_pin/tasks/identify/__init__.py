"""``pmwm identify``: the dynamic identification of the closed chain.

:mod:`.plan` writes an excitation trajectory (:mod:`pmwm_pin.analysis.excitation`).
"""

from pmwm_pin.tasks.identify.plan import write_plan

__all__ = ["write_plan"]
