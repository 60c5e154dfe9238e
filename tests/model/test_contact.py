"""Contact forces and stability measures: static closed forms by hand, the wrench against the rate of the
total momentum, the tangential forces against λ of eq. (6), the lateral split, a point-mass tip angle."""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from momaslope import SlopeModel
from momaslope.model.contact import critical_slopes, friction_needed, slope_wrench
from momaslope.model.kinematics import dh_transform, rot_z
from momaslope.model.pinocchio_model import GRAVITY
from momaslope.robot import RigidBody

from ..helpers import random_configuration

HEADINGS_DEG = [0.0, 35.0, 90.0, 180.0, -120.0]


def _com_by_hand(robot, joints):
    """COM (3,) in the platform frame from P (O_m on the surface): the robot file's bodies chained by DH."""
    platform = robot.platform
    up = np.array([0.0, 0.0, platform.wheel_radius])
    masses = [platform.body.mass, 2 * platform.wheels.mass]
    points = [up + platform.body.com, up]
    frame = np.eye(4)
    frame[:3, 3] = up + [platform.mount_forward, 0.0, platform.mount_height]
    for link, angle in zip(robot.arm.links, joints):
        frame = frame @ dh_transform(angle + link.theta_offset, link.d, link.a, link.alpha)
        masses.append(link.body.mass)
        points.append(frame[:3, :3] @ link.body.com + frame[:3, 3])
    masses = np.array(masses)
    return masses @ np.array(points) / masses.sum(), masses.sum()


def _static_normals_by_hand(robot, joints, slope, heading):
    """Moment balance about P in platform axes: gravity at the COM against N_L, N_R (y = ±d/2), N_C (x = −c)."""
    com, mass = _com_by_hand(robot, joints)
    gravity_m = GRAVITY * np.array([-math.sin(slope) * math.cos(heading), math.sin(slope) * math.sin(heading),
                                    -math.cos(slope)])
    weight = mass * gravity_m
    moment = np.cross(com, weight)            # gravity's moment about P; the slope's is its negative
    f_z, m_x, m_y = -weight[2], -moment[0], -moment[1]
    caster = m_y / robot.platform.caster_offset
    half = robot.platform.track / 2
    left = (f_z - caster) / 2 + m_x / (2 * half)
    right = (f_z - caster) / 2 - m_x / (2 * half)
    return np.array([left, right, caster]), mass


@pytest.mark.parametrize("heading_deg", HEADINGS_DEG)
def test_static_normal_forces_match_hand_moment_balance(robot, heading_deg):
    joints = np.radians([20.0, 40.0, 30.0, 90.0])
    for slope_deg in (0.0, 20.0, 35.0):
        model = SlopeModel(robot, slope_deg)
        zeta = np.r_[0.3, -0.2, math.radians(heading_deg), 0.4, -0.7, joints]
        state = model.contact_forces(zeta, np.zeros(6), np.zeros(6))
        expected, mass = _static_normals_by_hand(robot, joints, model.slope, math.radians(heading_deg))
        np.testing.assert_allclose(state.normal, expected, atol=1e-9)
        assert state.normal.sum() == pytest.approx(mass * GRAVITY * math.cos(model.slope), abs=1e-9)


def test_sum_of_normals_and_tangential_total_at_rest(model, rng):
    """Arm still: Σ N = m g cos θ and the wheels' tangential forces add up to m g sin θ up the slope."""
    weight = model.robot.total_mass * GRAVITY
    for _ in range(5):
        zeta = random_configuration(rng, model)
        state = model.contact_forces(zeta, np.zeros(6), np.zeros(6))
        assert state.normal.sum() == pytest.approx(weight * math.cos(model.slope), abs=1e-9)
        total_m = state.tangential.sum(axis=0)                 # [along X_m, along Y_m]
        total_s = rot_z(zeta[2])[:2, :2] @ total_m
        np.testing.assert_allclose(total_s, [weight * math.sin(model.slope), 0.0], atol=1e-9)


