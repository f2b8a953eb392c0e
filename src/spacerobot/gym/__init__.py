"""Gymnasium environments on the verified plant: ``spacerobot/PlanarTracking-v0`` and
``spacerobot/SpatialTracking-v0``, registered when this module is imported.

>>> import gymnasium as gym
>>> import spacerobot.gym
>>> env = gym.make("spacerobot/PlanarTracking-v0", residual="cnn_l2")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The environments (:class:`PlanarTrackingEnv`, :class:`SpatialTrackingEnv`, in
:mod:`spacerobot.gym.tracking`) are thin wrappers over :class:`spacerobot.Stepper`: one
control period of the scenario's sampled loop per step, the plant compiled in between. They
need the optional extra ``pip install "spacerobot[gym]"`` (Gymnasium 1.x); nothing else in
spacerobot imports Gymnasium.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - exercised where the extra is missing
    raise ImportError('spacerobot.gym needs Gymnasium: pip install "spacerobot[gym]"') from exc

from spacerobot.gym.tracking import (
    PLANAR_TORQUE_LIMIT,
    SPATIAL_TORQUE_LIMIT,
    PlanarTrackingEnv,
    SpatialTrackingEnv,
    TrackingEnv,
)

__all__ = [
    "ENVIRONMENTS",
    "PLANAR_TORQUE_LIMIT",
    "SPATIAL_TORQUE_LIMIT",
    "PlanarTrackingEnv",
    "SpatialTrackingEnv",
    "TrackingEnv",
]

#: The registered ids and their entry points.
ENVIRONMENTS = {
    "spacerobot/PlanarTracking-v0": "spacerobot.gym.tracking:PlanarTrackingEnv",
    "spacerobot/SpatialTracking-v0": "spacerobot.gym.tracking:SpatialTrackingEnv",
}

for _id, _entry in ENVIRONMENTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
