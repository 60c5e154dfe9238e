"""Baselines: PID, computed torque (exact and mismatched) and sliding mode — each law by hand on a stub with a
fixed J, and each tracking a feasible reference in a short sampled closed loop on the builtin robot."""

import numpy as np
import pytest

from momaslope import SlopeModel, load_robot
from momaslope.reference import Reference
from momaslope.control.baselines import ComputedTorque, SlidingMode, TaskSpacePID
from momaslope.robot import scaled_robot
from momaslope.control.error_system import pose_error

from ..helpers import robot_with_arm

# ----------------------------------------------------------------------------- shared closed-loop harness
SLOPE_DEG = 30.0
Q0 = np.array([0.0, 0.0, 0.0, 0.8, 0.3, 0.4])        # φ_L, φ_R, q1..q4: cond(J) ≈ 47, θ ≈ 1.52 rad
Q_AMPLITUDE = np.array([0.5, 0.5, 0.1, 0.1, 0.1, 0.1])  # rad, reference q_d = Q0 + A(1 − cos t)
#: Gains for the short closed-loop tests: the fastest closed-loop mode is ≈ 6·10³ 1/s (wrist roll), so a
#: 2·10⁻⁴ s control period is stable (the paper's K_P = 100 on all rows needs < 1.6·10⁻⁵ s, see below).
TEST_GAINS = dict(k_p=[1000.0, 1000.0, 1000.0, 100.0, 100.0, 1.0], lam=10.0, k_i=1000.0)
PERIOD = 2e-4
DURATION = 0.5


@pytest.fixture(scope="module")
def plant():
    return SlopeModel(load_robot("pioneer3dx-powercube4"), SLOPE_DEG)


def reference_zeta(plant, q):
    """ζ of a straight run (φ_L = φ_R) with heading 0, so the wheel angles give x_m = r_f·φ exactly."""
    return np.concatenate([[plant.robot.platform.wheel_radius * q[0], 0.0, 0.0], q])


def reference(plant, t):
    """A feasible x_d, ẋ_d, ẍ_d: a smooth wheel/joint motion mapped through the kinematics (eqs. 1-5)."""
    q = Q0 + Q_AMPLITUDE * (1.0 - np.cos(t))
    q_dot = Q_AMPLITUDE * np.sin(t)
    q_ddot = Q_AMPLITUDE * np.cos(t)
    zeta = reference_zeta(plant, q)
    jac = plant.jacobian(zeta)
    return Reference(plant.pose(zeta), jac @ q_dot, jac @ q_ddot + plant.jacobian_dot(zeta, q_dot) @ q_dot)


def closed_loop(plant, controller, *, period=PERIOD, duration=DURATION, offset=0.02, f_ext=None):
    """Sampled closed loop: ZOH τ from ``controller.compute`` each period, fixed-step RK4 on [ζ, q̇].

    The plant starts at rest with the arm joints ``offset`` rad away from the reference. Returns the pose
    errors (steps × 6), from the controller's ``e`` signal and recomputed independently from the state.
    """
    n_zeta = plant.n_zeta
    zeta0 = reference_zeta(plant, Q0)
    zeta0[5:] += offset
    state = np.concatenate([zeta0, np.zeros(plant.n_q)])

    def rhs(y, tau):
        zeta, q_dot = y[:n_zeta], y[n_zeta:]
        return np.concatenate([plant.zeta_dot(zeta, q_dot), plant.forward_dynamics(zeta, q_dot, tau, f_ext)])

    controller.reset()
    logged, independent = [], []
    for k in range(int(round(duration / period))):
        t = k * period
        ref = reference(plant, t)
        output = controller.compute(t, state[:n_zeta], state[n_zeta:], ref, period)
        logged.append(output.signals["e"])
        independent.append(pose_error(plant.pose(state[:n_zeta]), ref.pose))
        tau = output.tau
        k1 = rhs(state, tau)
        k2 = rhs(state + 0.5 * period * k1, tau)
        k3 = rhs(state + 0.5 * period * k2, tau)
        k4 = rhs(state + period * k3, tau)
        state = state + period / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        assert np.all(np.isfinite(state)) and np.abs(independent[-1]).max() < 1.0, f"diverged at t = {t:.4g} s"
    logged, independent = np.array(logged), np.array(independent)
    np.testing.assert_allclose(logged, independent, atol=1e-12)
    return logged


def assert_converging(errors, *, final_bound, shrink=0.5):
    """|e| stays bounded by its initial size, and its last value is ≤ ``final_bound`` and ≤ shrink·|e(0)|."""
    size = np.abs(errors).max(axis=1)
    assert size.max() <= 1.05 * size[0], f"error grew to {size.max():.3g} from {size[0]:.3g}"
    assert size[-1] <= final_bound
    assert size[-1] <= shrink * size[0]


