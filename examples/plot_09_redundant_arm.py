"""
A redundant arm's null-space objective
======================================

``steep-redundant``: the six-joint ``pioneer3dx-powercube6`` on a 24° slope, close to tipping forwards over the
wheel axle. With n + 2 = 8 inputs for the six task coordinates, two freedoms are left: the self-motion, driven by
a null-space torque N(ζ)ᵀτ₀ that does not disturb the end-effector. Its objective raises the ZMP margin
(``controller.null_space.tip_gain``); with ``tip_gain = 0`` it only holds the reference's posture. The first
0.5 s of both, with the objective faded in over 0.15 s instead of the scenario's 0.5 s.
"""

import json
import os
from pathlib import Path

import matplotlib.pyplot as plt

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs")) / "redundant"

scenario = momaslope.load_scenario("steep-redundant", overrides=["duration_s=0.5", "controller.null_space.ramp_s=0.15"])
runs = {"on": scenario, "posture": scenario.with_({"controller.null_space.tip_gain": 0.0})}
reports = {name: momaslope.run_to_folder(item, OUT / name, figures=False) for name, item in runs.items()}
(OUT / "comparison.json").write_text(json.dumps({name: report.metrics for name, report in reports.items()}, indent=2))
for name, report in reports.items():
    metrics = report.metrics
    print(f"{name:8s} min ZMP margin {1e3 * metrics['min_zmp_margin_m']:.2f} mm, min caster load "
          f"{metrics['min_normal_force_n']['caster']:.2f} N, RMS position error {metrics['rms_position_error_mm']:.3f} mm")

# %%
# The ZMP margin and the caster's normal force over time: the objective moves the self-motion so that the
# zero-moment point stays further inside the support triangle.

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
for name, label in (("on", "objective on"), ("posture", "posture only")):
    columns = reports[name].result.columns
    left.plot(columns["t"], 1e3 * columns["zmp_margin_m"], label=label)
    right.plot(columns["t"], columns["normal_force_caster_n"], label=label)
left.set(xlabel="t (s)", ylabel="mm", title="ZMP margin")
right.set(xlabel="t (s)", ylabel="N", title="caster normal force")
for axis in (left, right):
    axis.legend()
    axis.grid(alpha=0.3)
plt.show()
