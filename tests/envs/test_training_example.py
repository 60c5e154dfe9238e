"""The training example (examples/train_residual_sac.py) keeps working: a few hundred SAC steps on short
episodes, then its evaluation on one seed — the policy and the ANFC written as run folders, side by side."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

# Needs stable-baselines3 (and with it PyTorch), which no extra installs: `make test-training` installs it and runs
# this file; `make test` leaves the file out by name (Makefile), so it is never skipped silently.
try:
    import stable_baselines3  # noqa: F401
except ImportError:  # pragma: no cover - a clear failure, not a skip
    pytest.fail("the training example's test needs stable-baselines3: run `make test-training`", pytrace=False)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_residual_sac.py"


@pytest.mark.slow
def test_the_training_example_trains_and_compares(tmp_path):
    spec = importlib.util.spec_from_file_location("train_residual_sac", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    summary = module.main(["--steps", "300", "--budget-s", "300", "--period", "0.001", "--duration", "0.05",
                           "--eval-duration", "0.01", "--eval-seeds", "1", "--envs", "1", "--out", str(tmp_path)])
    assert summary["env_steps"] >= 300 and summary["episodes"] >= 5  # 50 steps per episode
    assert set(summary["mean"]) == {"anfc", "anfc+sac"}
    for label in ("anfc", "anfc+sac"):
        metrics = json.loads((tmp_path / "episodes" / "seed-1" / label / "metrics.json").read_text())
        assert metrics["controller"] == label and metrics["status"] == "completed"
    assert (tmp_path / "policy.zip").is_file() and (tmp_path / "learning.png").is_file()
