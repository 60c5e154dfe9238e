"""
The paper's run and Fig. 4
==========================

The paper's simulation (Liu & Li, section 4): the builtin robot on a 30° slope, the ANFC with the gains of
eq. (24), seeded noise torques on all six actuators and a 20 N force along X_B at the end-effector from
t = 2 s, which the controller does not measure. Here only its first 2.5 s, with the cheaper semi-implicit Euler
integrator, so that the page builds quickly; ``momaslope run paper`` runs the whole 12 s and writes all six
panels of Fig. 4.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))  # where the run folders go

scenario = momaslope.load_scenario("paper", overrides=["duration_s=2.5",
                                                       'integration.method="semi-implicit-euler"'])
report = momaslope.run_to_folder(scenario, OUT / "paper-short", figures=False)
metrics = report.metrics
print(f"status {metrics['status']}, {metrics['simulated_s']} s simulated in {metrics['wall_time_s']:.2f} s "
      f"(real-time factor {metrics['real_time_factor']:.2f})")
print(f"RMS / max position error {metrics['rms_position_error_mm']:.4f} / {metrics['max_position_error_mm']:.4f} mm")
print(f"error at the force step {metrics['position_error_at_force_step_mm']:.4f} mm, "
      f"peak after it {metrics['peak_position_error_after_force_mm']:.4f} mm")

# %%
# Fig. 4(c) and (d): the position and Euler-angle errors, from the logged columns (``timeseries.csv`` holds
# the same). The grey line is the force step.

columns = report.result.columns
t = columns["t"]
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
for axis, label in zip("xyz", ("e_x", "e_y", "e_z")):
    top.plot(t, 1e3 * columns[f"e_p_{axis}"], label=label)
top.set(ylabel="position error (mm)", title="Fig. 4(c): position error")
for angle, label in (("phi", "e_φ"), ("theta", "e_θ"), ("psi", "e_ψ")):
    bottom.plot(t, np.degrees(columns[f"e_euler_{angle}"]), label=label)
bottom.set(xlabel="t (s)", ylabel="Euler-angle error (°)", title="Fig. 4(d): Euler-angle error")
for axis in (top, bottom):
    axis.axvline(scenario.disturbances.force.start_s, color="0.6", lw=1)
    axis.legend(loc="upper left", ncols=3)
    axis.grid(alpha=0.3)
plt.show()

# %%
# The torques and the adaptive estimate ĝ of the task-space force (eq. 17) on the position rows: the
# neural-fuzzy system starts from the exact-model prior of the ``paper`` scenario
# (``controller.anfc.initialization = "experience"``).

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
for name in ("L", "R", "1", "2", "3", "4"):
    left.plot(t, columns[f"tau_{name}"], label=f"τ_{name}")
left.set(xlabel="t (s)", ylabel="N·m", title="actuator torques")
left.legend(ncols=3, fontsize=8)
for k, label in enumerate(("ĝ_x", "ĝ_y", "ĝ_z")):
    right.plot(t, columns[f"ctrl_g_hat_{k}"], label=label)
right.set(xlabel="t (s)", ylabel="N", title="ĝ, position rows")
right.legend()
for axis in (left, right):
    axis.grid(alpha=0.3)
plt.show()
