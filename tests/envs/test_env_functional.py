"""The functional interface: pure reset/step that jit and vmap, the same steps as the gymnasium environment."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from env_rollouts import NAME, OVERRIDES

from neurotrack.envs import FunctionalEnv, TrackingEnv

VARY = ["plant.mass=uniform(8,12)", "plant.pose0[1]=uniform(-2,-1)"]
N, STEPS = 8, 12


@pytest.fixture(scope="module")
def fenv():
    return FunctionalEnv.make(NAME, OVERRIDES, vary=VARY)


def _actions(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (STEPS, N, 2))


def test_vmap_over_8_envs_is_8_single_envs(fenv):
    params = fenv.params(seed=3, n=N)
    actions = _actions()
    reset, step = jax.jit(jax.vmap(fenv.reset, in_axes=(None, 0))), jax.jit(jax.vmap(fenv.step))
    state, obs = reset(None, params)
    batched = [np.asarray(obs)]
    rewards = []
    for a in actions:
        state, obs, r, term, trunc = step(state, jnp.asarray(a))
        batched.append(np.asarray(obs))
        rewards.append(np.asarray(r))
        assert not np.asarray(term).any() and not np.asarray(trunc).any()
    one_reset, one_step = jax.jit(fenv.reset), jax.jit(fenv.step)
    for i in range(N):
        s, o = one_reset(None, fenv.params(seed=3, start=i))
        single, rs = [np.asarray(o)], []
        for a in actions[:, i]:
            s, o, r, _, _ = one_step(s, jnp.asarray(a))
            single.append(np.asarray(o))
            rs.append(float(r))
        np.testing.assert_allclose(np.array(batched)[:, i], np.array(single), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.array(rewards)[:, i], rs, rtol=1e-12, atol=1e-12)
    # the robots differ: the batch is of perturbed robots, not 8 copies
    assert len({round(float(m), 9) for m in np.asarray(params.loop.plant.mass)}) == N


def test_the_functional_steps_are_the_gymnasium_envs(fenv):
    env = TrackingEnv(NAME, overrides=OVERRIDES, vary=VARY)
    obs_env, info = env.reset(seed=3, options={"episode": 2})
    state, obs = jax.jit(fenv.reset)(None, fenv.params(seed=3, start=2))
    np.testing.assert_array_equal(np.asarray(obs), obs_env)
    step = jax.jit(fenv.step)
    for a in _actions(1)[:, 0]:
        state, obs, r, term, trunc = step(state, jnp.asarray(a))
        o, r_env, *_ = env.step(a)
        np.testing.assert_allclose(np.asarray(obs), o, rtol=1e-12, atol=1e-12)
        assert float(r) == pytest.approx(r_env, rel=1e-12)


def test_a_key_seeds_the_noise_and_none_keeps_the_descriptions_seed():
    fe = FunctionalEnv.make(NAME, [*OVERRIDES, "sim.noise_std=0.01"])
    params = fe.params(seed=0)
    reset = jax.jit(fe.reset)
    _, a = reset(jax.random.PRNGKey(1), params)
    _, b = reset(jax.random.PRNGKey(1), params)
    _, c = reset(jax.random.PRNGKey(2), params)
    s0, _ = reset(None, params)
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert not np.array_equal(np.asarray(a), np.asarray(c))
    assert int(s0.loop.sim.noise_seed) == int(params.loop.sim.noise_seed)
