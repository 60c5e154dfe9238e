"""Metrics on hand-made signals with known answers."""

import numpy as np
import pytest

from momaslope.analysis.metrics import compute_metrics
from momaslope.sim.result import Result, SimulationSettings
from momaslope.sim.log_layout import column_names


def synthetic_result(time, position_error_m, torque=1.0):
    names = column_names(4)
    columns = {"t": time, "jacobian_condition": np.full(time.size, 50.0)}
    for index, name in enumerate(["p_x", "p_y", "p_z"]):
        columns[f"e_{name}"] = position_error_m if index == 0 else np.zeros(time.size)
    for name in ["euler_phi", "euler_theta", "euler_psi"]:
        columns[f"e_{name}"] = np.full(time.size, np.radians(1.0))
    for index, name in enumerate(names["actuators"]):
        columns[f"tau_{name}"] = np.full(time.size, torque * (index + 1))
    return Result(columns=columns, status="completed", failure=None, wall_time_s=2.0, simulated_s=float(time[-1]),
                  settings=SimulationSettings(duration_s=float(time[-1]), control_period_s=1e-3))


def test_rms_max_torques_and_limits():
    time = np.linspace(0.0, 4.0, 4001)
    result = synthetic_result(time, np.full(time.size, 0.003))
    metrics = compute_metrics(result, torque_limits=np.array([20, 20, 5, 5, 5, 5.5]), n_joints=4,
                              force_start_s=None)
    assert metrics["rms_position_error_mm"] == pytest.approx(3.0)
    assert metrics["max_position_error_mm"] == pytest.approx(3.0)
    assert metrics["rms_orientation_error_deg"] == pytest.approx(np.sqrt(3.0))
    assert metrics["rms_torque_nm"] == pytest.approx(np.sqrt(np.mean(np.arange(1, 7) ** 2)))
    assert metrics["peak_torque_nm"] == 6.0
    assert metrics["limits_exceeded"] == ["4"]  # 6 > 5.5; 5 > 5 is false; 3 and 4 are within 5
    assert metrics["real_time_factor"] == pytest.approx(2.0)
    assert metrics["recovery_time_s"] is None


def test_force_step_recovery_time_of_an_exponential():
    """1 mm before a step at 1 s, a jump to 11 mm decaying as e^{−(t−1)/0.2}: the band is 1 + 0.1·10 = 2 mm,
    reached when 10·e^{−τ/0.2} = 1, i.e. τ = 0.2·ln 10."""
    time = np.linspace(0.0, 4.0, 40001)
    error = np.where(time < 1.0, 1e-3, 1e-3 + 1e-2 * np.exp(-(time - 1.0) / 0.2))
    metrics = compute_metrics(synthetic_result(time, error), torque_limits=np.full(6, 100.0), n_joints=4,
                              force_start_s=1.0)
    assert metrics["position_error_at_force_step_mm"] == pytest.approx(11.0)
    assert metrics["peak_position_error_after_force_mm"] == pytest.approx(11.0)
    assert metrics["recovery_time_s"] == pytest.approx(0.2 * np.log(10.0), abs=2e-4)
    assert metrics["recovered"] is True


def test_not_recovered():
    time = np.linspace(0.0, 2.0, 201)
    error = np.where(time < 1.0, 0.0, 0.01)
    metrics = compute_metrics(synthetic_result(time, error), torque_limits=np.full(6, 100.0), n_joints=4,
                              force_start_s=1.0)
    assert metrics["recovered"] is False and metrics["recovery_time_s"] is None


def test_recovery_tolerance_floor():
    """An error that never leaves 1 mm counts as recovered at once with a 1 mm tolerance."""
    time = np.linspace(0.0, 2.0, 201)
    error = np.where(time < 1.0, 1e-5, 2e-4)
    metrics = compute_metrics(synthetic_result(time, error), torque_limits=np.full(6, 100.0), n_joints=4,
                              force_start_s=1.0, recovery_tolerance_mm=1.0)
    assert metrics["recovered"] is True and metrics["recovery_time_s"] == 0.0
    assert metrics["recovery_band_mm"] == 1.0
