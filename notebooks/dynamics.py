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
# # Dynamics: the paper's future work
#
# "In future, we will study on the optimal design and dynamic analysis included gravity,
# inertial loads and payloads." Here: the inverse dynamics of the closed chain along the screw
# motion at a feed rate, split into gravity, inertia, payload and process; then a free fall
# with the motors off, and computed-torque tracking, simulated with the loops kept closed.

# %%
import numpy as np
from IPython.display import Image, display

import pmwm_pin
from pmwm_pin.analysis import control, screw
from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.analysis.references import Screw
from pmwm_pin.model import drives
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.outputs import figures

robot = pmwm_pin.load("II")
depth = pmwm_pin.analysis.workspace.desired_fit(robot, collision=False).working_depth
payload = dyn.Payload(mass=5.0, com=(0.0, 0.0, 0.05))
d = screw.screw_dynamics(robot, depth, feed=0.1, payload=payload, samples=121)
for name, part in d.parts().items():
    print(f"{name:9s} peak leg force {np.abs(part[:, :3]).max():9.1f} N")
print(f"total     peak leg force {np.abs(d.total[:, :3]).max():9.1f} N")
assert np.allclose(sum(d.parts().values()), d.total, atol=1e-6)

# %%
path = figures.dynamics_figure(d, "dynamics_II.png", name="II")
display(Image(filename=str(path)))

# %% [markdown]
# ## Free fall with the motors off
# RK4 (1 ms) with a projection onto the loop constraints after every step.

# %%
sim = dyn.simulate(robot, robot.q0, np.zeros(robot.model.nv), duration=0.2, dt=1e-3)
print(f"energy error {np.abs(sim.energy - sim.energy[0]).max():.2e} J, "
      f"largest drift removed {sim.drift.max():.1e}")
assert np.abs(sim.energy - sim.energy[0]).max() < 1e-6

# %% [markdown]
# ## Computed-torque tracking of the screw motion
# The law of `pmwm simulate` evaluated continuously (at every RK4 stage), on the mechanism
# with its rotors; the sampled loop in Pinocchio and MuJoCo is `pmwm simulate`'s
# (docs/simulation.md).

# %%
ref = Screw(robot, depth, feed=0.1, force=0.0)
law = control.Controller(robot, "computed-torque", control.Gains(bandwidth=3.0), ref)
q0, v0 = ref.start()
run = dyn.simulate(robot, q0, v0, duration=0.2, dt=2e-3, efforts=law,
                   armature=drives.reflected_inertias(robot.design))
desired = ref.sampled(run.t)[0]
error = np.abs(robot.joints_from_q(run.q)[:, ACTUATED_COLUMNS] - desired).max()
print(f"largest tracking error over {run.t[-1]:.1f} s: {error:.1e}")
assert error < 1e-8
