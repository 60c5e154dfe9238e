"""
The MuJoCo cross-check
======================

``momaslope.crosscheck`` runs one scenario on both plants — the integrated model (wheels that never slip, a
platform that never leaves the slope) and MuJoCo (a free platform with friction contacts, built from the robot
file, not from the Pinocchio model) — and writes both run folders and ``crosscheck.json``. Here the first
0.5 s of the paper scenario (MuJoCo steps at the model's 10 µs, in the compiled MuJoCo loop).
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import momaslope
from momaslope.sim.log_layout import CONTACT_NORMAL, MUJOCO_CONTACTS, MUJOCO_NORMAL

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))

scenario = momaslope.load_scenario("paper", overrides=["duration_s=0.5"])
report = momaslope.crosscheck(scenario, OUT / "crosscheck", figures=False)
summary = report.summary
print(f"RMS difference of the end-effector paths: {summary['rms_path_difference_mm']:.3g} mm")
print("RMS normal-force difference, the model at MuJoCo's state (N):", summary["rms_normal_force_difference_n"])
for plant in ("model", "mujoco"):
    print(f"{plant:7s} status {summary[plant]['status']}, RMS position error "
          f"{summary[plant]['rms_position_error_mm']:.3g} mm")

# %%
# The position error on both plants, and the normal forces: MuJoCo's contact forces against the model's
# Newton–Euler contact forces (left, right, caster).

model_columns, mujoco_columns = report.model.result.columns, report.mujoco.result.columns
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
for columns, label in ((model_columns, "model"), (mujoco_columns, "MuJoCo")):
    error = np.linalg.norm(np.column_stack([columns[f"e_p_{axis}"] for axis in "xyz"]), axis=1)
    left.plot(1e3 * columns["t"], 1e3 * error, label=label)
left.set(xlabel="t (ms)", ylabel="‖e_p‖ (mm)", title="position error")
left.legend()
for index, (model_name, mujoco_name, contact) in enumerate(zip(CONTACT_NORMAL, MUJOCO_NORMAL, MUJOCO_CONTACTS)):
    right.plot(1e3 * model_columns["t"], model_columns[model_name], color=f"C{index}", label=f"{contact}, model")
    right.plot(1e3 * mujoco_columns["t"], mujoco_columns[mujoco_name], color=f"C{index}", ls="--",
               label=f"{contact}, MuJoCo")
right.set(xlabel="t (ms)", ylabel="N", title="normal forces")
right.legend(ncols=3, fontsize=8)
for axis in (left, right):
    axis.grid(alpha=0.3)
plt.show()
