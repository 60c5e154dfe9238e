"""``momaslope env-check``: the checker and a zero-residual episode against the run, from the command line."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("gymnasium")

from momaslope.cli import main  # noqa: E402


def test_env_check_passes_and_writes_the_episode(tmp_path, capsys):
    status = main(["env-check", "paper", "--set", "duration_s=0.01", "--control-period", "0.001", "--seed", "3",
                   "--out", str(tmp_path / "episode")])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "check_env" in out and "pass" in out and "10 steps, completed" in out
    metrics = json.loads((tmp_path / "episode" / "metrics.json").read_text())
    assert metrics["controller"] == "anfc+zero-residual" and metrics["seed"] == 3


def test_env_check_bad_period_is_one_error_line(capsys):
    status = main(["env-check", "paper", "--set", "duration_s=0.01", "--control-period", "0.000015"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("error: control_period_s")
