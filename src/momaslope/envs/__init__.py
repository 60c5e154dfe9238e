"""The Gymnasium environment (needs the ``rl`` extra): learning controllers on the same plant, judged by the same metrics.

Importing this package registers :class:`~momaslope.envs.slope_env.SlopeTrackingEnv` with Gymnasium as ``ENV_ID``, so that
``gymnasium.make("momaslope/SlopeTracking-v0", scenario="paper")`` works after ``import momaslope.envs`` (or,
without the import, ``gymnasium.make("momaslope.envs:momaslope/SlopeTracking-v0")``: Gymnasium ≥ 1.0 imports
the module before the id; it no longer reads plugin entry points). ``gymnasium.make_vec(ENV_ID, num_envs=N,
vectorization_mode="sync" | "async")`` gives N copies in one process or one process each.
"""

from __future__ import annotations

from .._extras import require

require("rl", "the Gymnasium environment (momaslope.envs)")

import gymnasium as _gym  # noqa: E402

from .observation import ObservationLayout, observation_names  # noqa: E402
from .reward import REWARD_TERMS, RewardWeights  # noqa: E402
from .slope_env import ACTIONS, SlopeTrackingEnv  # noqa: E402

__all__ = ["SlopeTrackingEnv", "RewardWeights", "REWARD_TERMS", "ACTIONS", "ObservationLayout", "observation_names",
           "ENV_ID", "register_envs"]

#: The environment's Gymnasium id.
ENV_ID = "momaslope/SlopeTracking-v0"


def register_envs() -> None:
    """Register ``ENV_ID`` with Gymnasium (idempotent; done when this package is imported)."""
    if ENV_ID not in _gym.registry:
        _gym.register(id=ENV_ID, entry_point="momaslope.envs.slope_env:SlopeTrackingEnv", disable_env_checker=False)


register_envs()
