"""A payload merged into the last link: mass, COM and inertia by the parallel-axis theorem, and the physics."""

import numpy as np
import pytest

from momaslope import SlopeModel, load_robot
from momaslope.model.pinocchio_model import GRAVITY
from momaslope.robot import RigidBody, combine_bodies, with_payload


def test_combine_two_point_masses_by_hand():
    """1 kg at x = 0 and 3 kg at x = 1: COM at 0.75, I_yy = I_zz = 1·0.75² + 3·0.25² = 0.75."""
    zero = np.zeros((3, 3))
    body = combine_bodies(RigidBody(1.0, np.zeros(3), zero), RigidBody(3.0, np.array([1.0, 0, 0]), zero))
    assert body.mass == 4.0
    np.testing.assert_allclose(body.com, [0.75, 0, 0])
    np.testing.assert_allclose(body.inertia, np.diag([0.0, 0.75, 0.75]), atol=1e-15)


def test_payload_adds_its_weight_at_the_end_effector(rng):
    robot = load_robot("pioneer3dx-powercube4")
    loaded = with_payload(robot, 2.0, [0.0, 0.0, 0.05])
    assert loaded.total_mass == pytest.approx(robot.total_mass + 2.0)
    bare, heavy = SlopeModel(robot, 30.0), SlopeModel(loaded, 30.0)
    for _ in range(5):
        zeta = rng.uniform(-1, 1, bare.n_zeta)
        transform = bare.end_effector_transform(zeta)
        payload_height = (transform[:3, :3] @ [0.0, 0.0, 0.05] + transform[:3, 3])[2]
        assert heavy.energy(zeta, 0 * zeta)[1] - bare.energy(zeta, 0 * zeta)[1] == pytest.approx(
            2.0 * GRAVITY * payload_height, abs=1e-9)
        np.testing.assert_allclose(heavy.pose(zeta), bare.pose(zeta), atol=1e-14)


def test_payload_mass_must_be_positive():
    with pytest.raises(ValueError, match="payload mass must be > 0"):
        with_payload(load_robot("pioneer3dx-powercube4"), 0.0)
