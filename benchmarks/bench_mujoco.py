"""Speed of the MuJoCo plant (issue 10), recorded in benchmarks/results/bench_mujoco.txt.

Run: `.venv/bin/python benchmarks/bench_mujoco.py [--duration S]`.

Measures µs per MuJoCo step of the contact model (Newton solver, elliptic cones, noslip), per reading of
ζ, q̇ and the wheel slip, per Python ANFC `compute`, and the wall time and real-time factor of the paper
scenario on the MuJoCo plant for --duration simulated seconds (default 0.5), against the model plant.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import header, record  # noqa: E402

from momaslope.mujoco.robot import SETTLE_S, MujocoRobot  # noqa: E402
from momaslope.sim.run import build_run, run_scenario  # noqa: E402
from momaslope.sim.scenario import load_scenario  # noqa: E402


def median_us(function, *, batches=20, batch=200) -> float:
    function()
    times = []
    for _ in range(batches):
        start = time.perf_counter()
        for _ in range(batch):
            function()
        times.append((time.perf_counter() - start) / batch)
    return 1e6 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration", type=float, default=0.5)
    args = parser.parse_args()
    load = os.getloadavg()[0]
    scenario = load_scenario("paper", overrides=["ground.friction=1.0"])
    setup = build_run(scenario)
    robot = MujocoRobot(setup.robot, scenario.slope_deg, friction=1.0, timestep=scenario.integration.control_period_s)
    robot.set_state(setup.zeta0, setup.qdot0)
    tau = setup.plant.null_space(setup.zeta0).T @ setup.plant.gravity(setup.zeta0)
    robot.settle(SETTLE_S, tau)
    step = median_us(lambda: robot.step(tau, np.zeros(6)))
    measure = median_us(lambda: (robot.measure(), robot.wheel_slip_speeds()))
    zeta, qdot = robot.measure()
    reference = setup.reference(0.0)
    control = median_us(lambda: setup.controller.evaluate(0.0, zeta, qdot, reference), batch=50)
    lines = [header("bench_mujoco"), "",
             f"MuJoCo step (contact model, 10 µs, Newton + noslip)   {step:8.1f} µs",
             f"read ζ, q̇ and the wheel slip                          {measure:8.1f} µs",
             f"ANFC evaluate from Python (N_r = 200)                 {control:8.1f} µs", ""]
    for plant in ("model", "mujoco"):
        run = load_scenario("paper", overrides=["ground.friction=1.0", f"duration_s={args.duration!r}",
                                                f'integration.plant="{plant}"'])
        result = run_scenario(run)
        lines.append(f"paper, {args.duration:g} s on the {plant:6s} plant: wall {result.wall_time_s:7.2f} s, "
                     f"real-time factor {result.real_time_factor:.4f} ({result.metadata['engine']} loop)")
    path = record("bench_mujoco.txt", "\n".join(lines) + f"\n(load average at start {load:.2f})")
    print(path.read_text())


if __name__ == "__main__":
    main()
