"""
A URDF arm: the Kinova Jaco2
============================

The builtin robot ``pioneer3dx-kinova4`` is the Pioneer platform carrying a Kinova Jaco2 read from its URDF
(``example-robot-data``), joints 1, 2, 3 and 6 kept and 4, 5 locked, so that n + 2 = 6 and the task Jacobian is
square. The scenario ``kinova-slope`` climbs a 10° slope with the ANFC in the compiled loop; here its first
second.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))

robot = momaslope.load_robot("pioneer3dx-kinova4")
print(f"{robot.name}: {robot.n_joints} arm joints from {type(robot.arm).__name__}, {robot.total_mass:.2f} kg")
print("torque limits (N·m) [L, R, joints]:", robot.torque_limits)

scenario = momaslope.load_scenario("kinova-slope", overrides=["duration_s=1"])
report = momaslope.run_to_folder(scenario, OUT / "kinova-slope", figures=False)
metrics = report.metrics
print(f"{metrics['status']} on the {metrics['engine']} loop: RMS position error "
      f"{metrics['rms_position_error_mm']:.4f} mm, peak torque {metrics['peak_torque_nm']:.2f} N·m, "
      f"max cond(J) {metrics['max_jacobian_condition']:.1f}")

# %%
# The end-effector error and the joint torques.

columns = report.result.columns
t = columns["t"]
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
error = np.linalg.norm(np.column_stack([columns[f"e_p_{axis}"] for axis in "xyz"]), axis=1)
left.plot(t, 1e3 * error)
left.set(xlabel="t (s)", ylabel="mm", title="‖e_p‖")
for name in ["L", "R"] + [str(i) for i in range(1, robot.n_joints + 1)]:
    right.plot(t, columns[f"tau_{name}"], label=f"τ_{name}")
right.set(xlabel="t (s)", ylabel="N·m", title="torques")
right.legend(ncols=3, fontsize=8)
for axis in (left, right):
    axis.grid(alpha=0.3)
plt.show()