# -------------------------------------------------------------------------------------- stub kinematics
class StubKinematics:
    """A fixed pose and an invertible fixed J (6×6), so τ can be computed by hand. No dynamics at all."""

    n_q = 6
    n_zeta = 6

    def __init__(self, pose, jac):
        self._pose, self._jac = np.asarray(pose, float), np.asarray(jac, float)

    def pose(self, zeta):
        return self._pose.copy()

    def jacobian(self, zeta):
        return self._jac.copy()

    def zeta_dot(self, zeta, qdot):
        return np.asarray(qdot, float).copy()


@pytest.fixture
def stub():
    rng = np.random.default_rng(7)
    jac = np.eye(6) + 0.3 * rng.standard_normal((6, 6))
    x = np.array([0.4, -0.2, 0.9, 3.1, 1.2, -3.0])
    return StubKinematics(x, jac)


@pytest.fixture
def hand_case(stub):
    """q̇, reference and the hand-computed e (wrapped), ė, γ for the stub."""
    qdot = np.array([0.3, -0.1, 0.2, 0.05, -0.4, 0.25])
    x_d = np.array([0.35, -0.1, 0.95, -3.1, 1.25, 3.0])           # φ, ψ errors cross ±π
    ref = Reference(x_d, np.array([0.1, 0.0, -0.2, 0.3, 0.0, 0.1]), np.array([1.0, -1.0, 0.5, 0.0, 0.2, 0.0]))
    e = stub.pose(None) - x_d
    e[3] -= 2 * np.pi                                              # 6.2 → 6.2 − 2π
    e[5] += 2 * np.pi                                              # −6.0 → −6.0 + 2π
    e_dot = stub.jacobian(None) @ qdot - ref.velocity
    return qdot, ref, e, e_dot


def test_pid_law_by_hand(stub, hand_case):
    qdot, ref, e, e_dot = hand_case
    k_p, k_i, lam, k_eps = np.arange(1.0, 7.0), 0.5, np.array([1, 2, 3, 4, 5, 6.0]), 0.7
    pid = TaskSpacePID(stub, k_p=k_p, k_i=k_i, lam=lam, k_eps=k_eps)
    integral = np.array([0.1, -0.2, 0.0, 0.3, 0.05, -0.1])
    pid.set_state(integral)
    out = pid.evaluate(0.0, np.zeros(6), qdot, ref)
    gamma = e_dot + lam * e
    jac_t = stub.jacobian(None).T
    np.testing.assert_allclose(out.signals["e"], e, atol=1e-12)
    np.testing.assert_allclose(out.signals["gamma"], gamma, atol=1e-12)
    np.testing.assert_allclose(out.signals["tau_p"], -jac_t @ (k_p * gamma), atol=1e-12)
    np.testing.assert_allclose(out.signals["tau_i"], -jac_t @ (k_i * integral), atol=1e-12)
    np.testing.assert_allclose(out.signals["tau_sgn"], -jac_t @ (k_eps * np.sign(gamma)), atol=1e-12)
    np.testing.assert_allclose(out.tau, jac_t @ (-k_eps * np.sign(gamma) - k_p * gamma - k_i * integral),
                               atol=1e-12)
    np.testing.assert_allclose(out.state_rate, gamma, atol=1e-12)
    assert "g_hat" not in out.signals and "tau_g" not in out.signals


def test_pid_compute_is_evaluate_plus_euler_and_reset(stub, hand_case):
    qdot, ref, *_ = hand_case
    pid = TaskSpacePID(stub)
    out = pid.evaluate(0.0, np.zeros(6), qdot, ref)
    computed = pid.compute(0.0, np.zeros(6), qdot, ref, 0.01)
    np.testing.assert_allclose(computed.tau, out.tau, atol=1e-12)
    np.testing.assert_allclose(pid.get_state(), 0.01 * out.state_rate, atol=1e-15)
    pid.reset()
    np.testing.assert_array_equal(pid.get_state(), np.zeros(6))
    with pytest.raises(ValueError, match="dt must be > 0"):
        pid.compute(0.0, np.zeros(6), qdot, ref, 0.0)


