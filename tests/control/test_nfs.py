"""Tests of momaslope.control.nfs: Eqs. (10), (14), (16), (19) of Liu & Li."""

import copy

import numpy as np
import pytest

from momaslope.control.nfs import DEFAULT_SIGMA_FLOOR, NeuralFuzzySystem, NFSSnapshot

RTOL = 1e-12


# ---------------------------------------------------------------- plain NumPy twin
def ref_value(chi, centers, widths, weights):
    """Eq. (10) literally: product of Gaussians, centre-average defuzzifier (no logs)."""
    mu = np.exp(-(((chi - centers) / widths) ** 2))          # (K, N_r, N_i)
    firing = np.prod(mu, axis=2)                               # (K, N_r)
    assert firing.sum(axis=1).min() > 1e-250, "reference would underflow; bad test data"
    phi = firing / firing.sum(axis=1, keepdims=True)
    return np.sum(weights * phi, axis=1), phi


def ref_gradients(chi, centers, widths, weights):
    """Eq. (16) literally."""
    g, d_w = ref_value(chi, centers, widths, weights)
    spread = (weights - g[:, None])[:, :, None] * d_w[:, :, None]
    d_c = 2.0 * (chi - centers) * spread / widths**2
    d_s = 2.0 * (chi - centers) ** 2 * spread / widths**3
    return g, d_w, d_c, d_s


def ref_rates(chi, gamma, centers, widths, weights, gain_w, gain_c, gain_s, floor):
    """Eq. (19), with the projection at the width floor."""
    g, d_w, d_c, d_s = ref_gradients(chi, centers, widths, weights)
    gam = gamma[:, None]
    r_w = -gain_w * gam * d_w
    r_c = -gain_c * gam[:, :, None] * d_c
    r_s = -gain_s * gam[:, :, None] * d_s
    r_s = np.where((widths <= floor) & (r_s < 0.0), 0.0, r_s)
    return g, r_w, r_c, r_s


def ref_adapt(chi, gamma, dt, centers, widths, weights, gain_w, gain_c, gain_s, floor):
    """One explicit Euler step of Eq. (19), gradients before the step, then projection."""
    g, r_w, r_c, r_s = ref_rates(chi, gamma, centers, widths, weights,
                                 gain_w, gain_c, gain_s, floor)
    return (g, weights + dt * r_w, centers + dt * r_c,
            np.maximum(widths + dt * r_s, floor))


def random_params(rng, n_k, n_r, n_i, *, width_low=0.6, width_high=3.0):
    centers = rng.uniform(-1.0, 1.0, (n_k, n_r, n_i))
    widths = rng.uniform(width_low, width_high, (n_k, n_r, n_i))
    weights = rng.uniform(-2.0, 2.0, (n_k, n_r))
    return centers, widths, weights


def assert_close(actual, desired, rtol=RTOL):
    """Agreement to rtol, relative to the largest entry of desired (for near-zero entries)."""
    scale = max(np.abs(desired).max(), np.finfo(float).tiny)
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * scale)


SHAPES = [(1, 1, 1), (2, 3, 4), (3, 7, 5), (6, 200, 36)]


# ------------------------------------------------------ Numba path == NumPy twin
@pytest.mark.parametrize("shape", SHAPES)
def test_value_and_gradients_match_reference(shape):
    rng = np.random.default_rng(10 + sum(shape))
    centers, widths, weights = random_params(rng, *shape)
    chi = rng.uniform(-1.0, 1.0, shape[2])
    nfs = NeuralFuzzySystem(centers, widths, weights)
    g_ref, d_w_ref, d_c_ref, d_s_ref = ref_gradients(chi, centers, widths, weights)
    assert_close(nfs(chi), g_ref)
    d_w, d_c, d_s = nfs.gradients(chi)
    assert_close(d_w, d_w_ref)
    assert_close(d_c, d_c_ref)
    assert_close(d_s, d_s_ref)
    np.testing.assert_array_equal(nfs.firing_strengths(chi), d_w)   # the same φ, bit for bit
    assert_close(nfs.firing_strengths(chi), d_w_ref)


