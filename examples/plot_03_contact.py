"""
Contact margins and ``check-stability``
=======================================

Will the robot slip or tip? The model's contact forces follow from the Newton–Euler balance of the whole robot:
three normal forces (left wheel, right wheel, caster), the wheels' friction demand μ_req and the zero-moment
point's margin inside the support triangle. Here the static picture of the paper scenario's pose, facing
straight uphill, against the slope angle.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs")) / "contact"
OUT.mkdir(parents=True, exist_ok=True)

robot = momaslope.load_robot("pioneer3dx-powercube4")
joints_deg = [0.0, -35.0, -50.0, 0.0]            # the paper scenario's arm pose: forward and low
slopes = np.arange(0.0, 50.5, 2.5)
normal, demand, margin = [], [], []
for slope in slopes:
    model = momaslope.SlopeModel(robot, slope_deg=slope)
    zeta = np.zeros(model.n_zeta)
    zeta[5:] = np.radians(joints_deg)
    state = model.contact_forces(zeta, np.zeros(model.n_q), np.zeros(model.n_q))   # at rest
    normal.append(state.normal)
    demand.append(state.friction_demand.max())
    margin.append(state.zmp_margin)
normal = np.array(normal)

fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
for column, label in enumerate(("left wheel", "right wheel", "caster")):
    axes[0].plot(slopes, normal[:, column], label=label)
axes[0].axhline(0.0, color="k", lw=0.8)
axes[0].set(xlabel="slope (°)", ylabel="N", title="normal forces")
axes[0].legend()
axes[1].plot(slopes, demand)
axes[1].axhline(0.8, color="C3", ls="--", label="μ = 0.8")
axes[1].set(xlabel="slope (°)", title="friction demand μ_req (worst wheel)", ylim=(0, 2))
axes[1].legend()
axes[2].plot(slopes, 1e3 * np.array(margin))
axes[2].axhline(0.0, color="k", lw=0.8)
axes[2].set(xlabel="slope (°)", ylabel="mm", title="ZMP margin (negative: tips)")
for axis in axes:
    axis.grid(alpha=0.3)
plt.show()

# %%
# The arm's pose decides it. On 30°, facing uphill: raising the arm lifts the centre of mass and moves the ZMP
# back onto the caster, which takes load the wheels need for grip; reaching forward and low loads the wheels
# but brings the caster near lift-off.

poses = {"forward and low (paper)": [0, -35, -50, 0], "stretched forward": [0, 0, 0, 0],
         "raised (first paper trajectory)": [0, 30, 30, 180], "raised further": [0, 60, -60, 0],
         "straight up": [0, 90, 0, 0]}
model = momaslope.SlopeModel(robot, slope_deg=30.0)
table = []
for label, pose in poses.items():
    zeta = np.zeros(model.n_zeta)
    zeta[5:] = np.radians(pose)
    state = model.contact_forces(zeta, np.zeros(model.n_q), np.zeros(model.n_q))
    table.append({"pose": label, "joints_deg": pose, "normal_n": state.normal.tolist(),
                  "friction_demand": float(state.friction_demand.max()), "zmp_margin_m": float(state.zmp_margin)})
    print(f"{label:32s} N = {np.round(state.normal, 1)} N, μ_req = {state.friction_demand.max():.3f}, "
          f"ZMP margin {1e3 * state.zmp_margin:.1f} mm")
(OUT / "poses.json").write_text(json.dumps({"slope_deg": 30.0, "poses": table}, indent=2))

# %%
# On gentle slopes the caster lifts (the arm puts the centre of mass ahead of the axle, and it tips forwards
# over the axle); on steep ones the wheels need more friction than the ground has. ``check-stability`` gives
# the same static picture from the command line, with the range of slopes on which the pose stands; it exits 0
# when the robot stands at this slope and friction, 1 when it would tip or slip.

command = ["momaslope", "check-stability", "pioneer3dx-powercube4", "--slope", "30",
           "--joints", ",".join(f"{angle:g}" for angle in joints_deg)]
print("$", " ".join(command))
completed = subprocess.run([sys.executable, "-m", "momaslope.cli", *command[1:]], capture_output=True, text=True,
                           env={**os.environ, "COLUMNS": "110"})
print(completed.stdout)
print("exit status", completed.returncode)
