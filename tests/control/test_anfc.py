"""ANFC: eq. (17) term by term on a stub with a fixed J, the error system (11), compute = evaluate + Euler
(eq. 19), reset, option validation, other arm sizes, the Lyapunov function (20) on a plant where Theorem 1's
assumptions hold exactly, and a closed loop on the builtin robot on a 30° slope."""

import numpy as np
import pytest

from momaslope import SlopeModel
from momaslope.control.anfc import ANFC
from momaslope.control.inputs import DEFAULT_INPUTS
from momaslope.control.protocol import Controller
from momaslope.control.error_system import error_system, pose_error
from momaslope.control.nfs import NeuralFuzzySystem
from momaslope.reference import Reference

from ..helpers import IdentityKinematics, robot_with_arm, toy_reference
from .test_baselines import TEST_GAINS, StubKinematics, assert_converging, closed_loop, plant  # noqa: F401
from .test_baselines import hand_case, stub  # noqa: F401  (fixtures)


def constant_nfs(values, n_inputs):
    """A one-rule NFS: ĝ ≡ ``values`` whatever χ (the normalised firing strength of a single rule is 1)."""
    values = np.asarray(values, float)
    k = values.size
    return NeuralFuzzySystem(np.zeros((k, 1, n_inputs)), np.ones((k, 1, n_inputs)), values[:, None])


def random_nfs(rng, n_outputs, n_rules, n_inputs, width=1.5):
    return NeuralFuzzySystem(rng.normal(0.0, 0.3, (n_outputs, n_rules, n_inputs)),
                             np.full((n_outputs, n_rules, n_inputs), width),
                             rng.normal(0.0, 2.0, (n_outputs, n_rules)))


# ------------------------------------------------------------------------------------- error system
def test_error_system_eq_11():
    x = np.array([1.0, 2.0, 3.0, 3.0, 0.5, -3.0])
    x_d = np.array([0.5, 2.5, 3.0, -3.0, 0.7, 3.0])
    e = pose_error(x, x_d)
    np.testing.assert_allclose(e, [0.5, -0.5, 0.0, 6.0 - 2 * np.pi, -0.2, -6.0 + 2 * np.pi], atol=1e-15)
    half_turns = pose_error(np.zeros(6), np.array([0, 0, 0, np.pi, 0, -np.pi]))   # wrapped to (−π, π]
    assert half_turns[3] == pytest.approx(np.pi) and half_turns[5] == pytest.approx(np.pi)
    lam = np.array([1.0, 2, 3, 4, 5, 6])
    x_dot, x_d_dot, x_d_ddot = np.full(6, 0.3), np.full(6, 0.1), np.full(6, -1.0)
    errors = error_system(x, x_dot, x_d, x_d_dot, x_d_ddot, lam)
    np.testing.assert_allclose(errors.gamma, (x_dot - x_d_dot) + lam * e)
    # γ = ẋ − ẋ_γ with ẋ_γ = ẋ_d − Λe, and γ̇ = ẍ − ẍ_γ with ẍ_γ = ẍ_d − Λė (eq. 12)
    np.testing.assert_allclose(errors.gamma, x_dot - (x_d_dot - lam * e), atol=1e-15)
    np.testing.assert_allclose(errors.x_gamma_dot, x_d_dot - lam * e, atol=1e-15)
    np.testing.assert_allclose(errors.x_gamma_ddot, x_d_ddot - lam * (x_dot - x_d_dot))
    rows = np.array([0, 2, 5])
    partial = error_system(x, x_dot, x_d, x_d_dot, x_d_ddot, lam[rows], rows)
    np.testing.assert_allclose(partial.gamma, errors.gamma[rows])
    np.testing.assert_allclose(partial.e, e)                       # e, ė stay 6-vectors


