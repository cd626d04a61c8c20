"""Every bundled scenario: a zero residual reproduces its sampled run, and its env passes check_env (slow)."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from env_rollouts import rollout
from gymnasium.utils.env_checker import check_env

import neurotrack as nt
from neurotrack.envs import TrackingEnv, env_id

T = 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n, _ in nt.list_scenarios() if not n.endswith("-tuned")])  # -tuned: other gains
def test_every_scenario_zero_residual_is_its_sampled_run_and_passes_check_env(name):
    st = nt.load_scenario(name).loop.sim.sample_time  # the scenario's own period (wmr-dnn-indirect: 2 ms)
    over = [f"sim.t_final={T}", f"sim.sample_time={st}"]
    res = nt.run_scenario(name, ["sim.mode=sampled", f"sim.record_dt={st}", *over])
    assert not res.diverged
    env = TrackingEnv(name, overrides=over)
    plant = env.functional.episodes.base.loop.plant
    ro = rollout(env, [np.zeros(len(plant.input_names))] * 100000)
    assert ro["truncated"][-1]
    x_run, u_run = np.stack([res[n] for n in plant.state_names], 1), np.stack([res[n] for n in plant.input_names], 1)
    # two programs of the same arithmetic (XLA fuses them apart): 1e-12 of each signal's range
    np.testing.assert_allclose(ro["x"], x_run, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(x_run))))
    np.testing.assert_allclose(ro["u"], u_run[:-1], rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(u_run))))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(gymnasium.make(env_id(name), overrides=over).unwrapped)
