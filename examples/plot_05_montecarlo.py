"""
Monte Carlo over seeds
======================

``momaslope.montecarlo`` runs every controller × seed (each seed a new draw of the noise torques), writes one
row per run to ``runs.csv`` and per-group statistics (mean, standard deviation, quantiles of every metric) to
``montecarlo.csv`` and ``montecarlo.json``. ``client=None`` runs them here, one after the other; give it a
``distributed.Client`` (``momaslope.open_client``) to run them on a cluster. Three seeds and 0.5 s runs keep
this page quick.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))

scenario = momaslope.load_scenario("paper", overrides=["duration_s=0.5", "disturbances.noise.power=1e-3"])
batch = momaslope.montecarlo(scenario, [1, 2, 3], OUT / "montecarlo", controllers=["anfc", "pid"], client=None,
                             figures=False)
for group in batch.groups:
    print(f"{group['controller']:5s} {group['runs']} runs: RMS position error "
          f"{group['rms_position_error_mm_mean']:.4f} ± {group['rms_position_error_mm_std']:.4f} mm, "
          f"RMS torque {group['rms_torque_nm_mean']:.3f} N·m")

# %%
# Box plots across the seeds, one box per controller (the batch's ``runs`` rows hold every run's metrics).

names = [group["controller"] for group in batch.groups]
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
for axis, metric, label in ((axes[0], "rms_position_error_mm", "RMS position error (mm)"),
                            (axes[1], "rms_torque_nm", "RMS torque (N·m)")):
    data = [[run[metric] for run in batch.runs if run["controller"] == name] for name in names]
    axis.boxplot(data, tick_labels=names)
    axis.set(title=label)
    axis.grid(alpha=0.3)
axes[0].set_yscale("log")
plt.show()