@pytest.mark.parametrize("shape", SHAPES)
def test_rates_match_reference(shape):
    rng = np.random.default_rng(20 + sum(shape))
    centers, widths, weights = random_params(rng, *shape)
    chi = rng.uniform(-1.0, 1.0, shape[2])
    gamma = rng.normal(0.0, 2.0, shape[0])
    nfs = NeuralFuzzySystem(centers, widths, weights)
    gains = (0.2, 0.1, 0.15)
    ref = ref_rates(chi, gamma, centers, widths, weights, *gains, nfs.sigma_floor)
    out = nfs.rates(chi, gamma, *gains)
    for actual, desired in zip(out, ref, strict=True):
        assert_close(actual, desired)
    g, flat = nfs.rates(chi, gamma, *gains, flat=True)
    assert_close(g, ref[0])
    assert_close(flat, np.concatenate([r.ravel() for r in ref[1:]]))


@pytest.mark.parametrize("shape", SHAPES)
def test_adapt_matches_reference(shape):
    rng = np.random.default_rng(30 + sum(shape))
    centers, widths, weights = random_params(rng, *shape)
    chi = rng.uniform(-1.0, 1.0, shape[2])
    gamma = rng.normal(0.0, 5.0, shape[0])
    # large steps so the increments are far above the comparison tolerance, and some
    # widths are pushed through the floor (the projection is then active)
    dt, gains, floor = 0.5, (3.0, 40.0, 40.0), 0.59
    nfs = NeuralFuzzySystem(centers, widths, weights, sigma_floor=floor)
    g_ref, w_ref, c_ref, s_ref = ref_adapt(chi, gamma, dt, centers, widths, weights,
                                           *gains, floor)
    g = nfs.adapt(chi, gamma, dt, *gains)
    assert_close(g, g_ref)
    assert_close(nfs.weights, w_ref)
    assert_close(nfs.centers, c_ref)
    assert_close(nfs.widths, s_ref)
    # the increments themselves (not just the new values) agree
    assert_close(nfs.weights - weights, w_ref - weights, rtol=1e-9)
    assert_close(nfs.centers - centers, c_ref - centers, rtol=1e-9)
    assert_close(nfs.widths - widths, s_ref - widths, rtol=1e-9)
    # the next evaluation sees the updated parameters (incl. the cached 1/widths)
    chi_next = rng.uniform(-1.0, 1.0, shape[2])
    assert_close(nfs(chi_next), ref_value(chi_next, c_ref, s_ref, w_ref)[0])
    if shape[1] > 1:                   # (a single rule has zero centre/width gradients)
        assert np.abs(nfs.centers - centers).max() > 1e-2
        assert np.any(nfs.widths == floor) and np.any(widths + 1e-3 < nfs.widths)


def test_rates_into_out_buffer():
    rng = np.random.default_rng(3)
    nfs = NeuralFuzzySystem(*random_params(rng, 2, 5, 3))
    chi, gamma, gains = rng.uniform(-1, 1, 3), rng.normal(size=2), (0.2, 0.1, 0.1)
    g, expected = nfs.rates(chi, gamma, *gains, flat=True)
    state_rate = np.full(2 + nfs.n_parameters, np.nan)     # e.g. [d/dt integral, d/dt theta]
    g_out, rate = nfs.rates(chi, gamma, *gains, flat=True, out=state_rate[2:])
    assert np.shares_memory(rate, state_rate)
    np.testing.assert_array_equal(g_out, g)
    np.testing.assert_array_equal(state_rate[2:], expected)
    assert np.all(np.isnan(state_rate[:2]))
    _, r_w, r_c, r_s = nfs.rates(chi, gamma, *gains, out=np.empty(nfs.n_parameters))
    np.testing.assert_array_equal(np.concatenate([r_w.ravel(), r_c.ravel(), r_s.ravel()]),
                                  expected)
    readonly = np.empty(nfs.n_parameters)
    readonly.flags.writeable = False
    for bad in (np.empty(nfs.n_parameters + 1), np.empty(nfs.n_parameters, np.float32),
                np.empty(2 * nfs.n_parameters)[::2], readonly, [0.0] * nfs.n_parameters):
        with pytest.raises(ValueError, match="out must be a writeable C-contiguous float64"):
            nfs.rates(chi, gamma, *gains, flat=True, out=bad)