def test_friction_demand_at_rest_facing_uphill(robot):
    """Frictionless caster: the wheels carry m g sin θ alone, half each, μ_req = (m g sin θ / 2) / N_wheel."""
    joints = np.radians([0.0, 30.0, 30.0, 180.0])
    for slope_deg in (10.0, 30.0, 40.0):
        model = SlopeModel(robot, slope_deg)
        state = model.contact_forces(np.r_[0.0, 0.0, 0.0, 0.0, 0.0, joints], np.zeros(6), np.zeros(6))
        normals, mass = _static_normals_by_hand(robot, joints, model.slope, 0.0)
        along = mass * GRAVITY * math.sin(model.slope) / 2
        np.testing.assert_allclose(state.tangential, [[along, 0.0], [along, 0.0]], atol=1e-9)
        np.testing.assert_allclose(state.friction_demand, along / normals[:2], rtol=1e-9)


def _momentum_about_origin(model, data, zeta, zeta_dot):
    hg = pin.computeCentroidalMomentum(model.pin_model, data, zeta, zeta_dot)
    com = data.com[0]
    return np.r_[hg.linear, hg.angular + np.cross(com, hg.linear)]


def test_wrench_equals_rate_of_total_momentum(robot, rng):
    """Independent route: slope wrench = d(total momentum about O_S)/dt − gravity − F_ext (central differences)."""
    model = SlopeModel(robot, 25.0)
    data = model.pin_model.createData()
    mass = robot.total_mass
    for _ in range(4):
        zeta = random_configuration(rng, model)
        zeta_dot, zeta_ddot = rng.normal(size=model.n_zeta), rng.normal(size=model.n_zeta)
        force_b = rng.normal(size=3) * 20
        h = 1e-5
        rate = (_momentum_about_origin(model, data, zeta + h * zeta_dot + h * h / 2 * zeta_ddot,
                                       zeta_dot + h * zeta_ddot)
                - _momentum_about_origin(model, data, zeta - h * zeta_dot + h * h / 2 * zeta_ddot,
                                         zeta_dot - h * zeta_ddot)) / (2 * h)
        com = pin.centerOfMass(model.pin_model, data, zeta)
        weight = mass * model.gravity_vector
        tip = model.end_effector_transform(zeta)[:3, 3]
        force_s, tip_s = model.rotation_base_slope.T @ force_b, model.rotation_base_slope.T @ tip
        expected = rate - np.r_[weight, np.cross(com, weight)] - np.r_[force_s, np.cross(tip_s, force_s)]
        force, moment, _ = slope_wrench(model, zeta, zeta_dot, zeta_ddot, np.r_[force_b, 0, 0, 0])
        np.testing.assert_allclose(np.r_[force, moment], expected, atol=1e-5 * (1 + np.abs(expected).max()))


def test_external_moment_enters_as_the_models_generalised_force(robot, rng):
    """F_ext with Euler-angle components: the RNEA route's generalised forces equal RNEA − (∂x/∂ζ)ᵀF_ext."""
    model = SlopeModel(robot, 30.0)
    zeta = random_configuration(rng, model)
    zeta_dot, zeta_ddot, f_ext = (rng.normal(size=model.n_zeta), rng.normal(size=model.n_zeta),
                                  rng.normal(size=6) * 10)
    _, _, generalized = slope_wrench(model, zeta, zeta_dot, zeta_ddot, f_ext)
    expected = pin.rnea(model.pin_model, model.pin_model.createData(), zeta, zeta_dot, zeta_ddot) \
        - model.pose_gradient(zeta).T @ f_ext
    np.testing.assert_allclose(generalized, expected, atol=1e-9)


