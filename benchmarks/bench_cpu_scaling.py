"""How much a second process gains on this machine: one compute-bound process alone, then two at once.

Run: `.venv/bin/python benchmarks/bench_cpu_scaling.py [--repeats N]`. Writes benchmarks/results/cpu_scaling.json
(the performance page reads it). A batch on two workers cannot be more than this much faster than on one: on a
virtual machine whose two CPUs are hyper-threads of one core (or share a quota) the figure is well below 2, and
the batch speed-up of ``bench_overhead.py`` is bounded by it.

The work is a Numba loop of sines (no memory traffic, no library threads), compiled in each process before it
starts its clock, each process timing itself; the best of ``--repeats`` for each case, the cases alternating
(``throughput_of_two_each_repeat`` keeps each repetition's ratio: on a shared virtual machine it drifts).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import RESULTS, commit, machine  # noqa: E402

WORK = """
import time
import numpy as np
from numba import njit

@njit
def work(n):
    total = 0.0
    for i in range(n):
        total += np.sin(i * 1e-3)
    return total

work(10)
start = time.perf_counter()
work(150_000_000)
print(time.perf_counter() - start)
"""


def _processes(count: int) -> list[float]:
    started = [subprocess.Popen([sys.executable, "-c", WORK], stdout=subprocess.PIPE, text=True)
               for _ in range(count)]
    return [float(process.communicate()[0].strip()) for process in started]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    load_start = os.getloadavg()[0]
    pairs = []  # one alone, then two at once, alternating: the machine's speed drifts within minutes
    for _ in range(args.repeats):
        pairs.append((_processes(1)[0], max(_processes(2))))
    alone, together = min(pair[0] for pair in pairs), min(pair[1] for pair in pairs)
    report = {"machine": machine(), "commit": commit(), "cpus": os.cpu_count(), "load_average_start": load_start,
              "load_average_end": os.getloadavg()[0], "repeats": args.repeats, "one_process_s": alone,
              "two_processes_s": together, "throughput_of_two": 2.0 * alone / together,
              "throughput_of_two_each_repeat": [2.0 * one / two for one, two in pairs]}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "cpu_scaling.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
