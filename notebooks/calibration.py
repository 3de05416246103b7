# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Calibration: the model of the machine as built
#
# A PMWM as built is a few tenths of a millimetre off its drawing at every joint centre, and
# about a millimetre off at the tool. Here a simulated machine with known errors is measured
# at planned poses (as a laser tracker would, 10 µm of noise), calibrated, and commanded
# through the calibrated model. `pmwm calibrate plan` and `fit` do the same from the shell
# (docs/calibration.md).

# %%
import numpy as np
from IPython.display import Image, display

import pmwm_pin
from pmwm_pin.analysis import calibration as cal
from pmwm_pin.analysis import measurement as ms
from pmwm_pin.design.calibration import NAMES, UNITS, Calibration
from pmwm_pin.model.joints import ACTUATED_COLUMNS

robot = pmwm_pin.load("II", q0="reference")
rng = np.random.default_rng(1)
truth = np.where(np.array(UNITS) == "m", rng.normal(0, 3e-4, len(NAMES)),
                 rng.normal(0, 1e-3, len(NAMES)))  # the machine as built (unknown to us)

# %% [markdown]
# ## Where to measure
# 30 poses chosen for the observability index O1 among feasible, collision-free candidates;
# what TCP positions cannot identify is named.

# %%
plan = ms.plan(robot, 30)
ident = plan.identifiability
print(f"O1 {ident.observability:.3f} (random poses {plan.random.observability:.3f}), "
      f"condition number {ident.condition_number:.3g}")
for line in ident.combinations:
    print("  not identifiable:", line)

# %% [markdown]
# ## Measure and fit

# %%
measured = cal.tcp(robot.design, truth, plan.a).positions
measured += rng.normal(0, 1e-5, measured.shape)
found = cal.fit(robot.design, plan.a, measured)
kept = list(found.identifiability.identified)
z = (found.calibration.vector - truth)[kept] / found.std[kept]
print(f"residual σ {found.noise * 1e6:.1f} µm; {np.mean(np.abs(z) < 1):.0%} of the "
      f"parameters within 1σ of the truth, all within {np.abs(z).max():.1f}σ")
assert (np.abs(z) < 3).all()

# %% [markdown]
# ## Compensation
# The calibrated robot's IK gives the encoder readings; run on the real machine, they put the
# tool where it was asked.

# %%
built = pmwm_pin.model.core.PmwmModel(robot.design, calibration=found.calibration)
held = ms.candidates(robot, 1000, rng)
targets = robot.forward_kinematics_batch(held)  # poses asked for
commands = pmwm_pin.model.kinematics.inverse_batch(built.geometry, targets.positions,
                                                   targets.rotations, held)
reached = cal.tcp(robot.design, truth, commands.joints[:, ACTUATED_COLUMNS]).positions
plain = cal.tcp(robot.design, truth, held).positions
print(f"TCP error over {len(held)} poses: drawing {cal.rms(plain - targets.positions) * 1e6:.0f}"
      f" µm, calibrated {cal.rms(reached - targets.positions) * 1e6:.1f} µm")
assert cal.rms(reached - targets.positions) < 3e-5

# %%
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(8, 3.5))
for label, pts in (("drawing", plain), ("calibrated", reached)):
    ax.semilogy(np.linalg.norm(pts - targets.positions, axis=1) * 1e6, ".", label=label)
ax.set_xlabel("pose")
ax.set_ylabel("|TCP error| [µm]")
ax.legend()
ax.grid(alpha=0.3, which="both")
fig.tight_layout()
fig.savefig("compensation.png", dpi=100)
display(Image(filename="compensation.png"))
print(Calibration.from_vector(found.calibration.vector).xacro_args(robot.design)["leg1_base"])
