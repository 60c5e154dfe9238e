"""The builtin URDF robots end to end: `check-model pioneer3dx-kinova` (six joints) with the independent URDF
check, and a short `run kinova-slope` (pioneer3dx-kinova4, four joints kept) through the compiled loop."""

import pytest
import json

from momaslope.cli import main


@pytest.mark.slow
def test_check_model_runs_the_independent_urdf_check(capsys):
    assert main(["check-model", "pioneer3dx-kinova", "--slope", "10"]) == 0
    printed = capsys.readouterr().out
    assert "MuJoCo URDF import: mj_fullM = M" in printed and "tip_link pose" in printed
    assert "n = 6" in printed and "all 16 checks passed" in printed   # n + 2 = 8 > 6: no Remark 1 rows


def test_run_kinova_slope_short(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "kinova-slope", "--out", str(out), "--no-progress", "--no-figures",
                 "--set", "duration_s=0.1", "--set", "integration.log_period_s=0.01"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "completed"
    assert metrics["max_position_error_mm"] < 1.0
    assert set(metrics["torque_limits_nm"]) == {"L", "R", "1", "2", "3", "4"}
    assert metrics["torque_limits_nm"]["2"] == 80.0   # the URDF's effort of j2s6s200_joint_2