def test_tangential_forces_agree_with_wrench_and_lambda(robot, rng):
    """Longitudinal forces close f_x and m_z of the wrench; with q̈ from forward dynamics they are λ₁, λ₂ of
    eq. (6) and the lateral total is −λ₃; the lateral split is in proportion to the normal loads."""
    model = SlopeModel(robot, 30.0)
    half = robot.platform.track / 2
    for _ in range(4):
        zeta, qdot = random_configuration(rng, model), rng.normal(size=6)
        tau, f_ext = rng.normal(size=6) * 5, np.r_[rng.normal(size=3) * 20, 0, 0, 0]
        qddot = model.forward_dynamics(zeta, qdot, tau, f_ext)
        state = model.contact_forces(zeta, qdot, qddot, f_ext)
        rotation = rot_z(zeta[2])
        force_m, moment_m = rotation.T @ state.force, rotation.T @ state.moment
        (long_l, lat_l), (long_r, lat_r) = state.tangential
        assert long_l + long_r == pytest.approx(force_m[0], abs=1e-8)
        assert half * (long_r - long_l) == pytest.approx(moment_m[2], abs=1e-8)
        assert lat_l + lat_r == pytest.approx(force_m[1], abs=1e-8)
        lam = model.constraint_forces(zeta, qdot, tau, f_ext)
        np.testing.assert_allclose([long_l, long_r, lat_l + lat_r], [lam[0], lam[1], -lam[2]], atol=1e-8)
        np.testing.assert_allclose(state.tau, tau, atol=1e-9)
        assert lat_l * state.normal[1] == pytest.approx(lat_r * state.normal[0], abs=1e-8)


def test_friction_needed_is_the_best_lateral_split(rng):
    """μ_min against a brute-force search over the lateral split, including splits outside [0, L]; it never
    exceeds the proportional split's max μ_req and equals it with no lateral force."""
    for _ in range(200):
        longitudinal, lateral, normal = rng.normal(size=2) * 20, rng.normal() * 30, rng.uniform(1, 100, size=2)
        shares = np.linspace(-1.0, 2.0, 300_001)
        ratios = np.maximum(np.hypot(longitudinal[0], shares * lateral) / normal[0],
                            np.hypot(longitudinal[1], (1 - shares) * lateral) / normal[1])
        needed = friction_needed(longitudinal, lateral, normal)
        assert needed <= ratios.min() + 1e-12  # no split on the grid does better: the optimum ...
        assert needed == pytest.approx(ratios.min(), rel=1e-5)  # ... to the grid's resolution
        proportional = np.hypot(longitudinal, lateral * normal / normal.sum()) / normal
        assert needed <= proportional.max() + 1e-12
        assert friction_needed(longitudinal, 0.0, normal) == pytest.approx((np.abs(longitudinal) / normal).max())
    assert friction_needed(np.ones(2), 1.0, np.array([10.0, 0.0])) == math.inf


def test_the_contact_state_carries_the_friction_needed(robot, rng):
    model = SlopeModel(robot, 30.0)
    zeta, qdot = random_configuration(rng, model), rng.normal(size=6)
    qddot = model.forward_dynamics(zeta, qdot, rng.normal(size=6) * 5)
    state = model.contact_forces(zeta, qdot, qddot)
    assert state.friction_needed == friction_needed(state.tangential[:, 0], state.tangential[:, 1].sum(),
                                                     state.normal[:2])
    assert state.friction_needed <= state.friction_demand.max() + 1e-12


def test_zmp_is_the_centre_of_pressure(robot, rng):
    model = SlopeModel(robot, 20.0)
    zeta, qdot, qddot = random_configuration(rng, model), rng.normal(size=6), rng.normal(size=6)
    state = model.contact_forces(zeta, qdot, qddot)
    np.testing.assert_allclose(state.zmp, state.normal @ state.points[:, :2] / state.normal.sum(), atol=1e-12)
    inside = bool(np.all(state.normal > 0))
    assert (state.zmp_margin > 0) == inside


def test_contact_is_continuous_and_affine_in_the_external_force(robot, rng):
    """At a fixed motion, the picture is affine in F_ext and tends to the force-free one (no jump at F → 0)."""
    model = SlopeModel(robot, 30.0)
    zeta, qdot, qddot = random_configuration(rng, model), rng.normal(size=6), rng.normal(size=6)
    force = np.r_[20.0, -5.0, 3.0, 0, 0, 0]
    free = model.contact_forces(zeta, qdot, qddot)
    tiny = model.contact_forces(zeta, qdot, qddot, 1e-9 * force)
    full = model.contact_forces(zeta, qdot, qddot, force)
    half = model.contact_forces(zeta, qdot, qddot, 0.5 * force)
    np.testing.assert_allclose(tiny.normal, free.normal, atol=1e-7)
    np.testing.assert_allclose(tiny.tangential, free.tangential, atol=1e-7)
    np.testing.assert_allclose(half.normal, (free.normal + full.normal) / 2, atol=1e-9)
    # a pull along X_B on the tip of a robot at rest: the normal forces change by its moment about P alone
    assert not np.allclose(full.normal, free.normal)


