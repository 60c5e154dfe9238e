"""Disturbances of section 4: band-limited white noise (σ = √(P/T_s), ZOH, seeded) and the step force."""

from __future__ import annotations

import numpy as np
import pytest

from momaslope.sim.disturbances import BandLimitedWhiteNoise, Disturbances, StepForce, paper_step_force


def noise(seed=7, power=0.04, sample_time_s=0.01, duration_s=12.0, **options):
    return BandLimitedWhiteNoise(power, sample_time_s, n_channels=6, duration_s=duration_s, rng=seed, **options)


# ------------------------------------------------------------------------------------------- noise
def test_same_seed_same_samples_and_different_seeds_differ():
    np.testing.assert_array_equal(noise(7).samples, noise(7).samples)
    from_generator = BandLimitedWhiteNoise(0.04, 0.01, n_channels=6, duration_s=12.0, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(noise(7).samples, from_generator.samples)
    assert not np.allclose(noise(7).samples, noise(8).samples)


def test_values_do_not_depend_on_query_order_or_frequency(rng):
    source = noise()
    times = rng.uniform(0.0, 12.0, 500)
    forward = np.array([source.value(t) for t in np.sort(times)])
    shuffled = np.array([source.value(t) for t in times])
    np.testing.assert_array_equal(forward[np.argsort(np.argsort(times))], shuffled)
    np.testing.assert_array_equal(source.values(times), shuffled)


def test_variance_is_power_over_sample_time():
    """Simulink's definition: σ² = P/T_s (not P, not P·T_s); 120 000 samples per channel."""
    power, sample_time = 0.04, 1e-4
    source = noise(power=power, sample_time_s=sample_time, duration_s=12.0)
    samples = source.samples
    assert samples.shape == (120_002, 6)
    np.testing.assert_allclose(samples.var(axis=0), power / sample_time, rtol=0.03)
    np.testing.assert_allclose(samples.mean(axis=0), 0.0, atol=5 * np.sqrt(power / sample_time / 120_000))
    np.testing.assert_allclose(source.sigma, np.sqrt(power / sample_time))


def test_per_channel_power_and_switched_off_channels():
    powers = np.array([0.01, 0.04, 0.09, 0.0, 0.25, 1.0])
    source = noise(power=powers, sample_time_s=0.001, duration_s=60.0)
    samples = source.samples
    np.testing.assert_allclose(samples.var(axis=0)[powers > 0], powers[powers > 0] / 0.001, rtol=0.04)
    np.testing.assert_array_equal(samples[:, 3], 0.0)
    enabled = [True, False, True, True, True, False]
    masked = noise(power=powers, sample_time_s=0.001, duration_s=60.0, enabled=enabled).samples
    np.testing.assert_array_equal(masked[:, [1, 5]], 0.0)
    np.testing.assert_array_equal(masked[:, [0, 2, 4]], samples[:, [0, 2, 4]])  # others unchanged


def test_zero_order_hold_within_each_sample_interval():
    source = noise(sample_time_s=0.01)
    samples = source.samples
    for k in (0, 1, 3, 117, 1199):
        start = k * 0.01
        for t in (start, start + 1e-6, start + 0.005, start + 0.0099999):
            np.testing.assert_array_equal(source.value(t), samples[k])
    # A sample instant built from a float step count belongs to the new sample.
    np.testing.assert_array_equal(source.value(3 * 0.01), samples[3])
    np.testing.assert_array_equal(source.value(30 * 0.001), samples[3])
    assert not np.array_equal(source.value(0.0299), source.value(0.03))


def test_noise_covers_the_run_and_rejects_other_times():
    source = noise(duration_s=12.0)
    source.value(12.0)
    source.value(12.005)
    with pytest.raises(ValueError, match=r"noise time must be in \[0, 12.02\) s"):
        source.value(-0.001)
    with pytest.raises(ValueError, match="noise time"):
        source.value(12.5)


@pytest.mark.parametrize("kwargs, match", [
    ({"power": [0.1, 0.2]}, "list of 6 numbers"),
    ({"power": -1.0}, "finite and ≥ 0"),
    ({"sample_time_s": 0.0}, "sample_time_s must be a finite number > 0"),
    ({"duration_s": -1.0}, "duration_s must be a finite number ≥ 0"),
    ({"enabled": [True, False]}, "enabled must hold 6 booleans"),
])
def test_noise_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        noise(**kwargs)


# -------------------------------------------------------------------------------------- step force
def test_paper_step_force_is_zero_before_two_seconds_and_20n_along_xb_after():
    step = paper_step_force()
    np.testing.assert_array_equal(step.value(0.0), np.zeros(6))
    np.testing.assert_array_equal(step.value(1.999999), np.zeros(6))
    for t in (2.0, 2.5, 12.0):
        np.testing.assert_array_equal(step.value(t), [20.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert step.switch_times == (2.0,)


def test_step_force_switches_off():
    step = StepForce([0.0, 5.0, -3.0, 0.0, 0.0, 0.0], t_on_s=1.0, t_off_s=3.0)
    assert [step.is_on(t) for t in (0.5, 1.0, 2.9, 3.0, 4.0)] == [False, True, True, False, False]
    np.testing.assert_array_equal(step.value(2.0), [0.0, 5.0, -3.0, 0.0, 0.0, 0.0])
    step.value(2.0)[1] = 99.0  # values are copies
    assert step.value(2.0)[1] == 5.0
    assert step.switch_times == (1.0, 3.0)


@pytest.mark.parametrize("force, times, match", [
    ([20.0, 0.0, 0.0], {"t_on_s": 2.0}, "must hold 6 numbers"),
    ([np.nan] * 6, {"t_on_s": 2.0}, "must be finite"),
    ([1.0] * 6, {"t_on_s": 2.0, "t_off_s": 1.0}, "t_off_s must be a finite number > t_on_s"),
])
def test_step_force_rejects_bad_arguments(force, times, match):
    with pytest.raises(ValueError, match=match):
        StepForce(force, **times)


# ------------------------------------------------------------------------------------------ bundle
def test_bundle_combines_and_fills_absent_parts_with_zeros():
    source, step = noise(), paper_step_force()
    both = Disturbances(6, torque_noise=source, external_force=step)
    np.testing.assert_array_equal(both.torque(0.123), source.value(0.123))
    np.testing.assert_array_equal(both.force(3.0), step.value(3.0))
    assert both.force_switch_times == (2.0,)
    empty = Disturbances(6)
    np.testing.assert_array_equal(empty.torque(1.0), np.zeros(6))
    np.testing.assert_array_equal(empty.force(3.0), np.zeros(6))
    assert empty.force_switch_times == ()
    with pytest.raises(ValueError, match="torque noise has 6 channels but the robot has 5 actuators"):
        Disturbances(5, torque_noise=source)
