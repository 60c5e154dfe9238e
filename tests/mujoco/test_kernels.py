"""The compiled reads and writes of MuJoCo's state (momaslope.mujoco.kernels) against plain NumPy twins and
MuJoCo's own functions (mj_forward's xpos/xmat, data.contact.pos, mj_jac), and the ctypes step (mujoco.capi)
against the bindings' mj_step."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from momaslope import SlopeModel, load_robot
from momaslope.model.kinematics import euler_zyz, euler_zyz_rate_matrix, wrap_angle
from momaslope.mujoco.capi import addresses, functions, library_path
from momaslope.mujoco.kernels import (external_wrench_into, measure_into, wheel_contact_points_into,
                                      wheel_slip_into)
from momaslope.mujoco.robot import MujocoRobot

ROBOT = load_robot("pioneer3dx-powercube4")


def _robot(zeta, qdot=None, *, slope=30.0, friction=1.0):
    plant = SlopeModel(ROBOT, slope)
    mj = MujocoRobot(ROBOT, slope, friction=friction, timestep=1e-5)
    mj.set_state(zeta, np.zeros(6) if qdot is None else qdot)
    mj.settle(0.01, plant.null_space(zeta).T @ plant.gravity(zeta))
    return mj, plant


ZETA = np.array([0.3, -0.2, 2.9, 0.4, -0.7, 0.3, -0.6, -0.9, 0.5])


def _wrench_twin(mj, f_ext):
    """The NumPy form of F_ext → xfrc_applied (as MujocoRobot computed it before the kernel)."""
    data = mj.data
    rotation_sb = mj.rotation_base_slope.T
    force = rotation_sb @ f_ext[:3]
    moment = np.zeros(3)
    if np.any(f_ext[3:]):
        euler = euler_zyz(mj.rotation_base_slope @ data.site_xmat[mj._site].reshape(3, 3))
        moment = rotation_sb @ np.linalg.solve(euler_zyz_rate_matrix(euler).T, f_ext[3:])
    lever = data.site_xpos[mj._site] - data.xipos[mj._end_body]
    return np.concatenate([force, moment + np.cross(lever, force)])


def test_measure_reads_the_free_joint_as_mj_forward_places_the_body():
    mj, _ = _robot(ZETA)
    rng = np.random.default_rng(3)
    for _ in range(200):  # wander, then compare with the derived frame of the same state
        mj.step(rng.normal(size=6) * 2.0, np.zeros(6))
    mujoco.mj_forward(mj.model, mj.data)
    zeta, qdot = mj.measure()
    rotation = mj.data.xmat[mj._platform].reshape(3, 3)
    np.testing.assert_allclose(zeta[:2], mj.data.xpos[mj._platform][:2], rtol=0, atol=1e-15)
    assert zeta[2] == pytest.approx(ZETA[2] + wrap_angle(math.atan2(rotation[1, 0], rotation[0, 0]) - ZETA[2]),
                                    abs=1e-12)
    np.testing.assert_array_equal(zeta[3:], mj.data.qpos[mj._qpos])
    np.testing.assert_array_equal(qdot, mj.data.qvel[mj._qvel])


def test_measure_unwraps_the_heading_across_pi():
    mj, _ = _robot(np.array([0, 0, math.pi - 1e-3, 0, 0, 0, -0.6, -0.9, 0.0]))
    yaw = np.array([math.pi - 1e-3])
    zeta, qdot = np.zeros(9), np.zeros(6)
    a = mj._free_qpos
    for heading in (math.pi - 1e-3, math.pi + 0.2, 3 * math.pi + 0.1):  # a full turn and a bit, continuously
        mj.data.qpos[a + 3:a + 7] = [math.cos(heading / 2), 0, 0, math.sin(heading / 2)]
        measure_into(mj.arrays, mj.index, yaw, zeta, qdot)
        assert zeta[2] == pytest.approx(heading if heading < 3 else math.pi + 0.2 + wrap_angle(heading - math.pi - 0.2))


@pytest.mark.parametrize("f_ext", [np.zeros(6), np.array([20.0, 0, 0, 0, 0, 0]),
                                   np.array([-5.0, 12.0, 7.0, 0.3, -0.8, 0.5])])
def test_external_wrench_equals_its_numpy_twin(f_ext):
    mj, _ = _robot(ZETA)
    mujoco.mj_kinematics(mj.model, mj.data)
    external_wrench_into(mj.arrays, mj.index, f_ext)
    np.testing.assert_allclose(mj.data.xfrc_applied[mj._end_body], _wrench_twin(mj, f_ext), rtol=1e-13, atol=1e-13)
    assert not np.any(np.delete(mj.data.xfrc_applied, mj._end_body, axis=0))


def test_contact_points_are_where_mujoco_puts_the_contacts():
    mj, _ = _robot(ZETA)
    mj.forward(np.zeros(6), np.zeros(6))
    points = np.zeros((2, 3))
    wheel_contact_points_into(mj.arrays, mj.index, points)
    np.testing.assert_allclose(points, mj.contact_points(), rtol=0, atol=1e-15)
    assert np.all(points[:, 2] < 0)  # halfway into the penetration, below the surface
    # a wheel off the plane: its lowest point
    mj.data.qpos[mj._free_qpos + 2] += 0.01
    mj.forward(np.zeros(6), np.zeros(6))
    wheel_contact_points_into(mj.arrays, mj.index, points)
    centres = mj.data.geom_xpos[mj._geoms[:2]]
    np.testing.assert_allclose(points, centres - [0, 0, ROBOT.platform.wheel_radius], atol=1e-15)
    np.testing.assert_allclose(mj.contact_points(), points, atol=1e-15)


def test_slip_velocity_is_the_material_points_velocity_by_mj_jac():
    mj, _ = _robot(ZETA, qdot=np.array([1.5, -0.7, 0.2, 0.1, -0.3, 0.4]))
    mj.data.qvel[:6] = [0.05, -0.02, 0.01, 0.3, -0.2, 0.4]  # the free body moving and turning too
    mj.forward(np.zeros(6), np.zeros(6))
    along, across = mj.slip_velocities()
    rotation = mj.data.xmat[mj._platform].reshape(3, 3)
    heading = rotation[:2, 0] / np.linalg.norm(rotation[:2, 0])
    jacp = np.zeros((3, mj.model.nv))
    for wheel, body in enumerate(mj._wheels):
        point = mj.data.contact.pos[[i for i in range(mj.data.ncon) if mj._geoms[wheel] in
                                     (mj.data.contact.geom1[i], mj.data.contact.geom2[i])][0]]
        mujoco.mj_jac(mj.model, mj.data, jacp, None, point, body)
        velocity = jacp @ mj.data.qvel
        assert along[wheel] == pytest.approx(velocity[:2] @ heading, abs=1e-12)
        assert across[wheel] == pytest.approx(velocity[0] * -heading[1] + velocity[1] * heading[0], abs=1e-12)
    speeds = np.zeros((2, 2))
    wheel_slip_into(mj.arrays, mj.index, mj.contact_points(), speeds[0], speeds[1])
    np.testing.assert_array_equal(speeds, [along, across])


def test_the_ctypes_step_is_the_bindings_step():
    assert library_path().is_file()
    step1, step2 = functions()
    runs = []
    for split in (False, True):
        mj, plant = _robot(ZETA)
        tau = plant.null_space(ZETA).T @ plant.gravity(ZETA)
        model_address, data_address = addresses(mj.model, mj.data)
        for _ in range(300):
            if split:
                step1(model_address, data_address)
                mj.data.ctrl[mj._actuators] = tau
                step2(model_address, data_address)
            else:
                mj.data.ctrl[mj._actuators] = tau
                mujoco.mj_step(mj.model, mj.data)
        runs.append(np.concatenate([mj.data.qpos, mj.data.qvel]))
    np.testing.assert_array_equal(*runs)


def test_a_forward_at_a_sample_does_not_change_the_trajectory():
    """MujocoRobot.forward (the log sample's readings) changes no state: the run is the same without it."""
    runs = []
    for readings in (False, True):
        mj, plant = _robot(ZETA)
        tau = plant.null_space(ZETA).T @ plant.gravity(ZETA)
        for k in range(400):
            if readings and k % 37 == 0:
                mj.forward(tau * 0.5, np.array([3.0, 0, 0, 0.1, 0, 0]))
                mj.contact_state()
            mj.step(tau, np.array([20.0, 0, 0, 0, 0, 0]))
        runs.append(np.concatenate([mj.data.qpos, mj.data.qvel]))
    np.testing.assert_array_equal(*runs)