# --------------------------------------------------------------------------------- eq. (17) by hand
def test_control_law_eq_17_term_by_term(stub, hand_case):
    qdot, ref, e, e_dot = hand_case
    g_hat = np.array([1.0, -2.0, 3.0, -0.5, 0.25, 0.1])
    k_p, k_i, k_eps = np.array([10.0, 20, 30, 1, 2, 3]), np.array([1.0, 0.5, 2, 0, 1, 4]), 0.4
    lam = np.array([2.0, 1, 0.5, 3, 2, 1])
    anfc = ANFC(stub, nfs=constant_nfs(g_hat, 30), k_p=k_p, k_i=k_i, lam=lam, k_eps=k_eps)
    integral = np.array([0.01, -0.02, 0.03, -0.04, 0.05, -0.06])
    state = anfc.get_state()
    state[:6] = integral
    anfc.set_state(state)
    out = anfc.evaluate(0.0, np.zeros(6), qdot, ref)
    gamma = e_dot + lam * e
    jac_t = stub.jacobian(None).T
    signals = out.signals
    np.testing.assert_allclose(signals["e"], e, atol=1e-12)
    np.testing.assert_allclose(signals["gamma"], gamma, atol=1e-12)
    np.testing.assert_allclose(signals["g_hat"], g_hat, atol=1e-12)
    np.testing.assert_allclose(signals["int_gamma"], integral, atol=1e-15)
    np.testing.assert_allclose(signals["tau_g_hat"], jac_t @ g_hat, atol=1e-12)
    np.testing.assert_allclose(signals["tau_sgn"], -jac_t @ (k_eps * np.sign(gamma)), atol=1e-12)
    np.testing.assert_allclose(signals["tau_p"], -jac_t @ (k_p * gamma), atol=1e-12)
    np.testing.assert_allclose(signals["tau_i"], -jac_t @ (k_i * integral), atol=1e-12)
    np.testing.assert_array_equal(signals["tau_force"], np.zeros(6))
    expected = jac_t @ (g_hat - k_eps * np.sign(gamma) - k_p * gamma - k_i * integral)
    np.testing.assert_allclose(out.tau, expected, atol=1e-12)
    np.testing.assert_allclose(sum(signals[k] for k in ("tau_g_hat", "tau_sgn", "tau_p", "tau_i", "tau_force")),
                               out.tau, atol=1e-12)
    np.testing.assert_allclose(out.state_rate[:6], gamma, atol=1e-12)   # d/dt ∫γ = γ
    # χ = [ζ, ζ̇, x_d, ẋ_d, ẍ_d] (the stub's ζ̇ = q̇)
    np.testing.assert_allclose(signals["chi"], np.concatenate([np.zeros(6), qdot, ref.pose, ref.velocity,
                                                               ref.acceleration]))


def test_measured_force_and_boundary_layer(stub, hand_case):
    qdot, ref, e, e_dot = hand_case
    force = np.array([20.0, 0.0, -5.0, 0.1, 0.2, 0.3])
    jac_t = stub.jacobian(None).T
    nfs = constant_nfs(np.zeros(6), 30)
    off = ANFC(stub, nfs=nfs, k_eps=1.0).evaluate(0.0, np.zeros(6), qdot, ref, f_ext=force)
    on = ANFC(stub, nfs=nfs, k_eps=1.0, measured_force=True).evaluate(0.0, np.zeros(6), qdot, ref, f_ext=force)
    np.testing.assert_allclose(on.signals["tau_force"], -jac_t @ force, atol=1e-12)
    np.testing.assert_allclose(on.tau - off.tau, -jac_t @ force, atol=1e-12)
    no_force = ANFC(stub, nfs=nfs, measured_force=True).evaluate(0.0, np.zeros(6), qdot, ref)
    np.testing.assert_array_equal(no_force.signals["tau_force"], np.zeros(6))

    phi = np.array([0.05, 0.05, 10.0, 10.0, 0.05, 10.0])
    gamma = e_dot + 2.0 * e
    layered = ANFC(stub, nfs=nfs, k_eps=1.5, boundary_layer=phi).evaluate(0.0, np.zeros(6), qdot, ref)
    sat = np.clip(gamma / phi, -1.0, 1.0)
    assert np.any(np.abs(sat) < 1.0) and np.any(np.abs(sat) == 1.0)
    np.testing.assert_allclose(layered.signals["tau_sgn"], -jac_t @ (1.5 * sat), atol=1e-12)
    np.testing.assert_allclose(off.signals["tau_sgn"], -jac_t @ np.sign(gamma), atol=1e-12)