def _point_mass_robot(robot, com):
    """The builtin geometry with every mass but the chassis made negligible and the chassis a point mass."""
    tiny = RigidBody(mass=1e-9, com=np.zeros(3), inertia=np.eye(3) * 1e-12)
    platform = robot.platform
    body = RigidBody(mass=10.0, com=np.asarray(com, dtype=float), inertia=np.eye(3) * 1e-12)
    wheels = dataclasses.replace(platform.wheels, mass=1e-9, inertia_axle=1e-12, inertia_diametral=1e-12)
    links = tuple(dataclasses.replace(link, body=tiny) for link in robot.arm.links)
    return dataclasses.replace(robot, platform=dataclasses.replace(platform, body=body, wheels=wheels),
                               arm=dataclasses.replace(robot.arm, links=links))


def test_point_mass_tips_at_atan_distance_over_height(robot):
    """A point mass at distance a behind the axle and height h: tips forwards (facing downhill) at atan(a/h);
    across the left wheel–caster edge at atan(distance to that edge / h); the contact forces agree."""
    a, height = 0.06, 0.25
    point_robot = _point_mass_robot(robot, [-a, 0.02, height - robot.platform.wheel_radius])
    model = SlopeModel(point_robot, 0.0)
    joints = np.zeros(4)
    slopes = critical_slopes(model, joints, heading=math.pi)
    assert slopes.forwards == pytest.approx(math.degrees(math.atan(a / height)), abs=1e-6)
    assert slopes.steepest_axis == "left-right"
    # the edge from the caster (−c, 0) to the left wheel (0, d/2): distance of (−a, 0.02) to it
    c, half = robot.platform.caster_offset, robot.platform.track / 2
    edge = np.array([c, half]) / math.hypot(c, half)
    outward = np.array([-edge[1], edge[0]])                      # points away from the right wheel
    distance = -np.dot(np.array([-a, 0.02]) - np.array([-c, 0.0]), outward)
    # tilt so that downhill is along `outward` in platform axes: u = (−cos ψ, sin ψ)
    heading = math.atan2(outward[1], -outward[0])
    at_heading = critical_slopes(model, joints, heading=heading)
    critical = math.degrees(math.atan(distance / height))
    assert at_heading.steepest_deg == pytest.approx(critical, abs=1e-6)
    assert at_heading.steepest_axis == "caster-left"
    for slope_deg, stands in ((critical - 0.5, True), (critical + 0.5, False)):
        state = SlopeModel(point_robot, slope_deg).contact_forces(np.r_[0, 0, heading, 0, 0, joints],
                                                                 np.zeros(6), np.zeros(6))
        assert bool(np.all(state.normal > 0)) is stands
        assert (state.force_angle > 0) is stands
        assert (state.zmp_margin > 0) is stands


def test_force_angle_sign_matches_the_opposite_normal_force(robot, rng):
    """With inertia, F_ext and its moments: the moment about a tip-over axis is held by the contact opposite
    it alone, so θ_i < 0 exactly when that normal force is negative ([left-right, right-caster, caster-left]
    face [caster, left, right])."""
    model = SlopeModel(robot, 30.0)
    signs_seen = set()
    for _ in range(40):
        zeta, qdot, qddot = random_configuration(rng, model), rng.normal(size=6) * 2, rng.normal(size=6) * 8
        f_ext = rng.normal(size=6) * np.r_[40, 40, 40, 5, 5, 5]
        state = model.contact_forces(zeta, qdot, qddot, f_ext)
        opposite = state.normal[[2, 0, 1]]
        np.testing.assert_array_equal(np.sign(state.force_angles), np.sign(opposite))
        assert (state.force_angle > 0) == bool(np.all(state.normal > 0))
        signs_seen.update(np.sign(opposite))
    assert signs_seen == {-1.0, 1.0}   # both cases were exercised


