"""
The learning curve
==================

Does the ANFC learn without a model? ``paper-learned`` starts its neural-fuzzy system from zero weights, with
the rules laid out along the reference and χ = [x_d, ẋ_d, ẍ_d]; ``momaslope.learning_trials`` repeats the run,
each trial starting its NFS from the parameters the previous one ended with (everything else — the state, the
noise draw — from the scenario). Here three short trials of 1 s (the standstill before the force step);
``momaslope learn paper-learned --trials 8 --set duration_s=4`` measures the real curve.
"""

import json
import os
from pathlib import Path

import matplotlib.pyplot as plt

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs")) / "learning"
OUT.mkdir(parents=True, exist_ok=True)

scenario = momaslope.load_scenario("paper-learned", overrides=["duration_s=1"])
records = momaslope.learning_trials(scenario, 3)
for record in records:
    print(f"trial {record.trial}: RMS position error {record.metrics['rms_position_error_mm']:.3f} mm, "
          f"RMS |ĝ − g| {record.metrics['rms_g_error']:.2f}")

# the same scenario with the baselines, for their levels (same duration and noise draw)
levels = {}
for name in ("pid", "computed-torque"):
    report = momaslope.run_to_folder(scenario.with_({"controller.name": name}), OUT / name, figures=False)
    levels[name] = report.metrics["rms_position_error_mm"]
print("levels:", {name: round(value, 4) for name, value in levels.items()})

# the numbers the "Does the ANFC learn?" page shows, read back from this file
(OUT / "learning.json").write_text(json.dumps(
    {"trials": [{"trial": record.trial, **{key: record.metrics[key] for key in
                 ("rms_position_error_mm", "max_position_error_mm", "rms_g_error")}} for record in records],
     "levels": levels, "duration_s": scenario.duration_s}, indent=2))

# %%
# The first trial learns gravity during the standstill; the next ones start from what it learned.

fig, axis = plt.subplots(figsize=(7, 3.8), layout="constrained")
trials = [record.trial for record in records]
axis.semilogy(trials, [record.metrics["rms_position_error_mm"] for record in records], "o-", label="ANFC, paper-learned")
axis.axhline(levels["pid"], color="C3", ls="--", label="task-space PID")
axis.axhline(levels["computed-torque"], color="C2", ls="--", label="computed torque, exact model")
axis.set(xlabel="trial", ylabel="RMS position error (mm)", xticks=trials, title="learning across trials")
axis.legend()
axis.grid(alpha=0.3, which="both")
plt.show()