def test_adapt_is_euler_step_of_rates():
    rng = np.random.default_rng(4)
    nfs = NeuralFuzzySystem(*random_params(rng, 3, 9, 5))
    chi, gamma, dt, gains = rng.uniform(-1, 1, 5), rng.normal(size=3), 0.01, (0.2, 0.1, 0.1)
    theta = nfs.parameter_vector()
    g_rates, rate = nfs.rates(chi, gamma, *gains, flat=True)
    g_adapt = nfs.adapt(chi, gamma, dt, *gains)
    np.testing.assert_array_equal(g_adapt, g_rates)
    np.testing.assert_allclose(nfs.parameter_vector(), theta + dt * rate, rtol=1e-14, atol=1e-15)


# ------------------------------------------------------------ Eq. (16) vs FD of (10)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradients_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    n_k, n_r, n_i = 2, 3, 4
    nfs = NeuralFuzzySystem(*random_params(rng, n_k, n_r, n_i, width_low=0.5, width_high=1.5))
    chi = rng.uniform(-1.0, 1.0, n_i)
    d_w, d_c, d_s = nfs.gradients(chi)
    analytic = [d_w, d_c, d_s]
    n_w, n_c = n_k * n_r, n_k * n_r * n_i
    blocks = [(0, n_w), (n_w, n_w + n_c), (n_w + n_c, n_w + 2 * n_c)]
    theta0 = nfs.parameter_vector()
    h = 1e-6
    for (start, stop), grad in zip(blocks, analytic, strict=True):
        fd = np.empty((n_k, stop - start))
        for p in range(start, stop):
            plus, minus = theta0.copy(), theta0.copy()
            plus[p] += h
            minus[p] -= h
            nfs.set_parameter_vector(plus)
            g_plus = nfs(chi)
            nfs.set_parameter_vector(minus)
            g_minus = nfs(chi)
            fd[:, p - start] = (g_plus - g_minus) / (2 * h)
        nfs.set_parameter_vector(theta0)
        # output k depends only on its own block of parameters
        per_output = (stop - start) // n_k
        for k in range(n_k):
            own = slice(k * per_output, (k + 1) * per_output)
            np.testing.assert_allclose(grad[k].ravel(), fd[k, own], rtol=1e-6, atol=1e-9)
            others = np.delete(fd[k], np.arange(own.start, own.stop))
            np.testing.assert_array_equal(others, 0.0)


