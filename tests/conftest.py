"""Shared fixtures: the builtin robot, models on several slopes, arms of other sizes, seeded generators."""

from __future__ import annotations

import numpy as np
import pytest

from momaslope import SlopeModel, load_robot

from .helpers import SLOPES_DEG, robot_with_arm


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def robot():
    return load_robot("pioneer3dx-powercube4")


@pytest.fixture(scope="session", params=SLOPES_DEG, ids=lambda s: f"slope{s:g}")
def model(request, robot):
    return SlopeModel(robot, request.param)


@pytest.fixture(scope="session", params=[1, 2, 4, 6], ids=lambda n: f"n{n}")
def model_any_arm(request):
    return SlopeModel(robot_with_arm(request.param), 30.0)


@pytest.fixture(autouse=True)
def _no_browser_outlives_its_test():
    """A browser test that fails or times out with Chromiums still running must not leave them to take the CPU
    from the rest of the suite (tests/viz/chromium.py)."""
    yield
    import sys
    module = sys.modules.get("tests.viz.chromium")
    if module is not None:
        module.kill_leftovers()