def test_sliding_mode_law_by_hand(stub, hand_case):
    qdot, ref, e, e_dot = hand_case
    k_s, phi = np.array([5.0, 4, 3, 2, 1, 0.5]), 0.3
    smc = SlidingMode(stub, k_s=k_s, boundary_layer=phi, k_p=2.0, lam=1.5)
    out = smc.evaluate(0.0, np.zeros(6), qdot, ref)
    gamma = e_dot + 1.5 * e
    assert np.any(np.abs(gamma) < phi) and np.any(np.abs(gamma) > phi)   # both branches of sat
    jac_t = stub.jacobian(None).T
    sat = np.clip(gamma / phi, -1.0, 1.0)
    np.testing.assert_allclose(out.signals["tau_s"], -jac_t @ (k_s * sat), atol=1e-12)
    np.testing.assert_allclose(out.tau, jac_t @ (-k_s * sat - 2.0 * gamma), atol=1e-12)
    assert out.state_rate.shape == (0,) and smc.get_state().shape == (0,)
    pure = SlidingMode(stub, k_s=k_s, boundary_layer=0.0, k_p=2.0, lam=1.5).evaluate(0.0, np.zeros(6), qdot, ref)
    np.testing.assert_allclose(pure.signals["tau_s"], -jac_t @ (k_s * np.sign(gamma)), atol=1e-12)


def test_measured_force_term(stub, hand_case):
    qdot, ref, *_ = hand_case
    force = np.array([20.0, -3.0, 1.0, 0.5, 0.0, -0.2])
    jac_t = stub.jacobian(None).T
    for cls in (TaskSpacePID, SlidingMode):
        off = cls(stub).evaluate(0.0, np.zeros(6), qdot, ref, f_ext=force)
        on = cls(stub, measured_force=True).evaluate(0.0, np.zeros(6), qdot, ref, f_ext=force)
        np.testing.assert_array_equal(off.signals["tau_force"], np.zeros(6))
        np.testing.assert_allclose(on.signals["tau_force"], -jac_t @ force, atol=1e-12)
        np.testing.assert_allclose(on.tau - off.tau, -jac_t @ force, atol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(k_p=0.0), "k_p must be > 0"), (dict(k_p=[1.0, 2.0]), "k_p must be a scalar or have shape"),
    (dict(k_i=-1.0), "k_i must be >= 0"), (dict(lam=np.nan), "lam must be finite"),
    (dict(k_eps=-0.1), "k_eps must be >= 0"), (dict(boundary_layer=-1.0), "boundary_layer must be >= 0"),
    (dict(measured_force="yes"), "measured_force must be True or False"),
    (dict(task_indices=[0, 1, 2]), "task_indices must have n \\+ 2 = 6 entries"),
    (dict(task_indices=[0, 1, 2, 3, 4, 6]), "task_indices must lie in 0..5"),
    (dict(task_indices=[0, 1, 2, 3, 4, 4]), "task_indices must be distinct"),
])
def test_pid_invalid_options(stub, kwargs, match):
    with pytest.raises(ValueError, match=match):
        TaskSpacePID(stub, **kwargs)


def test_sliding_mode_and_computed_torque_invalid_options(stub, plant):
    with pytest.raises(ValueError, match="k_s must be >= 0"):
        SlidingMode(stub, k_s=-1.0)
    with pytest.raises(ValueError, match="mass_scale must be > 0"):
        ComputedTorque(plant, mass_scale=0.0)
    with pytest.raises(TypeError, match="ComputedTorque needs a SlopeModel"):
        ComputedTorque(stub)


# ----------------------------------------------------------------------------------- computed torque
def test_scaled_robot_scales_every_mass_and_inertia_only(plant):
    robot = plant.robot
    scaled = scaled_robot(robot, 1.5)
    assert scaled.total_mass == pytest.approx(1.5 * robot.total_mass)
    assert robot.total_mass == pytest.approx(18.3)                    # the original is untouched
    np.testing.assert_allclose(scaled.platform.body.inertia, 1.5 * robot.platform.body.inertia)
    assert scaled.platform.wheels.inertia_axle == pytest.approx(1.5 * robot.platform.wheels.inertia_axle)
    assert scaled.platform.wheels.inertia_diametral == pytest.approx(1.5 * robot.platform.wheels.inertia_diametral)
    for link, scaled_link in zip(robot.arm.links, scaled.arm.links, strict=True):
        np.testing.assert_allclose(scaled_link.body.inertia, 1.5 * link.body.inertia)
        np.testing.assert_array_equal(scaled_link.body.com, link.body.com)
        assert (scaled_link.d, scaled_link.a, scaled_link.alpha) == (link.d, link.a, link.alpha)
    mismatched = SlopeModel(scaled, SLOPE_DEG)
    zeta = reference_zeta(plant, Q0)
    np.testing.assert_allclose(mismatched.mass_matrix(zeta), 1.5 * plant.mass_matrix(zeta), atol=1e-12)
    np.testing.assert_allclose(mismatched.jacobian(zeta), plant.jacobian(zeta), atol=1e-12)


