"""
A slope sweep
=============

``momaslope.sweep`` runs one scenario for every combination of some keys' values (here the slope) and returns
one row per run; it also writes ``sweep.csv``, ``sweep.json`` and ``sweep.png``. The contact picture of a run
does not depend on μ — only the verdict does — so one sweep tells on which slopes the paper's motion keeps all
three contacts loaded and which friction the wheels need. Short runs (1.5 s) and the semi-implicit Euler
integrator keep it quick; ``momaslope sweep paper --vary slope_deg=10..40:5`` runs the whole 12 s.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))

scenario = momaslope.load_scenario("paper", overrides=["duration_s=1.5", 'integration.method="semi-implicit-euler"'])
slopes = [20.0, 25.0, 30.0, 35.0]
rows = momaslope.sweep(scenario, {"slope_deg": slopes}, OUT / "sweep", client=None, figures=False)
for row in rows:
    print(f"{row['slope_deg']:4.0f}°  {row['status']:9s}  RMS error {row['rms_position_error_mm']:.3f} mm   "
          f"min normal force {row['worst_normal_force_n']:7.2f} N   max μ_req {row['worst_friction_demand']:.3f}")

# %%
# The worst normal force (over the three contacts) and the worst friction demand (over the two wheels) of
# each run, against the slope.

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
left.plot(slopes, [row["worst_normal_force_n"] for row in rows], "o-")
left.axhline(0.0, color="k", lw=0.8)
left.set(xlabel="slope (°)", ylabel="N", title="smallest normal force over the run")
right.plot(slopes, [row["worst_friction_demand"] for row in rows], "o-")
for mu in (0.6, 0.8, 1.0):
    right.axhline(mu, ls="--", lw=1, color="0.5")
    right.annotate(f"μ = {mu}", (slopes[0], mu), textcoords="offset points", xytext=(2, 3), fontsize=8)
right.set(xlabel="slope (°)", title="largest friction demand μ_req over the run")
for axis in (left, right):
    axis.grid(alpha=0.3)
plt.show()
