"""The environments' tests share one scenario and one short horizon (so they share compiled steps) and a rollout."""

from __future__ import annotations

import numpy as np

NAME = "wmr-mlp-computed-torque"
T_FINAL = 1.0  # s: 100 controller periods at the scenario's 10 ms
OVERRIDES = [f"sim.t_final={T_FINAL}"]


def plant_states(env) -> np.ndarray:
    return np.asarray(env.state.sim["plant"])


def rollout(env, actions, seed: int = 0) -> dict[str, np.ndarray]:
    """Reset with ``seed`` and step through ``actions`` (or until the episode ends): observations, rewards,
    applied inputs, plant states (one more than steps), flags."""
    obs, _ = env.reset(seed=seed)
    out = {"obs": [obs], "reward": [], "u": [], "x": [plant_states(env)], "terminated": [], "truncated": []}
    for a in actions:
        o, r, term, trunc, info = env.step(a)
        for k, v in (("obs", o), ("reward", r), ("u", info["u"]), ("x", plant_states(env)), ("terminated", term),
                     ("truncated", trunc)):
            out[k].append(v)
        if term or trunc:
            break
    return {k: np.asarray(v) for k, v in out.items()}