def test_computed_torque_law_is_task_space_model_plus_pid(plant):
    zeta = reference_zeta(plant, Q0) + 0.01
    qdot = np.array([0.2, -0.1, 0.3, 0.1, -0.2, 0.4])
    ref = reference(plant, 0.7)
    for scale in (1.0, 0.7):
        ct = ComputedTorque(plant, mass_scale=scale, k_p=3.0, k_i=2.0, lam=1.5)
        integral = np.linspace(-0.1, 0.1, 6)
        ct.set_state(integral)
        out = ct.evaluate(0.0, zeta, qdot, ref)
        model = SlopeModel(scaled_robot(plant.robot, scale), SLOPE_DEG)
        task_mass, task_coriolis, task_gravity = model.task_space(zeta, qdot)
        e = pose_error(plant.pose(zeta), ref.pose)
        e_dot = plant.pose_rate(zeta, qdot) - ref.velocity
        x_gamma_dot, x_gamma_ddot = ref.velocity - 1.5 * e, ref.acceleration - 1.5 * e_dot
        gamma = e_dot + 1.5 * e
        g = task_mass @ x_gamma_ddot + task_coriolis @ x_gamma_dot + task_gravity
        jac = plant.jacobian(zeta)
        np.testing.assert_allclose(out.signals["g"], g, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(out.tau, jac.T @ (g - 3.0 * gamma - 2.0 * integral), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(out.tau, sum(out.signals[k] for k in ("tau_g", "tau_sgn", "tau_p", "tau_i",
                                                                         "tau_force")), atol=1e-10)
    assert ComputedTorque(plant, mass_scale=0.7).name == "computed_torque_mass0.7"


@pytest.mark.parametrize("make", [
    lambda model, rows: TaskSpacePID(model, task_indices=rows),
    lambda model, rows: ComputedTorque(model, mass_scale=1.2, task_indices=rows),
    lambda model, rows: SlidingMode(model, task_indices=rows)], ids=["pid", "computed_torque", "sliding_mode"])
def test_baselines_on_a_3_dof_arm_with_task_indices(make):
    model = SlopeModel(robot_with_arm(3), SLOPE_DEG)
    rows = (0, 1, 2, 3, 4)
    with pytest.raises(ValueError, match="task_indices is required for an arm with n = 3 joints"):
        make(model, None)
    controller = make(model, rows)
    zeta = np.concatenate([np.zeros(5), [0.0, 0.8, 0.3]])
    ref = Reference(model.pose(zeta) + 0.01, np.zeros(6), np.zeros(6))
    out = controller.compute(0.0, zeta, np.full(model.n_q, 0.1), ref, 1e-3)
    assert out.tau.shape == (5,) and np.all(np.isfinite(out.tau))
    assert out.signals["gamma"].shape == (5,) and out.signals["e"].shape == (6,)


# --------------------------------------------------------------------------- closed loop, builtin robot
def test_pid_tracks_on_the_slope(plant):
    errors = closed_loop(plant, TaskSpacePID(plant, **TEST_GAINS))
    assert_converging(errors, final_bound=0.015)


def test_computed_torque_exact_model_tracks_closely(plant):
    errors = closed_loop(plant, ComputedTorque(plant, **TEST_GAINS))
    assert_converging(errors, final_bound=1e-3, shrink=0.02)


def test_computed_torque_mismatched_model_tracks(plant):
    errors = closed_loop(plant, ComputedTorque(plant, mass_scale=1.5, **TEST_GAINS))
    assert_converging(errors, final_bound=0.01)


def test_sliding_mode_tracks(plant):
    smc = SlidingMode(plant, k_p=TEST_GAINS["k_p"], lam=TEST_GAINS["lam"], k_s=50.0, boundary_layer=0.5)
    errors = closed_loop(plant, smc)
    assert_converging(errors, final_bound=0.03, shrink=0.75)


def test_paper_gains_need_a_control_period_below_16_microseconds(plant):
    """K_P = 100 on the ψ row against the wrist-roll inertia (8·10⁻⁴ kg·m²) gives a mode of 1.25·10⁵ 1/s:
    a sampled (ZOH) controller is stable only for T < 2/1.25·10⁵ = 1.6·10⁻⁵ s."""
    pid = TaskSpacePID(plant)                                   # the paper's K_P = 100, K_I = 10, Λ = 2
    closed_loop(plant, pid, period=1e-5, duration=0.005)
    with pytest.raises(AssertionError, match="diverged"):
        closed_loop(plant, pid, period=2e-5, duration=0.005)
