"""The gymnasium environments: the sampled run reproduced, the API checked, resets, divergence, rendering."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import jax
import numpy as np
import pytest
from env_rollouts import NAME, OVERRIDES, rollout
from gymnasium.utils.env_checker import check_env

import neurotrack as nt
from neurotrack.envs import ENV_IDS, TrackingEnv, env_id
from neurotrack.infra.errors import ConfigError

ZERO = np.zeros(2)


def _signals(res, names):
    return np.stack([res[n] for n in names], axis=1)


def test_every_bundled_scenario_is_registered():
    names = [n for n, _ in nt.list_scenarios()]
    assert tuple(f"neurotrack/{n}-v0" for n in names) == ENV_IDS
    assert all(eid in gymnasium.registry for eid in ENV_IDS)
    assert gymnasium.registry[env_id(NAME)].kwargs == {"scenario": NAME}


def test_the_module_form_makes_an_env_without_importing_the_package():
    code = ("import gymnasium, sys; env = gymnasium.make('neurotrack.envs:neurotrack/wmr-mlp-computed-torque-v0'); "
            "print(env.observation_space.shape, env.action_space.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[0] == "(18,) (2,)"


def test_a_zero_residual_is_the_sampled_run(sampled_run):
    env = TrackingEnv(NAME, overrides=OVERRIDES, action_mode="residual")
    ro = rollout(env, [ZERO] * 1000)
    plant = env.functional.episodes.base.loop.plant
    X, U = _signals(sampled_run, plant.state_names), _signals(sampled_run, plant.input_names)
    assert len(ro["u"]) == env.max_episode_steps == len(U) - 1 == 100
    assert ro["truncated"][-1] and not ro["truncated"][:-1].any() and not ro["terminated"].any()
    np.testing.assert_allclose(ro["x"], X, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ro["u"], U[:-1], rtol=1e-12, atol=1e-12)
    # the controller learned as in the run: its final weights are the run's
    for a, b in zip(jax.tree_util.tree_leaves(env.state.sim["ctrl"]),
                    jax.tree_util.tree_leaves(sampled_run.final_state["ctrl"]), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-12)


def test_input_mode_replaying_the_controllers_inputs_is_the_sampled_run(sampled_run):
    plant = nt.load_scenario(NAME).loop.plant
    X, U = _signals(sampled_run, plant.state_names), _signals(sampled_run, plant.input_names)
    env = TrackingEnv(NAME, overrides=OVERRIDES, action_mode="input", action_scale=1.0)
    ro = rollout(env, U[:-1])
    np.testing.assert_allclose(ro["x"], X, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(ro["u"], U[:-1])
    # the controller is off: its state never moves
    before = nt.load_scenario(NAME, ["sim.mode=sampled"]).loop.initial_state()["ctrl"]
    for a, b in zip(jax.tree_util.tree_leaves(env.state.sim["ctrl"]), jax.tree_util.tree_leaves(before), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_the_reward_is_the_weighted_error_and_effort_it_documents():
    w = {"x": 2.0, "y": 0.5, "theta": 0.0}
    env = TrackingEnv(NAME, overrides=OVERRIDES, error_weights=w, effort_weight=0.1, action_scale=[0.5, 2.0])
    assert env.observation_names[-3:] == ("e_x", "e_y", "e_theta")
    env.reset(seed=0)
    obs, r, *_, info = env.step(np.array([0.3, -0.2]))
    e, u = obs[-3:], info["u"]
    assert r == pytest.approx(-(2.0 * e[0] ** 2 + 0.5 * e[1] ** 2 + 0.1 * ((u[0] / 0.5) ** 2 + (u[1] / 2.0) ** 2)),
                              rel=1e-12)


def test_check_env_passes_on_the_registered_env():
    env = gymnasium.make(env_id(NAME), overrides=OVERRIDES)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # only the expected advice: an unbounded observation Box
    assert {str(w.message) for w in caught} <= {"\x1b[33mWARN: A Box observation space minimum value is -infinity. "
                                                "This is probably too low.\x1b[0m",
                                                "\x1b[33mWARN: A Box observation space maximum value is infinity. "
                                                "This is probably too high.\x1b[0m"}


def test_seeded_resets_are_sweep_samples_reproducible_and_differ_across_seeds():
    from neurotrack.workflows.sweep import SweepManifest, SweepPlan

    vary = ["plant.mass=uniform(8,12)", "plant.pose0[1]=uniform(-2,-1)"]
    env = TrackingEnv(NAME, overrides=OVERRIDES, vary=vary)
    o1, i1 = env.reset(seed=5)
    o2, i2 = env.reset()
    o1b, i1b = env.reset(seed=5)
    o3, i3 = env.reset(seed=6)
    assert (i1["episode"], i2["episode"], i1b["episode"]) == (0, 1, 0)
    assert i1["values"] == i1b["values"] != i2["values"] != i3["values"]
    np.testing.assert_array_equal(o1, o1b)
    assert o1[1] != o2[1] != o3[1]  # y.q[1]: the varied start
    plan = SweepPlan(SweepManifest.create(NAME, ["sim.mode=sampled", "sim.record_dt=0.01", *OVERRIDES], vary, seed=5,
                                          samples=2, chunk=2))
    assert [i1["values"], i2["values"]] == [plan.values(0), plan.values(1)]
    env.reset(seed=5, options={"episode": 1})
    assert float(env.state.loop.plant.mass) == pytest.approx(plan.values(1)["plant.mass"], rel=1e-15)


def test_a_huge_action_diverges_and_terminates_with_the_penalty():
    # the robot's traction limit (±2 N m) lifted: at its limits the plant clips the action and nothing diverges
    env = TrackingEnv(NAME, overrides=[*OVERRIDES, "plant.torque_limit=none"], action_mode="input", action_scale=1.0,
                      divergence_penalty=50.0)
    obs0, _ = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.array([1e12, -1e12]))
    assert term and not trunc and r == -50.0
    assert np.all(np.isfinite(obs))
    np.testing.assert_array_equal(obs, obs0)  # the state stays where it was, as a diverged run's does
    assert info["t"] == 0.0


def test_render_draws_the_robot():
    env = TrackingEnv(NAME, overrides=OVERRIDES, render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    for _ in range(3):
        env.step(ZERO)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (120, 160, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10  # a picture, not a blank


@pytest.mark.parametrize("kwargs, match", [
    ({"action_mode": "torque"}, "action_mode"),
    ({"overrides": ["sim.mode=continuous"]}, "sim.mode"),
    ({"error_weights": {"z": 1.0}}, "error_weights"),
    ({"action_scale": [1.0]}, "action_scale"),
    ({"vary": ["sim.dt=uniform(0.001,0.002)"]}, "static"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_settings_are_one_line_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        TrackingEnv(NAME, **{"overrides": OVERRIDES, **kwargs})


def test_bad_actions_and_seeds_are_config_errors():
    env = TrackingEnv(NAME, overrides=OVERRIDES)
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(ZERO)
    with pytest.raises(ConfigError, match="seed"):
        env.reset(seed=2**40)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ConfigError, match="options"):
        env.reset(options={"episodes": 2})


def test_a_float32_episode_is_the_float32_sampled_run():
    over = [*OVERRIDES, "sim.precision=float32"]
    res = nt.run_scenario(NAME, ["sim.mode=sampled", "sim.record_dt=0.01", *over])
    env = TrackingEnv(NAME, overrides=over)
    assert env.observation_space.dtype == np.float32
    ro = rollout(env, [np.zeros(2, np.float32)] * 1000)
    assert ro["obs"].dtype == np.float32
    plant = env.functional.episodes.base.loop.plant
    # the same float32 program up to the compiler: the episode starts where the float64 one does, as the run
    np.testing.assert_allclose(ro["x"], _signals(res, plant.state_names), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ro["u"], _signals(res, plant.input_names)[:-1], rtol=1e-4, atol=1e-6)
