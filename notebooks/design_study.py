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
# # The design study of the paper
#
# Workspace, singularities and self-collision for the three cases of Table I, the desired
# 600 × 400 mm cylinder, and the loads of the screw motion under the 10 kN push: the content of
# `pmwm study`, here with a coarser resolution so that it runs in a few seconds.

# %%
import json
import tempfile
from pathlib import Path

import numpy as np
from IPython.display import Image, display

from pmwm_pin.tasks.study import StudyConfig, run_study

out = Path(tempfile.mkdtemp()) / "study"
config = StudyConfig.from_mapping({"output": out, "samples": 121, "resolution": 0.002,
                                   "sweep_spacing": 0.04, "figure_spacing": 0.015})
report = run_study(config, progress=False)
summary = json.loads((out / "summary.json").read_text())
print("report:", report)

# %% [markdown]
# ## Desired workspace (Fig. 3)

# %%
for name, case in summary["cases"].items():
    band = case["depth_band"]
    print(f"case {name}: meets {case['meets_desired_workspace']}, depth band "
          f"{'–' if band is None else [round(b, 4) for b in band]} m, workspace volume "
          f"{case['workspace_volume']:.3f} m³")
assert [c["meets_desired_workspace"] for c in summary["cases"].values()] == [False, True, True]
display(Image(filename=str(out / "figures" / "workspace_II.png")))

# %% [markdown]
# ## Loads along the screw motion (Fig. 4) and joint motions (Fig. 5)

# %%
for name in ("II", "III"):
    m = summary["cases"][name]["screw_motion"]
    print(f"case {name}: peak leg force {m['peak_leg_force'] / 1e3:.2f} kN, RMS "
          f"{m['rms_leg_force'] / 1e3:.2f} kN, peak spherical joint "
          f"{np.degrees(m['peak_abs_angle']['spherical']):.1f}°")
less = summary["comparison"]["II_vs_III_peak_leg_force_percent_less"]
print(f"case II needs {less:.1f} % less peak leg force than case III (paper: 24 %)")
assert less > 0
display(Image(filename=str(out / "figures" / "efforts.png")))
display(Image(filename=str(out / "figures" / "joints_II.png")))
