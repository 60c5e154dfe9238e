"""Time the model's hot calls on the builtin robot; prints µs per call and records benchmarks/results/.

Run: `make bench` or `.venv/bin/python benchmarks/bench_model.py`.
"""

from __future__ import annotations

import datetime
import timeit
from pathlib import Path

import numpy as np

from momaslope import SlopeModel, load_robot
from _common import commit, machine  # noqa: E402  (benchmarks/ is on sys.path when run as a script)


RESULTS = Path(__file__).parent / "results" / "bench_model.txt"


def per_call_us(function, repeat: int = 7, number: int = 2000) -> float:
    return min(timeit.repeat(function, repeat=repeat, number=number)) / number * 1e6


def main() -> None:
    model = SlopeModel(load_robot("pioneer3dx-powercube4"), 30.0)
    rng = np.random.default_rng(0)
    zeta = rng.uniform(-1, 1, model.n_zeta)
    qdot = rng.normal(size=model.n_q)
    tau = rng.normal(size=model.n_q)
    zeta_dot = model.zeta_dot(zeta, qdot)
    rows = [
        ("pose + jacobian", per_call_us(lambda: (model.pose(zeta), model.jacobian(zeta)))),
        ("mass_matrix + coriolis_matrix + gravity",
         per_call_us(lambda: (model.mass_matrix(zeta), model.coriolis_matrix(zeta, zeta_dot), model.gravity(zeta)))),
        ("forward_dynamics", per_call_us(lambda: model.forward_dynamics(zeta, qdot, tau))),
        ("forward_dynamics with f_ext", per_call_us(lambda: model.forward_dynamics(zeta, qdot, tau,
                                                                                   np.r_[20.0, 0, 0, 0, 0, 0]))),
        ("jacobian_dot", per_call_us(lambda: model.jacobian_dot(zeta, qdot))),
    ]
    lines = [f"# bench_model  {datetime.date.today()}  commit {commit()}  {machine()}",
             f"# {model!r}; best of 7 × 2000 calls, one core",
             f"{'call':45s} {'µs/call':>10s}"]
    lines += [f"{name:45s} {value:10.1f}" for name, value in rows]
    text = "\n".join(lines)
    print(text)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(text + "\n")


if __name__ == "__main__":
    main()
