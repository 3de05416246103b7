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
# # A tour of pmwm_pin
#
# Regenerate a design case of the paper, look at it in meshcat, move the actuators and watch
# the three loops stay closed, and compare the three cases of Table I side by side.
# Units are SI (m, rad); frames follow `docs/conventions.md`.

# %%
import html

import numpy as np
from IPython.display import HTML, display

import pmwm_pin
from pmwm_pin.analysis import workspace as ws
from pmwm_pin.outputs import viz

robot = pmwm_pin.load("II")
print(f"design {robot.design.name}: {robot.model.nq} joints, "
      f"{len(robot.constraint_models)} loop closures, "
      f"closure residual at q0 {robot.closure_residual(robot.q0):.1e}")
assert robot.closure_residual(robot.q0) < 1e-10

# %% [markdown]
# ## The description of a design case
# The URDF comes from `description/pmwm.urdf.xacro` through xacro; its loops are declared in it.

# %%
design = pmwm_pin.Design.case("III", stroke=0.75)
xml = pmwm_pin.urdf(design)
loops = pmwm_pin.design.description.loop_closures(xml)
print(f"{len(xml):,} characters of URDF; loops: {[(lp.frame1, lp.frame2) for lp in loops]}")
assert [lp.frame2 for lp in loops] == ["platform_p1", "platform_p2", "platform_p3"]

# %% [markdown]
# ## In meshcat
# The viewer owns its meshcat server; the page below is a static copy of the scene.

# %%
viewer = viz.Viewer(robot)
print("live scene at", viewer.url)
viewer.show_closure_frames()
viewer.show_cylinder(1.3466)
display(HTML(f'<iframe srcdoc="{html.escape(viewer.static_html())}" '
             'width="100%" height="420" style="border:none"></iframe>'))

# %% [markdown]
# ## Move the actuators: the loops stay closed
# Forward kinematics (Newton on eq. 2, then closed forms) gives the whole configuration.

# %%
residuals = []
for length in np.linspace(1.15, 1.45, 7):
    fk = robot.forward_kinematics([length, 1.3, 1.3, 0.0, np.pi / 4, 0.0])
    viewer.display(fk.q)
    residuals.append(robot.closure_residual(fk.q))
    print(f"l1 = {length:.3f} m -> TCP {np.round(fk.pose.translation, 4)} m, "
          f"residual {residuals[-1]:.1e}")
assert max(residuals) < 1e-10

# %% [markdown]
# ## The three cases side by side

# %%
rows = []
for case in ("I", "II", "III"):
    r = pmwm_pin.load(case)
    fit = ws.desired_fit(r, collision=False)
    band = "–" if fit.depth_band is None else \
        f"{fit.depth_band[0] * 1e3:.0f}–{fit.depth_band[1] * 1e3:.0f} mm"
    rows.append((case, r.design.r_B, r.design.l_min, r.design.l_max, fit.meets, band))
    print(f"case {case}: r_B {r.design.r_B:.2f} m, legs {r.design.l_min:.2f}–"
          f"{r.design.l_max:.2f} m, meets the desired workspace: {fit.meets} ({band})")
assert [row[4] for row in rows] == [False, True, True]

# %%
viewer.close()
assert viewer.server_process.poll() is not None
