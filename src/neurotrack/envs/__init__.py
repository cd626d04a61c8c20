"""Gymnasium environments of the bundled scenarios, and the same as pure JAX functions.

    import gymnasium, neurotrack.envs
    env = gymnasium.make("neurotrack/wmr-mlp-computed-torque-v0", action_mode="residual")

Importing this package registers ``neurotrack/NAME-v0`` for every bundled scenario. ``TrackingEnv`` is the
gymnasium environment, ``FunctionalEnv`` its pure ``reset(key, params)`` / ``step(state, action)`` for jit and
vmap. docs/gym.md documents the observation, the action modes, the reward and the resets.
"""

from neurotrack.envs.functional import EnvState, FunctionalEnv
from neurotrack.envs.registration import env_id, register_envs
from neurotrack.envs.settings import EnvSettings, make_settings
from neurotrack.envs.tracking_env import TrackingEnv

ENV_IDS = tuple(register_envs())

__all__ = ["ENV_IDS", "EnvSettings", "EnvState", "FunctionalEnv", "TrackingEnv", "env_id", "make_settings",
           "register_envs"]