# --------------------------------------------------------------------- Eq. (14)
def test_evenly_spaced_layout_of_eq14():
    chi_lower = np.array([0.0, -1.0, 2.0])
    chi_upper = np.array([1.0, 3.0, 2.5])
    g_lower = np.array([-5.0, 0.0])
    g_upper = np.array([5.0, 1.0])
    nfs = NeuralFuzzySystem.evenly_spaced(chi_lower, chi_upper, g_lower, g_upper, 4)
    assert nfs.shape == (2, 4, 3)
    step = (chi_upper - chi_lower) / 4
    centers, widths, weights = nfs.centers, nfs.widths, nfs.weights
    for k in range(2):
        # rule index 0 is j = 1: one step above the lower bound
        np.testing.assert_allclose(centers[k, 0], chi_lower + step, rtol=1e-15)
        np.testing.assert_allclose(centers[k, 1], [0.5, 1.0, 2.25], rtol=1e-15)
        # the last rule (j = N_r) sits on the upper bound
        np.testing.assert_allclose(centers[k, -1], chi_upper, rtol=1e-15)
        # centres advance along the diagonal of the input box
        np.testing.assert_allclose(np.diff(centers[k], axis=0), np.tile(step, (3, 1)),
                                   rtol=1e-14)
    np.testing.assert_array_equal(widths, np.broadcast_to(step, (2, 4, 3)))
    np.testing.assert_allclose(weights[0], [-2.5, 0.0, 2.5, 5.0], rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(weights[1], [0.25, 0.5, 0.75, 1.0], rtol=1e-15)


def test_evenly_spaced_paper_size_is_finite():
    nfs = NeuralFuzzySystem.evenly_spaced(-np.ones(36), np.ones(36), -np.ones(6),
                                          np.ones(6), 200)
    assert nfs.shape == (6, 200, 36)
    rng = np.random.default_rng(5)
    chi = rng.uniform(-1.0, 1.0, 36)   # off the diagonal: far from every centre
    g = nfs.adapt(chi, rng.normal(size=6), 1e-3, 0.2, 0.1, 0.1)
    assert np.all(np.isfinite(g)) and np.all(np.abs(g) <= 1.0)
    assert np.all(np.isfinite(nfs.parameter_vector()))


@pytest.mark.parametrize("kwargs, match", [
    (dict(chi_upper=[1.0, -1.0]), "chi_upper must be > chi_lower.*index 1"),
    (dict(chi_upper=[0.0, 1.0]), "chi_upper must be > chi_lower.*index 0"),
    (dict(chi_upper=[1.0, 1.0, 1.0]), "chi_upper must have the shape of chi_lower"),
    (dict(chi_lower=[0.0, np.nan]), "chi_lower must be finite"),
    (dict(chi_upper=[np.inf, 1.0]), "chi_upper must be finite"),
    (dict(chi_lower=[[0.0, 0.0]]), "chi_lower must be a non-empty 1-D array"),
    (dict(g_upper=[1.0]), "g_upper must have the shape of g_lower"),
    (dict(g_upper=[-3.0, 1.0, 1.0]), "g_upper must be >= g_lower.*index 0"),
    (dict(g_lower=[0.0, np.nan, 0.0]), "g_lower must be finite"),
    (dict(n_rules=0), "n_rules must be an integer >= 1"),
    (dict(n_rules=2.5), "n_rules must be an integer >= 1"),
    (dict(n_rules=True), "n_rules must be an integer >= 1"),
    (dict(sigma_floor=0.0), "sigma_floor must be > 0"),
    (dict(sigma_floor=0.6), "below sigma_floor"),
])
def test_evenly_spaced_rejects_bad_input(kwargs, match):
    args = dict(chi_lower=[0.0, -1.0], chi_upper=[1.0, 1.0], g_lower=[0.0, 0.0, 0.0],
                g_upper=[1.0, 1.0, 1.0], n_rules=2)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        NeuralFuzzySystem.evenly_spaced(**args)


# ------------------------------------------------------------ adversarial numerics
def test_far_inputs_many_inputs_floor_widths_huge_weights():
    rng = np.random.default_rng(6)
    n_k, n_r, n_i, floor = 3, 50, 64, DEFAULT_SIGMA_FLOOR
    centers = rng.uniform(-1.0, 1.0, (n_k, n_r, n_i))
    widths = np.full((n_k, n_r, n_i), floor)
    weights = rng.choice([-1.0, 1.0], (n_k, n_r)) * 10.0 ** rng.uniform(90, 100, (n_k, n_r))
    nfs = NeuralFuzzySystem(centers, widths, weights, sigma_floor=floor)
    chi = np.full(n_i, 5.0)            # >= 4 units = 4e6 widths from every centre
    dist2 = np.sum(((chi - centers) / widths) ** 2, axis=2)
    assert dist2.min() > 1e12 * n_i
    nearest = np.argmin(dist2, axis=1)
    # nearest rule dominates: the limit of Eq. (10) is its weight
    g = nfs(chi)
    np.testing.assert_array_equal(g, weights[np.arange(n_k), nearest])
    d_w, d_c, d_s = nfs.gradients(chi)
    for d in (d_w, d_c, d_s):
        assert np.all(np.isfinite(d))
    expected_d_w = np.zeros((n_k, n_r))
    expected_d_w[np.arange(n_k), nearest] = 1.0
    np.testing.assert_array_equal(d_w, expected_d_w)
    np.testing.assert_array_equal(d_c, 0.0)   # w_kj - g_k = 0 or phi_kj = 0
    np.testing.assert_array_equal(d_s, 0.0)
    gamma = np.array([1.0, -2.0, 0.5])
    g_before = nfs.adapt(chi, gamma, 0.01, 0.2, 0.1, 0.1)
    np.testing.assert_array_equal(g_before, g)
    expected_w = weights.copy()
    expected_w[np.arange(n_k), nearest] -= 0.01 * 0.2 * gamma
    np.testing.assert_array_equal(nfs.weights, expected_w)
    np.testing.assert_array_equal(nfs.centers, centers)
    np.testing.assert_array_equal(nfs.widths, widths)


def test_tie_between_far_rules_gives_mean_and_stays_finite():
    n_i, floor = 64, DEFAULT_SIGMA_FLOOR
    chi = 0.25 * np.arange(n_i) - 8.0                       # chi +- 1 exact
    centers = np.stack([chi - 1.0, chi + 1.0])[None]          # both 1e6 widths away
    widths = np.full((1, 2, n_i), floor)
    weights = np.array([[1e100, -3e100]])
    nfs = NeuralFuzzySystem(centers, widths, weights, sigma_floor=floor)
    np.testing.assert_allclose(nfs(chi), [-1e100], rtol=1e-15)
    d_w, d_c, d_s = nfs.gradients(chi)
    np.testing.assert_array_equal(d_w, [[0.5, 0.5]])
    for d in (d_c, d_s):
        assert np.all(np.isfinite(d)) and np.abs(d).max() > 0
    nfs.adapt(chi, np.array([1e-3]), 1e-3, 0.2, 1e-120, 1e-120)
    theta = nfs.parameter_vector()
    assert np.all(np.isfinite(theta))
    assert nfs.widths.min() >= floor


def test_widths_driven_to_floor_stay_at_floor():
    rng = np.random.default_rng(7)
    nfs = NeuralFuzzySystem(*random_params(rng, 2, 10, 36), sigma_floor=1e-3)
    for _ in range(50):
        chi = rng.uniform(-1.0, 1.0, 36)
        g = nfs.adapt(chi, np.full(2, 1e3), 1.0, 1e3, 1e3, 1e6)  # absurd gains
        assert np.all(np.isfinite(g))
        assert np.all(np.isfinite(nfs.parameter_vector()))
        assert nfs.widths.min() >= 1e-3
    assert np.any(nfs.widths == 1e-3)


def test_rates_projection_at_floor():
    floor = 0.5
    centers = np.array([[[0.0], [3.0]], [[0.0], [3.0]]])
    widths = np.array([[[floor], [floor]], [[0.7], [0.7]]])   # output 0 at the floor
    weights = np.array([[1.0, 0.0], [1.0, 0.0]])
    nfs = NeuralFuzzySystem(centers, widths, weights, sigma_floor=floor)
    chi, gamma = np.array([0.4]), np.array([1.0, 1.0])
    _, _, _, r_s = nfs.rates(chi, gamma, 1.0, 1.0, 1.0)
    _, _, d_s = nfs.gradients(chi)
    raw = -d_s
    assert np.any(raw[0] < 0) and np.any(raw[0] > 0) and np.any(raw[1] < 0)
    np.testing.assert_array_equal(r_s[0], np.maximum(raw[0], 0.0))   # inward zeroed
    np.testing.assert_array_equal(r_s[1], raw[1])                    # above the floor: kept


# ----------------------------------------------------------------- online learning
def test_learns_smooth_function_online():
    def g_true(x):
        return np.array([np.sin(2.0 * x[0]) * np.cos(x[1]), x[0] ** 2 - 0.5 * x[1]])

    rng = np.random.default_rng(2024)
    grid = np.linspace(-1.0, 1.0, 5)
    cx, cy = np.meshgrid(grid, grid, indexing="ij")
    rule_centers = np.stack([cx.ravel(), cy.ravel()], axis=1)       # (25, 2)
    nfs = NeuralFuzzySystem(np.broadcast_to(rule_centers, (2, 25, 2)),
                            np.full((2, 25, 2), 0.5), np.zeros((2, 25)))
    test_x = rng.uniform(-1.0, 1.0, (200, 2))
    test_g = np.array([g_true(x) for x in test_x])

    def rms_error():
        return np.sqrt(np.mean([(nfs(x) - g) ** 2 for x, g in zip(test_x, test_g)]))

    before = rms_error()
    for _ in range(4000):
        x = rng.uniform(-1.0, 1.0, 2)
        nfs.adapt(x, nfs(x) - g_true(x), 1.0, 0.5, 0.05, 0.05)
    after = rms_error()
    assert before > 0.3
    assert after < before / 20.0


# ------------------------------------------------------------- boundary, state
def make_small(seed=8):
    return NeuralFuzzySystem(*random_params(np.random.default_rng(seed), 2, 3, 4))


@pytest.mark.parametrize("name, value, match", [
    ("centers", np.zeros((2, 3, 5)), r"centers must have shape \(2, 3, 4\), got \(2, 3, 5\)"),
    ("centers", np.full((2, 3, 4), np.nan), "centers must be finite"),
    ("widths", np.ones((3, 4)), r"widths must have shape \(2, 3, 4\)"),
    ("widths", np.zeros((2, 3, 4)), "widths must be positive"),
    ("widths", -np.ones((2, 3, 4)), "widths must be positive"),
    ("widths", np.full((2, 3, 4), 1e-9), "widths must be >= sigma_floor"),
    ("widths", np.full((2, 3, 4), np.inf), "widths must be finite"),
    ("weights", np.zeros((2, 4)), r"weights must have shape \(2, 3\)"),
    ("weights", np.zeros(6), r"weights must have shape \(2, 3\)"),
])
def test_setters_reject_bad_arrays(name, value, match):
    nfs = make_small()
    theta = nfs.parameter_vector()
    with pytest.raises(ValueError, match=match):
        setattr(nfs, name, value)
    np.testing.assert_array_equal(nfs.parameter_vector(), theta)


def test_constructor_rejects_bad_input():
    c, s, w = random_params(np.random.default_rng(9), 2, 3, 4)
    with pytest.raises(ValueError, match=r"centers must have shape \(K, N_r, N_i\)"):
        NeuralFuzzySystem(c[0], s, w)
    with pytest.raises(ValueError, match="widths must have shape"):
        NeuralFuzzySystem(c, s[:, :2], w)
    with pytest.raises(ValueError, match="weights must have shape"):
        NeuralFuzzySystem(c, s, w.T)
    with pytest.raises(ValueError, match="sigma_floor must be > 0"):
        NeuralFuzzySystem(c, s, w, sigma_floor=-1.0)


def test_setters_round_trip_and_update_evaluation():
    nfs = make_small()
    rng = np.random.default_rng(10)
    c, s, w = random_params(rng, 2, 3, 4)
    nfs.centers, nfs.widths, nfs.weights = c, s, w
    np.testing.assert_array_equal(nfs.centers, c)
    np.testing.assert_array_equal(nfs.widths, s)
    np.testing.assert_array_equal(nfs.weights, w)
    chi = rng.uniform(-1, 1, 4)
    assert_close(nfs(chi), ref_value(chi, c, s, w)[0])
    nfs.widths[...] = 7.0          # getters return copies
    np.testing.assert_array_equal(nfs.widths, s)


@pytest.mark.parametrize("call, match", [
    (lambda n: n(np.zeros(5)), r"chi must have shape \(4,\), got \(5,\)"),
    (lambda n: n(np.array([0.0, np.nan, 0.0, 0.0])), "chi must be finite"),
    (lambda n: n.gradients(np.zeros((4, 1))), r"chi must have shape \(4,\)"),
    (lambda n: n.adapt(np.zeros(4), np.zeros(3), 0.1, 1, 1, 1), r"gamma must have shape \(2,\)"),
    (lambda n: n.adapt(np.zeros(4), np.zeros(2), 0.0, 1, 1, 1), "dt must be > 0"),
    (lambda n: n.adapt(np.zeros(4), np.zeros(2), 0.1, -1, 1, 1), "gamma_w must be >= 0"),
    (lambda n: n.adapt(np.zeros(4), np.zeros(2), 0.1, 1, np.nan, 1), "gamma_center must be finite"),
    (lambda n: n.rates(np.zeros(4), np.zeros(2), 1, 1, "x"), "gamma_sigma must be a real number"),
    (lambda n: n.adapt(np.zeros(4), np.array([0.0, np.inf]), 0.1, 1, 1, 1),
     "chi and gamma must be finite"),
    (lambda n: n.set_parameter_vector(np.zeros(10)), r"v must have shape \(54,\)"),
    (lambda n: n.set_parameter_vector(np.full(54, np.nan)), "v must be finite"),
])
def test_methods_reject_bad_input_and_leave_state(call, match):
    nfs = make_small()
    theta = nfs.parameter_vector()
    with pytest.raises(ValueError, match=match):
        call(nfs)
    np.testing.assert_array_equal(nfs.parameter_vector(), theta)


def test_parameter_vector_layout_and_projection():
    nfs = make_small()
    v = nfs.parameter_vector()
    assert v.shape == (nfs.n_parameters,) == (2 * 3 * (2 * 4 + 1),)
    np.testing.assert_array_equal(
        v, np.concatenate([nfs.weights.ravel(), nfs.centers.ravel(), nfs.widths.ravel()]))
    v[0] = 123.0                      # a copy, not a view
    assert nfs.weights[0, 0] != 123.0
    v[-1] = -1.0                      # an overshooting integrator stage
    nfs.set_parameter_vector(v)
    assert nfs.weights[0, 0] == 123.0
    assert nfs.widths[-1, -1, -1] == nfs.sigma_floor
    chi = np.zeros(4)
    assert_close(nfs(chi), ref_value(chi, nfs.centers, nfs.widths, nfs.weights)[0])


def test_copy_is_independent():
    nfs = make_small()
    theta = nfs.parameter_vector()
    for twin in (nfs.copy(), copy.deepcopy(nfs)):
        twin.adapt(np.ones(4), np.ones(2), 0.1, 1.0, 1.0, 1.0)
        assert not np.array_equal(twin.parameter_vector(), theta)
        np.testing.assert_array_equal(nfs.parameter_vector(), theta)
    chi = np.full(4, 0.3)
    np.testing.assert_array_equal(nfs.copy()(chi), nfs(chi))
    assert nfs.copy().sigma_floor == nfs.sigma_floor


def test_snapshot_restore():
    nfs = make_small()
    chi, gamma = np.full(4, 0.2), np.array([1.0, -1.0])
    snap = nfs.snapshot()
    assert isinstance(snap, NFSSnapshot) and snap.shape == (2, 3, 4)
    first = [nfs.adapt(chi, gamma, 0.1, 1.0, 1.0, 1.0) for _ in range(3)]
    after = nfs.parameter_vector()
    assert not np.array_equal(after, snap.parameters)
    with pytest.raises(ValueError):
        snap.parameters[0] = 1.0      # read-only
    nfs.restore(snap)
    np.testing.assert_array_equal(nfs.parameter_vector(), snap.parameters)
    again = [nfs.adapt(chi, gamma, 0.1, 1.0, 1.0, 1.0) for _ in range(3)]
    np.testing.assert_array_equal(np.array(again), np.array(first))   # same run again
    np.testing.assert_array_equal(nfs.parameter_vector(), after)
    other = NeuralFuzzySystem(*random_params(np.random.default_rng(0), 2, 3, 5))
    with pytest.raises(ValueError, match=r"snapshot has shape \(2, 3, 4\)"):
        other.restore(snap)
    with pytest.raises(TypeError):
        nfs.restore(snap.parameters)


def test_a_copy_not_evaluated_yet_has_no_firing_whatever_the_memory_held(rng):
    """φ of eq. (10) before the first evaluation is all zero (the ANFC's signals at t = 0 read it: 1/Σφ² is
    then ∞ by design), not whatever the allocator left there; a copy starts so too."""
    import warnings

    from momaslope.control.anfc import effective_rules
    nfs = NeuralFuzzySystem(*random_params(rng, 3, 9, 5))
    np.testing.assert_array_equal(nfs.kernel_arrays()[4], 0.0)
    nfs(rng.normal(size=5))
    assert np.all(nfs.kernel_arrays()[4] > 0.0)
    garbage = [np.full(27, 1e300) for _ in range(50)]  # freed memory full of huge numbers for the next arrays
    del garbage
    twin = nfs.copy()
    np.testing.assert_array_equal(twin.kernel_arrays()[4], 0.0)
    np.testing.assert_array_equal(twin.kernel_arrays()[5], 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.all(effective_rules(twin.kernel_arrays()[4]) == np.inf)
