"""
A controller of your own
========================

Any object with ``name``, ``reset()``, ``get_state()``, ``set_state()``, ``evaluate(...)`` and ``compute(...)``
(the protocol :class:`momaslope.Controller`) runs on the robot: pass it to :func:`momaslope.run_scenario`, or name
it in a scenario file as a plugin so that ``momaslope run``, ``compare``, ``sweep`` and ``montecarlo`` run it.

Here a Cartesian impedance controller, the classic task-space PD with gravity compensation,
τ = J_cᵀ(K_p (x_d − x) + K_d (ẋ_d − ẋ)) + S̄ᵀG(ζ), at 1 kHz — the rate of a real robot's controller — on the
paper's slope and reference, next to the paper's ANFC at its 100 kHz. It uses the model of the robot (the pose,
J and the gravity vector of :class:`momaslope.SlopeModel`), which the paper's controllers do not need.
"""

import json
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import momaslope

OUT = Path(os.environ.get("MOMASLOPE_GALLERY_RUNS", "runs")) / "own-controller"
OUT.mkdir(parents=True, exist_ok=True)


# %%
# The controller, in a file of its own
# ------------------------------------
# A module with the class and a factory: the same file serves a run from Python and a scenario file.

CONTROLLER = '''
import numpy as np
import momaslope


class CartesianImpedance:
    """τ = J_cᵀ(K_p·(x_d − x) + K_d·(ẋ_d − ẋ)) + S̄ᵀG(ζ): no state, no adaptation."""

    name = "cartesian-impedance"

    def __init__(self, model, k_p, k_d):
        self.model, self.k_p, self.k_d = model, np.asarray(k_p, float), np.asarray(k_d, float)

    def reset(self):
        pass

    def get_state(self):
        return np.zeros(0)

    def set_state(self, state):
        pass

    def evaluate(self, t, zeta, qdot, reference, f_ext=None):
        model = self.model
        pose, jacobian = model.pose(zeta), model.jacobian(zeta)
        error = reference.pose - pose
        error[3:] = (error[3:] + np.pi) % (2 * np.pi) - np.pi          # Euler angles wrapped
        rate = reference.velocity - jacobian @ qdot
        gravity = model.null_space(zeta).T @ model.gravity(zeta)
        tau = jacobian.T @ (self.k_p * error + self.k_d * rate) + gravity
        return momaslope.ControlOutput(tau=tau, state_rate=np.zeros(0), signals={})

    def compute(self, t, zeta, qdot, reference, dt, f_ext=None):
        return self.evaluate(t, zeta, qdot, reference, f_ext)


# position gains for the end-effector's few kilograms, orientation gains for the wrist's small inertia:
# at 1 kHz the sampled loop must stay below the sampling limit of every task direction
GAINS = dict(k_p=[400, 400, 400, 2, 2, 2], k_d=[40, 40, 40, 0.1, 0.1, 0.1])


def make(setup):
    """The plugin factory: ``setup.plant`` is the controller's model of the robot."""
    return CartesianImpedance(setup.plant, **GAINS)
'''
(OUT / "impedance.py").write_text(CONTROLLER)
sys.path.insert(0, str(OUT))
from impedance import GAINS, CartesianImpedance  # noqa: E402

# %%
# One run from Python
# -------------------
# The object replaces the scenario's controller; the plant, the reference and the disturbances are the
# scenario's. It runs on the Python loop (the compiled loop needs a compiled law) over the compiled plant.

scenario = momaslope.load_scenario("paper", overrides=[
    "duration_s=0.6", "integration.control_period_s=1e-3", "integration.substeps=10",
    "integration.reference_step_s=0"])
model = momaslope.SlopeModel(momaslope.load_robot(scenario.robot), scenario.slope_deg)
ours = CartesianImpedance(model, **GAINS)
mine = momaslope.run_scenario(scenario, controller=ours)
print(mine.status, "on the", mine.metadata["engine"], "loop:", mine.metadata["engine_reason"])

paper_anfc = momaslope.run_scenario(momaslope.load_scenario("paper", overrides=["duration_s=0.6"]))

# %%
# From a scenario file: the plugin controller
# -------------------------------------------
# ``FACTORY(setup)`` gets what the build step resolved (``setup.plant`` is the controller's model of the robot,
# ``setup.scenario`` the resolved scenario) and returns the controller. The file runs from the command line as
# ``momaslope run own.toml`` (and in ``compare``, ``sweep``, ``montecarlo``); here from Python, the same run.

(OUT / "own.toml").write_text(
    'base = "paper"\n'
    'name = "own"\n'
    "duration_s = 0.6\n\n"
    "[integration]\n"
    "control_period_s = 1e-3\n"
    "substeps = 10\n"
    "reference_step_s = 0\n\n"
    "[controller]\n"
    'name = "plugin"\n'
    'plugin = "impedance.py:make"\n')
print((OUT / "own.toml").read_text())
from_file = momaslope.run_scenario(momaslope.load_scenario(OUT / "own.toml"))
assert np.array_equal(from_file.get("error"), mine.get("error"))   # the same controller, the same run

# %%
# The two side by side
# --------------------

fig, axis = plt.subplots(figsize=(7, 3.4), layout="constrained")
for result, label in ((paper_anfc, "paper's ANFC, 100 kHz"), (mine, "Cartesian impedance, 1 kHz")):
    error = 1e3 * np.linalg.norm(result.get("error")[:, :3], axis=1)
    axis.plot(result.time, error, label=label)
axis.set_xlabel("time (s)")
axis.set_ylabel("‖position error‖ (mm)")
axis.set_yscale("log")
axis.legend()
axis.grid(alpha=0.3)
plt.show()

for result, label in ((paper_anfc, "ANFC"), (mine, "impedance")):
    error = 1e3 * np.linalg.norm(result.get("error")[:, :3], axis=1)
    print(f"{label:10s} RMS position error {np.sqrt(np.mean(error ** 2)):.3f} mm, "
          f"max |e_φ,θ,ψ| {np.degrees(np.abs(result.get('error')[:, 3:]).max()):.3f}°")
summary = {label: float(np.sqrt(np.mean(np.sum(result.get("error")[:, :3] ** 2, axis=1))) * 1e3)
           for result, label in ((paper_anfc, "anfc"), (mine, "impedance"))}
(OUT / "rms_position_error_mm.json").write_text(json.dumps(summary, indent=2))
