"""
The 3-D animation
=================

``momaslope.animate_run`` turns a run folder into ``animation.html``: one self-contained file (meshcat's
three.js viewer, the scene and the frames inlined) that opens from disk in a browser, offline. Below, the first
3 s of the paper scenario — the robot standing on the 30° slope, the 20 N force arrow from t = 2 s, the normal
forces and the support triangle coloured by the ZMP margin. Drag to orbit, scroll to zoom.
"""

# sphinx_gallery_thumbnail_path = "animation.png"

import os
import shutil
from pathlib import Path

import matplotlib.pyplot as plt

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs"))
SITE = Path(os.environ.get("MOMASLOPE_GALLERY_EXTRA", "runs"))  # files copied into the built site

scenario = momaslope.load_scenario("paper", overrides=["duration_s=3", 'integration.method="semi-implicit-euler"'])
report = momaslope.run_to_folder(scenario, OUT / "animated", figures=False)
page = momaslope.animate_run(report.folder, fps=20)
print(f"{page.name}: {page.stat().st_size / 1e6:.2f} MB")
(SITE / "animations").mkdir(parents=True, exist_ok=True)
shutil.copy(page, SITE / "animations" / "paper.html")

# %%
# .. raw:: html
#
#    <iframe class="animation-frame" src="../animations/paper.html?t=2.5&play=0"
#            title="animation of the paper run"></iframe>
#
# The same run seen from above: the end-effector's path and the reference, from the logged columns.

columns = report.result.columns
fig, axis = plt.subplots(figsize=(6, 3.6), layout="constrained")
axis.plot(columns["p_x_d"], columns["p_y_d"], color="C2", lw=3, alpha=0.5, label="reference")
axis.plot(columns["p_x"], columns["p_y"], color="C1", label="end-effector")
axis.set(xlabel="p_x (m)", ylabel="p_y (m)", title="end-effector path in frame B", aspect="equal")
axis.legend()
axis.grid(alpha=0.3)
plt.show()
