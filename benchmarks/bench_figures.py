"""The eight figures of a run folder (``plot_all``: the seven of FIGURES and contact.png) for the paper's 12 s
run, timed; written to benchmarks/results/figures.json.

Run: `.venv/bin/python benchmarks/bench_figures.py [--result PICKLE] [--before REV] [--repeats N]`.

- ``--result PICKLE``: the paper run's Result, pickled; simulated (and saved there) when the file is missing,
  so repeated measurements need not rerun the 12 s simulation. Without it the run is simulated.
- ``--before REV``: also time ``analysis/plots.py`` as it was at git revision REV (loaded beside today's
  package, so it must import only names that still exist), alternating with today's code in each repeat.
- A second case, ``long_log``: the same log laid end to end ten times (a 120 s log at the same sampling), where
  the decimation for drawing is what keeps the figures' cost flat.

Each figure's time is the interval between consecutive PNGs being finished (their modification times, at the
kernel's clock tick, a few ms); the totals are wall and process CPU time. Each number is the minimum over the
repeats: the machine is shared, and the load average is recorded at the start and the end.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import RESULTS, commit, machine  # noqa: E402

from momaslope.analysis import plots  # noqa: E402
from momaslope.robot import load_robot  # noqa: E402
from momaslope.sim.result import Result  # noqa: E402
from momaslope.sim.run import run_scenario  # noqa: E402
from momaslope.sim.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "paper"


def paper_result(cache: Path | None) -> Result:
    """The paper run's Result: from ``cache`` if it exists, else simulated (and pickled to ``cache``)."""
    if cache is not None and cache.exists():
        with cache.open("rb") as file:
            return pickle.load(file)
    start = time.perf_counter()
    result = run_scenario(load_scenario(SCENARIO))
    print(f"simulated {SCENARIO} in {time.perf_counter() - start:.0f} s ({result.time.size} samples)", flush=True)
    if cache is not None:
        with cache.open("wb") as file:
            pickle.dump(result, file)
    return result


def laid_end_to_end(result: Result, times: int) -> Result:
    """The log repeated ``times`` times, each copy's time shifted past the previous one's end."""
    n, step = result.time.size, result.time[-1] - result.time[0] + (result.time[1] - result.time[0])
    columns = {name: np.tile(values, times) for name, values in result.columns.items()}
    columns["t"] = np.concatenate([result.time + k * step for k in range(times)])
    assert columns["t"].size == n * times
    return Result(columns=columns, status=result.status, failure=None, wall_time_s=result.wall_time_s,
                  simulated_s=result.simulated_s * times, settings=result.settings, layout=result.layout)


def plots_at(revision: str):
    """``momaslope.analysis.plots`` as it was at ``revision``, imported beside today's as a sibling module."""
    source = subprocess.run(["git", "show", f"{revision}:src/momaslope/analysis/plots.py"], capture_output=True,
                            text=True, check=True, cwd=ROOT).stdout
    folder = Path(tempfile.mkdtemp(prefix="plots-before-"))
    path = folder / "plots_before.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("momaslope.analysis._plots_before", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def time_figures(module, result: Result, out_dir: Path, options: dict) -> tuple[dict, float, float]:
    """({figure: s}, wall s, CPU s) of one ``module.plot_all`` call."""
    start_ns, wall, cpu = time.time_ns(), time.perf_counter(), time.process_time()
    paths = module.plot_all(result, out_dir, **options)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finished = [start_ns] + [path.stat().st_mtime_ns for path in paths]
    figures = {path.name: max(finished[k + 1] - finished[k], 0) * 1e-9 for k, path in enumerate(paths)}
    return figures, wall, cpu


def measure(codes: dict, result: Result, options: dict, repeats: int) -> dict:
    """Per code: each figure's, the wall and the CPU time, minimum over ``repeats`` alternating calls (after
    one warm-up call each: imports, fonts, Matplotlib's caches)."""
    folders = {name: Path(tempfile.mkdtemp(prefix=f"figures-{name}-")) for name in codes}
    for name, module in codes.items():
        module.plot_all(result, folders[name], **options)
    runs = {name: [] for name in codes}
    for _ in range(repeats):
        for name, module in codes.items():
            runs[name].append(time_figures(module, result, folders[name], options))
    summary = {}
    for name, items in runs.items():
        summary[name] = {"figures_s": {figure: round(min(item[0][figure] for item in items), 4)
                                       for figure in items[0][0]},
                         "total_s": round(min(item[1] for item in items), 4),
                         "total_cpu_s": round(min(item[2] for item in items), 4),
                         "total_s_each_repeat": [round(item[1], 3) for item in items]}
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--result", type=Path, help="pickled Result of the paper run (made when missing)")
    parser.add_argument("--before", help="git revision whose analysis/plots.py to time as well")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    load_start = os.getloadavg()
    result = paper_result(args.result)
    scenario = load_scenario(SCENARIO)
    force = scenario.disturbances.force
    options = dict(n_joints=result.layout.n_joints,
                   torque_limits=load_robot(scenario.robot).torque_limits,
                   title=f"{scenario.name} / {scenario.controller.name}",
                   events=[(force.start_s, f"F_ext {force.force_n[0]:g} N")] if force.enabled else [],
                   friction=scenario.ground.friction)
    codes = {"after": plots}
    if args.before:
        codes["before"] = plots_at(args.before)
    paper = measure(codes, result, options, args.repeats)
    long_result = laid_end_to_end(result, 10)
    long_log = measure(codes, long_result, options, max(args.repeats // 2, 1))

    record = {"machine": machine(), "commit": commit(), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
              "load_average": list(load_start), "load_average_end": list(os.getloadavg()),
              "scenario": SCENARIO, "samples": int(result.time.size), "repeats": args.repeats,
              **paper["after"], "long_log": {"samples": int(long_result.time.size), **long_log["after"]}}
    if args.before:
        record["before"] = {"revision": args.before, **paper["before"]}
        record["speedup_wall"] = round(paper["before"]["total_s"] / paper["after"]["total_s"], 3)
        record["speedup_cpu"] = round(paper["before"]["total_cpu_s"] / paper["after"]["total_cpu_s"], 3)
        record["long_log"]["before"] = long_log["before"]
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "figures.json").write_text(json.dumps(record, indent=2, ensure_ascii=False) + "\n")
    print(json.dumps({key: record[key] for key in ("load_average", "samples", "total_s", "total_cpu_s")}))
    if args.before:
        print(f"before {paper['before']['total_s']:.2f} s, after {paper['after']['total_s']:.2f} s wall "
              f"(×{record['speedup_wall']:.2f}; CPU ×{record['speedup_cpu']:.2f})")


if __name__ == "__main__":
    main()