def test_the_small_cross_product_is_numpys_bit_for_bit(rng):
    """contact._cross replaces np.cross in the per-sample contact code: the same bits, over 13 decades."""
    from momaslope.model.contact import _cross
    for _ in range(2000):
        a = rng.normal(size=3) * 10.0 ** rng.uniform(-6, 6)
        b = rng.normal(size=3) * 10.0 ** rng.uniform(-6, 6)
        assert np.array_equal(_cross(a, b), np.cross(a, b))


def _force_angle_by_hand(points, com, force, moment):
    """Papadopoulos & Rey (2000), built differently from the code: per edge of the support triangle (taken
    counter-clockwise seen from +Z), the axis point Q nearest the COM and l = Q − c; the equivalent force f*
    in the plane normal to the axis has f's component along l̂ and the component along â × l̂ that gives the
    same moment about the axis as f at the COM plus the moment n; θ is the signed angle from l̂ to f* about
    â; the distance is that of Q from f*'s line of action through the COM, |l × f̂*|."""
    if np.cross(points[1] - points[0], points[2] - points[0])[2] < 0:
        points = points[[1, 0, 2]]
    betas = []
    for start, end in ((points[0], points[1]), (points[1], points[2]), (points[2], points[0])):
        axis = (end - start) / np.linalg.norm(end - start)
        along = np.dot(com - start, axis)
        lever = start + along * axis - com
        unit = lever / np.linalg.norm(lever)
        side = np.cross(axis, unit)
        # moment of the applied loads about the axis (taken through Q): â·((c − Q) × f) + â·n
        about_axis = np.dot(axis, np.cross(-lever, force)) + np.dot(axis, moment)
        # f* = a·l̂ + b·(â × l̂) applied at c: â·((c − Q) × f*) = b·â·(−l × (â × l̂)) = b·|l| (for l ⟂ â)
        f_star = np.dot(force, unit) * unit + about_axis / np.dot(axis, np.cross(-lever, side)) * side
        f_unit = f_star / np.linalg.norm(f_star)
        angle = math.atan2(np.dot(np.cross(unit, f_unit), axis), np.dot(unit, f_unit))
        distance = np.linalg.norm(np.cross(lever, f_unit))
        betas.append(angle * distance * np.linalg.norm(f_star))
    return min(betas)


@pytest.mark.parametrize("clockwise", [False, True])
def test_force_angle_measure_against_an_independent_computation(rng, clockwise):
    """With the net force oblique to each axis's lever (so ‖d_i‖ ≠ ‖l_i‖) and a moment, the measure is the
    2000 form β = min θ_i‖d_i‖‖f_i*‖; a measure without the distance term, or with ‖l_i‖ for it, is not."""
    from momaslope.model.contact import force_angle_measure
    points = np.array([[0.0, 0.165, 0.0], [0.0, -0.165, 0.0], [-0.21, 0.0, 0.0]])
    if clockwise:
        points = points[[1, 0, 2]]
    for _ in range(20):
        com = np.array([rng.uniform(-0.15, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.2, 0.5)])
        force = np.array([rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(-200, -120)])
        moment = rng.uniform(-15, 15, 3)
        beta, _ = force_angle_measure(points, com, force, moment)
        assert beta == pytest.approx(_force_angle_by_hand(points, com, force, moment), rel=1e-9, abs=1e-12)
    # the case is one where the distance term matters: ‖d‖ differs from ‖l‖ by more than the tolerance
    com, force = np.array([-0.05, 0.02, 0.35]), np.array([40.0, -25.0, -160.0])
    beta, _ = force_angle_measure(points, com, force, np.array([3.0, -2.0, 1.0]))
    without_moment, _ = force_angle_measure(points, com, force, np.zeros(3))
    assert abs(beta - without_moment) > 1e-3 * abs(beta)  # the moment enters
    lever = np.array([0.0, 0.165, 0.0]) + np.dot(com - [0.0, 0.165, 0.0], [0, -1, 0]) * np.array([0, -1, 0]) - com
    assert abs(np.linalg.norm(np.cross(lever, force / np.linalg.norm(force))) - np.linalg.norm(lever)) > 1e-3