def test_anfc_uses_kinematics_only(stub, hand_case):
    """The stub has no mass_matrix/coriolis/gravity/forward_dynamics/task_space: the ANFC never needs them."""
    qdot, ref, *_ = hand_case
    anfc = ANFC(stub, nfs=random_nfs(np.random.default_rng(1), 6, 4, 30))
    assert isinstance(anfc, Controller)
    anfc.evaluate(0.0, np.zeros(6), qdot, ref)
    anfc.compute(0.0, np.zeros(6), qdot, ref, 1e-3)


# --------------------------------------------------------------------- state: eq. (19), compute, reset
def test_compute_equals_evaluate_plus_euler_step(stub, hand_case, rng):
    qdot, ref, *_ = hand_case
    anfc = ANFC(stub, nfs=random_nfs(rng, 6, 7, 30), gamma_w=2.0, gamma_center=0.5, gamma_sigma=0.3,
                k_eps=0.2, measured_force=True)
    zeta = rng.normal(0.0, 0.2, 6)
    force = rng.normal(size=6)
    dt = 1e-3
    for _ in range(3):
        state = anfc.get_state()
        out = anfc.evaluate(0.0, zeta, qdot, ref, f_ext=force)
        np.testing.assert_array_equal(anfc.get_state(), state)          # evaluate has no side effect
        stepped = anfc.compute(0.0, zeta, qdot, ref, dt, f_ext=force)
        np.testing.assert_allclose(stepped.tau, out.tau, rtol=0, atol=1e-12)
        for name, value in out.signals.items():
            if name == "g_hat_step":  # |Δĝ| of compute's own NFS update, which evaluate does not make
                continue
            np.testing.assert_allclose(stepped.signals[name], value, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(anfc.get_state(), state + dt * out.state_rate, rtol=0, atol=1e-12)
        assert np.all(np.isnan(stepped.state_rate)) and stepped.state_rate.shape == state.shape


def test_state_rate_is_eq_19(stub, hand_case, rng):
    """The NFS block of the state rate is −Γ·γ_k·∂ĝ_k/∂θ (eq. 19), with the gradients of eq. (16)."""
    qdot, ref, *_ = hand_case
    nfs = random_nfs(rng, 6, 3, 30)
    anfc = ANFC(stub, nfs=nfs, gamma_w=2.0, gamma_center=0.5, gamma_sigma=0.3)
    out = anfc.evaluate(0.0, np.zeros(6), qdot, ref)
    d_w, d_c, d_s = nfs.gradients(out.signals["chi"])
    gamma = out.signals["gamma"]
    expected = np.concatenate([(-2.0 * gamma[:, None] * d_w).ravel(), (-0.5 * gamma[:, None, None] * d_c).ravel(),
                               (-0.3 * gamma[:, None, None] * d_s).ravel()])
    np.testing.assert_allclose(out.state_rate[6:], expected, rtol=1e-12, atol=1e-14)


def test_reset_restores_the_initial_state(stub, hand_case, rng):
    qdot, ref, *_ = hand_case
    nfs = random_nfs(rng, 6, 5, 30)
    initial_parameters = nfs.parameter_vector()
    anfc = ANFC(stub, nfs=nfs, gamma_w=5.0, gamma_center=1.0, gamma_sigma=1.0)
    initial = anfc.get_state()
    np.testing.assert_array_equal(initial, np.concatenate([np.zeros(6), initial_parameters]))
    for _ in range(5):
        anfc.compute(0.0, np.zeros(6), qdot, ref, 1e-2)
    assert not np.allclose(anfc.get_state(), initial)
    np.testing.assert_array_equal(nfs.parameter_vector(), initial_parameters)   # the caller's NFS is copied
    anfc.reset()
    np.testing.assert_array_equal(anfc.get_state(), initial)


# ------------------------------------------------------------------------------------------ validation
@pytest.mark.parametrize("kwargs, match", [
    (dict(k_p=-1.0), "k_p must be > 0"), (dict(k_p=np.ones(5)), "k_p must be a scalar or have shape \\(6,\\)"),
    (dict(k_i=-0.1), "k_i must be >= 0"), (dict(lam=0.0), "lam must be > 0"),
    (dict(k_eps=[1, 1, 1, 1, 1, -1]), "k_eps must be >= 0"),
    (dict(boundary_layer=np.inf), "boundary_layer must be finite"),
    (dict(gamma_w=-0.2), "gamma_w must be >= 0"), (dict(gamma_center=np.nan), "gamma_center must be finite"),
    (dict(gamma_sigma="fast"), "gamma_sigma must be a real number"),
    (dict(measured_force=1), "measured_force must be True or False"),
    (dict(inputs=("zeta", "speed")), "inputs has unknown block 'speed'"),
    (dict(inputs="zeta"), "inputs must be a sequence"), (dict(inputs=()), "inputs must name at least one"),
    (dict(inputs=("zeta", "zeta")), "inputs must not repeat"),
    (dict(inputs=("zeta",)), "nfs must have 6 inputs"),
    (dict(task_indices=(0, 1, 2)), "task_indices must have n \\+ 2 = 6 entries"),
])
def test_invalid_options_raise_naming_the_option(stub, kwargs, match):
    with pytest.raises(ValueError, match=match):
        ANFC(stub, nfs=constant_nfs(np.zeros(6), 30), **kwargs)


def test_invalid_nfs(stub):
    with pytest.raises(ValueError, match="nfs must have one output per controlled task coordinate"):
        ANFC(stub, nfs=constant_nfs(np.zeros(5), 30))
    with pytest.raises(ValueError, match="nfs must have 30 inputs"):
        ANFC(stub, nfs=constant_nfs(np.zeros(6), 36))
    with pytest.raises(ValueError, match="nfs must be a NeuralFuzzySystem"):
        ANFC(stub, nfs=lambda chi: np.zeros(6))


def test_arm_with_n_not_4_needs_task_indices():
    model = SlopeModel(robot_with_arm(3), 30.0)
    with pytest.raises(ValueError, match="task_indices is required for an arm with n = 3 joints.*n \\+ 2 = 5"):
        ANFC(model, nfs=constant_nfs(np.zeros(5), 2 * 8 + 15))


@pytest.mark.parametrize("n_joints, rows, q_arm", [(2, (0, 1, 2, 4), [0.0, 0.8]),
                                                   (3, (0, 1, 2, 3, 4), [0.0, 0.8, 0.3])])
def test_smaller_arms_run_with_task_indices(n_joints, rows, q_arm):
    model = SlopeModel(robot_with_arm(n_joints), 30.0)
    m = len(rows)
    n_inputs = 2 * model.n_zeta + 3 * m
    anfc = ANFC(model, nfs=NeuralFuzzySystem.evenly_spaced(-np.ones(n_inputs), np.ones(n_inputs),
                                                           -np.ones(m), np.ones(m), 10),
                k_p=1.0, k_i=1.0, lam=1.0, task_indices=rows)
    zeta = np.zeros(model.n_zeta)
    zeta[5:] = q_arm
    assert np.linalg.cond(model.jacobian(zeta)[list(rows)]) < 100.0
    x = model.pose(zeta)
    ref = Reference(x + 0.01, np.zeros(6), np.zeros(6))
    qdot = np.full(model.n_q, 0.1)
    out = anfc.compute(0.0, zeta, qdot, ref, 1e-3)
    assert out.tau.shape == (model.n_q,) and np.all(np.isfinite(out.tau))
    assert out.signals["gamma"].shape == (m,) and out.signals["e"].shape == (6,)
    assert anfc.get_state().shape == (m + anfc.nfs.n_parameters,)
    jac = model.jacobian(zeta)[list(rows)]
    gamma = (model.jacobian(zeta) @ qdot)[list(rows)] + (pose_error(x, ref.pose))[list(rows)]
    np.testing.assert_allclose(out.signals["gamma"], gamma, atol=1e-12)
    np.testing.assert_allclose(out.tau, jac.T @ (out.signals["g_hat"] - gamma), atol=1e-12)


# -------------------------------------------------- Theorem 1 on a plant where its assumptions hold exactly
def test_lyapunov_function_eq_20_decreases_and_error_converges(rng):
    """M̄ẍ + Ḡ(χ) = τ̄ with constant SPD M̄, V̄ = 0 and Ḡ(χ) = f*(χ) − M̄ẍ_γ, so that g = M̄ẍ_γ + Ḡ = f*(χ) is
    an NFS with the controller's own centres and widths (ε = 0, only the weights adapt: Γ_ϖ = Γ_σ = 0).

    Then, by eqs. (18)-(23), V_S = ½γᵀM̄γ + ½∫γᵀK_I∫γ + ½Σ w̃²/Γ_w has dV_S/dt = −γᵀK_Pγ exactly.
    The controller state is integrated with the plant (continuous mode, RK4 through ``evaluate``).
    """
    n_rules, n_inputs = 4, 30
    centers = rng.normal(0.0, 0.3, (6, n_rules, n_inputs))
    widths = np.full((6, n_rules, n_inputs), 1.5)
    true_weights = rng.normal(0.0, 3.0, (6, n_rules))
    truth = NeuralFuzzySystem(centers, widths, true_weights)
    a = rng.normal(size=(6, 6))
    mass = a @ a.T / 6.0 + 0.5 * np.eye(6)
    k_p, k_i, lam, gamma_w = 10.0, 5.0, 2.0, 300.0
    anfc = ANFC(IdentityKinematics(), nfs=NeuralFuzzySystem(centers, widths, np.zeros((6, n_rules))),
                k_p=k_p, k_i=k_i, lam=lam, gamma_w=gamma_w, gamma_center=0.0, gamma_sigma=0.0)
    n_state = anfc.get_state().size
    n_weights = 6 * n_rules

    def rhs(t, y):
        """[ẋ, ẍ, controller state rate, γᵀK_Pγ]: the last entry integrates the dissipation of (23)."""
        x, x_dot, controller_state = y[:6], y[6:12], y[12:-1]
        anfc.set_state(controller_state)
        ref = toy_reference(t)
        out = anfc.evaluate(t, x, x_dot, ref)
        e, e_dot = pose_error(x, ref.pose), x_dot - ref.velocity
        chi = np.concatenate([x, x_dot, ref.pose, ref.velocity, ref.acceleration])
        x_gamma_ddot = ref.acceleration - lam * e_dot
        gravity = truth(chi) - mass @ x_gamma_ddot                      # Ḡ(χ) of the toy plant
        x_ddot = np.linalg.solve(mass, out.tau - gravity)               # J = I: τ̄ = τ
        gamma = out.signals["gamma"]
        return np.concatenate([x_dot, x_ddot, out.state_rate, [k_p * gamma @ gamma]])

    def lyapunov(t, y):
        x, x_dot, controller_state = y[:6], y[6:12], y[12:-1]
        ref = toy_reference(t)
        gamma = (x_dot - ref.velocity) + lam * pose_error(x, ref.pose)
        integral = controller_state[:6]
        weight_error = true_weights.ravel() - controller_state[6:6 + n_weights]
        return (0.5 * gamma @ mass @ gamma + 0.5 * k_i * integral @ integral
                + 0.5 * weight_error @ weight_error / gamma_w)

    y = np.concatenate([np.array([0.5, -0.4, 0.3, 0.6, -0.5, 0.4]), np.zeros(6), anfc.get_state(), [0.0]])
    h, n_steps = 5e-3, 3000
    values, dissipated, errors = [], [], []
    t = 0.0
    for _ in range(n_steps + 1):
        values.append(lyapunov(t, y))
        dissipated.append(y[-1])
        errors.append(np.abs(pose_error(y[:6], toy_reference(t).pose)).max())
        k1 = rhs(t, y)
        k2 = rhs(t + h / 2, y + h / 2 * k1)
        k3 = rhs(t + h / 2, y + h / 2 * k2)
        k4 = rhs(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    values, dissipated, errors = np.array(values), np.array(dissipated), np.array(errors)
    assert y[12:-1].size == n_state
    # (23): V_S is non-increasing, and its decrease is exactly ∫γᵀK_Pγ dt
    assert np.all(np.diff(values) <= 1e-9 * values[0])
    np.testing.assert_allclose(values[0] - values, dissipated, rtol=0, atol=1e-5 * values[0])  # RK4 error ~4e-7
    # e → 0 (Theorem 1): after 15 s the error is below 2 % of the initial one
    assert errors[-1] < 0.02 * errors[0]
    # with the adaptation switched off (Γ_w = 0) the same run keeps a much larger error: ĝ matters here
    anfc.gamma_w = 0.0
    anfc.reset()
    y = np.concatenate([np.array([0.5, -0.4, 0.3, 0.6, -0.5, 0.4]), np.zeros(6), anfc.get_state(), [0.0]])
    t, late = 0.0, []
    for step in range(n_steps + 1):
        if step > 0.8 * n_steps:
            late.append(np.abs(pose_error(y[:6], toy_reference(t).pose)).max())
        k1 = rhs(t, y)
        k2 = rhs(t + h / 2, y + h / 2 * k1)
        k3 = rhs(t + h / 2, y + h / 2 * k2)
        k4 = rhs(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    assert max(late) > 3.0 * errors[int(0.8 * n_steps):].max()


# --------------------------------------------------------------------------- closed loop, builtin robot
class KinematicsOnly:
    """Forwards only the kinematics of a SlopeModel; any use of its dynamics fails the test."""

    def __init__(self, model):
        self._model = model
        self.n_q, self.n_zeta = model.n_q, model.n_zeta

    def pose(self, zeta):
        return self._model.pose(zeta)

    def jacobian(self, zeta):
        return self._model.jacobian(zeta)

    def zeta_dot(self, zeta, qdot):
        return self._model.zeta_dot(zeta, qdot)


def paper_like_nfs(model, n_rules=200):
    """Eq. (14) with bounds around the test motion: ζ, ζ̇ in ±2, x_d in ±π, ẋ_d and ẍ_d in ±1; g in ±100."""
    n = model.n_zeta
    upper = np.concatenate([np.full(2 * n, 2.0), np.full(6, np.pi), np.full(12, 1.0)])
    return NeuralFuzzySystem.evenly_spaced(-upper, upper, np.full(6, -100.0), np.full(6, 100.0), n_rules)


def test_anfc_tracks_on_the_slope(plant):  # noqa: F811
    anfc = ANFC(KinematicsOnly(plant), nfs=paper_like_nfs(plant), **TEST_GAINS)
    assert anfc.n_inputs == 36 and anfc.inputs == DEFAULT_INPUTS
    errors = closed_loop(plant, anfc)
    assert_converging(errors, final_bound=0.015)
